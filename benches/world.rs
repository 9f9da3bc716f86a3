//! World and trial throughput: merge trials per second with 10 and 20 other vehicles on the built-in
//! town (one and two threads), and world ticks per second with 120 vehicles driving on CARLA's Town05.
//! Prints a Markdown table for BENCHMARKS.md.
//!
//! Run: `cargo bench --bench world` (Town05 from `maps/Town05.xodr`).

use std::time::Instant;

use glad::map::Map;
use glad::trial::{batch, TrialConfig};
use glad::world::{World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn trials_per_s(map: &Map, vehicles: usize, threads: usize, count: usize) -> f64 {
    let mut cfg = TrialConfig::default();
    cfg.trial.vehicles_min = vehicles;
    cfg.trial.vehicles_max = vehicles;
    let start = Instant::now();
    let out = batch::run_trials(map, &cfg, 7, count, threads, &|_| {}).expect("trials");
    assert_eq!(out.len(), count);
    count as f64 / start.elapsed().as_secs_f64()
}

fn main() {
    let town = Map::builtin();
    println!("| measurement | threads | result |");
    println!("|---|---|---|");
    for vehicles in [10, 20] {
        for threads in [1, 2] {
            let r = trials_per_s(&town, vehicles, threads, 400);
            println!("| merge trials/s, glad-town, {vehicles} other vehicles (11 s simulated each) | {threads} | {r:.1} |");
        }
    }
    let town05_path = concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr");
    let town05 = Map::load(town05_path).expect("maps/Town05.xodr");
    let cfg = WorldConfig::default();
    let mut world = World::new(&town05, cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let placed = world.spawn_random_traffic(120, (4.0, 8.0), 12.0, &mut rng);
    assert_eq!(placed, 120);
    for _ in 0..50 {
        world.step_tick(); // warm up: let traffic settle
    }
    let ticks = 1000;
    let start = Instant::now();
    for _ in 0..ticks {
        world.step_tick();
    }
    let secs = start.elapsed().as_secs_f64();
    let active = world.vehicles().iter().filter(|v| v.active).count();
    println!(
        "| world ticks/s, Town05, 120 vehicles spawned ({active} still on the map), {} substeps a tick | 1 | {:.0} ({:.0} rapier steps/s, {:.0}× real time) |",
        cfg.substeps,
        ticks as f64 / secs,
        ticks as f64 * cfg.substeps as f64 / secs,
        ticks as f64 * cfg.tick_s as f64 / secs
    );
}
