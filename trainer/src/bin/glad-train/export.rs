//! `glad-train export`: trains each asked head (SE-ANN, SE-SVM) on D_train of a features file and
//! writes its estimator bundle for the planner, printing its test scores.

use std::path::PathBuf;

use anyhow::{Context, Result};
use glad::estimator::manifest::EstimatorKind;
use trainer::export::{export, HeadTraining};
use trainer::features::Features;
use trainer::splits::{SplitKind, TRAIN_SHARE};
use trainer::svm::SvmConfig;

use crate::shared::{ceiling_rows, head_input, AnnArgs};

// The arguments of `glad-train export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    #[arg(long)]
    features: PathBuf,
    /// The encoder the features came from.
    #[arg(long)]
    encoder: PathBuf,
    /// Which head(s).
    #[arg(long, value_delimiter = ',', default_value = "se-ann,se-svm")]
    heads: Vec<String>,
    /// Output directory; each head goes to OUT/<head>.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, value_enum, default_value = "same-road")]
    split: SplitKind,
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Export even when the encoder saw scored instances or cross-road test roads in
    /// pretraining (flagged on stderr).
    #[arg(long)]
    allow_leak: bool,
    /// A head on the image features alone, without the merge direction.
    #[arg(long)]
    no_direction: bool,
    #[command(flatten)]
    ann: AnnArgs,
}

/// Runs `glad-train export`.
pub fn run(a: ExportArgs) -> Result<()> {
    let ExportArgs {
        features,
        encoder,
        heads,
        out,
        split,
        seed,
        allow_leak,
        no_direction,
        ann,
    } = a;
    let f = Features::open(&features)?;
    f.guard_leak(&features, TRAIN_SHARE, seed, allow_leak)?;
    let source = PathBuf::from(&f.source);
    let f = head_input(f, no_direction, &source)?;
    let ceiling = ceiling_rows(&source, &f, "no perception ceiling in the bundles")?;
    for h in &heads {
        let kind = match h.as_str() {
            "se-ann" | "ann" => EstimatorKind::SeAnn,
            "se-svm" | "svm" => EstimatorKind::SeSvm,
            other => anyhow::bail!("--heads: unknown head `{other}` (se-ann, se-svm)"),
        };
        let dir = out.join(kind.as_str());
        let training = HeadTraining {
            split_kind: split,
            seed,
            ann: &ann.config(seed),
            svm: &SvmConfig {
                seed,
                ..SvmConfig::default()
            },
        };
        let m = export(&f, &encoder, kind, &training, ceiling.as_ref(), &dir)
            .with_context(|| format!("exporting {}", kind.as_str()))?;
        println!(
            "{}: {} — test F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3} (TP {} TN {} FP {} FN {})",
            kind.as_str(), dir.display(), m.metrics.f1, m.metrics.precision, m.metrics.recall, m.metrics.accuracy,
            m.confusion.tp, m.confusion.tn, m.confusion.fp, m.confusion.fn_
        );
    }
    Ok(())
}
