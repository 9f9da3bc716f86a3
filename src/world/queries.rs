//! Lane queries: the leader IDM follows along a vehicle's lanes (with junction right of way), and
//! the nearest vehicles ahead and behind in a given lane.

use std::f32::consts::FRAC_1_SQRT_2;

use super::idm::Leader;
use super::junction::{goes_first, has_right_of_way};
use super::traffic::{overlaps_lane, VehicleId, World};
use crate::map::geometry::{dist, wrap_angle};
use crate::map::LaneIdx;

impl World<'_> {
    /// The nearest vehicle ahead of `id` whose body overlaps one of the lanes it drives (its lane,
    /// the next planned lanes, and while changing lanes the lane it leaves), as IDM sees it.
    pub fn leader_of(&self, id: VehicleId) -> Option<Leader> {
        self.leader_with_id(id).map(|(_, leader)| leader)
    }

    /// [`World::leader_of`] together with the leading vehicle's id: who `id` waits for.
    pub fn leader_with_id(&self, id: VehicleId) -> Option<(VehicleId, Leader)> {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        // (lane, arc length at which the lane starts relative to the vehicle's own s)
        let mut corridor: Vec<(LaneIdx, f32)> = vec![(v.lane, 0.0)];
        let mut start = lanes[v.lane].length;
        for &l in v.route.iter().take(2) {
            corridor.push((l, start));
            start += lanes[l].length;
        }
        if let Some(lc) = v.lane_change {
            let st = lanes[lc.from].centre.project(v.state.position());
            corridor.push((lc.from, v.s - st.s));
        }
        let mut best: Option<(VehicleId, Leader)> = None;
        for o in self.vehicles.iter().filter(|o| o.active && o.id != id) {
            if dist(o.state.position(), v.state.position()) > self.config.perception_range_m {
                continue;
            }
            for &(lane, offset) in &corridor {
                let l = &lanes[lane];
                let st = l.centre.project(o.state.position());
                if st.beyond > 0.0 || !overlaps_lane(o, l.width, st.t, l.centre.heading_at(st.s)) {
                    continue;
                }
                // A vehicle crossing the corridor (its heading 45° or more off the lane's) is
                // yielded to only when it is in a junction and entered its junction first: without
                // signals, crossing vehicles that each wait for the other lock the junction.
                let crossing =
                    wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos() < FRAC_1_SQRT_2;
                if crossing && !has_right_of_way(o, v) {
                    continue;
                }
                let d = st.s + offset - v.s;
                if d <= 0.0 {
                    continue;
                }
                // Two vehicles on converging lanes may each have the other ahead on its path; if
                // both waited, neither would move. The one that goes first ignores the other.
                if o.lane != lane
                    && ((self.is_ahead_on_path(v, o) && goes_first(v, o)) || self.waits_for(o, v))
                {
                    continue;
                }
                let speed =
                    o.state.speed * wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos();
                if best.is_none_or(|b| d < b.1.distance) {
                    best = Some((o.id, Leader { distance: d, speed }));
                }
                break;
            }
        }
        match (best, self.junction_yield(v)) {
            (Some(b), Some(y)) if y.1.distance < b.1.distance => Some(y),
            (None, y) => y,
            (b, _) => b,
        }
    }

    /// The nearest vehicles ahead and behind `id` whose bodies overlap `lane`: `(ahead, behind)`,
    /// each `(vehicle, centre distance along the lane (m), speed along the lane (m/s))`.
    pub fn neighbours_in_lane(
        &self,
        id: VehicleId,
        lane: LaneIdx,
    ) -> (Option<(VehicleId, f32, f32)>, Option<(VehicleId, f32, f32)>) {
        let v = &self.vehicles[id];
        let l = &self.map.graph.lanes[lane];
        let s_me = l.centre.project(v.state.position()).s;
        let (mut ahead, mut behind): (
            Option<(VehicleId, f32, f32)>,
            Option<(VehicleId, f32, f32)>,
        ) = (None, None);
        for o in self.vehicles.iter().filter(|o| o.active && o.id != id) {
            if dist(o.state.position(), v.state.position()) > self.config.perception_range_m {
                continue;
            }
            let st = l.centre.project(o.state.position());
            if st.beyond > 0.0 || !overlaps_lane(o, l.width, st.t, l.centre.heading_at(st.s)) {
                continue;
            }
            let d = st.s - s_me;
            let speed = o.state.speed * wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos();
            if d >= 0.0 {
                if ahead.is_none_or(|a| d < a.1) {
                    ahead = Some((o.id, d, speed));
                }
            } else if behind.is_none_or(|b| -d < b.1) {
                behind = Some((o.id, -d, speed));
            }
        }
        (ahead, behind)
    }
}
