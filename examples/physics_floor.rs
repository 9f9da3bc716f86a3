//! The floor rapier sets under the world's speed: runs N IDM/MOBIL vehicles on a map (Town05 by
//! default) for TICKS ticks recording every body's pose, then replays those poses into a fresh
//! [`glad::world::physics::Physics`] with the same bodies, step length and substeps — rapier's
//! broad and narrow phase and contact events alone, without the traffic model. Prints both rates:
//! the world's ticks/s can never exceed rapier's, whatever the traffic model costs.
//!
//! Run: `cargo run --release --example physics_floor -- [VEHICLES] [TICKS] [MAP.xodr]`
//! (defaults 120, 1000, maps/Town05.xodr).

use glad::map::Map;
use glad::world::physics::Physics;
use glad::world::{World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Where a body parks while its vehicle is off the map (far from every road).
const PARKED: [f32; 2] = [-1.0e6, -1.0e6];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let vehicles: usize = args.first().map_or(120, |a| a.parse().expect("VEHICLES"));
    let ticks: usize = args.get(1).map_or(1000, |a| a.parse().expect("TICKS"));
    let path = args.get(2).map_or("maps/Town05.xodr", String::as_str);
    let map = Map::load(std::path::Path::new(path)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let config = WorldConfig::default();
    let mut world = World::new(&map, config);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    world.spawn_random_traffic(vehicles, (5.0, 8.3), 10.0, &mut rng);
    for _ in 0..50 {
        world.step_tick();
    }
    // The world, timed, recording each tick's poses (x, y, yaw per body; parked when inactive).
    let mut poses: Vec<Vec<[f32; 3]>> = Vec::with_capacity(ticks);
    let mut world_secs = 0.0;
    for _ in 0..ticks {
        let t = std::time::Instant::now();
        world.step_tick();
        world_secs += t.elapsed().as_secs_f64();
        poses.push(
            world
                .vehicles()
                .iter()
                .map(|v| {
                    if v.active {
                        [v.state.x, v.state.y, v.state.yaw]
                    } else {
                        [PARKED[0], PARKED[1], 0.0]
                    }
                })
                .collect(),
        );
    }
    // rapier alone on the same bodies and poses.
    let substeps = config.substeps.max(1);
    let mut physics = Physics::new(config.tick_s / substeps as f32);
    let bodies: Vec<_> = world
        .vehicles()
        .iter()
        .zip(&poses[0])
        .map(|(v, p)| {
            physics
                .add_vehicle(p[0], p[1], p[2], v.model.length, v.model.width, false)
                .0
        })
        .collect();
    let start = std::time::Instant::now();
    let mut started = 0;
    for tick in &poses {
        for _ in 0..substeps {
            for (b, p) in bodies.iter().zip(tick) {
                physics.set_next_pose(*b, p[0], p[1], p[2]);
            }
            started += physics.step().len();
        }
    }
    let rapier_secs = start.elapsed().as_secs_f64();
    let (world_rate, rapier_rate) = (ticks as f64 / world_secs, ticks as f64 / rapier_secs);
    println!(
        "{vehicles} vehicles on {}, {substeps} substeps a tick: the world {world_rate:.0} ticks/s; \
         rapier alone on the same poses {rapier_rate:.0} ticks/s ({:.0} steps/s, {:.1} % of a world \
         tick; {started} contact events)",
        map.name,
        rapier_rate * substeps as f64,
        100.0 * rapier_secs / world_secs
    );
}
