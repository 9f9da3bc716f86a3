//! Driving a full trip: each motion layout tick by tick, the merges met on it, the legs done, the
//! time limit, and what every tick records.

use super::config::FullSimError;
use super::merge::{decide_at_merge, poses, MergeDecision};
use super::result::{CollisionEvent, MergeEvent};
use super::state::{LayoutEnd, TripContext, TripState};
use crate::map::Map;
use crate::planner::motion::{plan_motion, Drive};
use crate::planner::{SafetyTable, Step};
use crate::world::{VehicleId, World};

/// Lays out the motion of the behaviors still to drive from the ego's place and drives it tick
/// by tick, deciding each merge as it comes due, until the layout must be redone or the trip is
/// over.
pub(super) fn drive_layout(
    cx: &TripContext<'_>,
    trip: &mut TripState<'_>,
) -> Result<LayoutEnd, FullSimError> {
    let s = cx.run.map.graph.lanes[trip.from_lane]
        .centre
        .project(trip.world.vehicle(trip.ego).state.position())
        .s;
    let motion = plan_motion(cx.run.map, trip.from_lane, s, &trip.steps)?;

    let mut drive = Drive::start(&mut trip.world, trip.ego, motion, cx.run.cfg.ego_speed_mps);
    // After a kept merge whose replanned rest differs: re-lay the rest once the merge is done.
    let mut relayout_after: Option<(usize, Vec<Step>)> = None;
    loop {
        if let Some((i, step)) = drive.merge_due(&trip.world) {
            match decide_at_merge(cx, trip, i, step)? {
                MergeDecision::Avoid { mu, new } => {
                    trip.r.totals.replans += 1;
                    trip.record_merge(step, mu, false);
                    drive.stop(&mut trip.world);
                    trip.replan_around(new, step);
                    return Ok(LayoutEnd::Relayout);
                }
                MergeDecision::Take { mu, new_rest } => {
                    if let Some(new) = new_rest {
                        relayout_after = Some(trip.adopt_rest(new, i));
                    }
                    trip.record_merge(step, mu, true);
                    trip.r.totals.merges += 1;
                    trip.last_merge_s = Some(trip.world.time());
                    drive.begin_merge(&mut trip.world);
                    let event = trip.r.merge_events.len() - 1;
                    trip.watches.begin(event, trip.ego, &trip.world);
                }
            }
        }
        if let Some((next, rest)) = &relayout_after {
            if merge_behind(&trip.world, trip.ego, &drive, *next) {
                let merged_into = drive.plan().behaviors[*next - 1].step.to;
                trip.steps = rest.clone();
                trip.from_lane = merged_into;
                drive.stop(&mut trip.world);
                return Ok(LayoutEnd::Relayout);
            }
        }
        if drive.finished(&trip.world) {
            drive.stop(&mut trip.world);
            return Ok(trip.next_leg());
        }
        if trip.world.time() > cx.run.cfg.max_seconds {
            trip.abandon(cx);
            drive.stop(&mut trip.world);
            return Ok(LayoutEnd::TripOver);
        }
        trip.tick(cx.run.map);
    }
}

/// Whether the merge before behavior `next` of `motion` is behind: the next behavior is due or the
/// lane change ended.
fn merge_behind(world: &World<'_>, ego: VehicleId, drive: &Drive, next: usize) -> bool {
    // The merge is behind once the next behavior is due or the lane change ended.
    let lc_done = world.vehicle(ego).lane_change.is_none();
    let due = drive
        .plan()
        .behaviors
        .get(next)
        .is_none_or(|b| b.start_m <= drive.progress_m(world) + 3.0);
    lc_done || due
}

impl TripState<'_> {
    /// Records a merge met at the ego's position.
    pub(super) fn record_merge(&mut self, step: Step, mu: Option<f64>, taken: bool) {
        self.r.merge_events.push(MergeEvent {
            at: self.world.vehicle(self.ego).state.position(),
            time_s: self.world.time(),
            step,
            mu,
            taken,
            outcome: None,
        });
    }

    /// The leg's waypoint is reached: its task is done, and the next leg is driven from its
    /// waypoint, if there is one.
    pub(super) fn next_leg(&mut self) -> LayoutEnd {
        if let Some(&task) = self.plan.service.order.get(self.done.len()) {
            self.done.push(task);
        }
        self.leg += 1;
        if self.leg >= self.plan.legs.len() {
            return LayoutEnd::TripOver;
        }
        self.steps = self.plan.legs[self.leg].clone();
        self.from_lane = self.plan.service.waypoints[self.leg];
        LayoutEnd::Relayout
    }

    /// Abandons the trip at the time limit: charges the metres its plan had left, as if driven.
    pub(super) fn abandon(&mut self, cx: &TripContext<'_>) {
        let lanes = &cx.run.map.graph.lanes;
        let left: f64 = self
            .steps
            .iter()
            .filter(|s| !s.behavior.is_merge() && s.behavior != crate::planner::Behavior::Park)
            .map(|s| lanes[s.to].length as f64)
            .sum::<f64>()
            + self.plan.legs[self.leg + 1..]
                .iter()
                .map(|l| {
                    cx.run
                        .planner
                        .solver()
                        .cost(l, &SafetyTable::new())
                        .distance
                })
                .sum::<f64>();
        self.r.totals.distance += left;
        self.r.totals.timed_out = true;
    }

    /// Steps the world one tick and records it: the ego's contacts, what the merges being watched
    /// saw, the metres it drove, the scene for the history and, once a second, its position on the
    /// track.
    pub(super) fn tick(&mut self, map: &Map) {
        let label_window_s = self.watches.rule().window_s;
        for c in self.watches.step_tick(&mut self.world, &mut self.r) {
            if c.0 == self.ego || c.1 == self.ego {
                let v = self.world.vehicle(self.ego);
                let e = CollisionEvent {
                    at: v.state.position(),
                    time_s: self.world.time(),
                    other: if c.0 == self.ego { c.1 } else { c.0 },
                    after_merge: self
                        .last_merge_s
                        .is_some_and(|t| self.world.time() - t <= f64::from(label_window_s)),
                    in_junction: map.graph.lanes[v.lane].junction.is_some(),
                };
                if e.after_merge {
                    self.r.totals.collision = true;
                } else {
                    self.r.totals.other_contacts += 1;
                }
                self.r.collisions.push(e);
            }
        }
        let p = self.world.vehicle(self.ego).state.position();
        self.r.totals.distance += crate::map::geometry::dist(self.last, p) as f64;
        self.last = p;
        if self.history.len() == 11 {
            self.history.pop_front();
        }
        self.history.push_back(poses(&self.world, self.ego));
        let ticks = (self.world.time() / self.world.config().tick_s as f64).round() as u64;
        if ticks.is_multiple_of(10) {
            self.r.track.push(p);
        }
    }
}
