//! Merge roads: road stretches where an ego car can be forced to change lanes.
//!
//! A merge road is one lane section of one road, outside junctions, with two or more driving lanes in
//! the same direction and at least [`MIN_MERGE_LENGTH_M`] of length, so that a full lane change fits.

use std::collections::BTreeMap;

use serde::Serialize;

use super::graph::{LaneGraph, LaneIdx};

/// Shortest stretch (m) on which a lane change is considered to fit.
pub const MIN_MERGE_LENGTH_M: f32 = 40.0;

/// One merge road.
#[derive(Debug, Clone, Serialize)]
pub struct MergeRoad {
    /// Index in [`super::Map::merge_roads`].
    pub index: usize,
    /// A stable name: `road:side` with side `R` (right of the reference line, negative lane ids) or
    /// `L` (positive ids), plus `@section` for sections after the first.
    pub name: String,
    /// The OpenDRIVE `<road id>`.
    pub road: String,
    /// Lane section index.
    pub section: usize,
    /// The lanes, ordered from the leftmost to the rightmost in the travel direction.
    pub lanes: Vec<LaneIdx>,
    /// Length (m) of the stretch: the shortest of its lanes.
    pub length: f32,
}

/// Finds every merge road of a lane graph, ordered by road id (numerically where ids are numbers),
/// section and side.
pub fn find_merge_roads(graph: &LaneGraph) -> Vec<MergeRoad> {
    let mut groups: BTreeMap<(RoadKey, usize, bool), Vec<LaneIdx>> = BTreeMap::new();
    for lane in graph.lanes.iter().filter(|l| l.junction.is_none()) {
        groups
            .entry((RoadKey::new(&lane.road), lane.section, lane.od_lane < 0))
            .or_default()
            .push(lane.id);
    }
    let mut out = Vec::new();
    for ((key, section, right_side), members) in groups {
        if members.len() < 2 {
            continue;
        }
        let length = members
            .iter()
            .map(|&l| graph.lanes[l].length)
            .fold(f32::INFINITY, f32::min);
        if length < MIN_MERGE_LENGTH_M {
            continue;
        }
        // Order left to right by following `right` links from the lane with no left neighbour inside
        // the group; lanes not reached that way (a broken adjacency) are left out.
        let inside = |l: Option<LaneIdx>| l.filter(|x| members.contains(x));
        let Some(&first) = members
            .iter()
            .find(|&&l| inside(graph.lanes[l].left).is_none())
        else {
            continue;
        };
        let mut lanes = vec![first];
        while let Some(next) = inside(graph.lanes[*lanes.last().unwrap()].right) {
            if lanes.contains(&next) {
                break;
            }
            lanes.push(next);
        }
        if lanes.len() < 2 {
            continue;
        }
        let side = if right_side { "R" } else { "L" };
        let name = if section == 0 {
            format!("{}:{side}", key.raw)
        } else {
            format!("{}@{section}:{side}", key.raw)
        };
        out.push(MergeRoad {
            index: out.len(),
            name,
            road: key.raw.clone(),
            section,
            lanes,
            length,
        });
    }
    out
}

/// Sorts road ids numerically where they are numbers, else as text.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct RoadKey {
    num: Option<u64>,
    raw: String,
}

impl RoadKey {
    fn new(raw: &str) -> Self {
        Self {
            num: raw.parse().ok(),
            raw: raw.to_owned(),
        }
    }
}
