//! `glad-train`, the command line over the trainer library: `pretrain`, `import-torch`,
//! `features`, `curves`, `ceiling`, `export`, `eval`.

#![deny(missing_docs)]

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use glad::estimator::bundle::{file_sha256, load_encoder};
use glad::estimator::manifest::EstimatorKind;
use trainer::ceiling::{
    affordance_features, check_rows_match, run_ceiling, CeilingConfig, CeilingModel, CEILING_HEAD,
};
use trainer::curves::{run_curves, CurvesConfig};
use trainer::data::ImData;
use trainer::export::{eval, export};
use trainer::features::{extract, Existing, Features};
use trainer::heads::{AnnConfig, SvmConfig};
use trainer::pretrain::{pretrain, PretrainConfig};
use trainer::provenance::EncoderProvenance;
use trainer::splits::{SplitKind, TRAIN_SHARE};

/// The version line: the crate's version and the networks' backend it was built with.
fn version() -> &'static str {
    let line = format!(
        "{} (burn {})",
        env!("CARGO_PKG_VERSION"),
        glad::estimator::BACKEND
    );
    Box::leak(line.into_boxed_str())
}

#[derive(Parser)]
#[command(
    name = "glad-train",
    version = version(),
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

/// The splits and fractions of D_train a scoring run covers, shared by `curves` and `ceiling`.
#[derive(clap::Args, Clone)]
struct ScoringArgs {
    /// Split seed (also seeds the heads).
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Fractions k of k/6 to run (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    sixths: Vec<usize>,
    /// Splits to run.
    #[arg(long, value_delimiter = ',', default_value = "same-road,cross-road")]
    splits: Vec<SplitKind>,
}

impl ScoringArgs {
    /// Refuses a fraction k/6 outside 1..=6.
    fn checked(self) -> Result<Self> {
        if let Some(k) = self.sixths.iter().find(|&&k| k == 0 || k > 6) {
            anyhow::bail!("--sixths: {k} is not in 1..=6");
        }
        Ok(self)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Pretrain the encoder on segmentation + affordance targets of a dataset.
    Pretrain(PretrainArgs),
    /// Import the encoder from a PyTorch state_dict of the same architecture.
    ImportTorch(ImportTorchArgs),
    /// Extract the features of every IM of a dataset.
    Features(FeaturesArgs),
    /// F1 learning curves of both heads on both splits.
    Curves(CurvesArgs),
    /// The perception ceiling: F1 from the ground-truth affordances and the merge direction (what
    /// a perfect encoder would give the heads), on the curves' splits and sixths.
    Ceiling(CeilingArgs),
    /// Train a head on D_train and export its estimator bundle.
    Export(ExportArgs),
    /// Score an estimator bundle on a dataset.
    Eval(EvalArgs),
    /// Ship an export as a repository carries it: one shared encoder (half precision by
    /// default), the heads, and a SHA256SUMS that loading checks. Replaces OUT.
    Ship(ShipArgs),
    /// Rewrite DIR/SHA256SUMS over every file under DIR (after adding to a shipped directory).
    Checksums(ChecksumsArgs),
}

// The arguments of `glad-train ship`.
#[derive(clap::Args)]
struct ShipArgs {
    /// The export: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm).
    #[arg(long)]
    bundles: PathBuf,
    /// The shipped directory (replaced).
    #[arg(long)]
    out: PathBuf,
    /// The shared encoder's precision.
    #[arg(long, value_enum, default_value = "f16")]
    precision: ShipPrecision,
    /// The heads' precision (f16 halves an SE-SVM's support vectors, its bulk).
    #[arg(long, value_enum, default_value = "f32")]
    head_precision: ShipPrecision,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `--precision` of `glad-train ship`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum ShipPrecision {
    /// Half precision: half the bytes.
    F16,
    /// As trained.
    F32,
}

// The arguments of `glad-train checksums`.
#[derive(clap::Args)]
struct ChecksumsArgs {
    /// The directory.
    dir: PathBuf,
}

// The arguments of `glad-train pretrain`.
#[derive(clap::Args)]
struct PretrainArgs {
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
    /// Continue from the newest checkpoint in --out.
    #[arg(long)]
    resume: bool,
}

// The arguments of `glad-train import-torch`.
#[derive(clap::Args)]
struct ImportTorchArgs {
    /// `.pt` / `.pth` file.
    #[arg(long)]
    state_dict: PathBuf,
    /// Nested key holding the state_dict, if any.
    #[arg(long)]
    key: Option<String>,
    /// Output encoder record (burnpack).
    #[arg(long)]
    out: PathBuf,
}

// The arguments of `glad-train features`.
#[derive(clap::Args)]
struct FeaturesArgs {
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

// The arguments of `glad-train curves`.
#[derive(clap::Args)]
struct CurvesArgs {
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

// The arguments of `glad-train ceiling`.
#[derive(clap::Args)]
struct CeilingArgs {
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

// The arguments of `glad-train export`.
#[derive(clap::Args)]
struct ExportArgs {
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

// The arguments of `glad-train eval`.
#[derive(clap::Args)]
struct EvalArgs {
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

/// The heads' input from a features file: with the merge direction appended (taking it from the
/// source dataset when the file predates `/behavior`), or the image features alone.
fn head_input(mut f: Features, no_direction: bool, source: &std::path::Path) -> Result<Features> {
    if no_direction {
        return Ok(f);
    }
    if f.behaviors.len() != f.n && source.exists() {
        f.fill_behaviors_from(source)?;
    }
    f.with_direction()
}

fn main() {
    glad::files::die_quietly_on_closed_pipe();
    if let Err(e) = run() {
        eprintln!("glad-train: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    match Cli::parse().command {
        Command::Pretrain(a) => pretrain_command(a),
        Command::ImportTorch(a) => import_torch_command(a),
        Command::Features(a) => features_command(a),
        Command::Curves(a) => curves_command(a),
        Command::Ceiling(a) => ceiling_command(a),
        Command::Export(a) => export_command(a),
        Command::Eval(a) => eval_command(a),
        Command::Ship(a) => ship_command(a),
        Command::Checksums(a) => {
            let n = trainer::ship::write_all_checksums(&a.dir)?;
            println!("{}: {n} files", a.dir.join("SHA256SUMS").display());
            Ok(())
        }
    }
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

fn ship_command(a: ShipArgs) -> Result<()> {
    use glad::estimator::bundle::Precision;
    let precision = |p: ShipPrecision| match p {
        ShipPrecision::F16 => Precision::F16,
        ShipPrecision::F32 => Precision::F32,
    };
    let r = trainer::ship::ship(
        &a.bundles,
        &a.out,
        precision(a.precision),
        precision(a.head_precision),
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!(
            "{}: {} sharing encoder {:.12}… (from {:.12}…), {:.1} MB",
            r.out.display(),
            r.heads.join(", "),
            r.encoder_sha256,
            r.exported_encoder_sha256,
            r.bytes as f64 / 1e6
        );
    }
    Ok(())
}

fn pretrain_command(a: PretrainArgs) -> Result<()> {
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

fn import_torch_command(a: ImportTorchArgs) -> Result<()> {
    let ImportTorchArgs {
        state_dict,
        key,
        out,
    } = a;
    trainer::torch::import_torch(&state_dict, key.as_deref(), &out)?;
    println!("encoder: {}", out.display());
    Ok(())
}

fn features_command(a: FeaturesArgs) -> Result<()> {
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

fn curves_command(a: CurvesArgs) -> Result<()> {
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
    } else if source.exists() {
        let aff = affordance_features(&ImData::open(&source)?)?;
        check_rows_match(&aff, &f, &source)?;
        Some(aff)
    } else {
        eprintln!(
            "no perception ceiling: {} not found (pass --data, or --no-ceiling)",
            source.display()
        );
        None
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

fn ceiling_command(a: CeilingArgs) -> Result<()> {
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

fn export_command(a: ExportArgs) -> Result<()> {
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
    let ceiling = if source.exists() {
        let aff = affordance_features(&ImData::open(&source)?)?;
        check_rows_match(&aff, &f, &source)?;
        Some(aff)
    } else {
        eprintln!(
            "no perception ceiling in the bundles: {} not found",
            source.display()
        );
        None
    };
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
            ceiling.as_ref(),
            &dir,
        )
        .with_context(|| format!("exporting {}", kind.as_str()))?;
        println!(
            "{}: {} — test F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3} (TP {} TN {} FP {} FN {})",
            kind.as_str(), dir.display(), m.metrics.f1, m.metrics.precision, m.metrics.recall, m.metrics.accuracy,
            m.confusion.tp, m.confusion.tn, m.confusion.fp, m.confusion.fn_
        );
    }
    Ok(())
}

fn eval_command(a: EvalArgs) -> Result<()> {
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
