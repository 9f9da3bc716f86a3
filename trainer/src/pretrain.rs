//! Pretraining the encoder on "implicit affordances", as the original encoder was trained, with the
//! simulator's exact targets: a segmentation decoder on each camera's trunk map (the six rendered
//! classes of each of the four frames, at 1/8 resolution) and a regression head on the instance's
//! features (lateral offset, relative yaw, gaps and relative speeds of the nearest vehicles in the
//! own and target lanes, per frame, each scaled to about unit range).
//!
//! The objective is weighted: `--segmentation-weight` and `--affordance-weight` (1 and 1 by default,
//! the authors' sum; a segmentation weight of 0 trains on affordances alone and leaves the decoder
//! out of the graph), and `--affordance-direction` gives the affordance head the merge direction
//! beside the features — half of the targets describe the *target* lane, which only the direction
//! names, so without it the head of a middle-lane instance is trained towards the mean of both sides.
//!
//! Optionally (`--label-weight W`, 0 by default: the authors' objective) a third target, the
//! merge label of the pretraining set's own instances: a small head on the features and the merge
//! direction, its binary cross-entropy weighted by W. The pretraining set is its own collection
//! (another seed, the scored set's cross-road test roads held out), so this stays leak-free; it
//! spends the pretraining set's labels on the encoder, which the authors' encoder never saw.
//!
//! `--init-encoder E` fine-tunes: the encoder starts from E's weights (the pretraining heads
//! fresh), and the provenance record keeps E's own, so the leak check counts what E saw as seen.
//!
//! Checkpoints every epoch (`epoch-NNN/`: model record, optimizer state, `state.toml`), `--resume`
//! from the newest, a progress bar with loss and rate, a loss-curve PNG, and `encoder.bpk` for the
//! feature extractor.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::interpolate::{Interpolate2d, Interpolate2dConfig, InterpolateMode};
use burn::nn::loss::{BinaryCrossEntropyLossConfig, CrossEntropyLossConfig, MseLoss, Reduction};
use burn::nn::{BatchNorm, BatchNormConfig, Linear, LinearConfig, PaddingConfig2d, Relu};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use burn::store::{BurnpackStore, HalfPrecisionAdapter, ModuleAdapter, ModuleSnapshot};
use glad::estimator::encoder::{
    feature_len, im_batch, trunk_map_size, Encoder, CAMERA_COUNT, FEATURE_CAMERA_ORDER,
    FRAME_COUNT, TRUNK_CHANNELS,
};
use glad::estimator::{direction_one_hot, DIRECTION_COLUMNS};
use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::data::ImData;
use crate::objective::Objective;
use crate::plot;
use crate::provenance::{rows_outside, EncoderProvenance, FineTunedFrom};
use crate::splits::TRAIN_SHARE;

/// The seed of the held-out dataset's cross-road split whose test roads pretraining avoids: the
/// curves' and exports' default (`--seed 42`); scoring with another split seed is checked again.
pub const HELD_OUT_SPLIT_SEED: u64 = 42;

/// Semantic classes the renderer writes.
pub const SEG_CLASSES: usize = 6;
/// Subsampling of the segmentation targets relative to the images.
pub const SEG_STRIDE: usize = 8;

/// Scale that brings each affordance to about unit range, by name.
fn affordance_scale(name: &str) -> f32 {
    match name {
        "lateral_offset_m" => 2.0,
        "relative_yaw_rad" => 0.5,
        n if n.ends_with("_gap_m") => 60.0,
        _ => 10.0,
    }
}

/// Per-camera segmentation decoder: 3×3 conv 512→128 + BN + ReLU, ×4 nearest upsampling, 1×1 conv
/// to 4 frames × 6 classes.
#[derive(Module, Debug)]
pub struct SegDecoder {
    conv: Conv2d,
    bn: BatchNorm,
    up: Interpolate2d,
    classify: Conv2d,
    relu: Relu,
}

