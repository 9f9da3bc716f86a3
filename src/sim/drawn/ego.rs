//! The egos of a world-drawn episode: each a sedan like the full simulation's ego, driven by the
//! planner's motion layer ([`Drive`]) along a random route of behaviors over the lane graph, with a merge on
//! every merge-road lane it enters.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::DrawError;
use crate::map::geometry::dist;
use crate::map::{LaneIdx, Map};
use crate::planner::motion::{plan_motion, Drive};
use crate::planner::search::BehaviorGraph;
use crate::planner::{Behavior, Step};
use crate::world::{random_colour, Driver, SpawnSpec, VehicleId, World};

/// Lanes a route is laid over at once; it is laid anew before it runs out.
const ROUTE_LANES: usize = 12;
/// A route is laid anew when the ego has entered a lane (within this many metres of its start)
/// and at most this many behaviors of its plan are left.
const RELAY_BEHAVIORS_LEFT: usize = 2;
/// How far into a lane (m) the ego may be for its route to be laid anew there.
const RELAY_WITHIN_M: f32 = 5.0;
/// Spacing (m, centre to centre) of a spawned ego from every other vehicle: the traffic's.
const SPAWN_SPACING_M: f32 = 10.0;

/// Where routes go: the behaviors of each lane and the merge road of each lane.
pub(super) struct Routes<'m> {
    map: &'m Map,
    moves: BehaviorGraph,
    road_of: Vec<Option<usize>>,
    /// Lanes outside junctions an ego can be spawned on: a route leads on from each.
    spawn_lanes: Vec<LaneIdx>,
}

impl<'m> Routes<'m> {
    /// The routes of `map`.
    pub(super) fn new(map: &'m Map) -> Result<Self, DrawError> {
        if map.merge_roads.is_empty() {
            return Err(DrawError::NoMergeRoads(map.name.clone()));
        }
        let moves = BehaviorGraph::new(&map.graph);
        let mut routes = Self {
            map,
            moves,
            road_of: super::merge_road_of_lanes(map),
            spawn_lanes: Vec::new(),
        };
        routes.spawn_lanes = map
            .graph
            .lanes
            .iter()
            .filter(|l| l.junction.is_none() && l.length > 10.0 && routes.leads_on(l.id))
            .map(|l| l.id)
            .collect();
        if routes.spawn_lanes.is_empty() {
            return Err(DrawError::NoRoutes(map.name.clone()));
        }
        Ok(routes)
    }

    /// The merge road of `lane`, if it is on one.
    pub(super) fn road_of(&self, lane: LaneIdx) -> Option<usize> {
        self.road_of[lane.index()]
    }

    /// The turns and straights from `lane`.
    fn through(&self, lane: LaneIdx) -> impl Iterator<Item = (Behavior, LaneIdx)> + '_ {
        self.moves
            .moves(lane)
            .iter()
            .copied()
            .filter(|(b, _)| !b.is_merge())
    }

    /// Whether a turn or straight leads on from `lane`.
    fn leads_on(&self, lane: LaneIdx) -> bool {
        self.through(lane).next().is_some()
    }

    /// A random route from `from`: on each lane of a merge road (from the second lane on, or on
    /// the first when `merge_first`) a merge left or right into a lane of the same road, then a
    /// turn or straight into a lane that leads on again; at most [`ROUTE_LANES`] lanes, fewer
    /// where nothing leads on (the route then ends at a dead end).
    fn random_route(&self, from: LaneIdx, merge_first: bool, rng: &mut ChaCha8Rng) -> Vec<Step> {
        let mut steps = Vec::new();
        let mut lane = from;
        let mut merge_here = merge_first;
        for _ in 0..ROUTE_LANES {
            if let (true, Some(road)) = (merge_here, self.road_of(lane)) {
                let merges: Vec<(Behavior, LaneIdx)> = self
                    .moves
                    .moves(lane)
                    .iter()
                    .copied()
                    .filter(|&(b, to)| b.is_merge() && self.road_of(to) == Some(road))
                    .collect();
                lane = take_one(&mut steps, lane, &merges, rng).unwrap_or(lane);
            }
            let onward: Vec<(Behavior, LaneIdx)> = self.through(lane).collect();
            let leading: Vec<(Behavior, LaneIdx)> = onward
                .iter()
                .copied()
                .filter(|&(_, to)| self.leads_on(to))
                .collect();
            let choices = if leading.is_empty() { onward } else { leading };
            match take_one(&mut steps, lane, &choices, rng) {
                Some(to) => lane = to,
                None => break,
            }
            merge_here = true;
        }
        steps
    }
}

