//! `glad-train ceiling`: the perception ceiling alone — F1 of a model fitted on a dataset's
//! ground-truth affordances and merge direction (what a perfect encoder would give the heads), on
//! the curves' splits and sixths, printed as text or JSON.

use std::path::PathBuf;

use anyhow::Result;
use trainer::ceiling::{
    affordance_features, run_ceiling, CeilingConfig, CeilingModel, CEILING_HEAD,
};
use trainer::data::ImData;
use trainer::splits::TRAIN_SHARE;
use trainer::svm::SvmConfig;

use crate::shared::{AnnArgs, ScoringArgs};

// The arguments of `glad-train ceiling`.
#[derive(clap::Args)]
pub struct CeilingArgs {
    /// IM dataset (only `/affordance`, `/behavior`, `/label` and `/road` are read).
    #[arg(long)]
    data: PathBuf,
    /// The model.
    #[arg(long, value_enum, default_value = "gbdt")]
    model: CeilingModel,
    #[command(flatten)]
    scoring: ScoringArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    ann: AnnArgs,
}

/// Runs `glad-train ceiling`.
pub fn run(a: CeilingArgs) -> Result<()> {
    let CeilingArgs {
        data,
        model,
        scoring,
        json,
        ann,
    } = a;
    let ScoringArgs {
        seed,
        sixths,
        splits,
    } = scoring.checked()?;
    let aff = affordance_features(&ImData::open(&data)?)?;
    let cfg = CeilingConfig {
        model,
        svm: SvmConfig {
            seed,
            ..SvmConfig::default()
        },
        ann: ann.config(seed),
        seed,
        train_share: TRAIN_SHARE,
        sixths,
        splits,
    };
    let points = run_ceiling(&aff, &cfg)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "data": data,
                "model": model,
                "inputs": aff.f,
                "points": points,
            }))?
        );
    } else {
        println!(
            "{CEILING_HEAD} ({model:?}, {} inputs: ground-truth affordances + direction) on {}:",
            aff.f,
            data.display()
        );
        for p in &points {
            println!(
                "  {:<10} {}/6 ({} train / {} test): F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3}",
                p.split, p.sixths, p.train_len, p.test_len, p.metrics.f1, p.metrics.precision, p.metrics.recall, p.metrics.accuracy
            );
        }
    }
    Ok(())
}
