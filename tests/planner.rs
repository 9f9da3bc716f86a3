//! The behavior layer (ASP rules solved by clingo) against hand-checked plans and an exhaustive
//! enumeration, the baselines' defining behaviour, and the abstract simulation's reproducibility.

use glad::map::{LaneIdx, Map};
use glad::planner::safety::{
    verdict_posterior, ConfusionModel, RiskPricing, POSTERIOR_RISK_PER_PERCENT,
};
use glad::planner::{
    Behavior, FirstStep, LegSolver, Method, Objective, Planner, SafetyTable, ServiceRequest,
    UnseenPrices,
};
use glad::sim::abstract_sim::UtilityWeights;
use glad::sim::abstract_sim::{run_abstract, AbstractRun, Perceptions};

fn lane(map: &Map, road: &str, od: i32) -> LaneIdx {
    map.graph
        .find(road, od, None)
        .unwrap_or_else(|| panic!("lane {road}:{od}"))
}

const DIST: Objective = Objective::Distance {
    risk_per_percent: 500,
};

#[test]
fn hand_checked_plans() {
    let map = Map::builtin();
    let p = Planner::new(&map);
    let none = SafetyTable::new();
    // From the start (road 1, eastbound inner lane) to gas station 1 on road 13 (northbound, x = 120):
    // left at junction (1,0) onto road 12, straight across junction (1,1) onto road 13, park.
    let plan = p
        .leg(lane(&map, "1", -1), lane(&map, "13", -1), &none, DIST)
        .unwrap();
    let got: Vec<(Behavior, String)> = plan
        .iter()
        .map(|s| (s.behavior, map.graph.lanes[s.to].name()))
        .collect();
    assert_eq!(
        got,
        vec![
            (Behavior::TurnLeft, "12:-1".into()),
            (Behavior::GoStraight, "13:-1".into()),
            (Behavior::Park, "13:-1".into())
        ]
    );
    // From the outer eastbound lane the same goal needs a merge left first (left turns leave from the
    // inner lane only).
    let plan = p
        .leg(lane(&map, "1", -2), lane(&map, "13", -1), &none, DIST)
        .unwrap();
    assert_eq!(plan[0].behavior, Behavior::MergeLeft);
    assert_eq!(plan[0].to, lane(&map, "1", -1));
    // A merge that is certainly unsafe (μ = 0) is avoided when a detour exists; at μ = 1 it is kept.
    let from = lane(&map, "1", -2);
    let to = lane(&map, "1", -1);
    let risky = p
        .replan_at_merge(from, to, lane(&map, "13", -1), 0.0, DIST)
        .unwrap();
    assert_ne!(risky[0].to, to, "GLAD took a merge it knows is unsafe");
    let safe = p
        .replan_at_merge(from, to, lane(&map, "13", -1), 1.0, DIST)
        .unwrap();
    assert_eq!(safe[0].to, to);
    // TPAD ignores safety: it keeps the merge even at μ = 0.
    let tpad = p
        .replan_at_merge(
            from,
            to,
            lane(&map, "13", -1),
            0.0,
            Method::Tpad.objective(),
        )
        .unwrap();
    assert_eq!(tpad[0].to, to);
}

#[test]
fn clingo_optimum_equals_exhaustive_enumeration() {
    let map = Map::builtin();
    let p = Planner::new(&map);
    let none = SafetyTable::new();
    let mut alternatives = 0;
    let pairs = [
        ("1", -2, "12", -1),
        ("1", -1, "2", -2),
        ("5", -2, "6", -1),
        ("12", -1, "7", 1),
    ];
    for (ra, la, rb, lb) in pairs {
        let (a, b) = (lane(&map, ra, la), lane(&map, rb, lb));
        let best = p.leg(a, b, &none, DIST).unwrap();
        let score = |plan: &[glad::planner::Step]| {
            let c = p.solver().cost(plan, &none);
            c.distance + 25.0 * c.turns as f64
        };
        let horizon = best.len() as u32 + 3;
        let all = p.solver().enumerate(a, b, horizon).unwrap();
        assert!(!all.is_empty());
        let exhaustive = all.iter().map(|pl| score(pl)).fold(f64::INFINITY, f64::min);
        assert!(
            (score(&best) - exhaustive).abs() < 1e-6,
            "{ra}:{la} → {rb}:{lb}: clingo {} vs enumeration {exhaustive}",
            score(&best)
        );
        alternatives += all.len() - 1;
    }
    assert!(
        alternatives > 0,
        "the enumeration found nothing but the optima: the check would be vacuous"
    );
}

