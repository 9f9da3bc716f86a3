//! SE-SVM from the candidate crates, side by side in one run: our solver (`trainer::svm::fit_svm`:
//! Gram matrix from one matrix product + libsvm-style SMO + Platt from 5-fold CV), `linfa-svm` 0.8
//! (Gaussian kernel, Platt probabilities), `smartcore` 0.7 (RBF SVC, decisions only) and
//! scikit-learn's `SVC(gamma='auto', probability=True)` — all with C = 1, γ = 1/n_features, on the
//! same standard-scaled synthetic features. Fit seconds and test accuracy for each, and how often each
//! crate's verdict agrees with scikit-learn's.
//!
//! `cargo bench -p trainer --bench svm_crates --features svm-crates --profile dev` (env:
//! `BENCH_SVM_ROWS`, comma-separated training sizes, default 300,1000; `BENCH_SVM_FEATURES`,
//! default 2048 — the width of 96 px features; `BENCH_SVM_DATA=features.h5` takes the rows from a
//! features file of `glad-train features` instead, in a seeded random order; the test set is 300
//! rows; `BENCH_SVM_SMARTCORE_MAX`, default 1000: smartcore's fit grows fast, 48 s at 1,000 rows).
//! Needs the project's `.venv` with scikit-learn (`scripts/setup.sh`). Prints a Markdown
//! table for BENCHMARKS.md.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use linfa::prelude::*;
use trainer::features::Features;
use trainer::svm::{fit_svm, svm_probabilities, SvmConfig};

/// Rows standard-scaled with the training rows' mean and population deviation, as f64.
fn scaled(feats: &Features, train: usize) -> Vec<f64> {
    let f = feats.f;
    let mut mean = vec![0.0f64; f];
    let mut sq = vec![0.0f64; f];
    for i in 0..train {
        for (k, &v) in feats.row(i).iter().enumerate() {
            mean[k] += v as f64;
            sq[k] += (v as f64).powi(2);
        }
    }
    let n = train as f64;
    let sd: Vec<f64> = (0..f)
        .map(|k| {
            let m = mean[k] / n;
            (sq[k] / n - m * m).max(0.0).sqrt().max(1e-12)
        })
        .collect();
    (0..feats.n)
        .flat_map(|i| {
            let (mean, sd) = (&mean, &sd);
            feats
                .row(i)
                .iter()
                .enumerate()
                .map(move |(k, &v)| (v as f64 - mean[k] / n) / sd[k])
        })
        .collect()
}

fn accuracy(verdicts: &[bool], labels: &[u8]) -> f64 {
    verdicts
        .iter()
        .zip(labels)
        .filter(|(&v, &l)| v == (l != 0))
        .count() as f64
        / labels.len() as f64
}

fn agreement(a: &[bool], b: &[bool]) -> f64 {
    a.iter().zip(b).filter(|(x, y)| x == y).count() as f64 / a.len() as f64
}