impl SegDecoder {
    fn new(device: &Device) -> Self {
        Self {
            conv: Conv2dConfig::new([TRUNK_CHANNELS, 128], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(device),
            bn: BatchNormConfig::new(128).init(device),
            up: Interpolate2dConfig::new()
                .with_scale_factor(Some([4.0, 4.0]))
                .with_mode(InterpolateMode::Nearest)
                .init(),
            classify: Conv2dConfig::new([128, FRAME_COUNT * SEG_CLASSES], [1, 1]).init(device),
            relu: Relu::new(),
        }
    }

    /// # Shapes
    /// `[B·4, 512, h, w]` → `[B·4, 4 frames × 6 classes, 4h, 4w]`
    fn forward(&self, trunk: Tensor<4>) -> Tensor<4> {
        let x = self.relu.forward(self.bn.forward(self.conv.forward(trunk)));
        self.classify.forward(self.up.forward(x))
    }
}

/// Hidden width of the affordance and label heads.
const PRETRAIN_HEAD_HIDDEN: usize = 256;

/// The encoder with its pretraining heads.
#[derive(Module, Debug)]
pub struct PretrainNet {
    /// The encoder being trained.
    pub encoder: Encoder,
    seg: SegDecoder,
    aff_hidden: Linear,
    aff_out: Linear,
    /// Whether the affordance head takes features ‖ direction one-hot (else the features alone).
    #[module(skip)]
    affordance_direction: bool,
    /// The merge-label head on features ‖ direction one-hot (trained only with a label weight > 0).
    label_hidden: Linear,
    label_out: Linear,
    relu: Relu,
}

impl PretrainNet {
    /// A fresh network for `image_size` px images and `affordance_len` values per frame; with
    /// `affordance_direction` the affordance head also takes the merge direction.
    pub fn new(
        image_size: usize,
        affordance_len: usize,
        affordance_direction: bool,
        device: &Device,
    ) -> Self {
        let aff_in = feature_len(image_size)
            + if affordance_direction {
                DIRECTION_COLUMNS
            } else {
                0
            };
        Self {
            encoder: Encoder::new(device),
            seg: SegDecoder::new(device),
            aff_hidden: LinearConfig::new(aff_in, PRETRAIN_HEAD_HIDDEN).init(device),
            aff_out: LinearConfig::new(PRETRAIN_HEAD_HIDDEN, FRAME_COUNT * affordance_len)
                .init(device),
            label_hidden: LinearConfig::new(
                feature_len(image_size) + DIRECTION_COLUMNS,
                PRETRAIN_HEAD_HIDDEN,
            )
            .init(device),
            label_out: LinearConfig::new(PRETRAIN_HEAD_HIDDEN, 1).init(device),
            affordance_direction,
            relu: Relu::new(),
        }
    }

