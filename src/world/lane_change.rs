//! Lane changes: starting one, and MOBIL's choice of a neighbour lane
//! from the world's vehicles (the MOBIL formula itself is in [`super::mobil`]).

use super::idm::Leader;
use super::mobil::MobilAccelerations;
use super::traffic::{Driver, Search, VehicleId, World};
use super::vehicle::{LaneChange, LANE_CHANGE_FULL_PACE_MPS};
use crate::map::geometry::wrap_angle;
use crate::map::LaneIdx;

/// Distance (m) from a lane's start within which MOBIL does not change lanes: on Town05 the last
/// lane-change contacts were changes just past a junction, into a lane that a car still coming
/// out of the junction, accelerating, was about to enter.
pub const NO_CHANGE_AFTER_START_M: f32 = 15.0;

/// Bumper-to-bumper distance (m) a lane change keeps from every body along the target lane,
/// from its start to its end ([`World::change_is_clear`]).
pub const CHANGE_CLEARANCE_M: f32 = 1.0;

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

    /// IDM's acceleration of a follower (none: 0) behind a leader `(centre distance from the
    /// follower, speed)` (none: free road), at the follower's own desired speed: MOBIL's view of
    /// what a lane change does to the cars behind.
    fn follower_acceleration(
        &self,
        follower: Option<(VehicleId, f32, f32)>,
        leader: Option<(f32, f32)>,
    ) -> f32 {
        follower.map_or(0.0, |(fid, _, _)| {
            let fv = &self.vehicles[fid];
            let desired = match fv.driver {
                Driver::Idm { desired_speed, .. } => desired_speed,
                Driver::Scripted => fv.state.speed,
            };
            self.config.idm.acceleration(
                fv.model.length,
                fv.state.speed,
                desired,
                leader.map(|(d, s)| Leader {
                    distance: d,
                    speed: s,
                }),
            )
        })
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
        if v.state.speed < LANE_CHANGE_FULL_PACE_MPS || v.s < NO_CHANGE_AFTER_START_M {
            // A standing car does not move sideways; just past a junction, cars still coming out
            // of it behind are accelerating into the lane.
            return None;
        }
        let needed = v.state.speed * p.change_duration_s + 10.0;
        if lane.length - v.s < needed {
            return None;
        }
        let idm = &self.config.idm;
        let follower_acc = |f, leader| self.follower_acceleration(f, leader);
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
            // A body already alongside in the target lane, or one the change would sweep into
            // before it is over, rules the change out.
            let blocked = new_ahead.is_some_and(|(_, d, _)| d < v.model.length + 1.0)
                || new_behind.is_some_and(|(_, d, _)| d < v.model.length + 1.0)
                || !self.change_is_clear(id, target, p.change_duration_s);
            if !blocked && p.should_change(&a) {
                let gain = p.incentive(&a);
                if best.is_none_or(|b| gain > b.0) {
                    best = Some((gain, target));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Whether `id` can change into `target` over `duration` seconds without its body meeting
    /// another's along the target lane: every vehicle whose body overlaps the target lane, a lane
    /// leading into it (a follower still in the junction behind) or a lane it leads into, moving
    /// at its speed along the lane while `id` keeps its own, stays at least [`CHANGE_CLEARANCE_M`]
    /// from `id`'s body (bumper to bumper) from the start of the change to its end.
    pub(super) fn change_is_clear(&self, id: VehicleId, target: LaneIdx, duration: f32) -> bool {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        let t = &lanes[target];
        let s_me = t.centre.project(v.state.position()).s;
        let path: Vec<(LaneIdx, f32)> = std::iter::once((target, 0.0))
            .chain(t.predecessors.iter().map(|&p| (p, -lanes[p].length)))
            .chain(t.successors.iter().map(|&n| (n, t.length)))
            .collect();
        self.near(id).iter().all(|&o| {
            let o = &self.vehicles[o];
            let Some((d, speed)) = path.iter().find_map(|&(lane, offset)| {
                let (st, heading) = self.station_on(o, lane, Search::Indexed)?;
                Some((
                    st.s + offset - s_me,
                    o.state.speed * wrap_angle(o.state.yaw - heading).cos(),
                ))
            }) else {
                return true;
            };
            let clear = (v.model.length + o.model.length) / 2.0 + CHANGE_CLEARANCE_M;
            let after = d + (speed - v.state.speed) * duration;
            // Constant speeds: the distance is linear in time, so it stays clear throughout when
            // it is clear at both ends on the same side.
            (d >= clear && after >= clear) || (d <= -clear && after <= -clear)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::world::{SpawnSpec, WorldConfig, CAR_MODELS};

    fn car(lane: LaneIdx, s: f32, speed: f32, desired: f32, seed: u64) -> SpawnSpec {
        SpawnSpec::idm_car(lane, s, speed, desired, true, seed)
    }

    /// A car stuck behind a slow one wants the neighbour lane; with a faster car coming up from
    /// behind in that lane (or still in the junction before it), the gap would close before the
    /// change is over, and the change is refused; with the gap opening, it goes.
    #[test]
    fn a_lane_change_into_a_closing_gap_is_refused() {
        let map = Map::builtin();
        let lanes = &map.graph.lanes;
        let (lane, target) = lanes
            .iter()
            .filter(|l| l.junction.is_none() && l.length > 80.0)
            .find_map(|l| {
                let t = l.left.or(l.right)?;
                (!lanes[t].predecessors.is_empty()).then_some((l.id, t))
            })
            .expect("a long lane with a neighbour");
        let s_me = 30.0;
        let scene = |follower: Option<(LaneIdx, f32, f32)>| {
            let mut world = World::new(&map, WorldConfig::default());
            let me = world.spawn(car(lane, s_me, 8.0, 12.0, 1));
            world.spawn(car(lane, s_me + 14.0, 2.0, 2.0, 2)); // the slow leader
            if let Some((l, s, speed)) = follower {
                world.spawn(car(l, s, speed, speed, 3));
            }
            (world, me)
        };
        let duration = WorldConfig::default().mobil.change_duration_s;
        let length = CAR_MODELS[0].length;
        // Free: MOBIL changes.
        let (world, me) = scene(None);
        assert!(world.change_is_clear(me, target, duration));
        let acc = world
            .config
            .idm
            .acceleration(length, 8.0, 12.0, world.leader_of(me));
        assert_eq!(world.mobil_choice(me, 12.0, acc), Some(target));
        // 7 m behind, centre to centre, and 6 m/s faster: closing within the change.
        let (world, me) = scene(Some((target, s_me - 7.0, 14.0)));
        assert!(!world.change_is_clear(me, target, duration));
        // The same car 7 m behind but slower: the gap opens, and 7 m centre to centre clears.
        let (world, me) = scene(Some((target, s_me - 7.0, 4.0)));
        assert!(world.change_is_clear(me, target, duration));
        // A fast car still on the lane before the target lane, its centre 4 m before the target
        // lane's start (34 m back): MOBIL's neighbours in the target lane do not see it, the
        // swept check does (at 20 m/s it closes 36 m within the change).
        let before = lanes[target].predecessors[0];
        let (world, me) = scene(Some((before, lanes[before].length - 4.0, 20.0)));
        assert!(!world.change_is_clear(me, target, duration));
        assert_eq!(world.mobil_choice(me, 12.0, acc), None);
    }
}
