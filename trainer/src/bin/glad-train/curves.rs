//! `glad-train curves`: the F1 learning curves of both heads on 1/6 … 6/6 of D_train in the
//! same-road and cross-road splits, with the perception ceiling drawn beside them, written to
//! `curves.csv`, `curves.json` and `f1-curves.png`.

use std::path::PathBuf;

use anyhow::Result;
use trainer::ceiling::CeilingModel;
use trainer::curves::{run_curves, CurvesConfig};
use trainer::features::Features;
use trainer::splits::TRAIN_SHARE;
use trainer::svm::SvmConfig;

use crate::shared::{ceiling_rows, head_input, AnnArgs, ScoringArgs};

// The arguments of `glad-train curves`.
#[derive(clap::Args)]
pub struct CurvesArgs {
    #[arg(long)]
    features: PathBuf,
    /// Output directory (curves.csv, curves.json, f1-curves.png).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    scoring: ScoringArgs,
    /// The IM dataset the features came from, for the perception ceiling drawn beside the
    /// heads (default: the features file's `source`, when it exists).
    #[arg(long)]
    data: Option<PathBuf>,
    /// The ceiling's model.
    #[arg(long, value_enum, default_value = "gbdt")]
    ceiling_model: CeilingModel,
    /// Leave the perception ceiling out.
    #[arg(long)]
    no_ceiling: bool,
    /// Heads on the image features alone, without the merge direction (to measure what
    /// the direction adds).
    #[arg(long)]
    no_direction: bool,
    /// Score even when the encoder saw scored instances or cross-road test roads in
    /// pretraining (flagged on stderr and in curves.json).
    #[arg(long)]
    allow_leak: bool,
    #[command(flatten)]
    ann: AnnArgs,
}

/// Runs `glad-train curves`.
pub fn run(a: CurvesArgs) -> Result<()> {
    let CurvesArgs {
        features,
        out,
        scoring,
        data,
        ceiling_model,
        no_ceiling,
        no_direction,
        allow_leak,
        ann,
    } = a;
    let ScoringArgs {
        seed,
        sixths,
        splits,
    } = scoring.checked()?;
    let f = Features::open(&features)?;
    let leak = f.guard_leak(&features, TRAIN_SHARE, seed, allow_leak)?;
    let source = data.unwrap_or_else(|| PathBuf::from(&f.source));
    let f = head_input(f, no_direction, &source)?;
    let ceiling = if no_ceiling {
        None
    } else {
        ceiling_rows(
            &source,
            &f,
            "no perception ceiling (pass --data, or --no-ceiling)",
        )?
    };
    let cfg = CurvesConfig {
        ann: ann.config(seed),
        svm: SvmConfig {
            seed,
            ..SvmConfig::default()
        },
        seed,
        train_share: TRAIN_SHARE,
        sixths,
        splits,
        ceiling: ceiling_model,
        allowed_leak: leak,
    };
    eprintln!(
        "heads' input: {} encoder features{}",
        f.encoder_len(),
        if f.direction {
            " + the merge direction (one-hot)"
        } else {
            " (no direction)"
        }
    );
    run_curves(&f, ceiling.as_ref(), &cfg, &out)?;
    println!(
        "curves: {}/curves.csv, curves.json, f1-curves.png",
        out.display()
    );
    Ok(())
}
