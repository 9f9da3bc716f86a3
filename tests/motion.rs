//! The motion layer: A* junction paths against an exhaustive search, trajectories of behavior plans,
//! and the ego driving them in the world with CARLA's PID gains (on the lanes, into the goal lane,
//! braking for a stopped car).

use glad::map::facts::{links, Link};
use glad::map::{LaneIdx, Map};
use glad::planner::motion::{drive, junction_path, plan_motion, MotionError};
use glad::planner::{Behavior, Objective, Planner, SafetyTable};
use glad::world::{Driver, SpawnSpec, World, WorldConfig, CAR_MODELS};

fn lane(map: &Map, road: &str, od: i32) -> LaneIdx {
    map.graph
        .find(road, od, None)
        .unwrap_or_else(|| panic!("lane {road}:{od}"))
}

fn car(lane: LaneIdx, s: f32, speed: f32, ego: bool) -> SpawnSpec {
    SpawnSpec {
        model: CAR_MODELS[2],
        colour: [200, 200, 200],
        lane,
        s,
        t: 0.0,
        speed,
        driver: Driver::Scripted,
        seed: 3,
        report_contacts: ego,
        leaves_at_dead_end: !ego,
    }
}

/// Shortest junction-lane path by exhaustive depth-first search (at most 5 lanes).
fn exhaustive(map: &Map, from: LaneIdx, to: LaneIdx) -> Option<f32> {
    fn go(map: &Map, at: LaneIdx, to: LaneIdx, len: f32, depth: usize, best: &mut Option<f32>) {
        for &s in &map.graph.lanes[at].successors {
            let l = len + map.graph.lanes[s].length;
            if s == to {
                *best = Some(best.map_or(l, |b: f32| b.min(l)));
            } else if map.graph.lanes[s].junction.is_some() && depth < 5 {
                go(map, s, to, l, depth + 1, best);
            }
        }
    }
    let mut best = None;
    go(map, from, to, 0.0, 0, &mut best);
    best
}

#[test]
fn a_star_finds_the_shortest_junction_path_of_every_turn_and_straight() {
    let map = Map::builtin();
    let mut checked = 0;
    for (a, b, link) in links(&map.graph) {
        if link == Link::Next {
            continue;
        }
        let (path, len) = junction_path(&map.graph, a, b).expect("a path for every link");
        let want = exhaustive(&map, a, b).expect("exhaustive path");
        assert!((len - want).abs() < 1e-3, "{a} → {b}: A* {len} vs {want}");
        assert_eq!(*path.last().unwrap(), b);
        let inner = &path[..path.len() - 1];
        assert!(!inner.is_empty());
        assert!(inner.iter().all(|&l| map.graph.lanes[l].junction.is_some()));
        checked += 1;
    }
    assert!(checked > 100, "{checked} links");
    // Lanes that no junction joins.
    let a = lane(&map, "1", -1);
    assert_eq!(junction_path(&map.graph, a, a), None);
}

#[test]
fn the_ego_drives_a_leg_with_a_merge_into_its_goal_lane() {
    let map = Map::builtin();
    let planner = Planner::new(&map);
    let (from, goal) = (lane(&map, "1", -2), lane(&map, "13", -1));
    let steps = planner
        .leg(
            from,
            goal,
            &SafetyTable::new(),
            Objective::Distance {
                risk_per_percent: 500,
            },
        )
        .unwrap();
    assert_eq!(steps[0].behavior, Behavior::MergeLeft);
    let plan = plan_motion(&map, from, 10.0, &steps).unwrap();
    assert_eq!(plan.behaviors.len(), steps.len());
    // The motion cost of each behavior adds up to the trajectory; turns cross junction lanes.
    let sum: f32 = plan.behaviors.iter().map(|b| b.length_m).sum();
    let first = plan.behaviors[0].start_m;
    assert!((sum + first - plan.length_m).abs() < 1e-2);
    let turn = plan
        .behaviors
        .iter()
        .find(|b| b.step.behavior == Behavior::TurnLeft)
        .unwrap();
    assert!(turn.lanes.len() >= 2);
    let mut world = World::new(&map, WorldConfig::default());
    let ego = world.spawn(car(from, 10.0, 0.0, true));
    let report = drive(&mut world, ego, &plan, 8.0, 120.0);
    assert!(report.reached, "{report:?}");
    assert_eq!(report.final_lane, goal);
    assert!(report.contacts.is_empty());
    // CARLA's controller aims at a point 3 m + 0.5 s ahead, so it cuts the tight junction turns by
    // up to about a metre (well inside the 3.5 m lane); merges and straights stay closer.
    assert!(
        report.max_cross_track_m < 1.2,
        "cross-track error {} m",
        report.max_cross_track_m
    );
    assert!(
        (report.driven_m - plan.length_m).abs() < 0.05 * plan.length_m + 5.0,
        "drove {} m of a {} m trajectory",
        report.driven_m,
        plan.length_m
    );
    // It stopped at the POI on the goal lane.
    let stop = world.vehicle(ego).s;
    let poi = map.pois.iter().find(|p| p.lane == goal).map(|p| p.s);
    if let Some(poi) = poi {
        assert!((stop - poi).abs() < 8.0, "stopped at {stop}, POI at {poi}");
    }
}

