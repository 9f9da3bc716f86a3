//! The trained estimators the repository ships (`checkpoints/glad-town-96px/`, written by
//! `scripts/ship_estimators.py`): from the checkout alone they load — every file checked against
//! `SHA256SUMS` — carry a world calibration fitted for them, give on the committed fixture of IMs
//! the P(unsafe) recorded when they were shipped, and a changed byte in any of their files is
//! refused by name.

use std::path::{Path, PathBuf};

use glad::estimator::bundle::EstimatorBundle;

fn shipped() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .join("checkpoints/glad-town-96px")
}

/// `fixture/<head>.csv`: (index in the fixture, merge side, P(unsafe)) per line.
fn recorded(head: &str) -> Vec<(usize, u8, f32)> {
    let path = shipped().join("fixture").join(format!("{head}.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .enumerate()
        .map(|(i, line)| {
            let cols: Vec<&str> = line.split(',').collect();
            assert_eq!(cols.len(), 4, "{}: {line}", path.display());
            (i, cols[1].parse().unwrap(), cols[3].parse().unwrap())
        })
        .collect()
}

#[test]
fn the_shipped_bundles_give_their_recorded_estimates_on_the_fixture() {
    let device = glad::estimator::default_device();
    let ims = glad::dataset::DatasetFile::open(&shipped().join("fixture/ims.h5")).unwrap();
    for head in ["se-ann", "se-svm"] {
        let bundle = EstimatorBundle::load(&shipped().join(head), &device).unwrap();
        assert_eq!(bundle.manifest.image_size, ims.meta().image_size);
        let rows = recorded(head);
        assert_eq!(rows.len(), ims.len(), "{head}: one estimate per fixture IM");
        let mut spread = (f32::MAX, f32::MIN);
        for (i, side, expected) in rows {
            let im = ims.read_im(i).unwrap();
            let p = bundle.unsafe_probability(&[&im], &[side])[0];
            assert!(
                (p - expected).abs() < 1e-3,
                "{head}, fixture IM {i}: P(unsafe) {p}, recorded {expected}"
            );
            spread = (spread.0.min(p), spread.1.max(p));
        }
        // A real estimator tells the fixture's IMs apart.
        assert!(spread.1 - spread.0 > 0.05, "{head}: {spread:?}");
        let calibration = bundle
            .world_calibration(("glad-town", 120), 42)
            .unwrap()
            .expect("a shipped bundle carries its world calibration");
        assert!(
            calibration.provenance.trips >= 200,
            "{head}: calibrated on {} trips",
            calibration.provenance.trips
        );
    }
}

#[test]
fn a_changed_byte_in_a_shipped_file_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("glad-town-96px");
    let status = std::process::Command::new("cp")
        .arg("-r")
        .arg(shipped())
        .arg(&copy)
        .status()
        .unwrap();
    assert!(status.success());
    let device = glad::estimator::default_device();
    for file in ["se-svm/head.bpk", "se-ann/estimator.toml", "encoder.bpk"] {
        let path = copy.join(file);
        let good = std::fs::read(&path).unwrap();
        let mut bad = good.clone();
        let k = bad.len() / 2;
        bad[k] ^= 0x20;
        std::fs::write(&path, &bad).unwrap();
        let head = if file.starts_with("se-svm") {
            "se-svm"
        } else {
            "se-ann"
        };
        let Err(err) = EstimatorBundle::load(&copy.join(head), &device) else {
            panic!("{file} changed, yet {head} loads");
        };
        let err = err.to_string();
        assert!(err.contains(file) && err.contains("SHA256SUMS"), "{err}");
        std::fs::write(&path, &good).unwrap();
    }
    EstimatorBundle::load(&copy.join("se-svm"), &device).unwrap();
}

/// `glad-train ship` of the shipped directory itself (its heads find the shared encoder), with
/// its SE-SVM's support vectors in 8 bits as shipped, gives back its encoder and heads byte for
/// byte (quantizing widened 8-bit values again is exact), and refuses an output inside its input
/// or a missing export.
#[test]
fn shipping_is_reproducible_and_refuses_bad_directories() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("again");
    let ship = |bundles: &Path, out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_glad-train"))
            .arg("ship")
            .arg("--bundles")
            .arg(bundles)
            .arg("--out")
            .arg(out)
            .args(["--svm-support", "q8"])
            .output()
            .unwrap()
    };
    let o = ship(&shipped(), &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in [
        "encoder.bpk",
        "se-ann/head.bpk",
        "se-ann/estimator.toml",
        "se-svm/head.bpk",
        "se-svm/estimator.toml",
    ] {
        assert_eq!(
            std::fs::read(shipped().join(file)).unwrap(),
            std::fs::read(out.join(file)).unwrap(),
            "{file}"
        );
    }
    assert!(!out.join("se-ann/world-calibration.json").exists());
    for (bundles, target, says) in [
        (
            shipped(),
            shipped().join("inner"),
            "may not hold, or be inside",
        ),
        (
            dir.path().join("none"),
            dir.path().join("x"),
            "no estimator bundle",
        ),
    ] {
        let o = ship(&bundles, &target);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(err.contains(says) && err.lines().count() == 1, "{err}");
        assert!(!target.exists());
    }
}
