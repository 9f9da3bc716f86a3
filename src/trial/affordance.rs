//! Ground-truth "implicit affordances" of the ego at a kept frame: where it sits in its lane and what
//! is around it in its own lane and in the lane it is about to merge into.

use serde::Serialize;

use crate::map::geometry::wrap_angle;
use crate::map::LaneIdx;
use crate::world::{VehicleId, World};

/// Number of affordance values per frame.
pub const AFFORDANCE_LEN: usize = 10;

/// Names of the affordance values, in order. Gaps are body to body along the lane (m), relative
/// speeds are the other vehicle's speed along the lane minus the ego's (m/s). With no vehicle in
/// range a gap reads [`NO_VEHICLE_GAP_M`] and its relative speed 0.
pub const AFFORDANCE_NAMES: [&str; AFFORDANCE_LEN] = [
    "lateral_offset_m",
    "relative_yaw_rad",
    "own_ahead_gap_m",
    "own_ahead_rel_speed_mps",
    "own_behind_gap_m",
    "own_behind_rel_speed_mps",
    "target_ahead_gap_m",
    "target_ahead_rel_speed_mps",
    "target_behind_gap_m",
    "target_behind_rel_speed_mps",
];

/// The gap (m) reported when no vehicle is in range.
pub const NO_VEHICLE_GAP_M: f32 = 60.0;

/// Affordances of one frame, in the order of [`AFFORDANCE_NAMES`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Affordance(pub [f32; AFFORDANCE_LEN]);

impl Affordance {
    /// TMPUD's non-visual rule: the merge is called unsafe when a vehicle in the target lane,
    /// ahead or behind, is within `gap_m` (body to body).
    pub fn target_lane_vehicle_within(&self, gap_m: f32) -> bool {
        let a = &self.0;
        a[6] < gap_m || a[8] < gap_m
    }
}

/// Measures the ego's affordances in the world as it is now. `target` is the merge's target lane.
pub fn measure(world: &World<'_>, ego: VehicleId, target: LaneIdx) -> Affordance {
    let v = world.vehicle(ego);
    let lane = &world.map().graph.lanes[v.lane];
    let heading = lane.centre.heading_at(v.s);
    let mut out = [0.0; AFFORDANCE_LEN];
    out[0] = v.t;
    out[1] = wrap_angle(v.state.yaw - heading);
    let ego_speed = v.state.speed * out[1].cos();
    for (k, l) in [(2, v.lane), (6, target)] {
        let (ahead, behind) = world.neighbours_in_lane(ego, l);
        for (j, n) in [(k, ahead), (k + 2, behind)] {
            (out[j], out[j + 1]) = match n {
                Some((o, d, speed)) => {
                    let half = (world.vehicle(o).model.length + v.model.length) / 2.0;
                    // max first: a gap that is not a number reads as touching, not as NaN.
                    #[allow(clippy::manual_clamp)]
                    let gap = (d - half).max(0.0).min(NO_VEHICLE_GAP_M);
                    (gap, speed - ego_speed)
                }
                None => (NO_VEHICLE_GAP_M, 0.0),
            };
        }
    }
    Affordance(out)
}
