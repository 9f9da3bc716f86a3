//! The error of reading or writing a dataset file: which file, what is wrong with it, and the
//! underlying HDF5, I/O or shape error as its source where there is one.

use std::path::{Path, PathBuf};

use super::schema::READABLE_SCHEMAS;

/// A dataset file that cannot be read or written.
///
/// Variants that wrap an underlying error keep it as [`std::error::Error::source`]; their message
/// names the file and the problem, and `{:#}` (anyhow) appends the source's message.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// Missing file.
    #[error("{path}: no such file")]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// Not HDF5, or truncated.
    #[error("{path} is not a readable HDF5 file (truncated, or not HDF5)")]
    NotHdf5 {
        /// The file.
        path: PathBuf,
        /// What HDF5 said.
        #[source]
        source: hdf5::Error,
    },
    /// HDF5, but not an IM dataset of a schema this version reads.
    #[error("{path} is not a glad IM dataset of schema {READABLE_SCHEMAS:?}: {reason}")]
    WrongSchema {
        /// The file.
        path: PathBuf,
        /// What is off.
        reason: String,
    },
    /// HDF5, but an attribute of the schema cannot be read (missing, or of another type).
    #[error("{path} is not a glad IM dataset of schema {READABLE_SCHEMAS:?}: attribute `{name}`")]
    BadAttribute {
        /// The file.
        path: PathBuf,
        /// The attribute.
        name: String,
        /// What HDF5 said.
        #[source]
        source: hdf5::Error,
    },
    /// The file holds no instance (glad-collect never writes one; something else made it).
    #[error("{path}: the dataset holds no instances")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A column cannot be read: its Fletcher-32 checksum fails (damaged bytes) or HDF5 refuses it.
    #[error("{path}: cannot read /{column} (damaged: its checksum does not match, or it is not glad-collect's)")]
    Column {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// What HDF5 said.
        #[source]
        source: hdf5::Error,
    },
    /// One instance's stored chunk of `/im` or `/segmentation` cannot be read or inflated.
    #[error("{path}: cannot read /{dataset} of instance {index} (damaged)")]
    Chunk {
        /// The file.
        path: PathBuf,
        /// `im` or `segmentation`.
        dataset: String,
        /// The instance.
        index: usize,
        /// What HDF5 or the inflater said.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A column holds a value its meaning does not allow (a label other than 0 or 1, a road
    /// index past the file's road list).
    #[error("{path}: /{column} holds {value} at instance {index}; expected {expected}")]
    BadValue {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// The first instance holding a bad value.
        index: usize,
        /// Its value.
        value: u64,
        /// What the column may hold.
        expected: String,
    },
    /// A sampling weight that cannot weigh anything.
    #[error("{path}: /weight[{index}] is {value}; a sampling weight must be finite and above 0")]
    BadWeight {
        /// The file.
        path: PathBuf,
        /// The first instance holding a bad weight.
        index: usize,
        /// Its weight.
        value: f32,
    },
    /// An HDF5 call failed.
    #[error("{path}: an HDF5 call failed")]
    Hdf5 {
        /// The file.
        path: PathBuf,
        /// What failed.
        #[source]
        source: hdf5::Error,
    },
    /// The instances pushed to a writer do not fit the file it was created for (their number, or
    /// a segmentation chunk missing).
    #[error("{path}: {reason}")]
    Records {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        reason: String,
    },
    /// The affordances of the instances do not fill `/affordance` `[N, 4, K]`.
    #[error("{path}: affordance shape")]
    AffordanceShape {
        /// The file.
        path: PathBuf,
        /// What ndarray said.
        #[source]
        source: ndarray::ShapeError,
    },
    /// The finished temporary file cannot be renamed into place.
    #[error("{path}: cannot rename {tmp} into place")]
    Rename {
        /// The file.
        path: PathBuf,
        /// The temporary file it was written as.
        tmp: PathBuf,
        /// What the rename said.
        #[source]
        source: std::io::Error,
    },
}

/// Wraps an HDF5 error of a call on the file at `path`, its message on one line.
pub(super) fn h5err(path: &Path) -> impl Fn(hdf5::Error) -> DatasetError + '_ {
    move |source| DatasetError::Hdf5 {
        path: path.to_owned(),
        source: one_line(&source).into(),
    }
}

/// An HDF5 error's message on one line: libhdf5's can span several (a failed write reports the
/// time as `ctime` prints it, with its newline), and an error a binary prints is one line.
pub fn one_line(e: &hdf5::Error) -> String {
    e.to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}
