//! Errors raised while loading a map or its POI file. Each names the file and what is wrong with it.

use std::path::PathBuf;

/// A map, or its POI file, that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The file could not be read at all.
    #[error("cannot read map {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The OpenDRIVE importer rejected the document (not XML, not OpenDRIVE, broken records).
    #[error("{path} is not a usable OpenDRIVE map")]
    Import {
        /// The file.
        path: PathBuf,
        /// What the importer said.
        source: xodr::ImportError,
    },
    /// The map parsed but has no driving lane to put a vehicle on.
    #[error(
        "{path} has no driving lanes (an OpenDRIVE map needs <lane type=\"driving\"> records)"
    )]
    NoDrivingLanes {
        /// The file.
        path: PathBuf,
    },
    /// The lanes' coordinates are not finite, or span more than a map can (a damaged number).
    #[error("{path}: the driving lanes span {extent}, beyond the {limit_km} km a map may cover (a damaged coordinate?)")]
    Extent {
        /// The file.
        path: PathBuf,
        /// What they span, as `W × H m` (or the non-finite coordinate).
        extent: String,
        /// The largest side a map may have (km).
        limit_km: f32,
    },
    /// The POI file exists but cannot be read.
    #[error("cannot read POI file {path}")]
    PoiRead {
        /// The POI file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The POI file is not valid TOML of the expected shape.
    #[error("POI file {path} is not a list of [[poi]] tables (name, road, lane, s)")]
    PoiSyntax {
        /// The POI file.
        path: PathBuf,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// The POI file names a lane the map does not have, or a place off its lane.
    #[error("POI file {path}: {reason}")]
    Pois {
        /// The POI file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
