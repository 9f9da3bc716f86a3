//! The behavior layer (ASP rules solved by clingo) against hand-checked plans and an exhaustive
//! enumeration, the baselines' defining behaviour, and the abstract simulation's reproducibility.

use glad::map::Map;
use glad::planner::safety::ConfusionModel;
use glad::planner::{Behavior, Method, Objective, Planner, SafetyTable, ServiceRequest};
use glad::sim::abstract_sim::UtilityWeights;
use glad::sim::run::{run_abstract, Perceptions};

fn lane(map: &Map, road: &str, od: i32) -> usize {
    map.graph
        .find(road, od, None)
        .unwrap_or_else(|| panic!("lane {road}:{od}"))
}

const DIST: Objective = Objective::Distance { risk_weight: 1 };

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
    let p = Planner::new(&map);
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let perceptions = Perceptions {
        ann: ConfusionModel::authors_ann(),
        svm: ConfusionModel::authors_svm(),
        tmpud: ConfusionModel::authors_svm(),
    };
    let run = |threads| {
        run_abstract(
            &p,
            &req,
            &perceptions,
            &[0.05],
            60,
            7,
            threads,
            &UtilityWeights::default(),
        )
        .unwrap()
    };
    let a = serde_json::to_string(&run(1)).unwrap();
    let b = serde_json::to_string(&run(2)).unwrap();
    assert_eq!(a, b);
    // TPAD never estimates, so it collides on every jammed merge it meets; with λ = 0 nobody collides.
    let calm = run_abstract(
        &p,
        &req,
        &perceptions,
        &[0.0],
        30,
        7,
        2,
        &UtilityWeights::default(),
    )
    .unwrap();
    assert!(calm.iter().all(|r| r.collision_rate == 0.0));
}
