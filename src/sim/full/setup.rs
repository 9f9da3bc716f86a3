//! Setting a full trip up: the world with the ego at the start POI and its traffic, the method's
//! first plan and its trajectory.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{FullConfig, FullSimError};
use super::merge::poses;
use super::result::FullTripResult;
use super::state::{TripContext, TripState};
use crate::map::Map;
use crate::planner::motion::{plan_motion, MotionError};
use crate::planner::{ChosenPlan, ResolvedRequest, SafetyTable, Step};
use crate::trial::VehiclePose;
use crate::world::{Driver, SpawnSpec, VehicleId, World, WorldConfig};

/// XORed into a trip's seed for the stream of a calibration trip's random merge prices.
const ROUTE_SPREAD_STREAM: u64 = 0x726f_7574_6573_7072;

/// The world of a trip: the ego stopped at the start POI, scripted, and `cfg.vehicles` of traffic
/// drawn from `seed`. Returns the world and the ego's id.
fn spawn_world<'m>(
    map: &'m Map,
    req: &ResolvedRequest,
    cfg: &FullConfig,
    seed: u64,
) -> (World<'m>, VehicleId) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut world = World::new(map, WorldConfig::default());
    let start_s = map
        .pois
        .iter()
        .find(|p| p.lane == req.start)
        .map_or(5.0, |p| p.s);
    let ego = world.spawn(SpawnSpec {
        model: crate::sim::EGO_MODEL,
        colour: crate::sim::EGO_COLOUR,
        lane: req.start,
        s: start_s,
        t: 0.0,
        speed: 0.0,
        driver: Driver::Scripted,
        seed,
        report_contacts: true,
        leaves_at_dead_end: false,
    });
    world.spawn_random_traffic(cfg.vehicles, cfg.traffic_speeds_mps, 10.0, &mut rng);
    (world, ego)
}

/// The trajectory of every leg of `plan`, each from its waypoint's POI (m), for pictures.
fn first_trajectory(map: &Map, plan: &ChosenPlan) -> Result<Vec<[f32; 2]>, MotionError> {
    let mut r_first = Vec::new();
    for (k, leg) in plan.legs.iter().enumerate() {
        let lane = plan.service.waypoints[k];
        let s = map
            .pois
            .iter()
            .find(|p| p.lane == lane)
            .map_or(0.0, |p| p.s);
        r_first.extend(plan_motion(map, lane, s, leg)?.points);
    }
    Ok(r_first)
}

/// What the method knows of the merges before it has estimated any: nothing under the authors'
/// pricing (μ = 1 for every merge, the paper's Algorithm 1); under the posterior pricing with a
/// world-calibrated estimator, every merge of the map at the calibration's P(unsafe) for a merge
/// not yet estimated ([`WorldCalibration::unseen_merge_probability`]) — so an estimate that says
/// nothing leaves the price of a merge as it was, and the planner does not head for merges only
/// because nobody has looked at them yet.
///
/// [`WorldCalibration::unseen_merge_probability`]: crate::estimator::world_calibration::WorldCalibration::unseen_merge_probability
///
/// A calibration trip ([`FullPerception::Probe`] with a spread) instead prices every merge at a
/// random risk, drawn from `seed`, so that its plan varies from trip to trip.
///
/// [`FullPerception::Probe`]: super::config::FullPerception::Probe
pub(super) fn prior_memory(cx: &TripContext<'_>, seed: u64) -> SafetyTable {
    let memory = SafetyTable::new();
    let calibration = match cx.perception {
        super::config::FullPerception::Probe {
            route_spread_percent,
            ..
        } if *route_spread_percent > 0.0 && cx.method.uses_safety() => {
            return random_merge_prices(cx.map, *route_spread_percent, seed);
        }
        super::config::FullPerception::Vision {
            calibration: Some(c),
            ..
        } => c,
        _ => return memory,
    };
    if !cx.method.uses_safety() {
        return memory;
    }
    crate::planner::safety::unseen_merges(
        &cx.map.graph,
        cx.cfg.pricing,
        calibration.unseen_merge_probability(),
    )
}

