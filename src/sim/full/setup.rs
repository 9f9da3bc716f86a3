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
use crate::planner::unseen::{Forecasts, UnseenPrices, UnseenPricing};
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

/// What the method knows of the merges before it has looked at any: the merges it remembers (none,
/// but for a calibration trip, which prices every merge at a random risk drawn from `seed` so that
/// its plan varies from trip to trip: [`FullPerception::Probe`]) and the price of each merge not
/// yet looked at ([`FullConfig::unseen_pricing`]):
///
/// - [`UnseenPricing::Free`], a method that never looks (TPAD) and the probe: μ = 1.
/// - [`UnseenPricing::LookAhead`]: `E[min(P̂ · C, detour)]` over what the method's perception
///   forecasts for the world's merges — a world-calibrated head's forecasts of its calibration's
///   merges, TMPUD's calibrated verdicts at their shares, the oracle's 0 and 1 at the world's share
///   ([`FullConfig::merge_unsafe_prior`]), and a head without a world calibration the prior itself
///   (it says nothing the world has confirmed).
/// - [`UnseenPricing::Share`]: a world-calibrated head's calibration share; free otherwise.
///
/// [`FullPerception::Probe`]: super::config::FullPerception::Probe
pub(super) fn prior_knowledge(
    cx: &TripContext<'_>,
    seed: u64,
) -> Result<(SafetyTable, UnseenPrices), FullSimError> {
    use super::config::FullPerception as P;
    if let P::Probe {
        route_spread_percent,
        ..
    } = cx.perception
    {
        let memory = if *route_spread_percent > 0.0 && cx.method.uses_safety() {
            random_merge_prices(cx.run.map, *route_spread_percent, seed)
        } else {
            SafetyTable::new()
        };
        return Ok((memory, UnseenPrices::free()));
    }
    let free = Ok((SafetyTable::new(), UnseenPrices::free()));
    if !cx.method.uses_safety() {
        return free;
    }
    let prior = cx.run.cfg.merge_unsafe_prior;
    let forecasts = match (cx.run.cfg.unseen_pricing(), cx.perception) {
        (UnseenPricing::Free, _) | (_, P::None | P::Probe { .. }) => return free,
        (UnseenPricing::Share, P::Vision { calibration, .. }) => {
            return Ok((
                SafetyTable::new(),
                match calibration {
                    Some(c) => {
                        UnseenPrices::uniform(&cx.run.map.graph, 1.0 - c.unseen_merge_probability())
                    }
                    None => UnseenPrices::free(),
                },
            ))
        }
        (UnseenPricing::Share, P::Oracle | P::TargetLaneGap { .. }) => return free,
        (UnseenPricing::LookAhead, P::Vision { calibration, .. }) => match calibration {
            Some(c) => Forecasts::sample(&c.forecasts),
            None => Forecasts::constant(prior),
        },
        (UnseenPricing::LookAhead, P::Oracle) => Forecasts::perfect(prior),
        (UnseenPricing::LookAhead, P::TargetLaneGap { calibration }) => match calibration {
            Some(r) => {
                let flagged = r.flagged_share();
                Forecasts::weighted(&[
                    (r.unsafe_probability(true), flagged),
                    (r.unsafe_probability(false), 1.0 - flagged),
                ])
                // A rule that flags every merge or none is one forecast.
                .or_else(|_| Forecasts::constant(r.unsafe_probability(flagged >= 0.5)))
            }
            None => Forecasts::constant(prior),
        },
    }
    .expect("forecasts are probabilities: calibrations and the prior are checked on loading");
    let objective = cx.method.objective_with(cx.run.planner.risk_per_percent());
    Ok((
        SafetyTable::new(),
        crate::planner::look_ahead::look_ahead_prices(
            cx.run.planner,
            cx.run.req,
            objective,
            &forecasts,
        )?,
    ))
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
/// merges before looking at any, [`prior_knowledge`]) and the first leg to drive from the start.
pub(super) fn set_up<'a>(cx: &TripContext<'a>, seed: u64) -> Result<TripState<'a>, FullSimError> {
    let (world, ego) = spawn_world(cx.run.map, cx.run.req, cx.run.cfg, seed);
    let (memory, unseen) = prior_knowledge(cx, seed)?;
    let plan = cx
        .run
        .planner
        .plan_with(cx.run.req, cx.method, &memory, &unseen)?;
    let r_first = first_trajectory(cx.run.map, &plan)?;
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
    let from_lane = cx.run.req.start;
    Ok(TripState {
        world,
        ego,
        plan,
        memory,
        unseen,
        done,
        history,
        r,
        last,
        last_merge_s,
        leg,
        steps,
        from_lane,
        watches: super::watch::MergeWatches::new(cx.run.cfg.label),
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

    /// TMPUD's rule, calibrated on the world's merges, prices a merge it has not looked at at what
    /// looking will cost: each verdict's calibrated P(unsafe) at its share, capped by the detour —
    /// never free where a detour costs something; raw under the authors' pricing, as their
    /// Algorithm 1, it is free.
    #[test]
    fn tmpud_pays_for_a_merge_it_has_not_seen() {
        use crate::estimator::world_calibration::RuleCalibration;
        use crate::planner::vocab::COLLISION_COST;
        use crate::sim::full::FullPerception;
        let map = Map::builtin();
        let req = ServiceRequest::paper().resolve(&map).unwrap();
        let planner =
            Planner::with_risk_price(&map, 150).with_leg_solver(crate::planner::LegSolver::Search);
        let rule = RuleCalibration {
            gap_m: 5.0,
            flagged: 200,
            flagged_unsafe: 22,
            cleared: 741,
            cleared_unsafe: 20,
        };
        let perception = FullPerception::TargetLaneGap {
            calibration: Some(&rule),
        };
        let cfg = FullConfig::default();
        let cx = TripContext {
            run: crate::sim::full::FullRun {
                map: &map,
                planner: &planner,
                req: &req,
                cfg: &cfg,
            },
            method: Method::Tmpud,
            perception: &perception,
        };
        let (memory, unseen) = prior_knowledge(&cx, 1).unwrap();
        assert!(memory.is_empty());
        let objective = Method::Tmpud.objective_with(150);
        let (f, q_f, q_c) = (
            rule.flagged_share(),
            rule.unsafe_probability(true),
            rule.unsafe_probability(false),
        );
        let mut priced = 0;
        for (&merge, &mu) in unseen.for_goal(req.destination) {
            let mean = f * q_f + (1.0 - f) * q_c;
            let others = crate::planner::UnseenPrices::uniform(&map.graph, 1.0 - mean);
            let d = crate::planner::look_ahead::detour_cost(
                &planner,
                merge,
                req.destination,
                objective,
                others.for_goal(req.destination),
            )
            .unwrap()
            .unwrap_or(0.0);
            let expected =
                f * (q_f * COLLISION_COST).min(d) + (1.0 - f) * (q_c * COLLISION_COST).min(d);
            assert!(
                ((1.0 - mu) * COLLISION_COST - expected).abs() < 1e-6,
                "{merge:?}"
            );
            priced += usize::from(d > 0.0 && mu < 1.0);
        }
        assert!(priced > 0);
        let authors = FullConfig {
            pricing: crate::planner::safety::RiskPricing::Authors,
            ..cfg
        };
        let cx = TripContext {
            run: crate::sim::full::FullRun {
                cfg: &authors,
                ..cx.run
            },
            ..cx
        };
        assert!(prior_knowledge(&cx, 1).unwrap().1.is_free());
    }
}
