//! The trainer against its peers, side by side in one run on the same threads: ResNet-18 encoder
//! images/s at 288 × 288 (batch 16) vs PyTorch/torchvision, SE-ANN seconds per epoch vs PyTorch,
//! SE-SVM fit seconds (scaling, RBF SVC, Platt CV) vs scikit-learn, on the same features.
//!
//! `cargo bench -p trainer --bench train` (env: `BENCH_ROWS` rows of features, default 1000;
//! `BENCH_FEATURES` their width, default 32768; `BENCH_THREADS`, default 2). Needs the project's
//! `.venv` with torch, torchvision and scikit-learn (`scripts/setup.sh --torch`).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use burn::prelude::*;
use glad::estimator::encoder::Encoder;
use trainer::features::Features;
use trainer::heads::{fit_ann, fit_svm, AnnConfig, SvmConfig};

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let threads = env("BENCH_THREADS", 2);
    let rows = env("BENCH_ROWS", 1000);
    let width = env("BENCH_FEATURES", 32_768);
    let (size, batch, repeats) = (288usize, 16usize, 3usize);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .ok();

    // Encoder forward, inference mode.
    let device = glad::estimator::default_device();
    let enc = Encoder::new(&device);
    let x = Tensor::<4>::random(
        [batch, 12, size, size],
        burn::tensor::Distribution::Uniform(0.0, 1.0),
        &device,
    );
    let _ = enc.maps(x.clone()).1.into_data();
    let t = Instant::now();
    for _ in 0..repeats {
        let _ = enc.maps(x.clone()).1.into_data();
    }
    let enc_ips = (batch * repeats) as f64 / t.elapsed().as_secs_f64();

    // Features with a learnable signal: the label shifts the mean of every 64th column.
    let feats = Features::synthetic(rows, width, 64, 0.5, 7);
    let (data, labels) = (&feats.data, &feats.labels);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("features.f32"),
        data.iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    std::fs::write(dir.path().join("labels.u8"), &labels).unwrap();
    std::fs::write(dir.path().join("shape.txt"), format!("{rows} {width}")).unwrap();
    let all: Vec<usize> = (0..rows).collect();
    let mut epoch_times = Vec::new();
    let mut last = Instant::now();
    fit_ann(
        &feats,
        &all,
        &AnnConfig {
            epochs: 2,
            ..AnnConfig::default()
        },
        |_, _| {
            epoch_times.push(last.elapsed().as_secs_f64());
            last = Instant::now();
        },
    )
    .unwrap();
    let ann_s = epoch_times[1];
    let t = Instant::now();
    fit_svm(&feats, &all, &SvmConfig::default()).unwrap();
    let svm_s = t.elapsed().as_secs_f64();

    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    let peer = Command::new(py)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/peer.py"))
        .arg(dir.path())
        .args([
            threads.to_string(),
            size.to_string(),
            batch.to_string(),
            repeats.to_string(),
        ])
        .env("OMP_NUM_THREADS", threads.to_string())
        .output()
        .expect("the project's .venv (scripts/setup.sh --torch)");
    assert!(
        peer.status.success(),
        "peer failed: {}",
        String::from_utf8_lossy(&peer.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&peer.stdout).unwrap();
    let (p_enc, p_ann, p_svm) = (
        v["encoder_images_per_s"].as_f64().unwrap(),
        v["ann_epoch_s"].as_f64().unwrap(),
        v["svm_fit_s"].as_f64().unwrap(),
    );
    println!("trainer vs peers, {threads} threads, {rows} × {width} features");
    println!("| measure | glad (burn flex / own SMO) | peer | glad ÷ peer speed |");
    println!("|---|---|---|---|");
    println!("| encoder, 288², batch {batch} (images/s, higher is better) | {enc_ips:.1} | {p_enc:.1} (PyTorch) | {:.2}× |", enc_ips / p_enc);
    println!("| SE-ANN epoch, batch 16 (s, lower is better) | {ann_s:.2} | {p_ann:.2} (PyTorch) | {:.2}× |", p_ann / ann_s);
    println!("| SE-SVM fit incl. Platt CV (s, lower is better) | {svm_s:.2} | {p_svm:.2} (scikit-learn) | {:.2}× |", p_svm / svm_s);
}