#[test]
fn baselines_behave_as_defined() {
    let map = Map::builtin();
    let p = Planner::new(&map);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let none = SafetyTable::new();
    let glad = p.plan(&req, Method::Glad, &none).unwrap();
    let tmpud = p.plan(&req, Method::Tmpud, &none).unwrap();
    let mini = p.plan(&req, Method::Mini, &none).unwrap();
    // GLAD weighs the preferences; TMPUD ignores them, so it is never longer and may violate them.
    assert_eq!(glad.violations, 0);
    assert!(
        tmpud.cost.distance + 25.0 * tmpud.cost.turns as f64
            <= glad.cost.distance + 25.0 * glad.cost.turns as f64 + 1e-6
    );
    assert!(
        (tmpud.objective - (tmpud.cost.distance + 25.0 * tmpud.cost.turns as f64)).abs() < 1e-6,
        "TMPUD's objective includes a penalty"
    );
    // MINI minimises the number of behaviors.
    assert!(mini.cost.behaviors <= glad.cost.behaviors);
    assert_eq!(mini.violations, 0, "MINI keeps the preferences");
}

#[test]
fn the_abstract_simulation_is_reproducible() {
    let map = Map::builtin();
    let p = Planner::new(&map).with_leg_solver(LegSolver::Search);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let perceptions = Perceptions {
        pricing: RiskPricing::Authors,
        ann: ConfusionModel::authors_ann(),
        svm: ConfusionModel::authors_svm(),
        tmpud: ConfusionModel::authors_svm(),
    };
    let run = |threads| {
        run_abstract(
            &AbstractRun {
                planner: &p,
                req: &req,
                perceptions: &perceptions,
                weights: &UtilityWeights::default(),
            },
            &[0.05],
            60,
            7,
            threads,
        )
        .unwrap()
    };
    let a = serde_json::to_string(&run(1)).unwrap();
    let b = serde_json::to_string(&run(2)).unwrap();
    assert_eq!(a, b);
    // TPAD never estimates, so it collides on every jammed merge it meets; with λ = 0 nobody collides.
    let calm = run_abstract(
        &AbstractRun {
            planner: &p,
            req: &req,
            perceptions: &perceptions,
            weights: &UtilityWeights::default(),
        },
        &[0.0],
        30,
        7,
        2,
    )
    .unwrap();
    assert!(calm.iter().all(|r| r.collision_rate == 0.0));
}

#[test]
fn unseen_merges_cost_the_jam_rate_under_the_posterior_pricing() {
    use glad::planner::safety::unseen_merges;
    let map = Map::builtin();
    // Posterior: every merge of the map, both ways, at μ = 1 − λ; authors': nothing (μ = 1).
    let prior = unseen_merges(&map.graph, RiskPricing::Posterior, 0.2);
    assert_eq!(prior.len(), 2 * map.graph.merge_pairs().count());
    for m in merges_of(&map) {
        assert_eq!(prior.get(&m), Some(&0.8), "{m:?}");
    }
    assert!(unseen_merges(&map.graph, RiskPricing::Authors, 0.2).is_empty());
    // The first plan then pays λ · 15,000 for each merge it takes (20 % = 3,000 a merge): it takes
    // fewer merges than the risk-free plan, and its objective carries exactly their price.
    let p = Planner::with_risk_price(&map, POSTERIOR_RISK_PER_PERCENT)
        .with_leg_solver(LegSolver::Search);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let blind = p.plan(&req, Method::Glad, &SafetyTable::new()).unwrap();
    let priced = p.plan(&req, Method::Glad, &prior).unwrap();
    let merges = |c: &glad::planner::ChosenPlan| {
        c.legs
            .iter()
            .flatten()
            .filter(|s| s.behavior.is_merge())
            .count()
    };
    assert!(
        merges(&priced) < merges(&blind),
        "{} merges priced vs {} blind",
        merges(&priced),
        merges(&blind)
    );
    assert_eq!(priced.cost.risk, 20.0 * merges(&priced) as f64);
    assert!(priced.objective > blind.objective);
}