    /// Segmentation logits (when `segment`: the decoder is left out of the graph otherwise),
    /// affordance predictions and merge-label logits.
    ///
    /// # Shapes
    /// `[B, 4, 12, S, S]` images and `[B, 2]` direction one-hots → (`[B·4·4·(S/8)², 6]` logits,
    /// camera-major then frame, row-major pixels; `[B, 4·K]` affordances; `[B, 1]` label logits)
    pub fn forward(
        &self,
        x: Tensor<5>,
        direction: Tensor<2>,
        segment: bool,
    ) -> (Option<Tensor<2>>, Tensor<2>, Tensor<2>) {
        let [b, c, ch, h, w] = x.dims();
        let (trunk, reduced) = self.encoder.maps(x.reshape([b * c, ch, h, w]));
        let seg = segment.then(|| {
            let seg = self.seg.forward(trunk);
            let [_, _, sh, sw] = seg.dims();
            seg.reshape([b * c, FRAME_COUNT, SEG_CLASSES, sh, sw])
                .permute([0, 1, 3, 4, 2])
                .reshape([b * c * FRAME_COUNT * sh * sw, SEG_CLASSES])
        });
        let [_, rc, rh, rw] = reduced.dims();
        let feats = reduced.reshape([b, c * rc * rh * rw]);
        let aff_in = if self.affordance_direction {
            Tensor::cat(vec![feats.clone(), direction.clone()], 1)
        } else {
            feats.clone()
        };
        let aff = self
            .aff_out
            .forward(self.relu.forward(self.aff_hidden.forward(aff_in)));
        let label = self.label_out.forward(
            self.relu.forward(
                self.label_hidden
                    .forward(Tensor::cat(vec![feats, direction], 1)),
            ),
        );
        (seg, aff, label)
    }
}

/// Segmentation targets for a batch: per instance, per camera (feature order), per frame, the class
/// at the centre of every 8×8 cell — the order of [`PretrainNet::forward`]'s logits.
pub fn seg_targets(segs: &[Vec<u8>], image_size: usize) -> Vec<i64> {
    let s = image_size;
    let m = trunk_map_size(s) * 4;
    let mut out = Vec::with_capacity(segs.len() * CAMERA_COUNT * FRAME_COUNT * m * m);
    for seg in segs {
        for &cam in &FEATURE_CAMERA_ORDER {
            for frame in 0..FRAME_COUNT {
                let img = &seg[(frame * CAMERA_COUNT + cam) * s * s..][..s * s];
                for r in 0..m {
                    for col in 0..m {
                        let (y, x) = (
                            (r * SEG_STRIDE + SEG_STRIDE / 2).min(s - 1),
                            (col * SEG_STRIDE + SEG_STRIDE / 2).min(s - 1),
                        );
                        out.push(img[y * s + x].min(SEG_CLASSES as u8 - 1) as i64);
                    }
                }
            }
        }
    }
    out
}

/// Options of a pretraining run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PretrainConfig {
    /// Epochs.
    pub epochs: usize,
    /// Instances per batch (each 4 camera stacks).
    pub batch: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Train on the first this many instances only (0 = all).
    pub max_instances: usize,
    /// Shuffling and initialisation seed.
    pub seed: u64,
    /// The dataset to be scored later whose instances and cross-road test roads pretraining must
    /// not see (the leak-free protocol, [`crate::provenance`]); `None` uses every instance.
    #[serde(default)]
    pub held_out: Option<String>,
    /// The encoder whose weights the network starts from (`--init-encoder`: a fine-tune, the
    /// pretraining heads fresh); `None` starts from random weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_encoder: Option<String>,
    /// What it optimises (flattened: its fields sit beside the others in `state.toml`).
    #[serde(flatten)]
    pub objective: Objective,
}

/// What is kept after each epoch.
#[derive(Debug, Clone, Serialize, Deserialize, Default)]
struct PretrainState {
    config: Option<PretrainConfig>,
    dataset: String,
    epochs_done: usize,
    /// Mean loss per epoch: (total, segmentation, affordance).
    epoch_loss: Vec<[f64; 3]>,
    /// Mean merge-label cross-entropy per epoch (unweighted; recorded also at weight 0).
    #[serde(default)]
    epoch_label_loss: Vec<f64>,
    /// Loss of every batch, in order.
    batch_loss: Vec<f64>,
}

/// The half-precision copy of an epoch's model in its checkpoint directory: enough, with
/// `state.toml`, to resume on another machine (the optimizer's moments then start afresh).
pub const HALF_MODEL_FILE: &str = "model-f16.bpk";

fn epoch_dir(out: &Path, epoch: usize) -> PathBuf {
    out.join(format!("epoch-{epoch:03}"))
}

