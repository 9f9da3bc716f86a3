//! Routes: the lanes each vehicle plans ahead, the point along them that pure pursuit steers to,
//! and moving a vehicle on to its next lane (or off the map at a dead end).

use rand::Rng;

use super::traffic::{OwnFoot, VehicleId, World};
use crate::map::LaneIdx;

/// Route length (m) kept planned ahead of each vehicle.
const ROUTE_HORIZON_M: f32 = 90.0;

impl World<'_> {
    /// Replaces a vehicle's planned lanes after its current one (e.g. a planner's route); random
    /// choices continue past their end.
    pub fn set_route(&mut self, id: VehicleId, route: Vec<LaneIdx>) {
        self.vehicles[id].route = route;
        self.extend_route(id);
    }

    /// The point `ahead` metres further along `id`'s planned path, shifted `offset` to the left.
    pub(super) fn path_point(&self, id: VehicleId, ahead: f32, offset: f32) -> [f32; 2] {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        let mut lane = v.lane;
        let mut s = v.s + ahead;
        let mut next = v.route.iter();
        while s > lanes[lane].length {
            match next.next() {
                Some(&l) => {
                    s -= lanes[lane].length;
                    lane = l;
                }
                None => break,
            }
        }
        let c = &lanes[lane].centre;
        if s > c.length() {
            // Past a dead end: extend along the last heading.
            let (p, h) = (c.point_at(c.length()), c.heading_at(c.length()));
            let extra = s - c.length();
            return [
                p[0] + h.cos() * extra - h.sin() * offset,
                p[1] + h.sin() * extra + h.cos() * offset,
            ];
        }
        c.offset_point(s, offset)
    }

    /// Re-projects `id` on its lane, moving on to the next planned lane past the end.
    pub(super) fn update_station(&mut self, id: VehicleId) {
        let lanes = &self.map.graph.lanes;
        loop {
            let v = &self.vehicles[id];
            let p = v.state.position();
            // The last foot on this lane is near: the projection starts from its segment.
            let near = self
                .own_foot(id)
                .filter(|f| f.lane == v.lane)
                .map(|f| f.foot.segment);
            let foot = lanes[v.lane].centre.foot_near(p, near);
            let st = foot.station;
            if self.own_feet.len() <= id.index() {
                self.own_feet.resize(id.index() + 1, None);
            }
            self.own_feet[id.index()] = Some(OwnFoot {
                lane: v.lane,
                at: p,
                foot,
            });
            let at_end = st.s >= lanes[v.lane].length - 1e-3 && st.beyond > 0.0;
            if !at_end {
                let v = &mut self.vehicles[id];
                v.s = st.s;
                v.t = st.t;
                // Keep the planned route a horizon ahead (a long lane may have needed none so far).
                self.extend_route(id);
                return;
            }
            if v.route.is_empty() {
                // A dead end: traffic leaves the map; a vehicle that stays drives on past the end,
                // keeping its station clamped to the lane's end.
                let v = &mut self.vehicles[id];
                if v.leaves_at_dead_end {
                    v.active = false;
                } else {
                    v.s = st.s;
                    v.t = st.t;
                }
                return;
            }
            let v = &mut self.vehicles[id];
            // A lane change in progress carries over: its offset is relative to whichever lane the
            // vehicle follows, and successor lanes continue each other.
            v.lane = v.route.remove(0);
            v.in_junction_since = match (lanes[v.lane].junction.is_some(), v.in_junction_since) {
                (true, Some(t)) => Some(t),
                (true, None) => Some(self.time),
                (false, _) => None,
            };
            self.extend_route(id);
        }
    }

    /// Extends `id`'s planned route with random successors until it reaches the route horizon.
    pub(super) fn extend_route(&mut self, id: VehicleId) {
        let lanes = &self.map.graph.lanes;
        let v = &mut self.vehicles[id];
        let mut ahead =
            lanes[v.lane].length - v.s + v.route.iter().map(|&l| lanes[l].length).sum::<f32>();
        let mut last = *v.route.last().unwrap_or(&v.lane);
        while ahead < ROUTE_HORIZON_M {
            let succ = &lanes[last].successors;
            if succ.is_empty() {
                break;
            }
            let next = succ[v.rng.random_range(0..succ.len())];
            v.route.push(next);
            ahead += lanes[next].length;
            last = next;
        }
    }
}
