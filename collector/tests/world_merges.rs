//! `scripts/world_merges.py`, the study of the world's merges beside the dataset's, on a committed
//! 40-trip calibration sample (`glad sim calibrate --estimator checkpoints/glad-town-96px
//! --trials 40 --samples …`) and a small dataset this test collects: its counts are the file's,
//! every ROC AUC is a probability, the picture is written; a samples file without affordances, one
//! cut in the middle of a row and a truncated dataset are refused by name. It lives with the
//! collector because it needs `glad-collect` for the dataset.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

/// A small dataset of both labels (60 instances at 32 px: the study reads only the affordances,
/// the side and the outcome).
fn small_dataset(dir: &Path) -> PathBuf {
    common::collect(
        dir,
        "small",
        "[collect]\ncount = 60\npart_size = 20\nseed = 5\n[camera]\nimage_size = 32\n",
    )
}

fn python() -> PathBuf {
    root().join(".venv/bin/python")
}

fn script(args: &[&str]) -> Output {
    Command::new(python())
        .arg(root().join("scripts/world_merges.py"))
        .args(args)
        .output()
        .expect("run scripts/world_merges.py (bash scripts/setup.sh makes .venv)")
}

#[test]
fn the_world_merges_are_scored_beside_the_dataset() {
    let samples = root().join("tests/fixtures/world-calibration-40.csv");
    let dir = tempfile::tempdir().unwrap();
    let dataset = small_dataset(dir.path());
    let (png, json) = (dir.path().join("w.png"), dir.path().join("w.json"));
    let o = script(&[
        "--samples",
        samples.to_str().unwrap(),
        "--dataset",
        dataset.to_str().unwrap(),
        "--fresh",
        dataset.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // The fixture's rows: two estimators a merge.
    let text = std::fs::read_to_string(&samples).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(2)
        .map(|l| l.split(',').collect())
        .collect();
    let ann: Vec<&Vec<&str>> = rows.iter().filter(|r| r[1] == "se-ann").collect();
    assert_eq!(v["world"]["merges"], ann.len());
    let unsafe_merges = ann.iter().filter(|r| r[6] == "1").count();
    assert_eq!(v["world"]["unsafe"], unsafe_merges);
    assert!(unsafe_merges > 0);
    let auc = v["auc_on_world_merges"].as_object().unwrap();
    assert_eq!(auc.len(), 6, "{auc:?}");
    for (k, a) in auc {
        let a = a.as_f64().unwrap();
        assert!((0.0..=1.0).contains(&a), "{k}: {a}");
    }
    let share = v["dataset"]["target_lane_vehicle_within_10m"]
        .as_f64()
        .unwrap();
    assert!((0.0..=1.0).contains(&share));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));

    // A samples file of the older format (no affordances) is refused, naming the file.
    let old = dir.path().join("old.csv");
    let first = text.lines().next().unwrap();
    std::fs::write(
        &old,
        format!("{first}\ntrip,estimator,from,to,p_unsafe,unsafe\n0,se-ann,27,28,0.1,0\n"),
    )
    .unwrap();
    let o = script(&[
        "--samples",
        old.to_str().unwrap(),
        "--dataset",
        dataset.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("old.csv: no affordance columns"), "{e}");

    // A samples file cut in the middle of a row, and a dataset cut short, are refused by name and
    // line, without a traceback.
    let cut = dir.path().join("cut.csv");
    let mid = text[..text.len() / 2].rfind('\n').unwrap() + 8;
    std::fs::write(&cut, &text[..mid]).unwrap();
    let cut_h5 = dir.path().join("cut.h5");
    let bytes = std::fs::read(&dataset).unwrap();
    std::fs::write(&cut_h5, &bytes[..bytes.len() / 2]).unwrap();
    for (samples, data, says) in [
        (&cut, &dataset, "cut.csv: line "),
        (
            &samples,
            &cut_h5,
            "cut.h5: cannot read as a glad IM dataset",
        ),
    ] {
        let o = script(&[
            "--samples",
            samples.to_str().unwrap(),
            "--dataset",
            data.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says) && !e.contains("Traceback"), "{e}");
    }
}
