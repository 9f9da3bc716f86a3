//! `glad-train features`: runs an encoder over every IM of a dataset and writes the features file
//! (HDF5), resumable from the parts of an interrupted extraction.

use std::path::PathBuf;

use anyhow::{Context, Result};
use glad::estimator::bundle::{file_sha256, load_encoder};
use trainer::data::ImData;
use trainer::features::{extract, Existing};
use trainer::provenance::EncoderProvenance;

// The arguments of `glad-train features`.
#[derive(clap::Args)]
pub struct FeaturesArgs {
    #[arg(long)]
    data: PathBuf,
    /// Encoder record (from `pretrain` or `import-torch`).
    #[arg(long)]
    encoder: PathBuf,
    /// Output features file (HDF5); an existing one is never overwritten.
    #[arg(long)]
    out: PathBuf,
    /// IMs per encoder batch.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Continue an interrupted extraction from its parts (`OUT.parts/`), or keep a finished `OUT`
    /// of the same encoder and dataset.
    #[arg(long)]
    resume: bool,
}

/// Runs `glad-train features`.
pub fn run(a: FeaturesArgs) -> Result<()> {
    let FeaturesArgs {
        data,
        encoder,
        out,
        batch,
        resume,
    } = a;
    let d = ImData::open(&data)?;
    glad::estimator::encoder::check_image_size(d.image_size())
        .with_context(|| format!("{}: cannot extract features", data.display()))?;
    let device = glad::estimator::default_device();
    let enc = load_encoder(&encoder, &device)?;
    let sha = file_sha256(&encoder)?;
    let provenance = EncoderProvenance::load_for(&encoder)?;
    let existing = if resume {
        Existing::Resume
    } else {
        Existing::Refuse
    };
    extract(&d, &enc, &sha, provenance.as_ref(), batch, &out, existing)?;
    println!(
        "features: {} ({} × {})",
        out.display(),
        d.len(),
        glad::estimator::encoder::feature_len(d.image_size())
    );
    Ok(())
}