#[test]
fn the_ego_brakes_for_a_stopped_car() {
    let map = Map::builtin();
    let l = lane(&map, "1", -1);
    let next = map.graph.lanes[l].successors[0];
    let steps = vec![glad::planner::Step {
        behavior: Behavior::GoStraight,
        from: l,
        to: next,
    }];
    let plan = plan_motion(&map, l, 5.0, &steps).unwrap();
    let mut world = World::new(&map, WorldConfig::default());
    let ego = world.spawn(car(l, 5.0, 8.0, true));
    let blocker = world.spawn(car(l, 50.0, 0.0, false));
    let report = drive(&mut world, ego, &plan, 10.0, 20.0);
    assert!(report.contacts.is_empty(), "{report:?}");
    assert!(!report.reached);
    assert!(world.vehicle(ego).state.speed < 0.5);
    assert!(world.body_gap(ego, blocker) > 0.5);
}

#[test]
fn impossible_behaviors_are_refused() {
    let map = Map::builtin();
    let (a, far) = (lane(&map, "1", -1), lane(&map, "13", -1));
    let merge = glad::planner::Step {
        behavior: Behavior::MergeRight,
        from: a,
        to: far,
    };
    assert!(matches!(
        plan_motion(&map, a, 0.0, &[merge]),
        Err(MotionError::NotNeighbour { .. })
    ));
    let turn = glad::planner::Step {
        behavior: Behavior::TurnLeft,
        from: a,
        to: a,
    };
    assert!(matches!(
        plan_motion(&map, a, 0.0, &[turn]),
        Err(MotionError::NoPath { .. })
    ));
    // A merge at the very end of a lane has no room.
    let right = lane(&map, "1", -2);
    let len = map.graph.lanes[right].length;
    let merge = glad::planner::Step {
        behavior: Behavior::MergeLeft,
        from: right,
        to: a,
    };
    assert!(matches!(
        plan_motion(&map, right, len - 3.5, &[merge]),
        Err(MotionError::NoRoomToMerge { .. })
    ));
}

#[test]
fn a_fork_of_the_world_steps_as_the_world_does() {
    let map = Map::builtin();
    let mut world = World::new(&map, WorldConfig::default());
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(4);
    let ego = world.spawn(car(lane(&map, "1", -2), 20.0, 8.0, true));
    world.spawn_random_traffic(40, (5.0, 8.0), 10.0, &mut rng);
    for _ in 0..30 {
        world.step_tick();
    }
    let mut fork = world.fork();
    for _ in 0..50 {
        assert_eq!(world.step_tick(), fork.step_tick());
    }
    let pos =
        |w: &World| -> Vec<[f32; 2]> { w.vehicles().iter().map(|v| v.state.position()).collect() };
    assert_eq!(pos(&world), pos(&fork));
    assert_eq!(world.vehicle(ego).lane, fork.vehicle(ego).lane);
}

#[cfg(feature = "render")]
#[test]
fn the_oracle_sees_a_car_beside_and_an_empty_lane() {
    use glad::sim::full::{perceive, FullConfig, FullPerception};
    let map = Map::builtin();
    let (left, right) = (lane(&map, "1", -1), lane(&map, "1", -2));
    let step = glad::planner::Step {
        behavior: Behavior::MergeLeft,
        from: right,
        to: left,
    };
    let history = std::collections::VecDeque::new();
    let mu = |with_car: bool| {
        let mut world = World::new(&map, WorldConfig::default());
        let ego = world.spawn(car(right, 20.0, 8.0, true));
        if with_car {
            world.spawn(car(left, 20.0, 8.0, false));
        }
        perceive(
            &FullPerception::Oracle,
            &world,
            ego,
            step,
            &history,
            &FullConfig::default(),
        )
        .unwrap()
    };
    assert_eq!(mu(true), Some(0.0));
    assert_eq!(mu(false), Some(1.0));
}
