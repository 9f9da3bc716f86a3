//! Maps: OpenDRIVE road networks imported with the `xodr` crate, baked into the project's lane graph,
//! with merge roads, points of interest and the ASP facts the planner needs.
//!
//! ```no_run
//! let map = glad::map::Map::load("maps/glad-town.xodr")?;
//! println!("{} merge roads", map.merge_roads.len());
//! # Ok::<(), glad::map::MapError>(())
//! ```

pub mod conflicts;
mod error;
pub mod facts;
pub mod geometry;
pub mod graph;
pub mod lane_index;
pub mod merge;
pub mod pois;
pub mod town;

use std::path::{Path, PathBuf};

use serde::Serialize;
use sha2::{Digest, Sha256};

pub use conflicts::Conflict;
pub use error::MapError;
pub use geometry::{Centreline, Station, Vec2};
pub use graph::{Elevation, JunctionIdx, Lane, LaneGraph, LaneIdx, Turn, LEVEL_SEPARATION_M};
pub use merge::{MergeRoad, MIN_MERGE_LENGTH_M};
pub use pois::Poi;

/// The built-in town's OpenDRIVE text (written by [`town::generate`]).
pub const BUILTIN_TOWN_XODR: &str = include_str!("../../maps/glad-town.xodr");
/// The built-in town's POI file.
pub const BUILTIN_TOWN_POIS: &str = include_str!("../../maps/glad-town.pois.toml");
/// The name the built-in town goes by.
pub const BUILTIN_TOWN_NAME: &str = "glad-town";

/// A loaded map: the imported network, its lane graph, merge roads and POIs.
#[derive(Debug, Clone)]
pub struct Map {
    /// Short name (file stem, or `glad-town`).
    pub name: String,
    /// Where it was read from (`<built-in>` for the built-in town).
    pub source: PathBuf,
    /// SHA-256 of the OpenDRIVE text, hex.
    pub sha256: String,
    /// The imported network (surface mesh, road marks, objects for the renderer).
    pub network: xodr::RoadNetwork,
    /// The driving-lane graph.
    pub graph: LaneGraph,
    /// Merge roads, see [`merge`].
    pub merge_roads: Vec<MergeRoad>,
    /// Per lane (indexed by [`LaneIdx`]), where its path meets other lanes of its junction; empty
    /// outside junctions. See [`conflicts`].
    pub conflicts: Vec<Vec<Conflict>>,
    /// Points of interest, empty when the map has no POI file.
    pub pois: Vec<Poi>,
    /// Which lanes a body may overlap, by where it is (for the world's lane searches).
    pub lane_index: lane_index::LaneIndex,
}

/// A summary of a map, as `glad map --json` prints it.
#[derive(Debug, Clone, Serialize)]
pub struct MapSummary {
    /// Map name.
    pub name: String,
    /// SHA-256 of the OpenDRIVE text.
    pub sha256: String,
    /// Roads with driving lanes.
    pub roads: usize,
    /// Driving lanes.
    pub lanes: usize,
    /// Junctions with driving lanes.
    pub junctions: usize,
    /// Number of merge roads.
    pub merge_roads: usize,
    /// POI names.
    pub pois: Vec<String>,
}

impl Map {
    /// The built-in town with its POIs.
    pub fn builtin() -> Self {
        Self::from_xodr_text(
            BUILTIN_TOWN_XODR,
            Path::new("<built-in glad-town>"),
            BUILTIN_TOWN_NAME,
        )
        .and_then(|mut m| {
            m.pois = pois::parse_pois(
                BUILTIN_TOWN_POIS,
                Path::new("<built-in glad-town.pois.toml>"),
                &m.graph,
            )?;
            Ok(m)
        })
        .expect("the built-in town is valid")
    }

