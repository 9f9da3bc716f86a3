//! Merge trials: determinism (same seed, same outcome bit for bit, whatever the thread count), the
//! protocol's numbers, and the unsafe share of the built-in town.

use glad::map::Map;
use glad::trial::{batch, run_trial, MergeSide, TrialConfig, TrialSpec, FRAME_OFFSETS};

#[test]
fn a_trial_is_a_pure_function_of_its_seed() {
    let map = Map::builtin();
    let cfg = TrialConfig::default();
    let spec = TrialSpec {
        seed: 1234,
        road: None,
        behavior: None,
    };
    let a = run_trial(&map, &cfg, spec).unwrap();
    let b = run_trial(&map, &cfg, spec).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(a.frames, b.frames);
    assert_eq!(a.tracks, b.tracks);
    let c = run_trial(&map, &cfg, TrialSpec { seed: 1235, ..spec }).unwrap();
    assert_ne!(a.tracks, c.tracks, "another seed, another scene");
}

#[test]
fn batches_do_not_depend_on_the_thread_count() {
    let map = Map::builtin();
    let cfg = TrialConfig::default();
    let one = batch::run_trials(&map, &cfg, 9, 16, 1, &|_| {}).unwrap();
    let three = batch::run_trials(&map, &cfg, 9, 16, 3, &|_| {}).unwrap();
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&three).unwrap()
    );
}

#[test]
fn trials_follow_the_protocol() {
    let map = Map::builtin();
    let cfg = TrialConfig::default();
    for seed in 0..8 {
        for behavior in [MergeSide::Left, MergeSide::Right] {
            let out = run_trial(
                &map,
                &cfg,
                TrialSpec {
                    seed,
                    road: Some(seed as usize),
                    behavior: Some(behavior),
                },
            )
            .unwrap();
            assert!(
                (10..=20).contains(&out.vehicles),
                "{} vehicles",
                out.vehicles
            );
            assert_eq!(out.frames.len(), 4);
            assert_eq!(
                out.frames.iter().map(|f| f.offset).collect::<Vec<_>>(),
                FRAME_OFFSETS
            );
            let ego0 = &out.frames[0].vehicles[0];
            assert_eq!(ego0.id, glad::world::VehicleId::new(0));
            for v in &out.frames[0].vehicles[1..] {
                let d = ((v.x - ego0.x).powi(2) + (v.y - ego0.y).powi(2)).sqrt();
                // Spawned 5–60 m away; one tick of driving has happened by no frame yet.
                assert!(
                    (5.0 - 1e-3..=60.0 + 1e-3).contains(&d),
                    "spawned {d} m away"
                );
                assert!(
                    (v.yaw - ego0.yaw).sin().abs() <= 0.5 + 1e-3 && (v.yaw - ego0.yaw).cos() > 0.0
                );
                assert!(v.speed < 30.0 / 3.6);
            }
            // The ego starts a lane width away from the target lane and, unless it hit something and
            // stopped, is over the lane line 3 s later.
            let lane = map
                .graph
                .lanes
                .iter()
                .find(|l| l.name() == out.target_lane)
                .unwrap();
            let pose = |tick: u32| {
                out.tracks[0]
                    .poses
                    .iter()
                    .find(|p| p.0 == tick)
                    .map(|p| [p.1, p.2])
                    .unwrap()
            };
            let before = lane.centre.project(pose(out.merge_tick));
            assert!(
                (before.t.abs() - lane.width).abs() < 0.3,
                "ego starts {} m off the target lane",
                before.t
            );
            let after = lane.centre.project(pose(out.merge_tick + 30));
            if !out.collision && after.beyond == 0.0 {
                assert!(
                    after.t.abs() < lane.width / 2.0,
                    "ego {} m off the target lane after the merge",
                    after.t
                );
            }
            assert_eq!(out.label_paper, out.collision || out.min_gap < 1.0);
        }
    }
}

#[test]
fn the_built_in_town_is_near_balanced() {
    let map = Map::builtin();
    let cfg = TrialConfig::default();
    let out = batch::run_trials(&map, &cfg, 42, 300, 2, &|_| {}).unwrap();
    let s = batch::summarise(&map, &out, 1.0);
    assert!(
        (0.38..=0.57).contains(&s.unsafe_share),
        "unsafe share {}",
        s.unsafe_share
    );
    assert_eq!(s.per_road.len(), map.merge_roads.len());
}
