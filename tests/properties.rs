//! Properties, checked on random cases with shrinking (proptest): any partition of a full
//! simulation into shards, merged in any order, is the single run; the shards of any run cover
//! every trip exactly once; a trial's labels are their rules (the paper's: a contact or a body gap
//! under 1.0 m; the authors' code's: a contact or a centre within 5 m).

#[cfg(feature = "render")]
mod common;

use glad::parallel::Shard;
use glad::trial::{run_trial, TrialConfig, TrialSpec};
use proptest::prelude::*;

/// The full simulation's shard files (feature `render`, as the full simulation).
#[cfg(feature = "render")]
mod full_shards {
    use std::path::PathBuf;

    use glad::parallel::Shard;
    use glad::planner::Method;
    use glad::sim::full::{merge_shards, FullTripResult, ShardFile, TripTotals};
    use proptest::prelude::*;

    /// A trip with random totals (what a shard file keeps of it).
    fn trip() -> impl Strategy<Value = FullTripResult> {
        (
            0.0..5000.0f64,
            0u32..4,
            any::<bool>(),
            any::<bool>(),
            0u32..3,
            0u32..8,
            0u32..5,
            0.0..900.0f64,
            any::<bool>(),
        )
            .prop_map(
                |(
                    distance,
                    violations,
                    collision,
                    unsafe_b,
                    other,
                    merges,
                    replans,
                    seconds,
                    to,
                )| {
                    FullTripResult {
                        totals: TripTotals {
                            distance,
                            violations,
                            collision,
                            unsafe_behavior: unsafe_b || collision,
                            unsafe_merges: u32::from(unsafe_b || collision) * (1 + merges % 2),
                            other_contacts: other,
                            merges,
                            replans,
                            seconds,
                            timed_out: to,
                        },
                        ..Default::default()
                    }
                },
            )
    }