    /// Loads an OpenDRIVE file, and its POIs from `STEM.pois.toml` beside it when that file exists.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, MapError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MapError::Read {
            path: path.to_owned(),
            source,
        })?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("map")
            .to_owned();
        let mut map = Self::from_xodr_text(&text, path, &stem)?;
        let poi_path = path.with_file_name(format!("{stem}.pois.toml"));
        if poi_path.exists() {
            let poi_text =
                std::fs::read_to_string(&poi_path).map_err(|source| MapError::PoiRead {
                    path: poi_path.clone(),
                    source,
                })?;
            map.pois = pois::parse_pois(&poi_text, &poi_path, &map.graph)?;
        }
        Ok(map)
    }

    /// Loads `path`, or the built-in town when `None`.
    pub fn load_or_builtin(path: Option<&Path>) -> Result<Self, MapError> {
        match path {
            Some(p) => Self::load(p),
            None => Ok(Self::builtin()),
        }
    }

    /// Imports OpenDRIVE text; `path` and `name` only label the result and its errors.
    pub fn from_xodr_text(text: &str, path: &Path, name: &str) -> Result<Self, MapError> {
        let network = xodr::load_str(text).map_err(|source| MapError::Import {
            path: path.to_owned(),
            source,
        })?;
        let graph = LaneGraph::from_network(&network);
        if graph.lanes.is_empty() {
            return Err(MapError::NoDrivingLanes {
                path: path.to_owned(),
            });
        }
        check_extent(&graph, path)?;
        let merge_roads = merge::find_merge_roads(&graph);
        let conflicts = conflicts::junction_conflicts(&graph.lanes);
        let lane_index = lane_index::LaneIndex::new(&graph.lanes);
        let sha256 = Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        Ok(Self {
            name: name.to_owned(),
            source: path.to_owned(),
            sha256,
            network,
            graph,
            merge_roads,
            conflicts,
            pois: Vec::new(),
            lane_index,
        })
    }

    /// The summary `glad map` prints.
    pub fn summary(&self) -> MapSummary {
        MapSummary {
            name: self.name.clone(),
            sha256: self.sha256.clone(),
            roads: self.graph.roads,
            lanes: self.graph.lanes.len(),
            junctions: self.graph.junction_ids.len(),
            merge_roads: self.merge_roads.len(),
            pois: self.pois.iter().map(|p| p.name.clone()).collect(),
        }
    }

    /// The POI with this name.
    pub fn poi(&self, name: &str) -> Option<&Poi> {
        self.pois.iter().find(|p| p.name == name)
    }

    /// The axis-aligned bounds of all driving lanes: `(min, max)` in metres.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let mut lo = [f32::INFINITY; 2];
        let mut hi = [f32::NEG_INFINITY; 2];
        for b in self.graph.lanes.iter().map(|l| l.centre.bounds()) {
            for k in 0..2 {
                lo[k] = lo[k].min(b[k]);
                hi[k] = hi[k].max(b[k + 2]);
            }
        }
        (lo, hi)
    }
}

/// The largest side (m) of the box a map's lanes may span: the lane index grids it in 8 m cells,
/// so a larger box (most often one damaged coordinate) would allocate without bound.
pub const MAX_EXTENT_M: f32 = 20_000.0;

/// Refuses lanes whose coordinates are not finite or span more than [`MAX_EXTENT_M`].
fn check_extent(graph: &LaneGraph, path: &Path) -> Result<(), MapError> {
    let mut b = [
        f32::INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NEG_INFINITY,
    ];
    for l in graph.lanes.iter().map(|l| l.centre.bounds()) {
        b = [
            b[0].min(l[0]),
            b[1].min(l[1]),
            b[2].max(l[2]),
            b[3].max(l[3]),
        ];
    }
    let (w, h) = (b[2] - b[0], b[3] - b[1]);
    if w.is_finite() && h.is_finite() && w <= MAX_EXTENT_M && h <= MAX_EXTENT_M {
        return Ok(());
    }
    Err(MapError::Extent {
        path: path.to_owned(),
        extent: format!("{w:.0} × {h:.0} m"),
        limit_km: MAX_EXTENT_M / 1000.0,
    })
}
