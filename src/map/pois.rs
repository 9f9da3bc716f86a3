//! Points of interest (home, school, gas stations, grocery stores, the start) on a map's lanes, read
//! from a TOML file beside the map (`NAME.pois.toml`):
//!
//! ```toml
//! [[poi]]
//! name = "home"
//! road = "7"     # OpenDRIVE <road id>
//! lane = -1      # OpenDRIVE <lane id>
//! s = 40.0       # metres along the lane in its travel direction
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::MapError;
use super::graph::{LaneGraph, LaneIdx};

/// One point of interest, resolved to a lane of the graph.
#[derive(Debug, Clone, Serialize)]
pub struct Poi {
    /// Its name, e.g. `gas station 1`.
    pub name: String,
    /// The lane it is on.
    pub lane: LaneIdx,
    /// Distance (m) along that lane in its travel direction.
    pub s: f32,
    /// Its position (m).
    pub position: [f32; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoiFile {
    poi: Vec<PoiRecord>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoiRecord {
    name: String,
    road: String,
    lane: i32,
    s: f32,
}

/// Parses POI TOML text and resolves each POI on `graph`. `path` only names the file in errors.
pub fn parse_pois(text: &str, path: &Path, graph: &LaneGraph) -> Result<Vec<Poi>, MapError> {
    let err = |reason: String| MapError::Pois {
        path: path.to_owned(),
        reason,
    };
    let file: PoiFile = toml::from_str(text).map_err(|source| MapError::PoiSyntax {
        path: path.to_owned(),
        source,
    })?;
    let mut out = Vec::new();
    for rec in file.poi {
        let lane = graph.find(&rec.road, rec.lane, None).ok_or_else(|| {
            err(format!(
                "POI `{}`: road {} has no driving lane {}",
                rec.name, rec.road, rec.lane
            ))
        })?;
        let len = graph.lanes[lane].length;
        if !(0.0..=len).contains(&rec.s) {
            return Err(err(format!(
                "POI `{}`: s = {} is off lane {} ({len:.1} m long)",
                rec.name,
                rec.s,
                graph.lanes[lane].name()
            )));
        }
        if out.iter().any(|p: &Poi| p.name == rec.name) {
            return Err(err(format!("POI `{}` is listed twice", rec.name)));
        }
        let position = graph.lanes[lane].centre.point_at(rec.s);
        out.push(Poi {
            name: rec.name,
            lane,
            s: rec.s,
            position,
        });
    }
    Ok(out)
}
