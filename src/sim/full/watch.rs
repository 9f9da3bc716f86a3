//! Watching the merges the ego takes in the full simulation as the dataset's trials watch theirs:
//! from the merge's beginning, every substep of the merge window, the ego's first contact and the
//! smallest body gap to another vehicle ([`MergeMonitor`]). When the window closes the merge gets
//! its outcome under the paper's label (a contact, or another body within 1.0 m).

use super::calibrate::MERGE_WINDOW_S;
use super::result::{FullTripResult, MergeOutcome};
use crate::trial::monitor::MergeMonitor;
use crate::trial::TrialParams;
use crate::world::{Contact, World};

/// One merge being watched.
#[derive(Debug, Clone)]
pub(super) struct MergeWatch {
    /// Index of the merge in [`FullTripResult::merge_events`].
    pub event: usize,
    /// Simulated time (s) at which the merge began.
    pub began_s: f64,
    /// What has been seen since.
    pub monitor: MergeMonitor,
}

/// The merges being watched, the oldest first.
#[derive(Debug, Clone, Default)]
pub(super) struct MergeWatches {
    open: Vec<MergeWatch>,
}

impl MergeWatches {
    /// Starts watching merge event `event` of `ego`, begun now.
    pub fn begin(&mut self, event: usize, ego: crate::world::VehicleId, world: &World<'_>) {
        self.open.push(MergeWatch {
            event,
            began_s: world.time(),
            monitor: MergeMonitor::new(ego),
        });
    }

    /// Steps `world` one tick ([`World::step_tick_observed`]), each open watch observing every
    /// substep; closes the watches whose window has passed, writing their outcomes into `r`.
    /// Returns the tick's contacts.
    pub fn step_tick(&mut self, world: &mut World<'_>, r: &mut FullTripResult) -> Vec<Contact> {
        if self.open.is_empty() {
            return world.step_tick();
        }
        let contacts = world.step_tick_observed(|world, started| {
            for w in &mut self.open {
                let t = (world.time() - w.began_s) as f32;
                w.monitor.observe(world, started, t);
            }
        });
        let now = world.time();
        // A small tolerance: the window ends on the tick it completes, not one tick late by
        // rounding.
        let (done, open): (Vec<_>, Vec<_>) = self
            .open
            .drain(..)
            .partition(|w| now - w.began_s >= MERGE_WINDOW_S - 1e-6);
        self.open = open;
        for w in done {
            close(w, now, r);
        }
        contacts
    }

    /// Closes every watch still open (the trip is over), with what it saw so far.
    pub fn close_all(&mut self, now: f64, r: &mut FullTripResult) {
        for w in self.open.drain(..) {
            close(w, now, r);
        }
    }
}

