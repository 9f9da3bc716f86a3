//! Lane changes: starting one, and MOBIL's choice of a neighbour lane
//! from the world's vehicles (the MOBIL formula itself is in [`super::mobil`]).

use super::idm::Leader;
use super::mobil::MobilAccelerations;
use super::traffic::{Driver, VehicleId, World};
use super::vehicle::LaneChange;
use crate::map::LaneIdx;

impl World<'_> {
    /// Starts a lane change of `id` into `target` (a neighbour of its lane) over `duration` seconds.
    pub fn start_lane_change(&mut self, id: VehicleId, target: LaneIdx, duration: f32) {
        let v = &self.vehicles[id];
        let from = v.lane;
        let st = self.map.graph.lanes[target]
            .centre
            .project(v.state.position());
        let v = &mut self.vehicles[id];
        v.lane = target;
        v.s = st.s;
        v.t = st.t;
        v.route.clear();
        v.keep_offset = 0.0;
        v.lane_change = Some(LaneChange {
            from,
            start_offset: st.t,
            elapsed: 0.0,
            duration: duration.max(0.1),
        });
        self.extend_route(id);
    }

    /// MOBIL: the neighbour lane `id` should change into now, if any.
    pub(super) fn mobil_choice(
        &self,
        id: VehicleId,
        desired_speed: f32,
        own_now: f32,
    ) -> Option<LaneIdx> {
        let v = &self.vehicles[id];
        let lane = &self.map.graph.lanes[v.lane];
        if lane.junction.is_some() {
            return None;
        }
        let p = &self.config.mobil;
        let needed = v.state.speed * p.change_duration_s + 10.0;
        if lane.length - v.s < needed {
            return None;
        }
        let idm = &self.config.idm;
        let follower_acc = |f: Option<(VehicleId, f32, f32)>, leader: Option<(f32, f32)>| -> f32 {
            // `leader`: (centre distance from the follower, speed)
            f.map_or(0.0, |(fid, _, _)| {
                let fv = &self.vehicles[fid];
                let desired = match fv.driver {
                    Driver::Idm { desired_speed, .. } => desired_speed,
                    Driver::Scripted => fv.state.speed,
                };
                idm.acceleration(
                    fv.model.length,
                    fv.state.speed,
                    desired,
                    leader.map(|(d, s)| Leader {
                        distance: d,
                        speed: s,
                    }),
                )
            })
        };
        let (old_ahead, old_behind) = self.neighbours_in_lane(id, v.lane);
        let mut best: Option<(f32, LaneIdx)> = None;
        for target in [lane.left, lane.right].into_iter().flatten() {
            let (new_ahead, new_behind) = self.neighbours_in_lane(id, target);
            let own_after = idm.acceleration(
                v.model.length,
                v.state.speed,
                desired_speed,
                new_ahead.map(|(_, d, s)| Leader {
                    distance: d,
                    speed: s,
                }),
            );
            let a = MobilAccelerations {
                own_now,
                own_after,
                new_follower_now: follower_acc(
                    new_behind,
                    new_ahead.zip(new_behind).map(|(a, b)| (a.1 + b.1, a.2)),
                ),
                new_follower_after: follower_acc(
                    new_behind,
                    new_behind.map(|b| (b.1, v.state.speed)),
                ),
                old_follower_now: follower_acc(
                    old_behind,
                    old_behind.map(|b| (b.1, v.state.speed)),
                ),
                old_follower_after: follower_acc(
                    old_behind,
                    old_ahead.zip(old_behind).map(|(a, b)| (a.1 + b.1, a.2)),
                ),
            };
            // A body already alongside in the target lane rules the change out.
            let blocked = new_ahead.is_some_and(|(_, d, _)| d < v.model.length + 1.0)
                || new_behind.is_some_and(|(_, d, _)| d < v.model.length + 1.0);
            if !blocked && p.should_change(&a) {
                let gain = p.incentive(&a);
                if best.is_none_or(|b| gain > b.0) {
                    best = Some((gain, target));
                }
            }
        }
        best.map(|b| b.1)
    }
}
