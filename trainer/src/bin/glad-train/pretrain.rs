//! `glad-train pretrain`: pretrains the encoder on a dataset's segmentation and affordance
//! targets (optionally its merge labels), checkpointing every epoch, and prints the path and
//! SHA-256 of the `encoder.bpk` it writes.

use std::path::PathBuf;

use anyhow::Result;
use glad::estimator::bundle::file_sha256;
use trainer::data::ImData;
use trainer::pretrain::{pretrain, PretrainConfig};

// The arguments of `glad-train pretrain`.
#[derive(clap::Args)]
pub struct PretrainArgs {
    /// IM dataset (with /segmentation).
    #[arg(long)]
    data: PathBuf,
    /// Output directory (checkpoints, loss.png, encoder.bpk).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    /// Instances per batch.
    #[arg(long, default_value_t = 8)]
    batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    lr: f64,
    /// Train on the first N instances only (0 = all).
    #[arg(long, default_value_t = 0)]
    max_instances: usize,
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// The dataset the encoder will be scored on: its instances and the test roads of its
    /// cross-road split are left out of pretraining (the leak-free protocol; recorded in
    /// OUT/encoder.toml).
    #[arg(long)]
    held_out: Option<PathBuf>,
    /// Weight of a third target, the merge label of the pretraining set's own instances
    /// (binary cross-entropy of a small head on the features and the merge direction).
    /// 0 = the authors' objective (segmentation + affordances only).
    #[arg(long, default_value_t = 0.0)]
    label_weight: f64,
    /// Weight of the segmentation loss (1 = the authors'; 0 = affordances only).
    #[arg(long, default_value_t = 1.0)]
    segmentation_weight: f64,
    /// Weight of the affordance regression loss (1 = the authors').
    #[arg(long, default_value_t = 1.0)]
    affordance_weight: f64,
    /// Give the affordance head the merge direction beside the features (the target-lane
    /// affordances depend on it).
    #[arg(long)]
    affordance_direction: bool,
    /// Start from this encoder's weights (`encoder.bpk`, f32 or f16) instead of random ones: a
    /// fine-tune. Its provenance (`encoder.toml`, when it has one) is kept in OUT/encoder.toml.
    #[arg(long)]
    init_encoder: Option<PathBuf>,
    /// Continue from the newest checkpoint in --out.
    #[arg(long)]
    resume: bool,
}

/// Runs `glad-train pretrain`.
pub fn run(a: PretrainArgs) -> Result<()> {
    let PretrainArgs {
        data,
        out,
        epochs,
        batch,
        lr,
        max_instances,
        seed,
        held_out,
        label_weight,
        segmentation_weight,
        affordance_weight,
        affordance_direction,
        init_encoder,
        resume,
    } = a;
    let d = ImData::open(&data)?;
    let cfg = PretrainConfig {
        epochs,
        batch,
        lr,
        max_instances,
        seed,
        held_out: held_out.map(|p| p.display().to_string()),
        init_encoder: init_encoder.map(|p| p.display().to_string()),
        objective: trainer::objective::Objective {
            label_weight,
            segmentation_weight,
            affordance_weight,
            affordance_direction,
        },
    };
    let enc = pretrain(&d, &cfg, &out, resume)?;
    println!("encoder: {} (sha256 {})", enc.display(), file_sha256(&enc)?);
    Ok(())
}