#[test]
fn methods_that_perceive_alike_draw_alike() {
    // GLAD and GLAD-SVM plan with the same objective; given the same perception, every trip of one
    // is the other's (the verdict at a merge visit is drawn from a stream of the trip, the merge and
    // the visit, not of the method), so a paired difference measures planning, not draws.
    use glad::planner::safety::unseen_merges;
    use glad::sim::abstract_sim::{run_trip, TripSetup};
    let map = Map::builtin();
    let p = Planner::with_risk_price(&map, POSTERIOR_RISK_PER_PERCENT)
        .with_leg_solver(LegSolver::Search);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let ann = ConfusionModel::authors_ann();
    let lambda = 0.3;
    let prior = unseen_merges(&map.graph, RiskPricing::Posterior, lambda);
    let initial = p.plan(&req, Method::Glad, &prior).unwrap();
    let mut replanned = 0;
    for t in 0..40 {
        let trip = |m: Method| {
            let setup = TripSetup {
                planner: &p,
                req: &req,
                method: m,
                initial: &initial,
                prior: &prior,
                perception: Some(&ann),
                pricing: RiskPricing::Posterior,
                lambda,
            };
            run_trip(&setup, t).unwrap()
        };
        let (a, b) = (trip(Method::Glad), trip(Method::GladSvm));
        assert_eq!(a, b, "trip {t}");
        replanned += a.replans;
    }
    assert!(
        replanned > 0,
        "no trip replanned: the check would be vacuous"
    );
}

/// Every merge of `map` with an estimate, μ 0.1, 0.5 and 0.9 in turn.
fn every_merge_risky(map: &Map) -> SafetyTable {
    merges_of(map)
        .into_iter()
        .enumerate()
        .map(|(k, m)| (m, [0.1, 0.5, 0.9][k % 3]))
        .collect()
}

/// The merges (from, to) of the built-in town, in map order.
fn merges_of(map: &Map) -> Vec<(LaneIdx, LaneIdx)> {
    map.merge_roads
        .iter()
        .flat_map(|r| {
            r.lanes
                .windows(2)
                .flat_map(|w| [(w[0], w[1]), (w[1], w[0])])
        })
        .collect()
}

#[test]
fn replanning_with_remembered_risks_finds_clingos_optimum() {
    // `leg_under` skips most solves (see its doc); here each of its answers is checked against clingo
    // solving the leg with every remembered estimate, for memories of 1–6 merges with mixed risks.
    let map = Map::builtin();
    let p = Planner::new(&map);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let merges = merges_of(&map);
    assert!(merges.len() >= 6);
    let mut lanes = vec![req.start, req.destination];
    lanes.extend(req.tasks.iter().flatten().map(|t| t.1));
    let mut checked = 0;
    let mut changed = 0;
    for (case, size) in [1usize, 2, 3, 6].into_iter().enumerate() {
        let memory: SafetyTable = merges
            .iter()
            .cycle()
            .skip(case * 5)
            .step_by(3)
            .take(size)
            .enumerate()
            .map(|(i, &m)| (m, [0.0, 0.3, 0.9, 0.7, 0.05, 1.0][i % 6]))
            .collect();
        for &(from, _) in memory.keys().take(2) {
            for &to in &lanes {
                let ours = p.leg_under(from, to, &memory, DIST).unwrap();
                let full = p.solver().solve(from, to, &memory, DIST).unwrap();
                let value = |plan: &[glad::planner::Step]| {
                    glad::planner::objective_value(DIST, &p.solver().cost(plan, &memory))
                };
                assert!(
                    (value(&ours) - value(&full)).abs() < 1e-6,
                    "{from} → {to} with {memory:?}: leg_under {} vs clingo {}",
                    value(&ours),
                    value(&full)
                );
                checked += 1;
                changed += (ours != p.leg(from, to, &SafetyTable::new(), DIST).unwrap()) as usize;
            }
        }
        // The service layer: the best rest of the request from a merge lane equals the best over
        // every service plan with clingo's legs.
        let (at, _) = *memory.keys().next().unwrap();
        let chosen = p
            .replan_service(&req, Method::Glad, at, &[], &memory, &UnseenPrices::free())
            .unwrap();
        let mut best = f64::INFINITY;
        for sp in req.service_plans() {
            let mut value = req.violations(&sp.order).1;
            let mut w = vec![at];
            w.extend_from_slice(&sp.waypoints[1..]);
            for leg in w.windows(2) {
                match p.solver().solve(leg[0], leg[1], &memory, DIST) {
                    Ok(plan) => {
                        value +=
                            glad::planner::objective_value(DIST, &p.solver().cost(&plan, &memory))
                    }
                    Err(_) => value = f64::INFINITY,
                }
            }
            best = best.min(value);
        }
        assert!(
            (chosen.objective - best).abs() < 1e-6,
            "replan_service {} vs exhaustive {best}",
            chosen.objective
        );
    }
    assert!(checked >= 40);
    assert!(
        changed > 0,
        "no remembered risk changed any leg: the check would be vacuous"
    );
}