/// Appends to `steps` one of `choices` from `lane`, drawn uniformly, and returns the lane it
/// enters; `None` (nothing appended) when there is no choice.
fn take_one(
    steps: &mut Vec<Step>,
    lane: LaneIdx,
    choices: &[(Behavior, LaneIdx)],
    rng: &mut ChaCha8Rng,
) -> Option<LaneIdx> {
    if choices.is_empty() {
        return None;
    }
    let (behavior, to) = choices[rng.random_range(0..choices.len())];
    steps.push(Step {
        from: lane,
        behavior,
        to,
    });
    Some(to)
}

/// One ego of an episode.
pub(super) struct RoutedEgo {
    /// Its vehicle.
    pub id: VehicleId,
    /// The motion plan it drives.
    pub drive: Drive,
}

impl RoutedEgo {
    /// Spawns an ego at a random free place on a lane that leads on, at 60–100 % of `speed`
    /// (m/s), with a random traffic colour (its own cameras see it in [`crate::sim::EGO_COLOUR`]),
    /// and hands it a route; `None` when no free place was found.
    pub(super) fn spawn(
        world: &mut World<'_>,
        routes: &Routes<'_>,
        speed: f32,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<Self>, DrawError> {
        for _ in 0..200 {
            let lane = routes.spawn_lanes[rng.random_range(0..routes.spawn_lanes.len())];
            let len = routes.map.graph.lanes[lane].length;
            let s = rng.random_range(3.0..(len - 3.0).max(3.1));
            let p = routes.map.graph.lanes[lane].centre.point_at(s);
            if world
                .vehicles()
                .iter()
                .any(|o| o.active && dist(o.state.position(), p) < SPAWN_SPACING_M)
            {
                continue;
            }
            let colour = random_colour(rng);
            let id = world.spawn(SpawnSpec {
                model: crate::sim::EGO_MODEL,
                colour,
                lane,
                s,
                t: 0.0,
                speed: speed * rng.random_range(0.6..1.0),
                driver: Driver::Scripted,
                seed: rng.random(),
                report_contacts: true,
                // An ego whose route ends at a dead end leaves the map there, as traffic does,
                // and another takes its place.
                leaves_at_dead_end: true,
            });
            // Spawned mid-lane: no merge before the next lane (merges begin 12 m into a lane).
            let route = routes.random_route(lane, false, rng);
            let plan = plan_motion(routes.map, lane, s, &route)?;
            let drive = Drive::start(world, id, plan, speed);
            return Ok(Some(Self { id, drive }));
        }
        Ok(None)
    }

    /// Lays a new route from the ego's lane when it has just entered one, outside a junction and
    /// not changing lanes, with its plan nearly run out and no merge of it still to come.
    pub(super) fn relay_if_due(
        &mut self,
        world: &mut World<'_>,
        routes: &Routes<'_>,
        speed: f32,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), DrawError> {
        let v = world.vehicle(self.id);
        let lane = v.lane;
        let due = self.drive.behaviors_left() <= RELAY_BEHAVIORS_LEFT
            && self.drive.next_merge().is_none()
            && routes.map.graph.lanes[lane].junction.is_none()
            && v.lane_change.is_none()
            && v.s < RELAY_WITHIN_M
            && routes.leads_on(lane);
        if !due {
            return Ok(());
        }
        let s = v.s;
        let route = routes.random_route(lane, true, rng);
        let plan = plan_motion(routes.map, lane, s, &route)?;
        self.drive = Drive::start(world, self.id, plan, speed);
        Ok(())
    }
}
