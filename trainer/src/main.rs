//! `glad-train`, the command line over the trainer library: `pretrain`, `import-torch`,
//! `features`, `curves`, `export`, `eval`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use glad::estimator::bundle::{file_sha256, load_encoder};
use glad::estimator::manifest::EstimatorKind;
use trainer::curves::{run_curves, CurvesConfig};
use trainer::data::ImData;
use trainer::export::{eval, export};
use trainer::features::{extract, Features};
use trainer::heads::{AnnConfig, SvmConfig};
use trainer::pretrain::{pretrain, PretrainConfig};
use trainer::splits::SplitKind;

#[derive(Parser)]
#[command(
    name = "glad-train",
    version,
    about = "Train GLAD's vision-based merge-safety estimators"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// SE-ANN options shared by `curves` and `export`.
#[derive(clap::Args, Clone)]
struct AnnArgs {
    /// SE-ANN hidden units.
    #[arg(long, default_value_t = 1024)]
    hidden: usize,
    /// SE-ANN epochs.
    #[arg(long, default_value_t = 50)]
    epochs: usize,
    /// SE-ANN batch size.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Adadelta learning rate.
    #[arg(long, default_value_t = 0.05)]
    lr: f64,
}

impl AnnArgs {
    fn config(&self, seed: u64) -> AnnConfig {
        AnnConfig {
            hidden: self.hidden,
            epochs: self.epochs,
            batch: self.batch,
            lr: self.lr,
            seed,
            ..AnnConfig::default()
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Pretrain the encoder on segmentation + affordance targets of a dataset.
    Pretrain {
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
        /// Continue from the newest checkpoint in --out.
        #[arg(long)]
        resume: bool,
    },
    /// Import the encoder from a PyTorch state_dict of the same architecture.
    ImportTorch {
        /// `.pt` / `.pth` file.
        #[arg(long)]
        state_dict: PathBuf,
        /// Nested key holding the state_dict, if any.
        #[arg(long)]
        key: Option<String>,
        /// Output encoder record (burnpack).
        #[arg(long)]
        out: PathBuf,
    },
    /// Extract the features of every IM of a dataset.
    Features {
        #[arg(long)]
        data: PathBuf,
        /// Encoder record (from `pretrain` or `import-torch`).
        #[arg(long)]
        encoder: PathBuf,
        /// Output features file (HDF5).
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 16)]
        batch: usize,
    },
    /// F1 learning curves of both heads on both splits.
    Curves {
        #[arg(long)]
        features: PathBuf,
        /// Output directory (curves.csv, curves.json, f1-curves.png).
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Fractions k of k/6 to run (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
        sixths: Vec<usize>,
        /// Splits to run.
        #[arg(long, value_delimiter = ',', default_value = "same-road,cross-road")]
        splits: Vec<SplitKind>,
        #[command(flatten)]
        ann: AnnArgs,
    },
    /// Train a head on D_train and export its estimator bundle.
    Export {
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
        #[command(flatten)]
        ann: AnnArgs,
    },
    /// Score an estimator bundle on a dataset.
    Eval {
        /// Bundle directory.
        #[arg(long)]
        estimator: PathBuf,
        /// IM dataset.
        #[arg(long)]
        data: PathBuf,
        #[arg(long, default_value_t = 16)]
        batch: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() {
    if let Err(e) = run() {
        eprintln!("glad-train: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Pretrain {
            data,
            out,
            epochs,
            batch,
            lr,
            max_instances,
            seed,
            resume,
        } => {
            let d = ImData::open(&data)?;
            let cfg = PretrainConfig {
                epochs,
                batch,
                lr,
                max_instances,
                seed,
            };
            let enc = pretrain(&d, &cfg, &out, resume)?;
            println!("encoder: {} (sha256 {})", enc.display(), file_sha256(&enc)?);
        }
        Command::ImportTorch {
            state_dict,
            key,
            out,
        } => {
            trainer::torch::import_torch(&state_dict, key.as_deref(), &out)?;
            println!("encoder: {}", out.display());
        }
        Command::Features {
            data,
            encoder,
            out,
            batch,
        } => {
            let d = ImData::open(&data)?;
            let device = glad::estimator::default_device();
            let enc = load_encoder(&encoder, &device)?;
            let sha = file_sha256(&encoder)?;
            extract(&d, &enc, &sha, batch, &out)?;
            println!(
                "features: {} ({} × {})",
                out.display(),
                d.len(),
                glad::estimator::encoder::feature_len(d.image_size())
            );
        }
        Command::Curves {
            features,
            out,
            seed,
            sixths,
            splits,
            ann,
        } => {
            let f = Features::open(&features)?;
            if let Some(k) = sixths.iter().find(|&&k| k == 0 || k > 6) {
                anyhow::bail!("--sixths: {k} is not in 1..=6");
            }
            let cfg = CurvesConfig {
                ann: ann.config(seed),
                svm: SvmConfig {
                    seed,
                    ..SvmConfig::default()
                },
                seed,
                train_share: 0.7,
                sixths,
                splits,
            };
            run_curves(&f, &cfg, &out)?;
            println!(
                "curves: {}/curves.csv, curves.json, f1-curves.png",
                out.display()
            );
        }
        Command::Export {
            features,
            encoder,
            heads,
            out,
            split,
            seed,
            ann,
        } => {
            let f = Features::open(&features)?;
            for h in &heads {
                let kind = match h.as_str() {
                    "se-ann" | "ann" => EstimatorKind::SeAnn,
                    "se-svm" | "svm" => EstimatorKind::SeSvm,
                    other => anyhow::bail!("--heads: unknown head `{other}` (se-ann, se-svm)"),
                };
                let dir = out.join(kind.as_str());
                let m = export(
                    &f,
                    &encoder,
                    kind,
                    split,
                    seed,
                    &ann.config(seed),
                    &SvmConfig {
                        seed,
                        ..SvmConfig::default()
                    },
                    &dir,
                )
                .with_context(|| format!("exporting {}", kind.as_str()))?;
                println!(
                    "{}: {} — test F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3} (TP {} TN {} FP {} FN {})",
                    kind.as_str(), dir.display(), m.metrics.f1, m.metrics.precision, m.metrics.recall, m.metrics.accuracy,
                    m.confusion.tp, m.confusion.tn, m.confusion.fp, m.confusion.fn_
                );
            }
        }
        Command::Eval {
            estimator,
            data,
            batch,
            json,
        } => {
            let r = eval(&estimator, &data, batch)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{} on {} ({} instances): F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3} (TP {} TN {} FP {} FN {})",
                    r.estimator.display(), r.data.display(), r.instances, r.f1, r.precision, r.recall, r.accuracy,
                    r.confusion.tp, r.confusion.tn, r.confusion.fp, r.confusion.fn_
                );
            }
        }
    }
    Ok(())
}