#[test]
fn glad_avoids_jams_and_the_loop_ends() {
    // With the authors' counts, histograms and price of risk, GLAD collides less often than TPAD on
    // the same jams (TPAD takes every jammed merge it meets), and remembering estimates keeps every
    // trial well under the replan cap.
    let map = Map::builtin();
    let p = Planner::new(&map).with_leg_solver(LegSolver::Search);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let perceptions = Perceptions {
        pricing: RiskPricing::Authors,
        ann: ConfusionModel::authors_ann(),
        svm: ConfusionModel::authors_svm(),
        tmpud: ConfusionModel::authors_svm(),
    };
    let results = run_abstract(
        &AbstractRun {
            planner: &p,
            req: &req,
            perceptions: &perceptions,
            weights: &UtilityWeights::default(),
        },
        &[0.3],
        150,
        11,
        2,
    )
    .unwrap();
    let by = |m: Method| results.iter().find(|r| r.method == m).unwrap();
    let (glad, tpad) = (by(Method::Glad), by(Method::Tpad));
    assert!(tpad.collision_rate > 0.3, "{}", tpad.collision_rate);
    assert!(
        glad.collision_rate < tpad.collision_rate / 2.0,
        "GLAD {} vs TPAD {}",
        glad.collision_rate,
        tpad.collision_rate
    );
    assert_eq!(tpad.replans_mean, 0.0);
    assert!(glad.replans_mean > 0.0);
    for r in &results {
        assert_eq!(r.replan_capped_rate, 0.0, "{} hit the replan cap", r.method);
        assert!(
            r.replans_mean < 50.0,
            "{}: {} replans a trial",
            r.method,
            r.replans_mean
        );
    }
}

#[test]
fn the_exact_search_finds_clingos_optimum() {
    // The simulations' solver against clingo: legs between POIs and from merge lanes, with and
    // without estimates, every objective, with and without a constraint on the first behavior.
    use glad::planner::Step;
    let map = Map::builtin();
    let p = Planner::new(&map);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let merges = merges_of(&map);
    let mut lanes = vec![req.start, req.destination];
    lanes.extend(req.tasks.iter().flatten().map(|t| t.1));
    let memory: SafetyTable = merges
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(i, &m)| (m, [0.0, 0.3, 0.9, 0.75, 0.12][i % 5]))
        .collect();
    let objectives = [
        Objective::Distance {
            risk_per_percent: 500,
        },
        Objective::Distance {
            risk_per_percent: 20,
        },
        Objective::Distance {
            risk_per_percent: 0,
        },
        Objective::Behaviors {
            per_behavior: 80,
            risk_per_percent: 20,
        },
    ];
    let (mut checked, mut differs) = (0, 0);
    let froms: Vec<LaneIdx> = merges
        .iter()
        .take(6)
        .map(|m| m.0)
        .chain(lanes.clone())
        .collect();
    for (i, &from) in froms.iter().enumerate() {
        for (j, &to) in lanes.iter().enumerate() {
            let objective = objectives[(i + j) % objectives.len()];
            let safety = if (i + j) % 3 == 0 {
                SafetyTable::new()
            } else {
                memory.clone()
            };
            let first = merges
                .iter()
                .find(|m| m.0 == from)
                .map(|m| {
                    if (i + j) % 2 == 0 {
                        FirstStep::Enter(m.1)
                    } else {
                        FirstStep::Avoid(m.1)
                    }
                })
                .filter(|_| (i + j) % 4 == 1);
            let c = p
                .solver()
                .solve_constrained(from, to, &safety, objective, first);
            let s = p
                .solver()
                .search_constrained(from, to, &safety, objective, first);
            match (c, s) {
                (Ok(c), Ok(s)) => {
                    let value = |plan: &[Step]| p.solver().asp_value(plan, &safety, objective);
                    assert_eq!(
                        value(&c),
                        value(&s),
                        "{from} → {to}, {objective:?}, first {first:?}: clingo {c:?} vs search {s:?}"
                    );
                    assert_eq!(c.first().map(|x| x.from), s.first().map(|x| x.from));
                    differs += (c != s) as usize;
                    checked += 1;
                }
                (Err(_), Err(_)) => checked += 1,
                (c, s) => panic!("{from} → {to}: clingo {c:?} vs search {s:?}"),
            }
        }
    }
    assert!(checked >= 80, "{checked}");
    eprintln!("{checked} legs, {differs} with a different plan of the same value");
}

