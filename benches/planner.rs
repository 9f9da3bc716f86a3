//! Behavior-layer latency: clingo solves of single legs with `#minimize` (cold, no cache) as p50/p99,
//! the same optima by enumerating every plan and scoring it in Rust (the authors' way), and warm
//! replanning at a merge (cached). Prints a Markdown table for BENCHMARKS.md.
//!
//! Run: `cargo bench --bench planner`.

use std::time::Instant;

use glad::map::Map;
use glad::planner::{Objective, Planner, SafetyTable, Solver};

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
    let lanes: Vec<usize> = map.pois.iter().map(|p| p.lane).collect();
    let pairs: Vec<(usize, usize)> = lanes
        .iter()
        .flat_map(|&a| lanes.iter().map(move |&b| (a, b)))
        .filter(|(a, b)| a != b)
        .collect();
    let solver = Solver::new(&map.graph);
    let mut cold = Vec::new();
    for &(a, b) in &pairs {
        let t = Instant::now();
        solver.solve(a, b, &none, objective).expect("a plan");
        cold.push(t.elapsed().as_secs_f64() * 1e3);
    }
    println!("| measurement | result |");
    println!("|---|---|");
    println!(
        "| clingo `#minimize`, one leg, cold ({} POI-to-POI legs) | p50 {:.1} ms, p99 {:.1} ms |",
        pairs.len(),
        percentile(&mut cold.clone(), 0.5),
        percentile(&mut cold, 0.99)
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
    let merges: Vec<(usize, usize, usize)> = map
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
}
