//! Behavior-layer latency: clingo solves of single legs with `#minimize` (cold, no cache) as p50/p99,
//! the same optima by enumerating every plan and scoring it in Rust (the authors' way) and by the
//! exact search (`src/planner/search.rs`), warm replanning at a merge (cached), and replanning the
//! rest of the paper's service with remembered estimates (the GLAD loop's step), with each leg
//! solver. Prints a Markdown table for BENCHMARKS.md.
//!
//! Run: `cargo bench --bench planner`.

use std::time::Instant;

use glad::map::{LaneIdx, Map};
use glad::planner::{
    LegSolver, Method, Objective, Planner, SafetyTable, ServiceRequest, Solver, UnseenPrices,
};

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

fn main() {
    let map = Map::builtin();
    let objective = Objective::Distance {
        risk_per_percent: 500,
    };
    let none = SafetyTable::new();
    // Legs between every pair of POI lanes (what the service layer asks for).
    let lanes: Vec<LaneIdx> = map.pois.iter().map(|p| p.lane).collect();
    let pairs: Vec<(LaneIdx, LaneIdx)> = lanes
        .iter()
        .flat_map(|&a| lanes.iter().map(move |&b| (a, b)))
        .filter(|(a, b)| a != b)
        .collect();
    // Milliseconds of a cold solve of every leg by `solver`.
    let cold_legs = |solver: &Solver| -> Vec<f64> {
        pairs
            .iter()
            .map(|&(a, b)| {
                let t = Instant::now();
                solver.solve(a, b, &none, objective).expect("a plan");
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect()
    };
    // The first leg of a solver also grounds its path program (once per objective and thread).
    let t = Instant::now();
    let solver = Solver::new(&map.graph);
    solver
        .solve(pairs[0].0, pairs[0].1, &none, objective)
        .expect("a plan");
    let first_leg_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut cold = cold_legs(&solver);
    // The same legs grounded on the whole town's facts instead of each leg's corridor, on the
    // time steps (the encoding before corridors and relaxation).
    let mut whole_town = Solver::new(&map.graph);
    whole_town.set_corridor(false);
    whole_town.set_relaxation(false);
    let mut whole = cold_legs(&whole_town);
    // The same legs on the time steps only (without the path relaxation first).
    let mut steps_only = Solver::new(&map.graph);
    steps_only.set_relaxation(false);
    let mut steps = cold_legs(&steps_only);
    println!("| measurement | result |");
    println!("|---|---|");
    println!(
        "| the solver's first leg, grounding the town's path program (once per solver, objective and thread) | {first_leg_ms:.1} ms |"
    );
    println!(
        "| clingo `#minimize`, one leg, cold ({} POI-to-POI legs, none solved before), path relaxation on the grounded program first, time steps on the leg's corridor where it does not fit | p50 {:.1} ms, p99 {:.1} ms |",
        pairs.len(),
        percentile(&mut cold.clone(), 0.5),
        percentile(&mut cold, 0.99)
    );
    println!(
        "| the same legs on the time steps only, without the path relaxation (same run) | p50 {:.1} ms, p99 {:.1} ms |",
        percentile(&mut steps.clone(), 0.5),
        percentile(&mut steps, 0.99)
    );
    println!(
        "| the same legs grounded on the whole town's facts (same run) | p50 {:.1} ms, p99 {:.1} ms |",
        percentile(&mut whole.clone(), 0.5),
        percentile(&mut whole, 0.99)
    );
    // CARLA's Town05 (≈ 1,100 lanes, short lane sections): the same cold legs between its POIs.
    let town05 = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr"))
        .expect("maps/Town05.xodr");
    let t05_lanes: Vec<LaneIdx> = town05.pois.iter().map(|p| p.lane).collect();
    let t05_solver = Solver::new(&town05.graph);
    let t05: Vec<f64> = t05_lanes
        .iter()
        .flat_map(|&a| t05_lanes.iter().map(move |&b| (a, b)))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| {
            let t = Instant::now();
            t05_solver.solve(a, b, &none, objective).expect("a plan");
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    println!(
        "| the same on Town05, {} POI-to-POI legs (the first grounds its path program) | p50 {:.1} ms, p99 {:.1} ms, total {:.2} s |",
        t05.len(),
        percentile(&mut t05.clone(), 0.5),
        percentile(&mut t05.clone(), 0.99),
        t05.iter().sum::<f64>() / 1e3
    );
    // Enumerate-and-score on the short legs (enumeration grows exponentially with the horizon).
    let (mut enum_ms, mut opt_ms, mut same, mut tried) = (0.0, 0.0, 0, 0);
    for &(a, b) in &pairs {
        let t = Instant::now();
        let best = solver.solve(a, b, &none, objective).unwrap();
        let opt = t.elapsed().as_secs_f64() * 1e3;
        if best.len() > 5 {
            continue;
        }
        let t = Instant::now();
        let all = solver.enumerate(a, b, best.len() as u32 + 1).unwrap();
        let score = |p: &[glad::planner::Step]| {
            let c = solver.cost(p, &none);
            c.distance + 25.0 * c.turns as f64
        };
        let min = all.iter().map(|p| score(p)).fold(f64::INFINITY, f64::min);
        enum_ms += t.elapsed().as_secs_f64() * 1e3;
        opt_ms += opt;
        tried += 1;
        if (min - score(&best)).abs() < 1e-6 {
            same += 1;
        }
    }
    println!(
        "| enumerate-and-score vs `#minimize`, {tried} short legs (≤ 4 behaviors, horizon +1) | {:.1} ms vs {:.1} ms per leg; same optimum on {same}/{tried} |",
        enum_ms / tried.max(1) as f64,
        opt_ms / tried.max(1) as f64
    );
    // Warm replanning at a merge, as the abstract simulation does it.
    let planner = Planner::new(&map);
    let merges: Vec<(LaneIdx, LaneIdx, LaneIdx)> = map
        .merge_roads
        .iter()
        .flat_map(|r| r.lanes.windows(2).map(|w| (w[1], w[0])))
        .flat_map(|(from, to)| lanes.iter().map(move |&g| (from, to, g)))
        .take(60)
        .collect();
    for &(from, to, goal) in &merges {
        let _ = planner.replan_at_merge(from, to, goal, 0.9, objective);
    }
    let mut warm = Vec::new();
    for k in 0..2000 {
        let (from, to, goal) = merges[k % merges.len()];
        let mu = (k % 101) as f64 / 100.0;
        let t = Instant::now();
        let _ = planner.replan_at_merge(from, to, goal, mu, objective);
        warm.push(t.elapsed().as_secs_f64() * 1e6);
    }
    println!(
        "| replanning at a merge, warm cache (2000 estimates over {} merge/goal pairs) | p50 {:.1} µs, p99 {:.1} µs |",
        merges.len(),
        percentile(&mut warm.clone(), 0.5),
        percentile(&mut warm, 0.99)
    );
    // The exact search on the same cold legs, with the estimates of every other merge remembered.
    let merges: Vec<(LaneIdx, LaneIdx)> = map
        .merge_roads
        .iter()
        .flat_map(|r| {
            r.lanes
                .windows(2)
                .flat_map(|w| [(w[0], w[1]), (w[1], w[0])])
        })
        .collect();
    let memory: SafetyTable = merges
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(i, &m)| (m, [0.1, 0.7, 0.9, 0.3][i % 4]))
        .collect();
    let (mut c_ms, mut s_us) = (Vec::new(), Vec::new());
    for &(a, b) in &pairs {
        let t = Instant::now();
        let c = solver.solve(a, b, &memory, objective).unwrap();
        c_ms.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let x = solver
            .search_constrained(a, b, &memory, objective, None)
            .unwrap();
        s_us.push(t.elapsed().as_secs_f64() * 1e6);
        assert_eq!(
            solver.asp_value(&c, &memory, objective),
            solver.asp_value(&x, &memory, objective)
        );
    }
    println!(
        "| one leg with {} remembered estimates, cold: clingo vs exact search (same optimum on {}/{}) | p50 {:.1} ms vs {:.0} µs, p99 {:.1} ms vs {:.0} µs |",
        memory.len(),
        pairs.len(),
        pairs.len(),
        percentile(&mut c_ms.clone(), 0.5),
        percentile(&mut s_us.clone(), 0.5),
        percentile(&mut c_ms, 0.99),
        percentile(&mut s_us, 0.99)
    );
    // Replanning the rest of the service with a growing memory, from merge lanes, cold caches.
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    for leg_solver in [LegSolver::Search, LegSolver::Clingo] {
        let planner = Planner::with_risk_price(&map, 20).with_leg_solver(leg_solver);
        let mut times = Vec::new();
        let mut mem = SafetyTable::new();
        for (k, &(from, to)) in merges
            .iter()
            .take(if leg_solver == LegSolver::Clingo {
                12
            } else {
                60
            })
            .enumerate()
        {
            mem.insert((from, to), [0.95, 0.2, 0.85, 0.6][k % 4]);
            let t = Instant::now();
            let _ =
                planner.replan_service(&req, Method::Glad, from, &[], &mem, &UnseenPrices::free());
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "| replanning the rest of the paper's service (24 service plans) with 1–{} remembered estimates, {:?} | p50 {:.2} ms, p99 {:.2} ms |",
            times.len(),
            leg_solver,
            percentile(&mut times.clone(), 0.5),
            percentile(&mut times, 0.99)
        );
    }
}