fn main() {
    let sizes: Vec<usize> = std::env::var("BENCH_SVM_ROWS")
        .unwrap_or_else(|_| "300,1000".into())
        .split(',')
        .map(|s| s.trim().parse().expect("BENCH_SVM_ROWS"))
        .collect();
    let width: usize = std::env::var("BENCH_SVM_FEATURES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2048);
    let n_test = 300;
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build_global()
        .ok();
    let data = std::env::var_os("BENCH_SVM_DATA").map(|p| {
        let f = Features::open(Path::new(&p)).expect("BENCH_SVM_DATA: a features file");
        println!("rows from {} ({} × {})", Path::new(&p).display(), f.n, f.f);
        f
    });
    let width = data.as_ref().map_or(width, |d| d.f);
    println!(
        "SE-SVM candidates, {width} features, C = 1, γ = 1/{width}, {n_test} test rows, 2 threads"
    );
    println!("| training rows | solver | fit (s) | test accuracy | verdicts as scikit-learn's |");
    println!("|---|---|---|---|---|");
    let smart_max: usize = std::env::var("BENCH_SVM_SMARTCORE_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    // Quiet panics: smartcore's are expected and reported in the table.
    std::panic::set_hook(Box::new(|_| {}));
    for &n_train in &sizes {
        let rows = n_train + n_test;
        let feats = match &data {
            Some(all) => {
                use rand::seq::SliceRandom;
                use rand::SeedableRng;
                let mut order: Vec<usize> = (0..all.n).collect();
                order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
                assert!(rows <= all.n, "{rows} rows asked, {} in the file", all.n);
                all.select(&order[..rows])
            }
            // A weak, spread signal: about 75 % accuracy is reachable, as on real features.
            None => Features::synthetic(rows, width, 32, 0.05, 5),
        };
        let width = feats.f;
        let train: Vec<usize> = (0..n_train).collect();
        let test: Vec<usize> = (n_train..rows).collect();
        let test_labels = &feats.labels[n_train..];
        let z = scaled(&feats, n_train);

        // scikit-learn, on the same scaled rows.
        let dir = tempfile::tempdir().unwrap();
        let raw: Vec<u8> = z.iter().flat_map(|v| v.to_le_bytes()).collect();
        std::fs::write(dir.path().join("z.f64"), raw).unwrap();
        std::fs::write(dir.path().join("y.u8"), &feats.labels).unwrap();
        let code = format!(
            r#"
import time, numpy as np
from sklearn.svm import SVC
d = {dir:?}
z = np.fromfile(d + "/z.f64", dtype="<f8").reshape({rows}, {width})
y = np.fromfile(d + "/y.u8", dtype=np.uint8)
t = time.perf_counter()
clf = SVC(C=1.0, gamma="auto", probability=True, random_state=0).fit(z[:{n_train}], y[:{n_train}])
s = time.perf_counter() - t
np.savetxt(d + "/p.txt", clf.predict_proba(z[{n_train}:])[:, 1])
print(s)
"#,
            dir = dir.path().display().to_string()
        );
        let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
        let out = Command::new(py)
            .args(["-c", &code])
            .env("OMP_NUM_THREADS", "2")
            .output()
            .expect("the project's .venv (scripts/setup.sh)");
        assert!(
            out.status.success(),
            "scikit-learn: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let sk_s: f64 = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
        let sk: Vec<bool> = std::fs::read_to_string(dir.path().join("p.txt"))
            .unwrap()
            .lines()
            .map(|l| l.trim().parse::<f64>().unwrap() >= 0.5)
            .collect();

        // Ours (scales inside).
        let t = Instant::now();
        let (model, scalars) = fit_svm(&feats, &train, &SvmConfig::default()).unwrap();
        let ours_s = t.elapsed().as_secs_f64();
        let ours: Vec<bool> = svm_probabilities(&model, &scalars, &feats, &test)
            .iter()
            .map(|&p| p >= 0.5)
            .collect();

        // linfa-svm: Gaussian kernel exp(−‖x − x'‖² / eps), eps = 1/γ; Platt probabilities.
        let x_train =
            ndarray16::Array2::from_shape_vec((n_train, width), z[..n_train * width].to_vec())
                .unwrap();
        let x_test =
            ndarray16::Array2::from_shape_vec((n_test, width), z[n_train * width..].to_vec())
                .unwrap();
        let y_train = ndarray16::Array1::from_iter(feats.labels[..n_train].iter().map(|&l| l != 0));
        let t = Instant::now();
        let linfa_model = linfa_svm::Svm::<f64, Pr>::params()
            .pos_neg_weights(1.0, 1.0)
            .gaussian_kernel(width as f64)
            .fit(&Dataset::new(x_train, y_train))
            .expect("linfa-svm fit");
        let linfa_s = t.elapsed().as_secs_f64();
        let linfa: Vec<bool> = linfa_model
            .predict(&x_test)
            .iter()
            .map(|p| *p >= Pr::new(0.5))
            .collect();

        // smartcore: RBF SVC with labels −1/1 (decisions; its SVC has no probabilities).
        use smartcore::linalg::basic::matrix::DenseMatrix;
        use smartcore::svm::svc::{SVCParameters, SVC};
        use smartcore::svm::Kernels;
        let rows_of = |from: usize, to: usize| -> Vec<Vec<f64>> {
            (from..to)
                .map(|i| z[i * width..(i + 1) * width].to_vec())
                .collect()
        };
        let sx_train = DenseMatrix::from_2d_vec(&rows_of(0, n_train)).unwrap();
        let sx_test = DenseMatrix::from_2d_vec(&rows_of(n_train, rows)).unwrap();
        let sy: Vec<i32> = feats.labels[..n_train]
            .iter()
            .map(|&l| if l != 0 { 1 } else { -1 })
            .collect();
        let params = SVCParameters::default()
            .with_c(1.0)
            .with_kernel(Kernels::rbf().with_gamma(1.0 / width as f64));
        let t = Instant::now();
        let mut smart_fit_s = None;
        let smart = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if n_train > smart_max {
                return Err(format!(
                    "skipped above {smart_max} rows (BENCH_SVM_SMARTCORE_MAX)"
                ));
            }
            let m = SVC::fit(&sx_train, &sy, &params).map_err(|e| e.to_string())?;
            let s = t.elapsed().as_secs_f64();
            smart_fit_s = Some(s);
            let p = m.predict(&sx_test).map_err(|e| e.to_string())?;
            Ok::<_, String>((s, p.iter().map(|&v| v > 0.0).collect::<Vec<bool>>()))
        }));

        let row = |name: &str, secs: f64, v: &[bool]| {
            println!(
                "| {n_train} | {name} | {secs:.2} | {:.3} | {:.3} |",
                accuracy(v, test_labels),
                agreement(v, &sk)
            );
        };
        row("ours (Gram matmul + SMO, Platt 5-fold CV)", ours_s, &ours);
        row(
            "linfa-svm 0.8.1 (Platt on the training set)",
            linfa_s,
            &linfa,
        );
        match smart {
            Ok(Ok((s, v))) => row("smartcore 0.7.0 (no probabilities)", s, &v),
            Ok(Err(e)) => println!("| {n_train} | smartcore 0.7.0 | {e} | | |"),
            Err(_) => match smart_fit_s {
                Some(s) => println!(
                    "| {n_train} | smartcore 0.7.0 | {s:.2}, then panicked in predict (\"A and B should have the same shape\") | | |"
                ),
                None => println!("| {n_train} | smartcore 0.7.0 | panicked in fit | | |"),
            },
        }
        row("scikit-learn SVC(probability=True)", sk_s, &sk);
    }
}
