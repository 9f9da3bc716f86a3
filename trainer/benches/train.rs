//! The trainer against its peers, side by side in one run on the same threads: ResNet-18 encoder
//! images/s at 288 × 288 (batch 16) vs PyTorch/torchvision, a pretraining step (the encoder with
//! its segmentation and affordance heads, forward + backward + Adam, 96 × 96, 8 instances = 32
//! camera stacks) vs the same network in PyTorch, SE-ANN seconds per epoch vs PyTorch, SE-SVM fit
//! seconds (scaling, RBF SVC, Platt CV) vs scikit-learn, on the same features. The peer also counts
//! the FLOPs of the encoder and of the training step (torch's FlopCounterMode) and measures the
//! machine's reachable peak (a 4096² fp32 matrix product on the same threads), so both sides are
//! also shown as a share of that peak.
//!
//! `cargo bench -p trainer --bench train` (env: `BENCH_ROWS` rows of features, default 1000;
//! `BENCH_FEATURES` their width, default 32768; `BENCH_THREADS`, default 2; `--features tch` for
//! burn's LibTorch backend, the backend it is then built with). The peers need the project's `.venv`
//! with torch, torchvision and scikit-learn (`scripts/setup.sh --torch`); without them glad's side
//! is printed alone. With `GLAD_BENCH_TOY` set every measure runs at toy size (what CI runs, so
//! that the bench keeps working; the figures then mean nothing).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use burn::nn::loss::{CrossEntropyLossConfig, MseLoss, Reduction};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use glad::estimator::encoder::Encoder;
use trainer::features::Features;
use trainer::heads::{fit_ann, AnnConfig};
use trainer::pretrain::{PretrainNet, SEG_CLASSES, SEG_STRIDE};
use trainer::svm::{fit_svm, SvmConfig};

/// Image side (px) of the pretraining-step measure.
const STEP_SIZE: usize = 96;
/// Affordance values per frame.
const AFFORDANCES: usize = 10;

/// Instances per second of pretraining steps of `step_batch` instances: forward, both losses,
/// backward, Adam.
fn pretrain_steps_per_s(step_batch: usize, repeats: usize) -> f64 {
    let device = glad::estimator::default_device().autodiff();
    device.seed(0);
    let mut net = PretrainNet::new(STEP_SIZE, AFFORDANCES, false, &device);
    let mut optim: ModuleOptimizer = AdamConfig::new().init();
    let uniform = burn::tensor::Distribution::Uniform(0.0, 1.0);
    let x = Tensor::<5>::random([step_batch, 4, 12, STEP_SIZE, STEP_SIZE], uniform, &device);
    let cells = step_batch * 4 * 4 * (STEP_SIZE / SEG_STRIDE).pow(2);
    let seg: Vec<i64> = (0..cells).map(|i| (i * 7 % SEG_CLASSES) as i64).collect();
    let seg = Tensor::<1, Int>::from_data(TensorData::new(seg, [cells]), &device);
    let aff = Tensor::<2>::random([step_batch, 4 * AFFORDANCES], uniform, &device);
    let direction = Tensor::<2>::zeros([step_batch, 2], &device);
    let ce = CrossEntropyLossConfig::new().init(&device);
    let mut step = |net: PretrainNet| {
        // The authors' objective: the label head's logits are left out of the loss.
        let (s, a, _) = net.forward(x.clone(), direction.clone(), true);
        let loss = ce.forward(s.expect("segmentation logits"), seg.clone())
            + MseLoss::new().forward(a, aff.clone(), Reduction::Mean);
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        let net = optim.step(1e-3, net, grads);
        let _ = loss.into_scalar::<f32>();
        net
    };
    net = step(net);
    let t = Instant::now();
    for _ in 0..repeats {
        net = step(net);
    }
    (step_batch * repeats) as f64 / t.elapsed().as_secs_f64()
}

