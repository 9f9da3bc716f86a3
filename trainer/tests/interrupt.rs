//! Training survives `kill -9`: pretraining killed at moments spread over its epochs (mid-epoch
//! included), each time continued with `--resume`, ends in an `encoder.bpk` byte-identical to an
//! uninterrupted run of the same seed.
//!
//! The dataset is collected by `glad-collect` (beside `glad-train`, built by `cargo test --workspace`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn binary(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_BIN_EXE_glad-train")).with_file_name(name);
    assert!(
        path.exists(),
        "{} is missing: run `cargo test --workspace` (it builds every binary)",
        path.display()
    );
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// 16 instances of 40 px with segmentation, collected by glad-collect.
fn collect(dir: &Path) -> PathBuf {
    let cfg = dir.join("data.toml");
    std::fs::write(
        &cfg,
        "[collect]\ncount = 16\npart_size = 4\nbatch = 2\nseed = 9\nsegmentation = true\n[camera]\nimage_size = 40\n",
    )
    .unwrap();
    let out = dir.join("data.h5");
    let o = Command::new(binary("glad-collect"))
        .args(["--config", s(&cfg), "--out", s(&out), "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

const EPOCHS: usize = 3;
/// Instances of the dataset.
const INSTANCES: usize = 16;

fn pretrain(data: &Path, out: &Path) -> Command {
    let mut c = Command::new(binary("glad-train"));
    c.args([
        "pretrain",
        "--data",
        s(data),
        "--out",
        s(out),
        "--epochs",
        &EPOCHS.to_string(),
        "--batch",
        "2",
        "--seed",
        "3",
        "--resume",
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

/// Finished epochs: the checkpoints in `out`.
fn checkpoints(out: &Path) -> usize {
    (1..=EPOCHS)
        .filter(|e| out.join(format!("epoch-{e:03}/state.toml")).exists())
        .count()
}

#[test]
fn pretraining_killed_and_resumed_gives_the_same_encoder() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path());

    let whole = dir.path().join("whole");
    let started = Instant::now();
    let o = pretrain(&data, &whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let took = started.elapsed();
    let reference = std::fs::read(whole.join("encoder.bpk")).unwrap();
    // The length of an epoch (from the rate each epoch line reports) and of the start before it.
    let epoch_seconds: Vec<f64> = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("epoch "))
        .map(|l| {
            let rate: f64 = l
                .split(", ")
                .find_map(|f| f.strip_suffix(" instances/s"))
                .and_then(|r| r.parse().ok())
                .unwrap_or_else(|| panic!("no rate in {l:?}"));
            INSTANCES as f64 / rate
        })
        .collect();
    assert_eq!(epoch_seconds.len(), EPOCHS);
    let epoch = epoch_seconds.iter().sum::<f64>() / EPOCHS as f64;
    let start = (took.as_secs_f64() - epoch * EPOCHS as f64).max(0.0);

    // Each run is killed a share of an epoch after its start-up: below 1 inside the epoch it
    // resumed into, above 1 past a checkpoint into the next. A resumed run starts again from its
    // last checkpoint, so the work of a killed epoch is done again.
    let cut = dir.path().join("cut");
    let shares = [0.3, 0.6, 1.3, 0.5, 0.9, 1.2, 0.4, 0.7];
    let mut kills = Vec::new();
    for share in shares {
        if cut.join("encoder.bpk").exists() {
            break;
        }
        let before = checkpoints(&cut);
        let mut child = pretrain(&data, &cut).spawn().unwrap();
        std::thread::sleep(Duration::from_secs_f64(start + share * epoch));
        if child.try_wait().unwrap().is_some() {
            continue;
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        kills.push((share, before, checkpoints(&cut)));
    }
    let o = pretrain(&data, &cut).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        kills.len() >= 5,
        "only {} kills landed: {kills:?}",
        kills.len()
    );
    assert!(
        kills
            .iter()
            .filter(|(_, before, after)| before == after && *after < EPOCHS)
            .count()
            >= 3,
        "too few kills during the epochs: {kills:?}"
    );
    assert_eq!(
        std::fs::read(cut.join("encoder.bpk")).unwrap(),
        reference,
        "the encoder after {} kills ({kills:?}, as (share, checkpoints before, after)) differs from the uninterrupted run's",
        kills.len()
    );
}
