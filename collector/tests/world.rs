//! glad-collect's world-drawn source end to end on a tiny run: the same bytes whatever the thread
//! count, through shards and after a kill -9 and a resume; each instance's sampling weight stored
//! and checked; shards of a world run and of a trial run refused together.

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{bin, bytes, run as collect};

use glad::dataset::{DatasetFile, InstanceSource};

/// A tiny world run: 9 instances of 32 px, three to an episode, in parts of 2 (parts and shards
/// cut episodes), with four egos and half the safe merges kept.
fn tiny_world(dir: &Path) -> PathBuf {
    let cfg = dir.join("world.toml");
    std::fs::write(
        &cfg,
        "[collect]\nsource = \"world\"\ncount = 9\npart_size = 2\nbatch = 2\nseed = 3\n\
         segmentation = false\n[camera]\nimage_size = 32\n\
         [draw]\negos = 4\nwarmup_s = 5.0\nper_episode = 3\nkeep_safe = 0.5\n",
    )
    .unwrap();
    cfg
}

fn merge(out: &Path, shards: &[&Path]) -> Output {
    bin()
        .arg("merge")
        .arg("--out")
        .arg(out)
        .args(shards)
        .output()
        .unwrap()
}

#[test]
fn world_runs_give_the_same_bytes_whatever_the_threads_shards_or_kills() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_world(dir.path());
    let one = dir.path().join("one.h5");
    let two = dir.path().join("two.h5");
    collect(&cfg, &one, &["--threads", "1"]);
    collect(&cfg, &two, &["--threads", "2"]);
    assert_eq!(bytes(&one), bytes(&two), "thread count changed the file");

    let shards: Vec<PathBuf> = (0..2)
        .map(|i| dir.path().join(format!("s{i}.h5")))
        .collect();
    for (i, s) in shards.iter().enumerate() {
        collect(&cfg, s, &["--shard", &format!("{i}/2")]);
    }
    let merged = dir.path().join("merged.h5");
    let o = merge(&merged, &[&shards[1], &shards[0]]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(bytes(&one), bytes(&merged), "merged shards differ");

    // Killed after its first part, then resumed: the same bytes.
    let killed = dir.path().join("killed.h5");
    let mut child = bin()
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&killed)
        .args(["--quiet", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first_part = collector::run::parts_dir(&killed).join("part-0000000000.h5");
    let start = Instant::now();
    while !first_part.exists() && start.elapsed() < Duration::from_secs(300) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    collect(&cfg, &killed, &["--resume"]);
    assert_eq!(bytes(&one), bytes(&killed), "a resumed run differs");

    // The file says where its instances come from and how much each weighs.
    let f = DatasetFile::open(&one).unwrap();
    assert_eq!(f.meta().source, InstanceSource::World);
    let (labels, weights) = (f.labels().unwrap(), f.weights().unwrap());
    assert_eq!(weights.len(), 9);
    for (l, w) in labels.iter().zip(&weights) {
        assert_eq!(*w, if *l == 1 { 1.0 } else { 2.0 }, "label {l}");
    }

    // A trial shard of the same size does not merge with a world one.
    let trial_cfg = dir.path().join("trial.toml");
    std::fs::write(
        &trial_cfg,
        "[collect]\ncount = 9\npart_size = 2\nbatch = 2\nseed = 3\nsegmentation = false\n\
         [camera]\nimage_size = 32\n",
    )
    .unwrap();
    let trial = dir.path().join("trial-s1.h5");
    collect(&trial_cfg, &trial, &["--shard", "1/2"]);
    let mixed = dir.path().join("mixed.h5");
    let o = merge(&mixed, &[&shards[0], &trial]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("world-drawn run and of a trial run"),
        "{err}"
    );
    assert!(!mixed.exists());
}

/// Overwrites `/weight` of a copy of `src` with `weights` (or removes it with `None`) and returns
/// what opening the copy says.
fn opened_with_weights(dir: &Path, src: &Path, name: &str, weights: Option<&[f32]>) -> String {
    let path = dir.join(name);
    std::fs::copy(src, &path).unwrap();
    {
        let file = hdf5::File::open_rw(&path).unwrap();
        match weights {
            Some(w) => file.dataset("weight").unwrap().write_raw(w).unwrap(),
            None => file.unlink("weight").unwrap(),
        }
    }
    match DatasetFile::open(&path) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_sampling_weights_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny_world(dir.path());
    let good = dir.path().join("good.h5");
    collect(&cfg, &good, &[]);
    let n = DatasetFile::open(&good).unwrap().len();
    for (name, bad, says) in [
        ("zero.h5", 0.0f32, "/weight[4] is 0"),
        ("negative.h5", -1.0, "/weight[4] is -1"),
        ("nan.h5", f32::NAN, "/weight[4] is NaN"),
    ] {
        let mut w = vec![1.0f32; n];
        w[4] = bad;
        let err = opened_with_weights(dir.path(), &good, name, Some(&w));
        assert!(err.contains(name) && err.contains(says), "{err}");
    }
    let err = opened_with_weights(dir.path(), &good, "none.h5", None);
    assert!(
        err.contains("none.h5") && err.contains("no /weight"),
        "{err}"
    );

    // Through the binary: one line, exit 1.
    let o = bin()
        .arg("stats")
        .arg(dir.path().join("nan.h5"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
