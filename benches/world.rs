//! World and trial throughput: merge trials per second with 10 and 20 other vehicles on the built-in
//! town (one and two threads). Prints Markdown tables for BENCHMARKS.md.
//!
//! Then, on CARLA's Town05 and on glad-town, the world's cost per tick against the vehicle count
//! (10 to 240), and SUMO and highway-env side by side when `scripts/setup.sh --traffic-peers`
//! installed them (`benches/traffic_peer.py`, on the same `.xodr` converted by netconvert).
//!
//! Run: `cargo bench --bench world` (the maps from `maps/`). With `GLAD_BENCH_TOY` set, every
//! measure runs at toy size (a few trials and ticks, up to 20 vehicles): what CI runs, so that the
//! bench keeps working; its figures then mean nothing.

use std::time::Instant;

use glad::map::Map;
use glad::trial::{batch, TrialConfig};
use glad::world::{ContactLog, World, WorldConfig};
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

/// How much each measure runs: the bench's sizes, or toy ones (`GLAD_BENCH_TOY`).
#[derive(Clone, Copy)]
struct Sizes {
    /// Trials a throughput measure runs.
    trials: usize,
    /// World ticks before the timed ones, and timed.
    warm_up_ticks: usize,
    timed_ticks: usize,
    /// At most this many vehicles in a world.
    max_vehicles: usize,
}

impl Sizes {
    fn from_env() -> Self {
        if std::env::var_os("GLAD_BENCH_TOY").is_some() {
            Self {
                trials: 8,
                warm_up_ticks: 5,
                timed_ticks: 20,
                max_vehicles: 20,
            }
        } else {
            Self {
                trials: 400,
                warm_up_ticks: 50,
                timed_ticks: 1000,
                max_vehicles: usize::MAX,
            }
        }
    }
}

fn main() {
    let sizes = Sizes::from_env();
    let town = Map::builtin();
    println!("| measurement | threads | result |");
    println!("|---|---|---|");
    for vehicles in [10, 20] {
        for threads in [1, 2] {
            let r = trials_per_s(&town, vehicles, threads, sizes.trials);
            println!("| merge trials/s, glad-town, {vehicles} other vehicles (11 s simulated each) | {threads} | {r:.1} |");
        }
    }
    let town05_path = concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr");
    let town05 = Map::load(town05_path).expect("maps/Town05.xodr");
    let glad_town_path = concat!(env!("CARGO_MANIFEST_DIR"), "/maps/glad-town.xodr");
    // glad-town holds 120 cars at the spawn spacing (the full simulation's density), not 240.
    for (map, path, counts) in [
        (&town05, town05_path, &[10, 20, 30, 60, 120, 240][..]),
        (&town, glad_town_path, &[10, 20, 30, 60, 120][..]),
    ] {
        let counts: Vec<usize> = counts
            .iter()
            .copied()
            .filter(|&n| n <= sizes.max_vehicles)
            .collect();
        world_and_peers(map, path, &counts, sizes);
    }
}

/// The world's cost per tick on `map` at each vehicle count of `counts`, then the peers side by
/// side on the same map (`path`, the file SUMO converts) at the counts both run.
fn world_and_peers(map: &Map, path: &str, counts: &[usize], sizes: Sizes) {
    let cfg = WorldConfig::default();
    println!();
    println!("World ticks on {} ({} substeps a tick, {} s a tick), one thread, {} warm-up ticks then {} timed:", map.name, cfg.substeps, cfg.tick_s, sizes.warm_up_ticks, sizes.timed_ticks);
    println!();
    println!("| vehicles spawned | on the map at the end | ticks/s | µs a tick | µs a vehicle-tick | vehicle updates/s | × real time |");
    println!("|---|---|---|---|---|---|---|");
    let mut ours = Vec::new();
    for &vehicles in counts {
        let m = measure_world(map, cfg, vehicles, sizes);
        println!(
            "| {vehicles} | {} | {:.0} | {:.1} | {:.2} | {:.0} | {:.0} |",
            m.on_map_at_end,
            m.ticks_per_s,
            1e6 / m.ticks_per_s,
            1e6 / m.updates_per_s,
            m.updates_per_s,
            m.ticks_per_s * cfg.tick_s as f64
        );
        ours.push((vehicles, m));
    }
    peers(path, map, cfg, &ours, sizes);
}

/// One timed run of the world.
struct WorldRun {
    ticks_per_s: f64,
    /// Active vehicles summed over the timed ticks, per second.
    updates_per_s: f64,
    on_map_at_end: usize,
}

