//! Traffic at signal-free junctions: a car about to enter lets a crossing car already in the
//! junction pass, then goes; and the built-in town does not lock up with the full simulation's 120
//! vehicles (the gridlock of earlier versions: converging cars that each waited for the other).

use glad::map::{LaneIdx, Map};
use glad::world::{Driver, SpawnSpec, World, WorldConfig, CAR_MODELS};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn spec(lane: LaneIdx, s: f32, speed: f32, seed: u64) -> SpawnSpec {
    SpawnSpec {
        model: CAR_MODELS[0],
        colour: [200, 200, 200],
        lane,
        s,
        t: 0.0,
        speed,
        driver: Driver::Idm {
            desired_speed: speed,
            mobil: false,
        },
        seed,
        report_contacts: true,
        leaves_at_dead_end: false,
    }
}

#[test]
fn a_car_lets_a_crossing_car_in_the_junction_pass_first() {
    let map = Map::builtin();
    let lanes = &map.graph.lanes;
    // A crossing (not two lanes converging on one exit) whose zone lies well inside both lanes.
    let (mine, c) = lanes
        .iter()
        .filter(|l| l.junction.is_some() && l.predecessors.len() == 1)
        .flat_map(|l| map.conflicts[l.id].iter().map(move |c| (l.id, *c)))
        .find(|(l, c)| {
            let other = &lanes[c.other];
            !lanes[*l]
                .successors
                .iter()
                .any(|s| other.successors.contains(s))
                && c.enter_s > 6.0
                && other.predecessors.len() == 1
        })
        .expect("a crossing in glad-town");
    let theirs = c.other;
    let approach = lanes[mine].predecessors[0];
    let mut world = World::new(&map, WorldConfig::default());
    // The crossing car is already in its junction lane, about to reach the zone.
    let crossing = world.spawn(spec(theirs, 1.0, 6.0, 1));
    world.set_route(crossing, lanes[theirs].successors.clone());
    // Ours is 14 m before the junction at the same speed: it could get there first.
    let car = world.spawn(spec(approach, lanes[approach].length - 14.0, 6.0, 2));
    world.set_route(car, vec![mine]);
    // Where the zone ends on the crossing car's lane.
    let zone_exit = c.other_exit_s;
    let mut entered_at = None;
    for tick in 0..300 {
        let contacts = world.step_tick();
        assert!(
            !contacts.contains(&(crossing.min(car), crossing.max(car))),
            "the cars touched at tick {tick}"
        );
        let (o, v) = (world.vehicle(crossing), world.vehicle(car));
        if v.lane == mine && entered_at.is_none() {
            entered_at = Some(tick);
            // By then the crossing car is through the zone.
            assert!(
                o.lane != theirs || o.s > zone_exit,
                "entered while the crossing car was at s = {} (zone up to {zone_exit})",
                o.s
            );
        }
    }
    let entered = entered_at.expect("our car never entered the junction");
    // Unhindered it would have entered after about 14 m / 6 m/s ≈ 2 s; it waited.
    assert!(entered > 25, "entered at tick {entered}, without waiting");
}

#[test]
fn the_town_keeps_moving_with_120_vehicles() {
    let map = Map::builtin();
    let mut world = World::new(&map, WorldConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    assert_eq!(
        world.spawn_random_traffic(120, (5.0, 8.3), 10.0, &mut rng),
        120
    );
    // Earlier versions had every vehicle standing by 540 s and most by 300 s.
    let mut standing_share = Vec::new();
    for tick in 1..=4000 {
        world.step_tick();
        if tick % 500 == 0 {
            let vs = world.vehicles();
            let standing = vs
                .iter()
                .filter(|v| v.active && v.state.speed < 0.5)
                .count();
            standing_share.push(standing as f32 / vs.len() as f32);
        }
    }
    assert!(
        standing_share.iter().all(|&s| s < 0.2),
        "standing shares every 50 s: {standing_share:?}"
    );
}