/// Pretrains on `data`, writing checkpoints, `loss.png`, `loss.csv` and `encoder.bpk` under `out`.
/// Returns the path of `encoder.bpk`.
pub fn pretrain(data: &ImData, cfg: &PretrainConfig, out: &Path, resume: bool) -> Result<PathBuf> {
    cfg.objective.check()?;
    let device = glad::estimator::default_device().autodiff();
    device.seed(cfg.seed);
    let s = data.image_size();
    glad::estimator::encoder::check_image_size(s)
        .with_context(|| format!("{}: cannot pretrain on it", data.file.path().display()))?;
    let rows = pretraining_rows(data, cfg)?;
    if cfg.batch == 0 || cfg.epochs == 0 {
        bail!("pretrain: --batch and --epochs must be at least 1");
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut model = PretrainNet::new(
        s,
        data.affordance_len,
        cfg.objective.affordance_direction,
        &device,
    );
    let mut optim: ModuleOptimizer = AdamConfig::new().init();
    let mut state = PretrainState {
        config: Some(cfg.clone()),
        dataset: data.file.path().display().to_string(),
        ..Default::default()
    };
    if resume {
        optim = resume_from_checkpoint(out, cfg, &mut model, optim, &mut state)?;
    }
    if let (Some(init), 0) = (&cfg.init_encoder, state.epochs_done) {
        model.encoder = glad::estimator::bundle::load_encoder(Path::new(init), &device)
            .with_context(|| format!("pretrain --init-encoder {init}"))?;
        eprintln!("fine-tuning the encoder of {init}");
    }
    let targets = Targets::new(data, &device)?;
    let batches_per_epoch = rows.len().div_ceil(cfg.batch);
    for epoch in state.epochs_done + 1..=cfg.epochs {
        let (trained, mean) =
            train_epoch(&targets, cfg, &rows, epoch, model, &mut optim, &mut state)?;
        model = trained;
        state
            .epoch_loss
            .push([mean.total, mean.segmentation, mean.affordance]);
        state.epoch_label_loss.push(mean.label);
        state.epochs_done = epoch;
        save_checkpoint(out, epoch, &model, &optim, &state)?;
        plot::loss_curve(&out.join("loss.png"), &state.batch_loss, batches_per_epoch)?;
        write_loss_csv(&out.join("loss.csv"), &state)?;
    }
    save_encoder(data, cfg, &rows, &model, out)
}

/// The rows pretraining uses: every instance, or — with a held-out dataset — those outside its
/// instances and its cross-road test roads; the first `max_instances` of them when that is set.
fn pretraining_rows(data: &ImData, cfg: &PretrainConfig) -> Result<Vec<usize>> {
    let mut rows: Vec<usize> = match &cfg.held_out {
        None => (0..data.len()).collect(),
        Some(h) => {
            let held = ImData::open(Path::new(h))?;
            let rows = rows_outside(data, &held, TRAIN_SHARE, HELD_OUT_SPLIT_SEED)?;
            if rows.is_empty() {
                bail!(
                    "{}: no instance lies on the training roads of {h}'s cross-road split outside its instances",
                    data.file.path().display()
                );
            }
            eprintln!(
                "pretraining on {} of {} instances: {h}'s instances and cross-road test roads held out",
                rows.len(),
                data.len()
            );
            rows
        }
    };
    if cfg.max_instances > 0 {
        rows.truncate(cfg.max_instances);
    }
    Ok(rows)
}

/// Loads the newest checkpoint under `out` into `model`, `state` and the returned optimizer, when
/// there is one; refuses a checkpoint made with other options (only the epoch count may grow).
fn resume_from_checkpoint(
    out: &Path,
    cfg: &PretrainConfig,
    model: &mut PretrainNet,
    optim: ModuleOptimizer,
    state: &mut PretrainState,
) -> Result<ModuleOptimizer> {
    let Some(last) = (1..=cfg.epochs)
        .rev()
        .map(|e| epoch_dir(out, e))
        .find(|d| d.join("state.toml").exists())
    else {
        return Ok(optim);
    };
    let text = std::fs::read_to_string(last.join("state.toml"))?;
    *state =
        toml::from_str(&text).with_context(|| format!("{}: bad state.toml", last.display()))?;
    let same = state.config.as_ref().is_some_and(|c| {
        PretrainConfig {
            epochs: cfg.epochs,
            ..c.clone()
        } == *cfg
    });
    if !same {
        bail!("{}: checkpoint was made with other options ({:?}); rerun with those or without --resume", last.display(), state.config);
    }
    // A checkpoint from before the label head existed lacks its weights; at weight 0 they are
    // never trained, so that checkpoint still resumes. A checkpoint carried as its half-precision
    // copy alone (as a repository keeps a long run's last stage) is widened back to f32.
    let full = last.join("model.bpk");
    let mut store = if full.exists() {
        BurnpackStore::from_file(full)
    } else {
        BurnpackStore::from_file(last.join(HALF_MODEL_FILE))
            .with_from_adapter(HalfPrecisionAdapter::new())
    }
    .allow_partial(!cfg.objective.labels());
    model
        .load_from(&mut store)
        .with_context(|| format!("{}: bad model record", last.display()))?;
    let optim = if last.join("optim.bin").exists() {
        optim
            .load(last.join("optim.bin"))
            .map_err(|e| anyhow::anyhow!("{}: bad optimizer state: {e:?}", last.display()))?
    } else {
        eprintln!(
            "{}: no optimizer state (a carried checkpoint): Adam's moments start afresh",
            last.display()
        );
        optim
    };
    state.config = Some(cfg.clone());
    eprintln!(
        "resuming after epoch {} from {}",
        state.epochs_done,
        last.display()
    );
    Ok(optim)
}

/// What every batch's targets and losses are made from: the dataset, its merge directions, the
/// affordances' scales and the three losses.
struct Targets<'a> {
    data: &'a ImData,
    device: Device,
    behaviors: Vec<u8>,
    scales: Vec<f32>,
    ce: burn::nn::loss::CrossEntropyLoss,
    mse: MseLoss,
    bce: burn::nn::loss::BinaryCrossEntropyLoss,
}

