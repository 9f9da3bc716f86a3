//! Training survives `kill -9`: pretraining killed again and again (during its start-up and in the
//! middle of epochs), each time continued with `--resume`, ends in an `encoder.bpk` byte-identical
//! to an uninterrupted run of the same seed; `features` killed or stopped by a full disk resumes
//! to the uninterrupted file's bytes; `curves` killed and rerun fits only the points it had not
//! scored; `export` killed and rerun writes the same bundles.
//!
//! The dataset is collected by `glad-collect` (beside `glad-train`, built by `cargo test --workspace`).

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{binary, s};

/// 8 instances of 40 px with segmentation.
fn collect(dir: &Path) -> std::path::PathBuf {
    common::collect(dir, "data.h5", 8, 40, 9)
}

const EPOCHS: usize = 6;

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
    let o = pretrain(&data, &whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reference = std::fs::read(whole.join("encoder.bpk")).unwrap();

    // Kill moments that fall inside epochs whatever the machine's speed and load: a run is
    // watched until it writes its next checkpoint, then killed a share of the time that took
    // (start-up plus one epoch) later — inside the epoch after it for shares well below 1. One
    // more run is killed during its start-up. A resumed run starts again from its last
    // checkpoint, so the killed epoch's work is done again.
    let cut = dir.path().join("cut");
    let mut kills = Vec::new();
    let kill = |child: &mut std::process::Child| {
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
    };
    let mut child = pretrain(&data, &cut).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    if child.try_wait().unwrap().is_none() {
        kill(&mut child);
        kills.push((0.0, 0, checkpoints(&cut)));
    }
    for share in [0.2, 0.5, 0.35, 0.65, 0.1] {
        let before = checkpoints(&cut);
        if before >= EPOCHS - 1 {
            break;
        }
        let spawned = Instant::now();
        let mut child = pretrain(&data, &cut).spawn().unwrap();
        while checkpoints(&cut) == before && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(spawned.elapsed().mul_f64(share));
        if child.try_wait().unwrap().is_some() {
            continue;
        }
        kill(&mut child);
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
            .filter(|(_, before, after)| *after == before + 1)
            .count()
            >= 3,
        "too few kills inside epochs (after one checkpoint, before the next): {kills:?}"
    );
    assert_eq!(
        std::fs::read(cut.join("encoder.bpk")).unwrap(),
        reference,
        "the encoder after {} kills ({kills:?}, as (share, checkpoints before, after)) differs from the uninterrupted run's",
        kills.len()
    );
}

/// `features` killed at moments spread over its run, or stopped by a full disk (a file-size
/// limit; the kernel's SIGXFSZ ignored, as a full disk sends none), leaves no file at its output's
/// name; `--resume` continues from the parts already written and ends in the uninterrupted run's
/// bytes. Without `--resume` an interrupted extraction and a finished output are refused, not
/// overwritten.
#[test]
fn features_killed_or_out_of_disk_resume_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    // 40 instances in batches of 1: three parts of 16 rows.
    let data = common::collect(dir.path(), "rows.h5", 40, 40, 11);
    let encoder = common::quick_encoder(dir.path(), &data);
    let features = |out: &Path, resume: bool| {
        let mut c = Command::new(binary("glad-train"));
        c.args([
            "features",
            "--data",
            s(&data),
            "--encoder",
            s(&encoder),
            "--out",
            s(out),
            "--batch",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        if resume {
            c.arg("--resume");
        }
        c
    };
    let whole = dir.path().join("whole.h5");
    let started = Instant::now();
    let o = features(&whole, false).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let took = started.elapsed();
    let reference = std::fs::read(&whole).unwrap();
    let err = common::fails(features(&whole, false).output().unwrap());
    assert!(
        err.contains("whole.h5") && err.contains("--resume"),
        "an existing output not refused: {err}"
    );
    let o = features(&whole, true).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        reference,
        "--resume of a finished file changed it"
    );

    let out = dir.path().join("features.h5");
    let parts = dir.path().join("features.h5.parts");
    // Each attempt resumes what the last one left; one that finished is complete, and is
    // removed so that the next attempt works again.
    let mut resumed_from_parts = false;
    let landed = common::kill_at_moments(took, &[0.3, 0.5, 0.7, 0.85, 0.95, 0.4], || {
        if out.exists() {
            assert_eq!(std::fs::read(&out).unwrap(), reference);
            std::fs::remove_file(&out).unwrap();
        }
        resumed_from_parts |= parts.join("part-00000.f32").exists();
        features(&out, true)
    });
    assert!(
        landed >= 2,
        "only {landed} kills landed before features finished"
    );
    eprintln!("{landed} kills landed; a part was on disk at one of them: {resumed_from_parts}");
    let o = features(&out, true).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), reference);
    assert!(!parts.exists(), "the parts were left behind");
    std::fs::remove_file(&out).unwrap();

    // A full disk where the parts fit but the assembled file does not (a file-size limit of half
    // the file; a part holds 16 of the 40 rows): one line naming the output, no file at the name,
    // the parts kept, and --resume assembles them.
    let limit_kb = reference.len() / 2 / 1024;
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!("trap '' XFSZ; ulimit -f {limit_kb}; exec \"$0\" features --data \"$1\" --encoder \"$2\" --out \"$3\" --batch 1"))
        .arg(binary("glad-train"))
        .arg(&data)
        .arg(&encoder)
        .arg(&out)
        .output()
        .unwrap();
    let err = common::fails(o);
    assert!(
        err.contains("features.h5"),
        "the output is not named: {err}"
    );
    assert!(!out.exists(), "a partial file at the final name");
    assert!(
        parts.join("part-00002.f32").exists(),
        "the parts were not kept"
    );
    let err = common::fails(features(&out, false).output().unwrap());
    assert!(
        err.contains("features.h5.parts") && err.contains("--resume"),
        "an interrupted extraction not refused: {err}"
    );
    let o = features(&out, true).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&out).unwrap(), reference);
}