#[test]
fn an_unreachable_lane_is_named() {
    // A leg into a junction lane (never a `lane/1` fact) has no plan; the error names both lanes.
    let map = Map::builtin();
    let p = Planner::new(&map).with_leg_solver(LegSolver::Search);
    let from = lane(&map, "1", -1);
    let junction = map
        .graph
        .lanes
        .iter()
        .find(|l| l.junction.is_some())
        .unwrap()
        .id;
    let e = p
        .leg(from, junction, &SafetyTable::new(), DIST)
        .unwrap_err();
    let text = p.describe(&e);
    assert!(text.contains("1:-1"), "{text}");
    assert!(text.contains(&map.graph.lanes[junction].name()), "{text}");
    assert!(text.contains("cannot be reached"), "{text}");
}

/// The principled price of risk on hand-computed numbers: with the authors' SE-ANN test counts
/// (TP 1,387, TN 1,564, FP 252, FN 257) at a jam rate λ = 0.05, Bayes' rule puts P(jam | "unsafe")
/// at 0.2424 and P(jam | "safe") at 0.00946 (not the 0.7–1.0 and 0–0.3 of the clamped
/// histograms), and at λ = 0.08 at 0.3458 and 0.01554; a plan then pays 150 a percent of it, the
/// evaluation's 15,000 for a collision.
#[test]
fn the_posterior_price_is_bayes_at_the_deployment_prior() {
    let (tp, tn, fp, fn_) = (1387, 1564, 252, 257);
    let c = glad::metrics::Confusion { tp, tn, fp, fn_ };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4;
    assert!(close(verdict_posterior(&c, true, 0.05), 0.24242));
    assert!(close(verdict_posterior(&c, false, 0.05), 0.009463));
    assert!(close(verdict_posterior(&c, true, 0.08), 0.34584));
    assert!(close(verdict_posterior(&c, false, 0.08), 0.015539));
    // At the training set's own prior the posterior is the test set's precision / false omission
    // rate.
    let prior = (tp + fn_) as f64 / (tp + tn + fp + fn_) as f64;
    assert!(close(
        verdict_posterior(&c, true, prior),
        tp as f64 / (tp + fp) as f64
    ));
    assert_eq!(POSTERIOR_RISK_PER_PERCENT, 150);
    assert_eq!(
        RiskPricing::Posterior.default_risk_per_percent(),
        POSTERIOR_RISK_PER_PERCENT
    );
}

/// Grounding a leg on its corridor (the lanes within the horizon from the start and to the goal)
/// gives the plans the whole town's facts give: the optimum's value for every POI-to-POI leg of
/// glad-town, without estimates and with every merge risky, and every plan within 5 behaviors.
#[test]
fn the_corridor_gives_the_whole_towns_plans() {
    use glad::planner::Solver;
    let map = Map::builtin();
    let corridor = Solver::new(&map.graph);
    let mut whole = Solver::new(&map.graph);
    whole.set_corridor(false);
    let risky = every_merge_risky(&map);
    let lanes: Vec<LaneIdx> = map.pois.iter().map(|p| p.lane).collect();
    let mut legs = 0;
    for &a in &lanes {
        for &b in lanes.iter().filter(|&&b| b != a) {
            for safety in [&SafetyTable::new(), &risky] {
                // The same optimum (clingo may pick another of several equally good plans).
                let (c, w) = (
                    corridor.solve(a, b, safety, DIST).unwrap(),
                    whole.solve(a, b, safety, DIST).unwrap(),
                );
                assert_eq!(
                    corridor.asp_value(&c, safety, DIST),
                    whole.asp_value(&w, safety, DIST),
                    "leg {a} → {b}: {c:?} vs {w:?}"
                );
            }
            let (mut c, mut w) = (
                corridor.enumerate(a, b, 5).unwrap(),
                whole.enumerate(a, b, 5).unwrap(),
            );
            c.sort_by_key(|p| format!("{p:?}"));
            w.sort_by_key(|p| format!("{p:?}"));
            assert_eq!(c, w, "plans of leg {a} → {b} within 5 behaviors");
            legs += 1;
        }
    }
    assert!(legs >= 20, "{legs} legs");
}