/// One batch's (or an epoch's mean) loss terms: the weighted total and each term unweighted
/// (NaN for a term the objective leaves out).
#[derive(Debug, Clone, Copy, Default)]
struct Loss {
    total: f64,
    segmentation: f64,
    affordance: f64,
    label: f64,
}

impl<'a> Targets<'a> {
    fn new(data: &'a ImData, device: &Device) -> Result<Self> {
        let behaviors = data
            .file
            .behaviors()
            .with_context(|| format!("{}: /behavior", data.file.path().display()))?;
        if behaviors.len() != data.len() {
            bail!(
                "{}: /behavior has {} rows for {} instances",
                data.file.path().display(),
                behaviors.len(),
                data.len()
            );
        }
        let scales = data
            .file
            .meta()
            .affordance_names
            .iter()
            .map(|n| affordance_scale(n))
            .collect();
        Ok(Self {
            data,
            device: device.clone(),
            behaviors,
            scales,
            ce: CrossEntropyLossConfig::new().init(device),
            mse: MseLoss::new(),
            bce: BinaryCrossEntropyLossConfig::new()
                .with_logits(true)
                .init(device),
        })
    }

    /// The scaled affordance targets of `chunk`, `[batch, frames × K]`.
    fn affordances(&self, chunk: &[usize]) -> Tensor<2> {
        let k = self.data.affordance_len;
        let mut aff = Vec::with_capacity(chunk.len() * FRAME_COUNT * k);
        for &i in chunk {
            for (j, v) in self.data.affordances[i * FRAME_COUNT * k..][..FRAME_COUNT * k]
                .iter()
                .enumerate()
            {
                aff.push(v / self.scales[j % k]);
            }
        }
        Tensor::<2>::from_data(
            TensorData::new(aff, [chunk.len(), FRAME_COUNT * k]),
            &self.device,
        )
    }

    /// The merge directions of `chunk`, one-hot, `[batch, DIRECTION_COLUMNS]`.
    fn directions(&self, chunk: &[usize]) -> Tensor<2> {
        let direction: Vec<f32> = chunk
            .iter()
            .flat_map(|&i| direction_one_hot(self.behaviors[i]))
            .collect();
        Tensor::<2>::from_data(
            TensorData::new(direction, [chunk.len(), DIRECTION_COLUMNS]),
            &self.device,
        )
    }

    /// The merge labels of `chunk`, `[batch, 1]`.
    fn labels(&self, chunk: &[usize]) -> Tensor<2, Int> {
        let labels: Vec<i64> = chunk.iter().map(|&i| self.data.labels[i] as i64).collect();
        Tensor::<2, Int>::from_data(TensorData::new(labels, [chunk.len(), 1]), &self.device)
    }