/// `export` (SE-ANN and SE-SVM trained and written) killed at moments spread over its run leaves
/// bundles that refuse to load (the manifest is written last) or complete ones, and a rerun
/// writes the uninterrupted run's bytes, file by file.
#[test]
fn export_killed_and_rerun_gives_the_same_bundles() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path());
    let encoder = common::quick_encoder(dir.path(), &data);
    let features = dir.path().join("features.h5");
    common::features(&data, &encoder, &features);
    let export = |out: &Path| {
        let mut c = Command::new(binary("glad-train"));
        c.args([
            "export",
            "--features",
            s(&features),
            "--encoder",
            s(&encoder),
            "--out",
            s(out),
            "--epochs",
            "20",
            "--allow-leak",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
        c
    };
    let files = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut all = Vec::new();
        for head in ["se-ann", "se-svm"] {
            let mut names: Vec<_> = std::fs::read_dir(d.join(head))
                .unwrap()
                .map(|e| e.unwrap().file_name().into_string().unwrap())
                .filter(|n| !n.ends_with(".png"))
                .collect();
            names.sort();
            for n in names {
                let b = std::fs::read(d.join(head).join(&n)).unwrap();
                all.push((format!("{head}/{n}"), b));
            }
        }
        all
    };
    let whole = dir.path().join("whole");
    let started = Instant::now();
    assert!(export(&whole).status().unwrap().success());
    let took = started.elapsed();
    let reference = files(&whole);

    let out = dir.path().join("bundles");
    let landed =
        common::kill_at_moments(took, &[0.2, 0.4, 0.6, 0.8, 0.95, 0.3, 0.5], || export(&out));
    assert!(
        landed >= 2,
        "only {landed} kills landed before export finished"
    );
    assert!(export(&out).status().unwrap().success());
    let got = files(&out);
    assert_eq!(
        got.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        reference.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    for ((name, a), (_, b)) in got.iter().zip(&reference) {
        assert!(a == b, "{name} differs from the uninterrupted export's");
    }
}

/// `curves` killed at moments across its run and rerun fits only the points it had not
/// finished (journalled in `points.jsonl`) and ends with the uninterrupted run's points; a rerun
/// with more sixths reuses the ones it has.
#[test]
fn curves_killed_and_rerun_reuse_the_scored_points() {
    let dir = tempfile::tempdir().unwrap();
    let data = common::collect(dir.path(), "rows.h5", 40, 40, 11);
    let encoder = common::quick_encoder(dir.path(), &data);
    let feats = dir.path().join("features.h5");
    common::features(&data, &encoder, &feats);
    let curves = |out: &Path, sixths: &str| {
        let mut c = Command::new(binary("glad-train"));
        c.args([
            "curves",
            "--features",
            s(&feats),
            "--out",
            s(out),
            "--epochs",
            "3",
            "--hidden",
            "8",
            "--no-ceiling",
            "--splits",
            "same-road",
            "--sixths",
            sixths,
            // The encoder was pretrained on these very rows: no score here is a measurement.
            "--allow-leak",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        c
    };
    // The points without their fit times.
    let points = |out: &Path| -> Vec<serde_json::Value> {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("curves.json")).unwrap())
                .unwrap();
        json["points"]
            .as_array()
            .unwrap()
            .iter()
            .cloned()
            .map(|mut p| {
                p.as_object_mut().unwrap().remove("fit_seconds");
                p
            })
            .collect()
    };
    let whole = dir.path().join("whole");
    let started = Instant::now();
    let o = curves(&whole, "1,2,3,4,5,6").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let took = started.elapsed();
    let reference = points(&whole);
    assert_eq!(reference.len(), 12);

    let cut = dir.path().join("cut");
    common::kill_at_moments(took, &[0.4, 0.6, 0.8], || curves(&cut, "1,2,3,4,5,6"));
    let o = curves(&cut, "1,2,3,4,5,6").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(points(&cut), reference);

    let grown = dir.path().join("grown");
    let o = curves(&grown, "1,2").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = curves(&grown, "1,2,3,4,5,6").output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{log}");
    assert!(log.contains("4 points scored by an earlier run"), "{log}");
    assert_eq!(points(&grown), reference);
}
