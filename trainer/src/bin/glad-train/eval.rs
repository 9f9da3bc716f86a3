//! `glad-train eval`: scores an estimator bundle on a dataset (F1, precision, recall, accuracy,
//! calibration, and how much of the perception ceiling it recovers), optionally writing every
//! instance's P(unsafe) as CSV.

use std::path::PathBuf;

use anyhow::{Context, Result};
use trainer::export::eval;

// The arguments of `glad-train eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Bundle directory.
    #[arg(long)]
    estimator: PathBuf,
    /// IM dataset.
    #[arg(long)]
    data: PathBuf,
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Write every instance's P(unsafe) here (CSV: index, behavior, label, p_unsafe).
    #[arg(long)]
    probabilities: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `eval --probabilities`: one line per instance of `data`, in its order.
fn write_probabilities(csv: &std::path::Path, data: &std::path::Path, p: &[f32]) -> Result<()> {
    let file = glad::dataset::DatasetFile::open(data)?;
    let (indices, behaviors, labels) = (file.indices()?, file.behaviors()?, file.labels()?);
    let mut text = String::from("index,behavior,label,p_unsafe\n");
    for (i, p) in p.iter().enumerate() {
        text += &format!("{},{},{},{p}\n", indices[i], behaviors[i], labels[i]);
    }
    glad::files::write_whole(csv, text.as_bytes())
        .with_context(|| format!("{}: cannot write", csv.display()))
}

/// Runs `glad-train eval`.
pub fn run(a: EvalArgs) -> Result<()> {
    let EvalArgs {
        estimator,
        data,
        batch,
        probabilities,
        json,
    } = a;
    let r = eval(&estimator, &data, batch)?;
    if let Some(csv) = &probabilities {
        write_probabilities(csv, &data, &r.probabilities)?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{} on {} ({} instances): F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3} (TP {} TN {} FP {} FN {}); Brier {:.3}, ECE {:.3}",
            r.estimator.display(), r.data.display(), r.instances, r.f1, r.precision, r.recall, r.accuracy,
            r.confusion.tp, r.confusion.tn, r.confusion.fp, r.confusion.fn_, r.calibration.brier, r.calibration.ece
        );
        match r.test_split_ceiling {
            Some(c) => println!(
                "on its test split at export: F1 {:.3}; the perception ceiling (ground-truth affordances) on the same rows: F1 {:.3} — the encoder recovers {:.0} % of it",
                r.test_split.f1, c.f1, 100.0 * r.test_split.f1 / c.f1.max(1e-9)
            ),
            None => println!(
                "on its test split at export: F1 {:.3} (no ceiling recorded)",
                r.test_split.f1
            ),
        }
    }
    Ok(())
}
