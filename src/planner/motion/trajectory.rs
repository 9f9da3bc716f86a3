//! A behavior plan laid out as a trajectory: lane centres, quintic lateral blends for merges,
//! junction paths for turns and straights, the stop at the goal's POI; metres per behavior.

use serde::Serialize;

use super::astar::junction_path;
use super::{MotionError, MERGE_LEAD_M, MERGE_LENGTH_M, MIN_MERGE_M, POINT_SPACING_M};
use crate::map::geometry::dist;
use crate::map::{LaneIdx, Map};
use crate::planner::vocab::{Behavior, Step};

/// What one behavior drives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BehaviorMotion {
    /// The behavior.
    pub step: Step,
    /// The lanes it enters, in order (junction lanes, then its target lane; empty for park).
    pub lanes: Vec<LaneIdx>,
    /// Where it starts along the trajectory (m).
    pub start_m: f32,
    /// Metres of trajectory from its start to the next behavior's (its motion cost).
    pub length_m: f32,
}

/// A trajectory for a behavior plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionPlan {
    /// The lane it starts on.
    pub start_lane: LaneIdx,
    /// Points (m) every ~[`POINT_SPACING_M`], in driving order.
    pub points: Vec<[f32; 2]>,
    /// The behaviors along it.
    pub behaviors: Vec<BehaviorMotion>,
    /// Total length (m).
    pub length_m: f32,
}

/// Where a park behavior stops on `lane`: the first POI on it, else 5 m before its end.
fn park_s(map: &Map, lane: LaneIdx) -> f32 {
    let len = map.graph.lanes[lane].length;
    map.pois
        .iter()
        .find(|p| p.lane == lane)
        .map_or(len - 5.0, |p| p.s)
        .clamp(0.0, len)
}

/// Appends points of `lane`'s centre from `s0` to `s1` (m).
fn push_lane(map: &Map, lane: LaneIdx, s0: f32, s1: f32, pts: &mut Vec<[f32; 2]>) {
    let c = &map.graph.lanes[lane].centre;
    let n = ((s1 - s0) / POINT_SPACING_M).ceil().max(0.0) as usize;
    for i in 1..=n {
        let s = s0 + (s1 - s0) * i as f32 / n as f32;
        pts.push(c.point_at(s));
    }
}

fn arc_length(pts: &[[f32; 2]]) -> f32 {
    pts.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Lays out `steps` from arc length `start_s` on lane `start`.
pub fn plan_motion(
    map: &Map,
    start: LaneIdx,
    start_s: f32,
    steps: &[Step],
) -> Result<MotionPlan, MotionError> {
    let lanes = &map.graph.lanes;
    let mut path = Path {
        map,
        pts: vec![lanes[start].centre.point_at(start_s)],
        lane: start,
        s: start_s,
    };
    let mut behaviors: Vec<BehaviorMotion> = Vec::with_capacity(steps.len());
    for step in steps {
        let (start_m, lanes_driven) = match step.behavior {
            Behavior::MergeLeft | Behavior::MergeRight => (path.merge(step)?, vec![step.to]),
            Behavior::Park | Behavior::Stop => (path.park(), Vec::new()),
            Behavior::TurnLeft | Behavior::TurnRight | Behavior::GoStraight => {
                path.through(step)?
            }
        };
        behaviors.push(BehaviorMotion {
            step: *step,
            lanes: lanes_driven,
            start_m,
            length_m: 0.0,
        });
    }
    let Path {
        mut pts, lane, s, ..
    } = path;
    if !matches!(
        steps.last().map(|s| s.behavior),
        Some(Behavior::Park | Behavior::Stop)
    ) {
        push_lane(map, lane, s, lanes[lane].length, &mut pts);
    }
    pts.dedup_by(|a, b| dist(*a, *b) < 1e-3);
    let length_m = arc_length(&pts);
    for i in 0..behaviors.len() {
        let end = behaviors.get(i + 1).map_or(length_m, |b| b.start_m);
        behaviors[i].length_m = end - behaviors[i].start_m;
    }
    Ok(MotionPlan {
        start_lane: start,
        points: pts,
        behaviors,
        length_m,
    })
}

/// A motion plan's polyline as it is built, and where along the lanes it has got to.
struct Path<'m> {
    map: &'m Map,
    pts: Vec<[f32; 2]>,
    lane: LaneIdx,
    /// Arc length along `lane`.
    s: f32,
}