    /// A run: 1–3 methods × 1–30 trips, and a shard count for it.
    fn run() -> impl Strategy<Value = (Vec<Vec<FullTripResult>>, usize)> {
        (1usize..=3, 1usize..=30).prop_flat_map(|(methods, trials)| {
            (
                prop::collection::vec(prop::collection::vec(trip(), trials), methods),
                1..=trials.min(8),
            )
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn any_partition_merged_in_any_order_is_the_single_run(
            (whole, count) in run(),
            order_seed in any::<u64>(),
        ) {
            let trials = whole[0].len();
            let methods: Vec<Method> = Method::ALL[..whole.len()].to_vec();
            let settings = crate::common::oracle_settings(30);
            let mut files: Vec<(PathBuf, ShardFile)> = (0..count)
                .map(|index| {
                    let shard = Shard { index, count };
                    let part: Vec<Vec<FullTripResult>> =
                        whole.iter().map(|m| m[shard.block(trials)].to_vec()).collect();
                    let f = ShardFile::new(shard, trials, settings.clone(), methods.clone(), &part, 1.0);
                    (PathBuf::from(format!("shard-{index}.json")), f)
                })
                .collect();
            // Any order: a rotation and a reversal drawn from the seed.
            files.rotate_left((order_seed as usize) % count);
            if order_seed & 1 == 1 {
                files.reverse();
            }
            let merged = merge_shards(&files).unwrap();
            prop_assert_eq!(merged.trials, trials);
            prop_assert_eq!(&merged.methods, &methods);
            for (m, trips) in merged.trips.iter().enumerate() {
                let got: Vec<TripTotals> = trips.iter().map(|t| t.totals).collect();
                let want: Vec<TripTotals> = whole[m].iter().map(|t| t.totals).collect();
                prop_assert_eq!(got, want);
            }
            // Leaving any one shard out is refused.
            if count > 1 {
                let missing = (order_seed as usize / 2) % count;
                let mut fewer = files.clone();
                fewer.remove(missing);
                prop_assert!(merge_shards(&fewer).is_err());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_shards_of_a_run_cover_every_trip_once(total in 0usize..5000, count in 1usize..64) {
        let mut next = 0;
        for index in 0..count {
            let b = Shard { index, count }.block(total);
            prop_assert_eq!(b.start, next);
            prop_assert!(b.end >= b.start);
            next = b.end;
        }
        prop_assert_eq!(next, total);
    }
}

proptest! {
    // Each case runs one merge trial (≈ 0.1 s).
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn a_trials_labels_are_their_rules(seed in any::<u64>()) {
        let map = glad::map::Map::builtin();
        let o = run_trial(&map, &TrialConfig::default(), TrialSpec { seed, road: None, behavior: None })
            .unwrap();
        prop_assert_eq!(o.label_paper, o.collision || o.min_gap < 1.0);
        prop_assert_eq!(o.label_center5m, o.collision || o.min_centre_distance < 5.0);
        prop_assert_eq!(o.label, o.label_paper, "the default rule is the paper's");
        if o.collision {
            prop_assert!(o.collision_time_s.is_some());
        }
    }
}

/// OpenDRIVE text moved as a whole: every geometry's start pose turned by `quarters` quarter
/// turns about the origin, then shifted by `(dx, dy)` metres. A geometry's shape (line, arc,
/// spiral, polynomial) is given in the frame of its start pose, and lanes, elevation and links
/// along its length, so this moves the whole map and nothing else.
fn moved(xodr: &str, quarters: u8, dx: f64, dy: f64) -> String {
    let attr = |tag: &str, name: &str| -> f64 {
        let key = format!(" {name}=\"");
        let at = tag.find(&key).unwrap_or_else(|| panic!("{name} in {tag}")) + key.len();
        tag[at..at + tag[at..].find('"').unwrap()].parse().unwrap()
    };
    let set = |tag: &str, name: &str, value: f64| -> String {
        let key = format!(" {name}=\"");
        let at = tag.find(&key).unwrap() + key.len();
        let end = at + tag[at..].find('"').unwrap();
        format!("{}{value:.9}{}", &tag[..at], &tag[end..])
    };
    let mut out = String::with_capacity(xodr.len());
    let mut rest = xodr;
    while let Some(start) = rest.find("<geometry ") {
        let end = start + rest[start..].find('>').unwrap();
        out.push_str(&rest[..start]);
        let tag = &rest[start..end];
        let (mut x, mut y) = (attr(tag, "x"), attr(tag, "y"));
        for _ in 0..quarters {
            (x, y) = (-y, x);
        }
        let hdg = attr(tag, "hdg") + f64::from(quarters) * std::f64::consts::FRAC_PI_2;
        let tag = set(&set(&set(tag, "x", x + dx), "y", y + dy), "hdg", hdg);
        out.push_str(&tag);
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

proptest! {
    // Each case imports the town twice and runs one merge trial on each (≈ 0.3 s).
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The built-in town moved and turned as a whole gives every trial the same merge road,
    /// lanes, traffic and label: the world and the trial depend on where things are relative to
    /// each other, not on the map's frame.
    #[test]
    fn a_map_moved_or_turned_as_a_whole_gives_the_same_labels(
        seed in any::<u64>(),
        quarters in 0u8..4,
        dx in -2000i32..2000,
        dy in -2000i32..2000,
    ) {
        let here = glad::map::Map::builtin();
        let text = moved(glad::map::BUILTIN_TOWN_XODR, quarters, f64::from(dx), f64::from(dy));
        let there = glad::map::Map::from_xodr_text(&text, std::path::Path::new("<moved>"), "moved")
            .unwrap();
        prop_assert_eq!(here.graph.lanes.len(), there.graph.lanes.len());
        let spec = TrialSpec { seed, road: None, behavior: None };
        let a = run_trial(&here, &TrialConfig::default(), spec).unwrap();
        let b = run_trial(&there, &TrialConfig::default(), spec).unwrap();
        prop_assert_eq!((&a.road, &a.ego_lane, &a.target_lane), (&b.road, &b.ego_lane, &b.target_lane));
        prop_assert_eq!(a.vehicles, b.vehicles);
        prop_assert_eq!(
            (a.label, a.collision),
            (b.label, b.collision),
            "min gap {} m here, {} m there", a.min_gap, b.min_gap
        );
    }
}
