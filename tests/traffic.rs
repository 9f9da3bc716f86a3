//! Traffic at signal-free junctions: a car about to enter lets a crossing car already in the
//! junction pass, then goes; two cars arriving together take turns; the built-in town does not
//! lock up with the full simulation's 120 vehicles (the gridlock of earlier versions: converging
//! cars that each waited for the other), and neither town's traffic ever touches.

use glad::map::{LaneIdx, Map};
use glad::world::{ContactLog, SpawnSpec, World, WorldConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn spec(lane: LaneIdx, s: f32, speed: f32, seed: u64) -> SpawnSpec {
    SpawnSpec::idm_car(lane, s, speed, speed, false, seed)
}

#[test]
fn a_car_lets_a_crossing_car_in_the_junction_pass_first() {
    let map = Map::builtin();
    let lanes = &map.graph.lanes;
    // A crossing (not two lanes converging on one exit) whose zone lies well inside both lanes.
    let (mine, c) = lanes
        .iter()
        .filter(|l| l.junction.is_some() && l.predecessors.len() == 1)
        .flat_map(|l| map.conflicts[l.id.index()].iter().map(move |c| (l.id, *c)))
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

/// Two cars reaching a junction together on paths that meet (a crossing, and two lanes converging
/// on one exit): one waits for the other, they never touch, and both get through.
#[test]
fn two_cars_converging_on_a_junction_never_overlap() {
    let map = Map::builtin();
    let lanes = &map.graph.lanes;
    let single_entry = |l: LaneIdx| lanes[l].predecessors.len() == 1;
    let merge = |a: LaneIdx, b: LaneIdx| {
        lanes[a]
            .successors
            .iter()
            .any(|s| lanes[b].successors.contains(s))
    };
    let pairs: Vec<(LaneIdx, LaneIdx)> = [false, true]
        .into_iter()
        .map(|want_merge| {
            lanes
                .iter()
                .filter(|l| l.junction.is_some() && single_entry(l.id))
                .flat_map(|l| {
                    map.conflicts[l.id.index()]
                        .iter()
                        .map(move |c| (l.id, c.other))
                })
                .find(|&(a, b)| {
                    single_entry(b)
                        && merge(a, b) == want_merge
                        && lanes[a].predecessors[0] != lanes[b].predecessors[0]
                })
                .expect("a crossing and a merge in glad-town")
        })
        .collect();
    for (mine, theirs) in pairs {
        let mut world = World::new(&map, WorldConfig::default());
        let mut cars = Vec::new();
        for (k, lane) in [mine, theirs].into_iter().enumerate() {
            let approach = lanes[lane].predecessors[0];
            // Both fronts 12 m before the line at 6 m/s: they would arrive together.
            let id = world.spawn(spec(approach, lanes[approach].length - 14.3, 6.0, k as u64));
            let mut route = vec![lane];
            route.extend(lanes[lane].successors.first());
            world.set_route(id, route);
            cars.push(id);
        }
        let (a, b) = (cars[0], cars[1]);
        let mut through = [false; 2];
        for tick in 0..400 {
            world.step_tick();
            let gap = world.body_gap(a, b);
            assert!(
                gap > 0.0,
                "{} and {} touched at tick {tick}",
                lanes[mine].name(),
                lanes[theirs].name()
            );
            for (k, &id) in cars.iter().enumerate() {
                let v = world.vehicle(id);
                through[k] |= lanes[v.lane].junction.is_none()
                    && lanes[[mine, theirs][k]].successors.contains(&v.lane);
            }
        }
        assert_eq!(
            through,
            [true, true],
            "both cars through {} / {}",
            lanes[mine].name(),
            lanes[theirs].name()
        );
    }
}

/// 120 vehicles on Town05 for 400 s: no two bodies ever touch, and traffic keeps moving.
#[test]
fn town05_traffic_is_collision_free_for_400_s() {
    let map = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr")).unwrap();
    let mut world = World::new(&map, WorldConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    world.spawn_random_traffic(120, (5.0, 8.3), 10.0, &mut rng);
    let (mut log, mut contacts) = (ContactLog::new(), Vec::new());
    for tick in 1..=4000 {
        world.step_tick();
        contacts.extend(log.started(&world).into_iter().map(|p| (tick, p)));
    }
    assert!(contacts.is_empty(), "contacts (tick, pair): {contacts:?}");
    let vs = world.vehicles();
    let (on, standing) = vs.iter().filter(|v| v.active).fold((0, 0), |(on, st), v| {
        (on + 1, st + usize::from(v.state.speed < 0.5))
    });
    assert!(
        (standing as f32) < 0.3 * on as f32,
        "{standing} of {on} standing at 400 s"
    );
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
    // Earlier versions had every vehicle standing by 540 s and most by 300 s, and before the
    // junction order and the swept lane-change check about 20 contacts a 100 s.
    let mut standing_share = Vec::new();
    let (mut log, mut contacts) = (ContactLog::new(), Vec::new());
    for tick in 1..=4000 {
        world.step_tick();
        contacts.extend(log.started(&world).into_iter().map(|p| (tick, p)));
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
        standing_share.iter().all(|&s| s < 0.35),
        "standing shares every 50 s: {standing_share:?}"
    );
    assert!(contacts.is_empty(), "contacts (tick, pair): {contacts:?}");
}