/// The path relaxation (`paths.lp`, no time steps) gives the time-stepped model's optimum: on every
/// POI-to-POI leg of glad-town, without estimates and with every merge risky, at horizons so tight
/// (the leg's fewest behaviors, and one more) that the relaxation's own optimum often takes more
/// behaviors than the horizon allows — the solver must then fall back to the time steps.
#[test]
fn the_path_relaxation_gives_the_time_steps_optimum() {
    use glad::planner::Solver;
    let map = Map::builtin();
    let mut relaxed = Solver::new(&map.graph);
    let mut steps = Solver::new(&map.graph);
    steps.set_relaxation(false);
    let fewest = Objective::Behaviors {
        per_behavior: 80,
        risk_per_percent: 0,
    };
    let risky = every_merge_risky(&map);
    let lanes: Vec<LaneIdx> = map.pois.iter().map(|p| p.lane).collect();
    let behaviors = |plan: &[glad::planner::Step]| {
        plan.iter().filter(|s| s.behavior != Behavior::Park).count() as u32
    };
    let (mut legs, mut binding) = (0, 0);
    for &a in &lanes {
        for &b in lanes.iter().filter(|&&b| b != a) {
            relaxed.max_horizon = 40;
            let least = behaviors(&relaxed.solve(a, b, &SafetyTable::new(), fewest).unwrap());
            for safety in [&SafetyTable::new(), &risky] {
                relaxed.max_horizon = 40;
                let free = behaviors(&relaxed.solve(a, b, safety, DIST).unwrap());
                for horizon in [least, least + 1] {
                    relaxed.max_horizon = horizon;
                    steps.max_horizon = horizon;
                    let (r, s) = (
                        relaxed.solve(a, b, safety, DIST).unwrap(),
                        steps.solve(a, b, safety, DIST).unwrap(),
                    );
                    assert!(
                        behaviors(&r) <= horizon,
                        "leg {a} → {b} at {horizon}: {r:?}"
                    );
                    assert_eq!(
                        relaxed.asp_value(&r, safety, DIST),
                        steps.asp_value(&s, safety, DIST),
                        "leg {a} → {b} at horizon {horizon}: {r:?} vs {s:?}"
                    );
                    binding += usize::from(free > horizon);
                    legs += 1;
                }
            }
        }
    }
    assert!(legs >= 80, "{legs} legs");
    assert!(
        binding >= 5,
        "the horizon bound the relaxation on {binding} legs only"
    );
}

/// The path program is grounded once per solver and objective and re-used leg after leg through
/// its external atoms: a leg solved after others (risks, first-step constraints, other ends) has
/// the optimum a fresh solver gives it, and a first step forced onto a merge is taken.
#[test]
fn a_grounded_path_program_forgets_the_previous_leg() {
    use glad::planner::Solver;
    let map = Map::builtin();
    let reused = Solver::new(&map.graph);
    let risky = every_merge_risky(&map);
    let lanes: Vec<LaneIdx> = map.pois.iter().map(|p| p.lane).collect();
    let merges = merges_of(&map);
    let mut forced = 0;
    for &a in &lanes {
        for &b in lanes.iter().filter(|&&b| b != a) {
            // Something else first on the same solver: risky merges, a forced first merge.
            let _ = reused.solve(a, b, &risky, DIST);
            if let Some(&(from, to)) = merges.iter().find(|m| m.0 == a) {
                let plan = reused
                    .solve_constrained(from, b, &risky, DIST, Some(FirstStep::Enter(to)))
                    .unwrap();
                assert_eq!(
                    plan[0].to, to,
                    "{from} → {b} must start into {to}: {plan:?}"
                );
                forced += 1;
            }
            let fresh = Solver::new(&map.graph);
            for safety in [&SafetyTable::new(), &risky] {
                let (r, f) = (
                    reused.solve(a, b, safety, DIST).unwrap(),
                    fresh.solve(a, b, safety, DIST).unwrap(),
                );
                assert_eq!(
                    reused.asp_value(&r, safety, DIST),
                    fresh.asp_value(&f, safety, DIST),
                    "leg {a} → {b}: {r:?} vs {f:?}"
                );
            }
        }
    }
    assert!(forced > 0);
}
