//! The authors' protocol (`glad sim abstract authors`): their lane graph against
//! CARLA's Town05, and whole batches against their own program's rows.
//!
//! References: their `main_abstract.py` (github.com/yding25/Test) run unchanged but for its library
//! file, once with a library listed in our enumerator's order (batch 1, seed 42). With their own
//! stored library order (what `scripts/authors-leg-order.py` writes from a clone of their
//! repository) batch 1 reproduces their published `results/8/test_ANN_100_8_nonew` batch 1; that
//! order is not shipped, so that check runs only when `GLAD_AUTHORS_LEG_ORDER` names such a file.

use glad::map::Map;
use glad::planner::authors::{AuthorsGraph, LegOrder, Library};
use glad::planner::Method;
use glad::sim::abstract_sim::authors::{
    method_setup, run_authors, run_authors_trial, AuthorsConfig, BatchTotals, Requests,
};
use glad::sim::abstract_sim::np_random::NpRandom;

#[test]
fn every_authors_lane_is_a_town05_lane_costing_its_road_length() {
    let map = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr")).unwrap();
    let g = AuthorsGraph::builtin();
    let mut seen = std::collections::HashSet::new();
    for l in &g.lanes {
        let idx = map
            .graph
            .find(&l.road, l.od_lane, None)
            .unwrap_or_else(|| panic!("lane {} = {}:{} not in Town05", l.n, l.road, l.od_lane));
        assert!(
            map.graph.lanes[idx].junction.is_none(),
            "lane {} in a junction",
            l.n
        );
        // The cost is the waypoint count of their waypoint file, about one a metre of the road.
        let len = map
            .network
            .roads()
            .iter()
            .find(|r| r.od_id() == l.road)
            .unwrap()
            .length();
        assert!(
            (f64::from(l.cost) - len).abs() <= 2.0,
            "lane {}: cost {} vs road length {len:.1} m",
            l.n,
            l.cost
        );
        assert!(
            seen.insert((l.road.clone(), l.od_lane)),
            "lane {} repeated",
            l.n
        );
    }
    // leftof: OpenDRIVE neighbours on Town05 too.
    for &[left, right] in &g.leftof {
        let f = |n: u16| {
            let l = &g.lanes[n as usize - 1];
            map.graph.find(&l.road, l.od_lane, None).unwrap()
        };
        assert_eq!(
            map.graph.lanes[f(right)].left,
            Some(f(left)),
            "leftof({left}, {right})"
        );
    }
}

fn batch1(lib: &Library, method: Method, lambda: f64) -> BatchTotals {
    let g = AuthorsGraph::builtin();
    let (w, per) = method_setup(method);
    let mut rng = NpRandom::seed(42);
    let trials: Vec<_> = (0..100)
        .map(|_| run_authors_trial(&g, lib, &g.request, &w, &per, lambda, &mut rng).unwrap())
        .collect();
    for t in &trials {
        assert!(!t.stalled && t.cost > 0);
        assert!(!t.collided || t.jams >= 1);
        assert!(t.collisions <= t.jams);
    }
    BatchTotals::of(&trials)
}

fn totals(cost: u64, pref: u64, collided: u32, jams: u32, collisions: u32) -> BatchTotals {
    BatchTotals {
        cost,
        pref,
        collided,
        jams,
        collisions,
    }
}

#[test]
fn batch_one_in_our_order_matches_their_program() {
    let g = AuthorsGraph::builtin();
    let lib = Library::build(&g, &g.request);
    // Their main_abstract.py, λ = 0.08, SE-ANN, on a library in our enumerator's order.
    assert_eq!(
        batch1(&lib, Method::Glad, 0.08),
        totals(223_389, 11_400, 25, 114, 30)
    );
}

#[test]
fn batch_one_in_their_order_matches_their_published_rows() {
    let Ok(path) = std::env::var("GLAD_AUTHORS_LEG_ORDER") else {
        eprintln!("GLAD_AUTHORS_LEG_ORDER not set: skipped (scripts/authors-leg-order.py writes the file)");
        return;
    };
    let g = AuthorsGraph::builtin();
    let order = LegOrder::load(&path).unwrap();
    let lib = Library::with_order(&g, &g.request, &order).unwrap();
    // Their results/8/test_ANN_100_8_nonew and results/5/test_ANN_100_5_nonew, batch 1.
    let t = batch1(&lib, Method::Glad, 0.08);
    assert_eq!((t.cost, t.pref, t.collided, t.jams), (226_574, 0, 11, 80));
    let t = batch1(&lib, Method::Glad, 0.05);
    assert_eq!((t.cost, t.pref, t.collided, t.jams), (226_574, 0, 10, 45));
}

#[test]
fn a_whole_run_is_deterministic_and_has_every_method() {
    let g = AuthorsGraph::builtin();
    let cfg = AuthorsConfig {
        lambdas: vec![0.05, 0.08],
        batches: 2,
        epochs: 10,
        seed: 42,
        requests: Requests::Random,
        leg_order: None,
        threads: 2,
    };
    let a = run_authors(&g, &cfg).unwrap();
    let b = run_authors(&g, &AuthorsConfig { threads: 1, ..cfg }).unwrap();
    assert_eq!(a.len(), 10);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.method, x.lambda), (y.method, y.lambda));
        assert_eq!(x.trials, y.trials);
        assert_eq!(x.trials.len(), 20);
    }
}