/// Every merge of `map`, each way, at μ = 1 − a risk drawn uniformly from 0 to `spread_percent`
/// percent, from a stream of `seed` apart from the traffic's (which is seeded with `seed` itself).
pub fn random_merge_prices(map: &Map, spread_percent: f64, seed: u64) -> SafetyTable {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ROUTE_SPREAD_STREAM);
    let mut memory = SafetyTable::new();
    for (lane, left) in map.graph.merge_pairs() {
        for pair in [(lane, left), (left, lane)] {
            let risk = rng.random_range(0.0..=spread_percent) / 100.0;
            memory.insert(pair, 1.0 - risk);
        }
    }
    memory
}

/// Sets the trip up: the world and the ego, the method's first plan (with what it knows of the
/// merges before estimating any, [`prior_memory`]) and the first leg to drive from the start.
pub(super) fn set_up<'a>(cx: &TripContext<'a>, seed: u64) -> Result<TripState<'a>, FullSimError> {
    let (world, ego) = spawn_world(cx.map, cx.req, cx.cfg, seed);
    let memory = prior_memory(cx, seed);
    let plan = cx.planner.plan(cx.req, cx.method, &memory)?;
    let r_first = first_trajectory(cx.map, &plan)?;
    let done: Vec<usize> = Vec::new();
    let mut history: VecDeque<Vec<VehiclePose>> = VecDeque::with_capacity(12);
    history.push_back(poses(&world, ego));
    let r = FullTripResult {
        track: vec![world.vehicle(ego).state.position()],
        first_trajectory: r_first,
        ..Default::default()
    };
    let last = world.vehicle(ego).state.position();
    let last_merge_s: Option<f64> = None;
    let (leg, steps): (usize, Vec<Step>) = (0, plan.legs[0].clone());
    let from_lane = cx.req.start;
    Ok(TripState {
        world,
        ego,
        plan,
        memory,
        done,
        history,
        r,
        last,
        last_merge_s,
        leg,
        steps,
        from_lane,
        watches: super::watch::MergeWatches::new(cx.cfg.label),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{Method, Planner, ServiceRequest};

    /// The random merge prices are reproducible by seed, stay within the spread, cover every merge
    /// both ways, and send the plan over different merges from seed to seed.
    #[test]
    fn random_merge_prices_vary_the_plan() {
        let map = Map::builtin();
        let a = random_merge_prices(&map, 4.0, 11);
        assert_eq!(a, random_merge_prices(&map, 4.0, 11));
        assert_ne!(a, random_merge_prices(&map, 4.0, 12));
        assert_eq!(a.len(), 2 * map.graph.merge_pairs().count());
        assert!(a.values().all(|&mu| (0.96..=1.0).contains(&mu)));
        let req = ServiceRequest::paper().resolve(&map).unwrap();
        let planner =
            Planner::with_risk_price(&map, 150).with_leg_solver(crate::planner::LegSolver::Search);
        let merges_of = |memory: &SafetyTable| -> Vec<Step> {
            let plan = planner.plan(&req, Method::Glad, memory).unwrap();
            plan.legs
                .iter()
                .flatten()
                .filter(|s| s.behavior.is_merge())
                .copied()
                .collect()
        };
        let shortest = merges_of(&SafetyTable::new());
        let varied: std::collections::BTreeSet<Vec<(crate::map::LaneIdx, crate::map::LaneIdx)>> =
            (0..8)
                .map(|seed| {
                    merges_of(&random_merge_prices(&map, 4.0, seed))
                        .iter()
                        .map(|s| (s.from, s.to))
                        .collect()
                })
                .collect();
        assert!(varied.len() >= 3, "{varied:?} (shortest: {shortest:?})");
    }
}
