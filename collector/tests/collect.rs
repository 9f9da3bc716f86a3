//! glad-collect end to end on tiny datasets: same bytes whatever the thread count, after a kill -9 and
//! a resume, and from shards merged; inspect and stats; clear errors on bad files.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

mod common;
use common::{bin, bytes, run as collect};

/// A tiny run: 12 instances of 32 × 32 in parts of 4.
fn tiny(dir: &Path) -> PathBuf {
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "[collect]\ncount = 12\npart_size = 4\nbatch = 3\nseed = 5\n[camera]\nimage_size = 32\n",
    )
    .unwrap();
    cfg
}

/// A run of 40 instances of 48 px in ten parts: long enough to be stopped between parts.
fn ten_parts(dir: &Path) -> PathBuf {
    let cfg = dir.join("run.toml");
    std::fs::write(
        &cfg,
        "[collect]\ncount = 40\npart_size = 4\nbatch = 2\nseed = 8\n[camera]\nimage_size = 48\n",
    )
    .unwrap();
    cfg
}

/// Starts `glad-collect --config CFG --out OUT --quiet` in the background.
fn spawn_collect(cfg: &Path, out: &Path) -> std::process::Child {
    bin()
        .arg("--config")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits (two minutes at most) until `path` exists.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn same_bytes_whatever_the_threads_and_through_shards() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let one = dir.path().join("one.h5");
    let two = dir.path().join("two.h5");
    collect(&cfg, &one, &["--threads", "1"]);
    collect(&cfg, &two, &["--threads", "2"]);
    assert_eq!(bytes(&one), bytes(&two), "thread count changed the file");
    assert!(
        !dir.path().join("one.h5.parts").exists(),
        "parts left behind"
    );

    let shards: Vec<PathBuf> = (0..3)
        .map(|i| dir.path().join(format!("s{i}.h5")))
        .collect();
    for (i, s) in shards.iter().enumerate() {
        collect(&cfg, s, &["--shard", &format!("{i}/3")]);
    }
    let merged = dir.path().join("merged.h5");
    let o = bin()
        .arg("merge")
        .arg("--out")
        .arg(&merged)
        .args([&shards[2], &shards[0], &shards[1]])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        bytes(&one),
        bytes(&merged),
        "shards merged differ from one run"
    );

    // A missing shard is refused.
    let partial = dir.path().join("partial.h5");
    let o = bin()
        .arg("merge")
        .arg("--out")
        .arg(&partial)
        .args([&shards[0], &shards[2]])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));

    // The same shard twice, or a copy of it, is named as such (not as instances missing).
    let copy = dir.path().join("s1-copy.h5");
    std::fs::copy(&shards[1], &copy).unwrap();
    for (extra, says) in [(&shards[1], "s1.h5 is given twice"), (&copy, "overlap")] {
        let out = dir.path().join("twice.h5");
        let o = bin()
            .arg("merge")
            .arg("--out")
            .arg(&out)
            .args([&shards[0], &shards[1], extra, &shards[2]])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{err}");
        assert!(!out.exists(), "a refused merge left {}", out.display());
    }
}

#[test]
fn resume_after_kill_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ten_parts(dir.path());
    let whole = dir.path().join("whole.h5");
    collect(&cfg, &whole, &[]);

    // kill -9 as soon as the first part is on disk.
    let killed = dir.path().join("killed.h5");
    let parts = dir.path().join("killed.h5.parts");
    let mut child = spawn_collect(&cfg, &killed);
    wait_for(&parts.join("part-0000000000.h5"));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !killed.exists(),
        "the run finished before it could be killed"
    );
    let done: Vec<_> = std::fs::read_dir(&parts)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".h5"))
        .collect();
    assert!(!done.is_empty());
    // Every part left behind is a whole, readable dataset.
    for p in &done {
        let o = bin()
            .arg("stats")
            .arg(p.path())
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "part {} unreadable after kill: {}",
            p.path().display(),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Without --resume the interrupted run is not touched.
    let o = bin()
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&killed)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    collect(&cfg, &killed, &["--resume"]);
    assert_eq!(
        bytes(&whole),
        bytes(&killed),
        "resumed run differs from an uninterrupted one"
    );

    // An existing output is never overwritten.
    let o = bin()
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&whole)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("already exists"));
}

#[test]
fn stats_and_inspect() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let out = dir.path().join("d.h5");
    collect(&cfg, &out, &[]);
    let o = bin().arg("stats").arg(&out).arg("--json").output().unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["count"], 12);
    assert_eq!(v["image_size"], 32);
    let share = v["unsafe_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share));
    assert_eq!(v["per_road"].as_array().unwrap().len(), 12); // instance i on road i mod 34
    let png = dir.path().join("m.png");
    let o = bin()
        .arg("inspect")
        .arg(&out)
        .arg("--index")
        .arg("3")
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap();
    assert!(img.width() >= 4 * 192);
    let o = bin()
        .arg("inspect")
        .arg(&out)
        .arg("--index")
        .arg("99")
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
}

#[test]
fn bad_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let out = dir.path().join("d.h5");
    collect(&cfg, &out, &[]);
    let truncated = dir.path().join("truncated.h5");
    let all = bytes(&out);
    std::fs::write(&truncated, &all[..all.len() / 3]).unwrap();
    let text = dir.path().join("text.h5");
    std::fs::write(&text, "not hdf5 at all").unwrap();
    for (file, needle) in [
        (&truncated, "truncated.h5"),
        (&text, "not a readable HDF5 file"),
        (&dir.path().join("none.h5"), "no such file"),
    ] {
        let o = bin().arg("stats").arg(file).output().unwrap();
        assert!(!o.status.success(), "{} accepted", file.display());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "stderr lacks {needle:?}: {e}");
    }
    let bad_cfg = dir.path().join("bad.toml");
    std::fs::write(&bad_cfg, "[collect]\ncount = 0\n").unwrap();
    let o = bin()
        .arg("--config")
        .arg(&bad_cfg)
        .arg("--out")
        .arg(dir.path().join("x.h5"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"));
}

/// Two processes writing the same output: the second is refused at its start, naming the lock,
/// and the first finishes with the same bytes as a run alone. (That a kill -9 frees the lock,
/// `resume_after_kill_gives_the_same_bytes` shows: its resume takes the lock the killed run held.)
#[test]
fn a_second_writer_of_the_same_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = ten_parts(dir.path());
    let alone = dir.path().join("alone.h5");
    collect(&cfg, &alone, &[]);

    let out = dir.path().join("shared.h5");
    let parts = dir.path().join("shared.h5.parts");
    let mut first = spawn_collect(&cfg, &out);
    wait_for(&parts);
    let second = bin()
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--resume")
        .arg("--quiet")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(!second.status.success(), "the second writer ran: {err}");
    assert!(
        err.contains("another process is writing it") && err.contains("shared.h5.lock"),
        "{err}"
    );
    assert!(first.wait().unwrap().success());
    assert_eq!(
        bytes(&alone),
        bytes(&out),
        "the first writer's file changed"
    );
}

/// Output into a closed pipe (`glad-collect config | head -1` once `head` has gone) ends the
/// binary quietly, as command-line tools do: no panic on its next print.
#[test]
fn a_closed_pipe_ends_glad_collect_quietly() {
    let mut child = bin()
        .args(["config", "--preset", "paper"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
}
