//! Properties of collection, checked on random cases with shrinking (proptest): any partition of a
//! run into shards (`--shard I/N`, N from 1 to 6), merged in any order, is byte for byte the run
//! collected in one piece.

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use collector::config::{CollectConfig, Preset};
use collector::run::{merge, run, RunOptions, Shard};
use proptest::prelude::*;

/// 12 instances of 32 px in parts of 2.
fn config() -> CollectConfig {
    let mut cfg = CollectConfig::preset(Preset::Quick);
    cfg.collect.count = 12;
    cfg.collect.part_size = 2;
    cfg.collect.batch = 2;
    cfg.collect.seed = 21;
    cfg.camera.image_size = 32;
    cfg
}

fn collect(map: &glad::map::Map, out: &Path, shard: Shard) {
    run(RunOptions {
        map,
        config: &config(),
        out,
        shard,
        threads: 2,
        resume: false,
        progress: false,
        stop_after_parts: None,
    })
    .unwrap();
}

/// A permutation of `0..n`, for n in 1..=6.
fn partition_and_order() -> impl Strategy<Value = Vec<usize>> {
    (1usize..=6).prop_flat_map(|n| Just((0..n).collect::<Vec<_>>()).prop_shuffle())
}

#[test]
fn any_partition_into_shards_merged_in_any_order_is_the_whole_run() {
    let dir = tempfile::tempdir().unwrap();
    let map = glad::map::Map::builtin();
    let whole = dir.path().join("whole.h5");
    collect(&map, &whole, Shard::WHOLE);
    let want = std::fs::read(&whole).unwrap();
    // Shard files, collected once each and shared by the cases that use them.
    let shards: RefCell<HashMap<(usize, usize), PathBuf>> = RefCell::new(HashMap::new());
    let merges = Cell::new(0);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: 12,
        ..ProptestConfig::default()
    });
    runner
        .run(&partition_and_order(), |order| {
            let n = order.len();
            let files: Vec<PathBuf> = order
                .iter()
                .map(|&i| {
                    shards
                        .borrow_mut()
                        .entry((i, n))
                        .or_insert_with(|| {
                            let p = dir.path().join(format!("s{i}-of-{n}.h5"));
                            collect(&map, &p, Shard { index: i, count: n });
                            p
                        })
                        .clone()
                })
                .collect();
            merges.set(merges.get() + 1);
            let out = dir.path().join(format!("merged-{}.h5", merges.get()));
            merge(&out, &files).unwrap();
            let got = std::fs::read(&out).unwrap();
            std::fs::remove_file(&out).unwrap();
            prop_assert!(
                got == want,
                "shards {order:?} of {n} merged differ from the whole run"
            );
            Ok(())
        })
        .unwrap();
}
