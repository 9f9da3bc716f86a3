//! World speed and a fingerprint of where it ends: N IDM/MOBIL vehicles on a map (Town05 by
//! default), 50 warm-up ticks, then TICKS timed ticks on one thread; prints ticks/s, µs a
//! vehicle-tick and a checksum of the final positions, so two builds can be compared for speed and
//! for giving the same trajectories (BENCHMARKS.md, "The world at scale").
//!
//! Run: `cargo run --release --example traffic_speed -- [VEHICLES] [TICKS] [MAP.xodr]`
//! (defaults 120, 1000, maps/Town05.xodr).

use glad::map::Map;
use glad::world::{World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let vehicles: usize = args.first().map_or(120, |a| a.parse().expect("VEHICLES"));
    let ticks: usize = args.get(1).map_or(1000, |a| a.parse().expect("TICKS"));
    let path = args.get(2).map_or("maps/Town05.xodr", String::as_str);
    let map = Map::load(std::path::Path::new(path)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let mut world = World::new(&map, WorldConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    world.spawn_random_traffic(vehicles, (5.0, 8.3), 10.0, &mut rng);
    for _ in 0..50 {
        world.step_tick();
    }
    let start = std::time::Instant::now();
    for _ in 0..ticks {
        world.step_tick();
    }
    let secs = start.elapsed().as_secs_f64();
    let checksum: f64 = world
        .vehicles()
        .iter()
        .map(|v| 1.3 * v.state.x as f64 + v.state.y as f64)
        .sum();
    println!(
        "{vehicles} vehicles on {}: {:.0} ticks/s ({:.1} µs a vehicle-tick), final-state checksum {checksum:.6}",
        map.name,
        ticks as f64 / secs,
        secs * 1e6 / (ticks * vehicles) as f64
    );
}