    /// The forward pass of `chunk` and its loss (the graph to differentiate) with the terms'
    /// values. At segmentation weight 0 the decoder is not in the graph (affordances only); at
    /// label weight 0 the label head is not (the authors' objective, same steps).
    fn batch_loss(
        &self,
        model: &PretrainNet,
        objective: &Objective,
        chunk: &[usize],
    ) -> Result<(Tensor<1>, Loss)> {
        let s = self.data.image_size();
        let segment = objective.segments();
        let ims = self.data.ims(chunk)?;
        let refs: Vec<&[u8]> = ims.iter().map(|v| v.as_slice()).collect();
        let x = im_batch(&refs, s, &self.device);
        let seg_target = if segment {
            let seg_t = seg_targets(&self.data.segmentations(chunk)?, s);
            let seg_n = seg_t.len();
            Some(Tensor::<1, Int>::from_data(
                TensorData::new(seg_t, [seg_n]),
                &self.device,
            ))
        } else {
            None
        };
        let aff_target = self.affordances(chunk);
        let direction = self.directions(chunk);
        let label_target = self.labels(chunk);
        let (seg_logits, aff_pred, label_logits) = model.forward(x, direction, segment);
        let l_aff = self.mse.forward(aff_pred, aff_target, Reduction::Mean);
        let mut loss = l_aff.clone().mul_scalar(objective.affordance_weight);
        let segmentation = match seg_logits.zip(seg_target) {
            Some((logits, target)) => {
                let l_seg = self.ce.forward(logits, target);
                loss = loss + l_seg.clone().mul_scalar(objective.segmentation_weight);
                l_seg.into_scalar::<f32>() as f64
            }
            None => f64::NAN,
        };
        let label = if objective.labels() {
            let l_label = self.bce.forward(label_logits, label_target);
            loss = loss + l_label.clone().mul_scalar(objective.label_weight);
            l_label.into_scalar::<f32>() as f64
        } else {
            f64::NAN
        };
        let total = loss.clone().into_scalar::<f32>() as f64;
        let affordance = l_aff.into_scalar::<f32>() as f64;
        Ok((
            loss,
            Loss {
                total,
                segmentation,
                affordance,
                label,
            },
        ))
    }
}

