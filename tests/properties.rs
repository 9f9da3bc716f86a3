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
    use glad::sim::full::{merge_shards, FullTripResult, ShardFile, TripRecord};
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
                        distance,
                        violations,
                        collision,
                        unsafe_behavior: unsafe_b || collision,
                        other_contacts: other,
                        merges,
                        replans,
                        seconds,
                        timed_out: to,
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
                let got: Vec<TripRecord> = trips.iter().map(TripRecord::of).collect();
                let want: Vec<TripRecord> = whole[m].iter().map(TripRecord::of).collect();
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
