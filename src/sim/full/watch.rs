//! Watching the merges the ego takes in a full trip ([`crate::sim::watch::MergeWatches`], each
//! watch carrying the index of its merge event): when a window closes, the merge event gets its
//! outcome, and an unsafe one makes the trip's
//! [`TripTotals::unsafe_behavior`](super::TripTotals::unsafe_behavior).

use super::result::FullTripResult;
use crate::trial::MergeRule;
use crate::world::{Contact, World};

/// The merges of a trip being watched, each by the index of its event in
/// [`FullTripResult::merge_events`].
#[derive(Debug, Clone)]
pub(super) struct MergeWatches(crate::sim::watch::MergeWatches<usize>);

impl MergeWatches {
    /// No merge watched yet; each will be labelled by `rule`.
    pub fn new(rule: MergeRule) -> Self {
        Self(crate::sim::watch::MergeWatches::new(rule))
    }

    /// The rule the watches label with.
    pub fn rule(&self) -> &MergeRule {
        self.0.rule()
    }

    /// Starts watching merge event `event` of `ego`, begun now.
    pub fn begin(&mut self, event: usize, ego: crate::world::VehicleId, world: &World<'_>) {
        self.0.begin(event, ego, world);
    }

    /// Steps `world` one tick, each open watch observing every substep; closes the watches whose
    /// window has passed, writing their outcomes into `r`. Returns the tick's contacts.
    pub fn step_tick(&mut self, world: &mut World<'_>, r: &mut FullTripResult) -> Vec<Contact> {
        let (contacts, closed) = self.0.step_tick(world);
        record(closed, r);
        contacts
    }

    /// Closes every watch still open (the trip is over), with what it saw so far.
    pub fn close_all(&mut self, now: f64, r: &mut FullTripResult) {
        record(self.0.close_all(now), r);
    }
}

/// Writes the outcomes of `closed` into their merge events; an unsafe one makes the trip's
/// [`TripTotals::unsafe_behavior`](super::TripTotals::unsafe_behavior) and counts in
/// [`TripTotals::unsafe_merges`](super::TripTotals::unsafe_merges).
fn record(closed: Vec<crate::sim::watch::Closed<usize>>, r: &mut FullTripResult) {
    for c in closed {
        r.totals.unsafe_behavior |= c.outcome.unsafe_behavior;
        r.totals.unsafe_merges += u32::from(c.outcome.unsafe_behavior);
        if let Some(e) = r.merge_events.get_mut(c.payload) {
            e.outcome = Some(c.outcome);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{LaneIdx, Map};
    use crate::sim::full::{MergeEvent, MergeOutcome};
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
    /// is still open; returns the outcome and the trip's
    /// [`TripTotals::unsafe_behavior`](super::TripTotals::unsafe_behavior).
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
        let mut watches = MergeWatches::new(MergeRule::PAPER);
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
            r.totals.unsafe_behavior,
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
            (hit.watched_s - MergeRule::PAPER.window_s).abs() < 0.06,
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
            (free.watched_s - MergeRule::PAPER.window_s).abs() < 0.06,
            "{free:?}"
        );

        let (cut, _) = forced_merge(None, 4.0);
        assert!(cut.watched_s < 4.1 && !cut.unsafe_behavior, "{cut:?}");
    }

    /// A trip that takes two merges, each with a car closing fast from behind in the target lane
    /// (a contact or a near miss), is charged the collision cost twice: once per unsafe merge.
    #[test]
    fn a_trip_with_two_unsafe_merges_is_charged_twice() {
        use crate::sim::abstract_sim::UtilityWeights;
        let map = Map::builtin();
        let (lane, target) = lane_and_neighbour(&map);
        let mut world = World::new(&map, WorldConfig::default());
        let ego = world.spawn(SpawnSpec::idm_car(lane, 10.0, 4.0, 4.0, false, 1));
        let mut r = FullTripResult::default();
        let mut watches = MergeWatches::new(MergeRule::PAPER);
        for (k, (from, to)) in [(lane, target), (target, lane)].into_iter().enumerate() {
            let s = world.vehicle(ego).s;
            world.spawn(SpawnSpec::idm_car(
                to,
                s - 10.0,
                12.0,
                12.0,
                false,
                2 + k as u64,
            ));
            r.merge_events.push(MergeEvent {
                at: [0.0, 0.0],
                time_s: world.time(),
                step: crate::planner::Step {
                    from,
                    behavior: crate::planner::Behavior::MergeLeft,
                    to,
                },
                mu: None,
                taken: true,
                outcome: None,
            });
            world.start_lane_change(ego, to, 3.0);
            watches.begin(k, ego, &world);
            let end = world.time() + f64::from(MergeRule::PAPER.window_s) + 0.5;
            while world.time() < end {
                watches.step_tick(&mut world, &mut r);
            }
        }
        let outcomes: Vec<_> = r.merge_events.iter().map(|e| e.outcome).collect();
        assert!(
            outcomes
                .iter()
                .all(|o| o.is_some_and(|o| o.unsafe_behavior)),
            "{outcomes:?}"
        );
        assert_eq!((r.totals.unsafe_merges, r.safety_events()), (2, 2));
        let w = UtilityWeights::default();
        assert_eq!(r.utility(&w), -r.totals.distance - 2.0 * w.collision);
    }
}
