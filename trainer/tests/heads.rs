//! The safety heads on synthetic features: training is a pure function of the seed (SE-ANN and
//! SE-SVM, bit for bit), and SE-SVM's decision values and Platt probabilities agree with
//! scikit-learn's `SVC(gamma='auto', probability=True)` after `StandardScaler` — the authors' model —
//! on the same rows.

use std::path::{Path, PathBuf};
use std::process::Command;

use trainer::features::Features;
use trainer::heads::{ann_probabilities, fit_ann, AnnConfig};
use trainer::svm::{fit_svm, svm_probabilities, SvmConfig};

/// `rows × width` features where the label shifts every eighth column.
fn synthetic(rows: usize, width: usize, seed: u64) -> Features {
    Features::synthetic(rows, width, 8, 0.6, seed)
}

fn python() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python")
}

#[test]
fn training_the_heads_twice_with_one_seed_gives_the_same_bits() {
    let feats = synthetic(200, 96, 3);
    let train: Vec<usize> = (0..150).collect();
    let test: Vec<usize> = (150..200).collect();
    let cfg = AnnConfig {
        hidden: 32,
        epochs: 3,
        ..AnnConfig::default()
    };
    let run_ann = || {
        let model = fit_ann(&feats, &train, &cfg, |_, _| {}).unwrap();
        ann_probabilities(&model, &feats, &test)
    };
    let (a, b) = (run_ann(), run_ann());
    assert_eq!(
        a.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
        b.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
        "SE-ANN"
    );
    let other = fit_ann(&feats, &train, &AnnConfig { seed: 7, ..cfg }, |_, _| {}).unwrap();
    assert_ne!(
        a,
        ann_probabilities(&other, &feats, &test),
        "another seed, another network"
    );
    let run_svm = || {
        let (m, s) = fit_svm(&feats, &train, &SvmConfig::default()).unwrap();
        svm_probabilities(&m, &s, &feats, &test)
    };
    assert_eq!(run_svm(), run_svm(), "SE-SVM");
}

#[test]
fn se_svm_agrees_with_scikit_learn() {
    let (rows, width, n_train) = (400, 64, 300);
    let feats = synthetic(rows, width, 11);
    let train: Vec<usize> = (0..n_train).collect();
    let test: Vec<usize> = (n_train..rows).collect();
    let (model, scalars) = fit_svm(&feats, &train, &SvmConfig::default()).unwrap();
    let device = glad::estimator::default_device();
    let ours_dec = model.decision(feats.batch(&test, &device), &scalars);
    let ours_p = svm_probabilities(&model, &scalars, &feats, &test);

    let dir = tempfile::tempdir().unwrap();
    let raw: Vec<u8> = feats.data.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(dir.path().join("x.f32"), raw).unwrap();
    std::fs::write(dir.path().join("y.u8"), &feats.labels).unwrap();
    let code = format!(
        r#"
import numpy as np
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
d = {dir:?}
x = np.fromfile(d + "/x.f32", dtype="<f4").reshape({rows}, {width}).astype(np.float64)
y = np.fromfile(d + "/y.u8", dtype=np.uint8)
sc = StandardScaler().fit(x[:{n_train}])
clf = SVC(C=1.0, gamma="auto", tol=1e-3, probability=True, random_state=0)
clf.fit(sc.transform(x[:{n_train}]), y[:{n_train}])
xt = sc.transform(x[{n_train}:])
np.savetxt(d + "/dec.txt", clf.decision_function(xt))
np.savetxt(d + "/p.txt", clf.predict_proba(xt)[:, 1])
"#,
        dir = dir.path().display().to_string()
    );
    let out = Command::new(python()).args(["-c", &code]).output().unwrap();
    assert!(
        out.status.success(),
        "scikit-learn (scripts/setup.sh installs it): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read = |f: &str| -> Vec<f64> {
        std::fs::read_to_string(dir.path().join(f))
            .unwrap()
            .lines()
            .map(|l| l.trim().parse().unwrap())
            .collect()
    };
    let (sk_dec, sk_p) = (read("dec.txt"), read("p.txt"));
    assert_eq!(sk_dec.len(), test.len());
    // The same dual problem solved to the same tolerance: decision values within 2e-3.
    let max_dec = ours_dec
        .iter()
        .zip(&sk_dec)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("SE-SVM vs scikit-learn: decision values differ by up to {max_dec:.2e}");
    assert!(max_dec < 2e-3, "decision values differ by up to {max_dec}");
    // Platt scaling from 5-fold cross-validation: the folds are drawn differently, so only close.
    let mean_p = ours_p
        .iter()
        .zip(&sk_p)
        .map(|(&a, b)| (a as f64 - b).abs())
        .sum::<f64>()
        / test.len() as f64;
    eprintln!("P(unsafe) differs by {mean_p:.3} on average");
    assert!(mean_p < 0.05, "probabilities differ by {mean_p} on average");
    // And the verdicts at 0.5 nearly always agree.
    let agree = ours_p
        .iter()
        .zip(&sk_p)
        .filter(|(&a, &b)| (a >= 0.5) == (b >= 0.5))
        .count();
    assert!(
        agree * 100 >= test.len() * 95,
        "{agree}/{} verdicts agree",
        test.len()
    );
}

/// The question in the input: when the label is the merge direction itself and the features say
/// nothing (no shift), a head that gets the direction one-hot learns it and a head without it
/// cannot — and `with_direction` lays the pair after the features, `[mergeleft, mergeright]`.
#[test]
fn the_direction_one_hot_reaches_the_heads() {
    let mut feats = Features::synthetic(240, 32, 8, 0.0, 5);
    feats.behaviors = feats.labels.clone();
    let with = feats.with_direction().unwrap();
    assert_eq!((with.f, with.encoder_len(), with.direction), (34, 32, true));
    for i in 0..with.n {
        let row = with.row(i);
        assert_eq!(&row[..32], feats.row(i));
        let expected = if feats.behaviors[i] == 0 {
            [1.0, 0.0]
        } else {
            [0.0, 1.0]
        };
        assert_eq!(&row[32..], &expected);
    }
    let train: Vec<usize> = (0..180).collect();
    let test: Vec<usize> = (180..240).collect();
    let accuracy = |f: &Features, p: &[f32]| {
        test.iter()
            .zip(p)
            .filter(|(&i, &p)| (p >= 0.5) == (f.labels[i] == 1))
            .count() as f64
            / test.len() as f64
    };
    let (m, s) = fit_svm(&with, &train, &SvmConfig::default()).unwrap();
    let svm_with = accuracy(&with, &svm_probabilities(&m, &s, &with, &test));
    let (m, s) = fit_svm(&feats, &train, &SvmConfig::default()).unwrap();
    let svm_without = accuracy(&feats, &svm_probabilities(&m, &s, &feats, &test));
    let cfg = AnnConfig {
        hidden: 16,
        epochs: 30,
        lr: 1.0,
        ..AnnConfig::default()
    };
    let m = fit_ann(&with, &train, &cfg, |_, _| {}).unwrap();
    let ann_with = accuracy(&with, &ann_probabilities(&m, &with, &test));
    assert!(
        svm_with >= 0.95 && ann_with >= 0.95,
        "with the direction: SVM {svm_with}, ANN {ann_with}"
    );
    assert!(svm_without <= 0.75, "without it: SVM {svm_without}");
    let mut old = feats.select(&(0..feats.n).collect::<Vec<_>>());
    old.behaviors.clear();
    let err = old.with_direction().err().expect("refused").to_string();
    assert!(err.contains("no merge direction"), "{err}");
}