/// `vehicles` IDM/MOBIL vehicles on `map` (seed 5): warm-up, then timed ticks.
fn measure_world(map: &Map, cfg: WorldConfig, vehicles: usize, sizes: Sizes) -> WorldRun {
    let mut world = World::new(map, cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let placed = world.spawn_random_traffic(vehicles, (4.0, 8.0), 12.0, &mut rng);
    assert_eq!(
        placed, vehicles,
        "{} should fit {vehicles} vehicles",
        map.name
    );
    for _ in 0..sizes.warm_up_ticks {
        world.step_tick();
    }
    let mut updates = 0usize;
    let start = Instant::now();
    for _ in 0..sizes.timed_ticks {
        updates += world.vehicles().iter().filter(|v| v.active).count();
        world.step_tick();
    }
    let secs = start.elapsed().as_secs_f64();
    WorldRun {
        ticks_per_s: sizes.timed_ticks as f64 / secs,
        updates_per_s: updates as f64 / secs,
        on_map_at_end: world.vehicles().iter().filter(|v| v.active).count(),
    }
}

/// Traffic–traffic contacts over the timed span of [`measure_world`]'s run (untimed here): pairs
/// of bodies that start touching, each counted once per contact.
fn contacts(map: &Map, cfg: WorldConfig, vehicles: usize, sizes: Sizes) -> usize {
    let mut world = World::new(map, cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    world.spawn_random_traffic(vehicles, (4.0, 8.0), 12.0, &mut rng);
    let (mut log, mut started) = (ContactLog::new(), 0);
    for tick in 0..sizes.warm_up_ticks + sizes.timed_ticks {
        world.step_tick();
        let new = log.started(&world).len();
        if tick >= sizes.warm_up_ticks {
            started += new;
        }
    }
    started
}

/// SUMO (and highway-env) through `benches/traffic_peer.py` in the project's venv, side by side
/// with our runs at the vehicle counts both measured; skipped with a note when the peers are not
/// installed (`scripts/setup.sh --traffic-peers`).
fn peers(xodr: &str, map: &Map, cfg: WorldConfig, ours: &[(usize, WorldRun)], sizes: Sizes) {
    let python = std::env::var("GLAD_PYTHON")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/.venv/bin/python").into());
    let counts: Vec<usize> = [20usize, 60, 120, 240]
        .into_iter()
        .filter(|n| ours.iter().any(|(v, _)| v == n))
        .collect();
    let seconds = sizes.timed_ticks as f64 * cfg.tick_s as f64;
    let out = std::process::Command::new(&python)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/benches/traffic_peer.py"
        ))
        .args([
            "--map",
            xodr,
            "--seconds",
            &seconds.to_string(),
            "--vehicles",
        ])
        .args(counts.iter().map(|c| c.to_string()))
        .output();
    let peer: serde_json::Value = match out {
        Ok(o) if o.status.success() => serde_json::from_slice(&o.stdout).expect("peer JSON"),
        Ok(o) => {
            println!(
                "\n(peers failed: {})",
                String::from_utf8_lossy(&o.stderr).trim()
            );
            return;
        }
        Err(e) => {
            println!("\n(no peers: {python}: {e}; scripts/setup.sh --traffic-peers)");
            return;
        }
    };
    println!();
    println!("Side by side on {}, {seconds} simulated s at 0.1 s steps after a warm-up, one thread each (SUMO keeps the count by replacing arrived vehicles with new random routes; ours drive random turns until a dead end; both count the vehicles on the map; highway-env's straight 4-lane highway):", map.name);
    println!();
    println!("| vehicles | glad updates/s | glad × real time | glad contacts | SUMO updates/s | SUMO × real time | SUMO collisions / teleports | glad ÷ SUMO | highway-env updates/s | glad ÷ highway-env |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let row = |side: &serde_json::Value, n: usize| -> Option<serde_json::Value> {
        side.as_array()?
            .iter()
            .find(|r| r["vehicles"] == n)
            .cloned()
    };
    for n in counts {
        let Some((_, m)) = ours.iter().find(|(v, _)| *v == n) else {
            continue;
        };
        let touches = contacts(map, cfg, n, sizes);
        let cell =
            |r: &Option<serde_json::Value>, key: &str| r.as_ref().and_then(|r| r[key].as_f64());
        let (sumo, hw) = (row(&peer["sumo"], n), row(&peer["highway_env"], n));
        let fmt = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.0}"));
        let ratio = |x: Option<f64>| {
            x.map_or("–".to_string(), |x| {
                format!("{:.2}×", m.updates_per_s / x)
            })
        };
        println!(
            "| {n} | {:.0} | {:.0} | {touches} | {} | {} | {} / {} | {} | {} | {} |",
            m.updates_per_s,
            m.ticks_per_s * cfg.tick_s as f64,
            fmt(cell(&sumo, "vehicle_updates_per_s")),
            fmt(cell(&sumo, "real_time_factor")),
            fmt(cell(&sumo, "collisions")),
            fmt(cell(&sumo, "teleports")),
            ratio(cell(&sumo, "vehicle_updates_per_s")),
            fmt(cell(&hw, "vehicle_updates_per_s")),
            ratio(cell(&hw, "vehicle_updates_per_s")),
        );
    }
    for (name, side) in [
        ("SUMO", &peer["sumo"]),
        ("highway-env", &peer["highway_env"]),
    ] {
        if let Some(why) = side.as_str() {
            println!("\n{name}: {why}");
        }
    }
}
