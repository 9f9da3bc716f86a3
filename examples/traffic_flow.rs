//! Traffic health on a map: spawns N IDM/MOBIL vehicles and reports, every 30 simulated seconds,
//! how many are still on the map, how many stand still (speed < 0.5 m/s) — in a junction, at a
//! junction entrance (within 15 m of a lane's end with a junction ahead) or elsewhere — their mean
//! speed and the pairs of bodies that came into contact since the last report (in a junction or
//! not). A gridlocked town shows a growing standing share; at the end, the waiting cycles (each
//! standing vehicle's leader, followed round) that lock it.
//!
//! Run: `cargo run --release --example traffic_flow -- [VEHICLES] [SECONDS] [SEED] [MAP.xodr]`
//! (defaults 120, 600, 1, the built-in glad-town).

use glad::map::Map;
use glad::world::{ContactLog, VehicleId, World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let vehicles: usize = args.first().map_or(120, |a| a.parse().expect("VEHICLES"));
    let seconds: f64 = args.get(1).map_or(600.0, |a| a.parse().expect("SECONDS"));
    let seed: u64 = args.get(2).map_or(1, |a| a.parse().expect("SEED"));
    let map = match args.get(3) {
        Some(p) => Map::load(std::path::Path::new(p)).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        }),
        None => Map::builtin(),
    };
    let mut world = World::new(&map, WorldConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let placed = world.spawn_random_traffic(vehicles, (5.0, 8.3), 10.0, &mut rng);
    let road_m: f32 = map
        .graph
        .lanes
        .iter()
        .filter(|l| l.junction.is_none())
        .map(|l| l.length)
        .sum();
    println!(
        "{placed} vehicles on {} ({:.1} lane-km outside junctions, {:.0} m of lane a vehicle)",
        map.name,
        road_m / 1000.0,
        road_m / placed.max(1) as f32
    );
    println!("| t (s) | on map | standing | in junction | at entrance | elsewhere | mean speed (m/s) | new contacts in junctions | elsewhere |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let lanes = &map.graph.lanes;
    let (mut log, mut contacts_junction, mut contacts_road) = (ContactLog::new(), 0usize, 0usize);
    let ticks_per_report = (30.0 / world.config().tick_s as f64).round() as usize;
    let mut tick = 0usize;
    while world.time() < seconds - 1e-6 {
        world.step_tick();
        tick += 1;
        // Pairs of bodies that started touching; a pair counts once per contact.
        for (a, b) in log.started(&world) {
            let (a, b) = (world.vehicle(a), world.vehicle(b));
            if lanes[a.lane].junction.is_some() || lanes[b.lane].junction.is_some() {
                contacts_junction += 1;
            } else {
                contacts_road += 1;
            }
        }
        if !tick.is_multiple_of(ticks_per_report) {
            continue;
        }
        let (mut on, mut standing, mut in_j, mut at_entry, mut speed) = (0, 0, 0, 0, 0.0f32);
        for v in world.vehicles().iter().filter(|v| v.active) {
            on += 1;
            speed += v.state.speed;
            if v.state.speed >= 0.5 {
                continue;
            }
            standing += 1;
            if lanes[v.lane].junction.is_some() {
                in_j += 1;
            } else if lanes[v.lane].length - v.s < 15.0
                && v.route
                    .first()
                    .is_some_and(|&n| lanes[n].junction.is_some())
            {
                at_entry += 1;
            }
        }
        println!(
            "| {:.0} | {on} | {standing} | {in_j} | {at_entry} | {} | {:.2} | {contacts_junction} | {contacts_road} |",
            world.time(),
            standing - in_j - at_entry,
            speed / on.max(1) as f32
        );
        (contacts_junction, contacts_road) = (0, 0);
    }
    // Who waits for whom at the end: standing vehicles whose leader stands too, and waiting cycles.
    let waits: Vec<Option<VehicleId>> = (0..world.vehicles().len())
        .map(VehicleId::new)
        .map(|id| {
            let v = world.vehicle(id);
            if !v.active || v.state.speed >= 0.5 {
                return None;
            }
            world.leader_with_id(id).map(|(o, _)| o)
        })
        .collect();
    let mut cycles = 0;
    let mut seen = vec![false; waits.len()];
    for start in 0..waits.len() {
        let mut path = Vec::new();
        let mut at = VehicleId::new(start);
        while let Some(next) = waits[at.index()] {
            if seen[at.index()] {
                break;
            }
            seen[at.index()] = true;
            path.push(at);
            at = next;
            if let Some(k) = path.iter().position(|&p| p == at) {
                cycles += 1;
                let cycle: Vec<String> = path[k..]
                    .iter()
                    .map(|&id| {
                        let v = world.vehicle(id);
                        let l = &lanes[v.lane];
                        let gap = world
                            .leader_with_id(id)
                            .map_or(f32::NAN, |(_, l)| l.distance);
                        format!(
                            "{id}@{}{} (s {:.1}/{:.1}, in since {}, leader at {gap:.1} m)",
                            v.lane,
                            if l.junction.is_some() { "(J)" } else { "" },
                            v.s,
                            l.length,
                            v.in_junction_since
                                .map_or("-".into(), |t| format!("{t:.1}"))
                        )
                    })
                    .collect();
                println!("waiting cycle of {}: {}", cycle.len(), cycle.join(" -> "));
                break;
            }
        }
    }
    let no_leader = (0..waits.len())
        .filter(|&id| {
            let v = world.vehicle(VehicleId::new(id));
            v.active && v.state.speed < 0.5 && waits[id].is_none()
        })
        .count();
    println!("{cycles} waiting cycles; {no_leader} standing vehicles without a leader");
    if std::env::var_os("GLAD_TRAFFIC_CHAINS").is_some() {
        for start in (0..waits.len()).filter(|&i| waits[i].is_some()).take(8) {
            let mut at = VehicleId::new(start);
            let mut chain = Vec::new();
            for _ in 0..6 {
                let v = world.vehicle(at);
                let l = &lanes[v.lane];
                chain.push(format!(
                    "{at}@{}{} s{:.1}/{:.1} v{:.1} in{:?}",
                    v.lane,
                    if l.junction.is_some() { "J" } else { "" },
                    v.s,
                    l.length,
                    v.state.speed,
                    v.in_junction_since.map(|t| t.round())
                ));
                match world.leader_with_id(at) {
                    Some((o, lead)) => {
                        chain.push(format!("-({:.1}m)->", lead.distance));
                        at = o;
                    }
                    None => break,
                }
            }
            println!("{}", chain.join(" "));
        }
    }
}
