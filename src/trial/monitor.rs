//! Watching the ego during a merge: the first contact (rapier contact events), the smallest
//! body-to-body gap (rapier distance queries) and the smallest centre distance; the labels they
//! give come from [`super::label::MergeRule::labels`].

use super::affordance::NO_VEHICLE_GAP_M;
use crate::map::geometry::dist;
use crate::world::{Contact, VehicleId, World};

/// Body gap (m) beyond which the exact distance query is skipped (its centre is farther than this
/// plus both half lengths, so it cannot be the smallest gap that matters).
const GAP_QUERY_RANGE_M: f32 = 12.0;

/// What has been seen of the ego so far.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeMonitor {
    /// The watched vehicle.
    pub ego: VehicleId,
    /// Seconds (from the watch start) of its first contact.
    pub collision_time: Option<f32>,
    /// Smallest body gap (m) seen, capped at [`NO_VEHICLE_GAP_M`].
    pub min_gap: f32,
    /// When (s) the smallest gap was seen.
    pub min_gap_time: f32,
    /// Which vehicle was at the smallest gap.
    pub min_gap_vehicle: Option<VehicleId>,
    /// Smallest centre distance (m) seen.
    pub min_centre: f32,
}

impl MergeMonitor {
    /// Starts watching `ego`.
    pub fn new(ego: VehicleId) -> Self {
        Self {
            ego,
            collision_time: None,
            min_gap: NO_VEHICLE_GAP_M,
            min_gap_time: 0.0,
            min_gap_vehicle: None,
            min_centre: f32::INFINITY,
        }
    }

    /// Takes in one substep: the contacts it reported and the world after it, `t` seconds into the
    /// watch.
    pub fn observe(&mut self, world: &World<'_>, contacts: &[Contact], t: f32) {
        let ego = self.ego;
        if self.collision_time.is_none() && contacts.iter().any(|&(a, b)| a == ego || b == ego) {
            self.collision_time = Some(t);
        }
        let me = world.vehicle(ego);
        for o in world.vehicles().iter().filter(|o| o.active && o.id != ego) {
            let centre = dist(o.state.position(), me.state.position());
            self.min_centre = self.min_centre.min(centre);
            if centre - (o.model.length + me.model.length) / 2.0 > GAP_QUERY_RANGE_M {
                continue;
            }
            let gap = world.body_gap(ego, o.id);
            if gap < self.min_gap {
                (self.min_gap, self.min_gap_time, self.min_gap_vehicle) = (gap, t, Some(o.id));
            }
        }
    }
}
