//! Hand-built two-car scenes on the built-in town's straight road 1 (eastbound lanes 1:-1 on the
//! left, 1:-2 on the right): collisions come from rapier contact events, gaps from rapier distance
//! queries, and the labels follow the paper's rule and the authors' code rule.

use glad::map::{LaneIdx, Map};
use glad::trial::monitor::MergeMonitor;
use glad::trial::{Labels, MergeRule};
use glad::world::{Driver, SpawnSpec, World, WorldConfig, CAR_MODELS};

const SEDAN: usize = 2; // 4.6 m × 1.8 m

fn spec(lane: LaneIdx, s: f32, t: f32, speed: f32, ego: bool) -> SpawnSpec {
    SpawnSpec {
        model: CAR_MODELS[SEDAN],
        colour: [200, 200, 200],
        lane,
        s,
        t,
        speed,
        driver: Driver::Scripted,
        seed: 7,
        report_contacts: ego,
        leaves_at_dead_end: !ego,
    }
}

/// Runs 10 s of a scene; the ego (spawned first) merges into `merge_into` at the start if given.
fn run(
    map: &Map,
    ego: SpawnSpec,
    others: &[SpawnSpec],
    merge_into: Option<LaneIdx>,
) -> (MergeMonitor, Labels, (LaneIdx, f32)) {
    let cfg = WorldConfig::default();
    let mut world = World::new(map, cfg);
    let ego_id = world.spawn(ego);
    for o in others {
        world.spawn(*o);
    }
    if let Some(target) = merge_into {
        world.start_lane_change(ego_id, target, 3.0);
    }
    let mut monitor = MergeMonitor::new(ego_id);
    let dt = cfg.tick_s / cfg.substeps as f32;
    for k in 0..100 * cfg.substeps {
        let contacts = world.substep(dt);
        monitor.observe(&world, &contacts, (k + 1) as f32 * dt);
    }
    let labels = MergeRule::PAPER.labels(&monitor);
    let ego = world.vehicle(ego_id);
    (monitor, labels, (ego.lane, ego.t))
}

fn lanes(map: &Map) -> (LaneIdx, LaneIdx) {
    let left = map.graph.find("1", -1, None).expect("lane 1:-1");
    let right = map.graph.find("1", -2, None).expect("lane 1:-2");
    assert_eq!(map.graph.lanes[right].left, Some(left));
    (left, right)
}

#[test]
fn merging_into_a_car_alongside_is_a_collision() {
    let map = Map::builtin();
    let (left, right) = lanes(&map);
    let (m, labels, _) = run(
        &map,
        spec(right, 10.0, 0.0, 6.0, true),
        &[spec(left, 10.0, 0.0, 6.0, false)],
        Some(left),
    );
    assert!(labels.collision, "no contact: min gap {}", m.min_gap);
    let t = m.collision_time.unwrap();
    assert!(t > 0.3 && t < 3.0, "contact at {t} s");
    assert_eq!(m.min_gap, 0.0);
    assert!(labels.paper && labels.center5m);
}

#[test]
fn a_clean_merge_into_an_empty_lane_is_safe() {
    let map = Map::builtin();
    let (left, right) = lanes(&map);
    // A car far ahead in the target lane, faster than the ego: it never comes close.
    let (m, labels, (lane, t)) = run(
        &map,
        spec(right, 5.0, 0.0, 5.0, true),
        &[spec(left, 40.0, 0.0, 7.0, false)],
        Some(left),
    );
    assert!(
        !labels.collision && !labels.paper && !labels.center5m,
        "{m:?}"
    );
    assert!(m.min_gap > 25.0, "min gap {}", m.min_gap);
    // The ego ends on the target lane's centreline.
    assert_eq!(lane, left);
    assert!(t.abs() < 0.1, "{t} m off the target lane's centre");
}

/// A car passing the ego in the next lane with `gap` metres between the bodies.
fn pass_at(gap: f32) -> (MergeMonitor, Labels, (LaneIdx, f32)) {
    let map = Map::builtin();
    let (left, right) = lanes(&map);
    let w = CAR_MODELS[SEDAN].width;
    let lane_width = map.graph.lanes[left].width;
    let offset = -(lane_width - (w + gap)); // towards the ego's lane
    run(
        &map,
        spec(right, 30.0, 0.0, 5.0, true),
        &[spec(left, 10.0, offset, 8.0, false)],
        None,
    )
}

#[test]
fn a_near_miss_at_0_8_m_is_unsafe_under_the_paper_rule() {
    let (m, labels, _) = pass_at(0.8);
    assert!(!labels.collision);
    assert!((m.min_gap - 0.8).abs() < 0.05, "min gap {}", m.min_gap);
    assert!(labels.paper, "a 0.8 m pass must be unsafe");
    assert!(labels.center5m);
}

#[test]
fn a_pass_at_1_5_m_is_safe_under_the_paper_rule() {
    let (m, labels, _) = pass_at(1.5);
    assert!(!labels.collision);
    assert!((m.min_gap - 1.5).abs() < 0.05, "min gap {}", m.min_gap);
    assert!(!labels.paper, "a 1.5 m pass must be safe");
    // The authors' centre rule still calls it unsafe: the centres pass 3.3 m apart.
    assert!(labels.center5m);
}

#[test]
fn idm_stops_behind_a_standing_car_without_touching_it() {
    let map = Map::builtin();
    let (_, right) = lanes(&map);
    let follower = SpawnSpec {
        driver: Driver::Idm {
            desired_speed: 8.0,
            mobil: false,
        },
        ..spec(right, 5.0, 0.0, 8.0, true)
    };
    let standing = spec(right, 45.0, 0.0, 0.0, false);
    let (m, labels, _) = run(&map, follower, &[standing], None);
    assert!(!labels.collision, "IDM ran into a standing car");
    // It comes to rest about its jam distance behind: d0 = 5 m + own length centre to centre, i.e. a
    // body gap near 5 m.
    assert!(m.min_gap > 3.0 && m.min_gap < 6.0, "rest gap {}", m.min_gap);
}

#[test]
fn mobil_overtakes_a_slow_leader_through_the_empty_lane() {
    let map = Map::builtin();
    let (left, right) = lanes(&map);
    let mut world = World::new(&map, WorldConfig::default());
    let fast = world.spawn(SpawnSpec {
        driver: Driver::Idm {
            desired_speed: 8.0,
            mobil: true,
        },
        ..spec(right, 5.0, 0.0, 7.0, false)
    });
    world.spawn(spec(right, 25.0, 0.0, 2.0, false)); // a slow scripted car ahead
    let mut changed_at = None;
    for tick in 0..60 {
        world.step_tick();
        if changed_at.is_none() && world.vehicle(fast).lane == left {
            changed_at = Some(tick);
        }
    }
    let tick = changed_at.expect("MOBIL never left the slow lane");
    assert!(tick < 40, "changed lanes only at tick {tick}");
}