/// The allocator `glad-train` runs with, so that the bench measures what the binary does.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let toy = std::env::var_os("GLAD_BENCH_TOY").is_some();
    let threads = env("BENCH_THREADS", 2);
    let rows = env("BENCH_ROWS", if toy { 40 } else { 1000 });
    let width = env("BENCH_FEATURES", if toy { 1024 } else { 32_768 });
    // Encoder: image side, batch, timed batches; instances per pretraining step.
    let (size, batch, repeats, step_batch) = if toy {
        (96usize, 2usize, 1usize, 1usize)
    } else {
        (288, 16, 3, 8)
    };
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
    let step_ips = pretrain_steps_per_s(step_batch, repeats);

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
    std::fs::write(dir.path().join("labels.u8"), labels).unwrap();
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

    let backend = glad::estimator::BACKEND;
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    let peer = Command::new(&py)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/peer.py"))
        .arg(dir.path())
        .args([
            threads.to_string(),
            size.to_string(),
            batch.to_string(),
            repeats.to_string(),
            STEP_SIZE.to_string(),
            step_batch.to_string(),
        ])
        .env("OMP_NUM_THREADS", threads.to_string())
        .output();
    let peer = match peer {
        Ok(out) if out.status.success() => out,
        failed => {
            let why = match failed {
                Ok(out) => String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("no message")
                    .to_string(),
                Err(e) => format!("{}: {e}", py.display()),
            };
            println!("trainer alone ({why}; the peers need scripts/setup.sh --torch), {threads} threads, {rows} × {width} features; burn backend {backend}");
            println!("| measure | glad (burn {backend} / own SMO) |");
            println!("|---|---|");
            println!("| encoder, {size}², batch {batch} (images/s) | {enc_ips:.1} |");
            println!("| pretraining step, {STEP_SIZE}², {step_batch} instances (instances/s) | {step_ips:.2} |");
            println!("| SE-ANN epoch, batch 16 (s) | {ann_s:.2} |");
            println!("| SE-SVM fit incl. Platt CV (s) | {svm_s:.2} |");
            return;
        }
    };
    let v: serde_json::Value = serde_json::from_slice(&peer.stdout).unwrap();
    let num = |k: &str| v[k].as_f64().unwrap();
    let (p_enc, p_step, p_ann, p_svm) = (
        num("encoder_images_per_s"),
        num("pretrain_instances_per_s"),
        num("ann_epoch_s"),
        num("svm_fit_s"),
    );
    // Share of the reachable peak: FLOPs per image (or instance) × rate ÷ the GEMM rate.
    let (peak, enc_flops, step_flops) = (
        num("peak_gflops"),
        num("encoder_gflop_per_image"),
        num("pretrain_gflop_per_instance"),
    );
    let share = |gflop: f64, rate: f64| 100.0 * gflop * rate / peak;
    println!("trainer vs peers, {threads} threads, {rows} × {width} features; burn backend {backend}; reachable peak (fp32 GEMM 4096², PyTorch) {peak:.0} GFLOP/s");
    println!("| measure | glad (burn {backend} / own SMO) | peer | glad ÷ peer speed |");
    println!("|---|---|---|---|");
    println!("| encoder, {size}², batch {batch} (images/s, higher is better; {enc_flops:.2} GFLOP an image) | {enc_ips:.1} ({:.0} % of peak) | {p_enc:.1} (PyTorch, {:.0} %) | {:.2}× |", share(enc_flops, enc_ips), share(enc_flops, p_enc), enc_ips / p_enc);
    println!("| pretraining step, {STEP_SIZE}², {step_batch} instances (instances/s; {step_flops:.2} GFLOP an instance) | {step_ips:.2} ({:.0} % of peak) | {p_step:.2} (PyTorch, {:.0} %) | {:.2}× |", share(step_flops, step_ips), share(step_flops, p_step), step_ips / p_step);
    println!("| SE-ANN epoch, batch 16 (s, lower is better) | {ann_s:.2} | {p_ann:.2} (PyTorch) | {:.2}× |", p_ann / ann_s);
    println!("| SE-SVM fit incl. Platt CV (s, lower is better) | {svm_s:.2} | {p_svm:.2} (scikit-learn) | {:.2}× |", p_svm / svm_s);
}
