//! The full simulation in shards: the shards of a run, written to their files and merged, give the
//! table of the run itself — the same trips on the same seeds, the same paired comparisons — and a
//! missing, doubled or foreign shard is refused with the file named.

#![cfg(feature = "render")]

mod common;

use std::path::PathBuf;

use glad::map::Map;
use glad::planner::{LegSolver, Method, Planner, ServiceRequest};
use glad::sim::abstract_sim::UtilityWeights;
use glad::sim::full::shard::ShardError;
use glad::sim::full::{
    merge_shards, run_full_trips, summarise_full_all, FullConfig, FullPerception, FullRun, Shard,
    ShardFile,
};

const TRIALS: usize = 5;

fn table(methods: &[Method], trips: &[Vec<glad::sim::full::FullTripResult>]) -> String {
    let runs: Vec<_> = methods
        .iter()
        .zip(trips)
        .map(|(m, r)| (*m, r.as_slice()))
        .collect();
    serde_json::to_string(&summarise_full_all(&runs, &UtilityWeights::default())).unwrap()
}

#[test]
fn sharded_and_single_runs_give_the_same_table() {
    let map = Map::builtin();
    let req = ServiceRequest::paper().resolve(&map).unwrap();
    let planner = Planner::new(&map).with_leg_solver(LegSolver::Search);
    // GLAD with perfect perception (no estimator needed) and TPAD, in light traffic.
    let methods = [
        (Method::Glad, FullPerception::Oracle),
        (Method::Tpad, FullPerception::None),
    ];
    let names: Vec<Method> = methods.iter().map(|(m, _)| *m).collect();
    let cfg = FullConfig {
        vehicles: 15,
        max_seconds: 300.0,
        ..Default::default()
    };
    let full = FullRun {
        map: &map,
        planner: &planner,
        req: &req,
        cfg: &cfg,
    };
    let run = |trips| run_full_trips(&full, &methods, trips, 9, 2, &|| {}).unwrap();
    let whole = run(0..TRIALS);
    let dir = tempfile::tempdir().unwrap();
    let settings = || common::oracle_settings(15);
    // Three uneven shards (trips 0..1, 1..3, 3..5), written and read back, given out of order.
    let mut files = Vec::new();
    for index in [2, 0, 1] {
        let shard = Shard { index, count: 3 };
        let part = run(shard.block(TRIALS));
        let f = ShardFile::new(shard, TRIALS, settings(), names.clone(), &part, 1.0);
        let path = dir.path().join(format!("shard-{index}.json"));
        std::fs::write(&path, serde_json::to_string(&f).unwrap()).unwrap();
        files.push((path.clone(), ShardFile::load(&path).unwrap()));
    }
    let merged = merge_shards(&files).unwrap();
    assert_eq!(merged.trials, TRIALS);
    assert_eq!(table(&names, &merged.trips), table(&names, &whole));

    // A missing shard (1/3: the first two files are shards 2 and 0), a doubled one and one of
    // another run are refused.
    match merge_shards(&files[..2]) {
        Err(ShardError::Incomplete { missing, .. }) => {
            assert!(missing.contains("1/3"), "{missing}")
        }
        other => panic!("{:?}", other.err()),
    }
    let doubled = vec![files[0].clone(), files[0].clone(), files[1].clone()];
    let err = merge_shards(&doubled).err().unwrap().to_string();
    assert!(
        err.contains("given twice") && err.contains("shard-2.json"),
        "{err}"
    );
    let mut foreign = files.clone();
    foreign[1].1.settings.vehicles = 120;
    let err = merge_shards(&foreign).err().unwrap().to_string();
    assert!(err.contains("other methods or settings"), "{err}");
    let broken: PathBuf = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"kind\": 3}").unwrap();
    let err = ShardFile::load(&broken).err().unwrap().to_string();
    assert!(
        err.contains("broken.json") && err.contains("not a glad sim full shard file"),
        "{err}"
    );
}

#[test]
fn shards_cut_the_trips_into_contiguous_blocks() {
    for (trials, count) in [(100, 8), (5, 3), (3, 5), (1, 1)] {
        let mut next = 0;
        for index in 0..count {
            let r = Shard { index, count }.block(trials);
            assert_eq!(r.start, next);
            next = r.end;
        }
        assert_eq!(next, trials);
    }
    assert_eq!(Shard::parse("2/8").unwrap(), Shard { index: 2, count: 8 });
    for bad in ["8/8", "1", "a/3", "0/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}