/// Writes the outcome of `w`, closed at `now`, into its merge event; a merge unsafe by the paper's
/// label makes the trip's [`FullTripResult::unsafe_behavior`].
fn close(w: MergeWatch, now: f64, r: &mut FullTripResult) {
    let labels = w.monitor.labels(&TrialParams::default());
    let outcome = MergeOutcome {
        contact_after_s: w.monitor.collision_time,
        min_gap_m: w.monitor.min_gap,
        closest_after_s: w.monitor.min_gap_time,
        watched_s: (now - w.began_s) as f32,
        unsafe_behavior: labels.paper,
    };
    r.unsafe_behavior |= outcome.unsafe_behavior;
    if let Some(e) = r.merge_events.get_mut(w.event) {
        e.outcome = Some(outcome);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{LaneIdx, Map};
    use crate::sim::full::MergeEvent;
    use crate::world::{SpawnSpec, WorldConfig};

    /// A long lane of the built-in town with a neighbour, and that neighbour.
    fn lane_and_neighbour(map: &Map) -> (LaneIdx, LaneIdx) {
        map.graph
            .lanes
            .iter()
            .filter(|l| l.junction.is_none() && l.length > 80.0)
            .find_map(|l| Some((l.id, l.left.or(l.right)?)))
            .expect("a long lane with a neighbour")
    }

    /// Forces the ego (at 30 m, 8 m/s) into the neighbour lane with a car there at `other` (its
    /// station (m) and speed (m/s), if any), watching the merge for `seconds`, then closes what
    /// is still open; returns the outcome and the trip's [`FullTripResult::unsafe_behavior`].
    fn forced_merge(other: Option<(f32, f32)>, seconds: f64) -> (MergeOutcome, bool) {
        let map = Map::builtin();
        let (lane, target) = lane_and_neighbour(&map);
        let mut world = World::new(&map, WorldConfig::default());
        let ego = world.spawn(SpawnSpec::idm_car(lane, 30.0, 8.0, 8.0, false, 1));
        if let Some((s, v)) = other {
            world.spawn(SpawnSpec::idm_car(target, s, v, v, false, 2));
        }
        let mut r = FullTripResult::default();
        r.merge_events.push(MergeEvent {
            at: [0.0, 0.0],
            time_s: world.time(),
            step: crate::planner::Step {
                from: lane,
                behavior: crate::planner::Behavior::MergeLeft,
                to: target,
            },
            mu: None,
            taken: true,
            outcome: None,
        });
        // The same scene stepped without a watch: the watch must not change the trajectories.
        let mut plain = world.fork();
        world.start_lane_change(ego, target, 3.0);
        plain.start_lane_change(ego, target, 3.0);
        let mut watches = MergeWatches::default();
        watches.begin(0, ego, &world);
        while world.time() < seconds - 1e-9 {
            watches.step_tick(&mut world, &mut r);
            plain.step_tick();
        }
        assert_eq!(
            world.vehicle(ego).state.position(),
            plain.vehicle(ego).state.position()
        );
        watches.close_all(world.time(), &mut r);
        (
            r.merge_events[0].outcome.expect("closed"),
            r.unsafe_behavior,
        )
    }

    /// A car closing fast from behind in the target lane meets the ego (a contact, unsafe); a car
    /// alongside at the ego's speed comes within 1.0 m without touching (a near miss: unsafe by
    /// the paper's rule); one 10 m ahead, or an empty lane, is safe. Each is watched for the whole
    /// window and no longer; a window the trip cuts short keeps what it saw.
    #[test]
    fn a_watched_merge_gets_the_papers_label() {
        let (hit, trip_unsafe) = forced_merge(Some((20.0, 14.0)), 12.0);
        assert!(
            hit.contact_after_s.is_some() && hit.min_gap_m == 0.0,
            "{hit:?}"
        );
        assert!(hit.unsafe_behavior && trip_unsafe);
        assert!(
            (hit.watched_s - MERGE_WINDOW_S as f32).abs() < 0.06,
            "{hit:?}"
        );

        let (near, trip_unsafe) = forced_merge(Some((30.0, 8.0)), 12.0);
        assert!(
            near.contact_after_s.is_none() && near.min_gap_m < 1.0,
            "{near:?}"
        );
        assert!(near.unsafe_behavior && trip_unsafe);

        let (ahead, trip_unsafe) = forced_merge(Some((40.0, 8.0)), 12.0);
        assert!(
            ahead.min_gap_m > 1.0 && !ahead.unsafe_behavior && !trip_unsafe,
            "{ahead:?}"
        );

        let (free, trip_unsafe) = forced_merge(None, 12.0);
        assert!(free.contact_after_s.is_none() && !free.unsafe_behavior && !trip_unsafe);
        assert!(
            (free.watched_s - MERGE_WINDOW_S as f32).abs() < 0.06,
            "{free:?}"
        );

        let (cut, _) = forced_merge(None, 4.0);
        assert!(cut.watched_s < 4.1 && !cut.unsafe_behavior, "{cut:?}");
    }
}