impl Path<'_> {
    /// A lane change into the neighbour `step.to`: a lead along the lane, then a quintic blend
    /// onto the neighbour's centreline. On a short stretch (leaving a POI near a lane's end) the
    /// lead and then the change itself shorten, down to [`MIN_MERGE_M`]. Returns where along the
    /// plan the change starts.
    fn merge(&mut self, step: &Step) -> Result<f32, MotionError> {
        let lanes = &self.map.graph.lanes;
        let lane = self.lane;
        let neighbour = if step.behavior == Behavior::MergeLeft {
            lanes[lane].left
        } else {
            lanes[lane].right
        };
        if neighbour != Some(step.to) {
            return Err(MotionError::NotNeighbour {
                from: lane,
                to: step.to,
                behavior: step.behavior.name(),
            });
        }
        let left = lanes[lane].length - self.s;
        let lead = (left - MERGE_LENGTH_M - 1.0).clamp(0.0, MERGE_LEAD_M);
        let lead_end = self.s + lead;
        push_lane(self.map, lane, self.s, lead_end, &mut self.pts);
        let start_m = arc_length(&self.pts);
        let d = MERGE_LENGTH_M.min(left - lead - 1.0);
        if d < MIN_MERGE_M {
            return Err(MotionError::NoRoomToMerge { lane, left_m: left });
        }
        let (from_c, to_c) = (&lanes[lane].centre, &lanes[step.to].centre);
        let n = (d / POINT_SPACING_M).ceil() as usize;
        for i in 1..=n {
            let u = i as f32 / n as f32;
            let a = from_c.point_at(lead_end + u * d);
            let b = to_c.point_at(to_c.project(a).s);
            let w = crate::world::vehicle::quintic(u);
            self.pts
                .push([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]);
        }
        self.s = to_c.project(*self.pts.last().expect("points")).s;
        self.lane = step.to;
        Ok(start_m)
    }

    /// Drives on along the lane to where the plan parks (or stops) on it. Returns where along
    /// the plan the behavior starts.
    fn park(&mut self) -> f32 {
        let start_m = arc_length(&self.pts);
        let end = park_s(self.map, self.lane).max(self.s);
        push_lane(self.map, self.lane, self.s, end, &mut self.pts);
        self.s = end;
        start_m
    }

    /// To the lane's end, then onto `step.to`: a successor, or through a junction along its
    /// lanes. Returns where along the plan the behavior starts and the lanes it drives.
    fn through(&mut self, step: &Step) -> Result<(f32, Vec<LaneIdx>), MotionError> {
        let (map, lane) = (self.map, self.lane);
        let lanes = &map.graph.lanes;
        push_lane(map, lane, self.s, lanes[lane].length, &mut self.pts);
        let start_m = arc_length(&self.pts);
        let path = if lanes[lane].successors.contains(&step.to) {
            vec![step.to]
        } else {
            junction_path(&map.graph, lane, step.to)
                .ok_or(MotionError::NoPath {
                    from: lane,
                    to: step.to,
                    behavior: step.behavior.name(),
                })?
                .0
        };
        for (i, &l) in path.iter().enumerate() {
            if i + 1 < path.len() {
                push_lane(map, l, 0.0, lanes[l].length, &mut self.pts);
            }
        }
        self.lane = step.to;
        self.s = 0.0;
        self.pts.push(lanes[step.to].centre.point_at(0.0));
        Ok((start_m, path))
    }
}