/// One epoch over `rows` in the epoch's shuffled order: a step per batch, each batch's loss
/// recorded in `state`, a progress bar, and the epoch's mean loss reported. Returns the trained
/// model and the epoch's mean loss terms.
fn train_epoch(
    targets: &Targets<'_>,
    cfg: &PretrainConfig,
    rows: &[usize],
    epoch: usize,
    mut model: PretrainNet,
    optim: &mut ModuleOptimizer,
    state: &mut PretrainState,
) -> Result<(PretrainNet, Loss)> {
    let n = rows.len();
    let mut order = rows.to_vec();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(
        cfg.seed ^ (epoch as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    ));
    let bar = ProgressBar::new(n as u64).with_style(
        ProgressStyle::with_template(
            "pretrain epoch {prefix} [{bar:30}] {pos}/{len} {msg} {per_sec} eta {eta}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("{epoch}/{}", cfg.epochs));
    let mut sum = Loss::default();
    let started = Instant::now();
    for chunk in order.chunks(cfg.batch) {
        let (loss, l) = targets.batch_loss(&model, &cfg.objective, chunk)?;
        if !l.total.is_finite() {
            bail!("pretrain: the loss diverged (NaN) in epoch {epoch}; lower --lr");
        }
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(cfg.lr, model, grads);
        let w = chunk.len() as f64;
        sum.total += l.total * w;
        sum.segmentation += l.segmentation * w;
        sum.affordance += l.affordance * w;
        sum.label += l.label * w;
        state.batch_loss.push(l.total);
        bar.inc(chunk.len() as u64);
        bar.set_message(if cfg.objective.labels() {
            format!(
                "loss {:.3} (seg {:.3}, aff {:.3}, label {:.3})",
                l.total, l.segmentation, l.affordance, l.label
            )
        } else {
            format!(
                "loss {:.3} (seg {:.3}, aff {:.3})",
                l.total, l.segmentation, l.affordance
            )
        });
    }
    bar.finish_and_clear();
    let mean = Loss {
        total: sum.total / n as f64,
        segmentation: sum.segmentation / n as f64,
        affordance: sum.affordance / n as f64,
        label: sum.label / n as f64,
    };
    report_epoch(
        cfg,
        epoch,
        &mean,
        n as f64 / started.elapsed().as_secs_f64(),
        n.div_ceil(cfg.batch),
    );
    Ok((model, mean))
}

/// The epoch's line on stderr: its mean loss, each term with its weight, the rate and batches.
fn report_epoch(cfg: &PretrainConfig, epoch: usize, m: &Loss, rate: f64, batches: usize) {
    let o = &cfg.objective;
    let label_text = if o.labels() {
        format!(", label {:.4} × {}", m.label, o.label_weight)
    } else {
        String::new()
    };
    let seg_text = if o.segments() {
        format!(
            "segmentation {:.4} × {}, ",
            m.segmentation, o.segmentation_weight
        )
    } else {
        String::new()
    };
    eprintln!(
        "epoch {epoch}/{}: loss {:.4} ({seg_text}affordances {:.4} × {}{label_text}), {rate:.1} instances/s, {batches} batches",
        cfg.epochs, m.total, m.affordance, o.affordance_weight
    );
}

/// Writes `encoder.bpk` (the trained encoder's inference copy, without random parameter ids, so
/// the same weights give the same bytes) after its provenance: an `encoder.bpk` is only there
/// once the record of what it saw is.
fn save_encoder(
    data: &ImData,
    cfg: &PretrainConfig,
    rows: &[usize],
    model: &PretrainNet,
    out: &Path,
) -> Result<PathBuf> {
    let enc_path = out.join("encoder.bpk");
    let fine_tuned_from = match &cfg.init_encoder {
        None => None,
        Some(init) => {
            let path = Path::new(init);
            Some(FineTunedFrom {
                encoder: init.clone(),
                sha256: glad::estimator::bundle::file_sha256(path)
                    .with_context(|| format!("{init}: cannot read"))?,
                provenance: EncoderProvenance::load_for(path)?.map(Box::new),
            })
        }
    };
    EncoderProvenance {
        objective: cfg.objective,
        fine_tuned_from,
        ..EncoderProvenance::of_rows(data, rows, cfg.held_out.as_deref().map(Path::new))?
    }
    .save_for(&enc_path)?;
    glad::files::write_via_temp(
        &enc_path,
        |tmp| {
            let mut store = BurnpackStore::from_file(tmp)
                .overwrite(true)
                .with_to_adapter(glad::estimator::WithoutParamIds);
            model
                .encoder
                .clone()
                .valid()
                .save_into(&mut store)
                .map_err(|e| anyhow::anyhow!("{}: {e}", tmp.display()))
        },
        |_, e| e.into(),
    )?;
    Ok(enc_path)
}

fn save_checkpoint(
    out: &Path,
    epoch: usize,
    model: &PretrainNet,
    optim: &ModuleOptimizer,
    state: &PretrainState,
) -> Result<()> {
    let dir = epoch_dir(out, epoch);
    let tmp = out.join(format!(".epoch-{epoch:03}.tmp"));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp)?;
    let mut store = BurnpackStore::from_file(tmp.join("model.bpk")).overwrite(true);
    // A batch-norm running statistic keeps its latest update aside until it is next read or
    // updated, and a record holds only the committed value: the inference copy commits it, so the
    // checkpoint is the state the next batch would see and a resumed run continues bit for bit.
    let valid = model.valid();
    valid
        .save_into(&mut store)
        .map_err(|e| anyhow::anyhow!("{}: {e}", tmp.display()))?;
    // The half-precision copy a repository can carry (BatchNorm statistics stay f32), without
    // random parameter ids so that the same weights give the same bytes.
    let mut half = BurnpackStore::from_file(tmp.join(HALF_MODEL_FILE))
        .overwrite(true)
        .with_to_adapter(HalfPrecisionAdapter::new().chain(glad::estimator::WithoutParamIds));
    valid
        .save_into(&mut half)
        .map_err(|e| anyhow::anyhow!("{}: {e}", tmp.display()))?;
    optim
        .save(tmp.join("optim.bin"))
        .map_err(|e| anyhow::anyhow!("{}: {e:?}", tmp.display()))?;
    std::fs::write(tmp.join("state.toml"), toml::to_string(state)?)?;
    glad::files::replace_dir(&tmp, &dir).with_context(|| {
        format!(
            "{}: cannot move {} into place",
            dir.display(),
            tmp.display()
        )
    })
}

fn write_loss_csv(path: &Path, state: &PretrainState) -> Result<()> {
    let mut text = String::from("epoch,loss,segmentation,affordance,label\n");
    // A term left out of the objective (NaN) is an empty cell.
    let cell = |v: f64| {
        if v.is_finite() {
            format!("{v:.6}")
        } else {
            String::new()
        }
    };
    for (e, l) in state.epoch_loss.iter().enumerate() {
        // Empty for an epoch without the label target (weight 0, or a checkpoint from before it).
        let label = state
            .epoch_label_loss
            .get(e)
            .filter(|v| v.is_finite())
            .map(|v| format!("{v:.6}"))
            .unwrap_or_default();
        text += &format!("{},{:.6},{},{:.6},{label}\n", e + 1, l[0], cell(l[1]), l[2]);
    }
    std::fs::write(path, text)?;
    Ok(())
}
