//! `glad-train`, the command line over the trainer library: parses the flags and dispatches to one
//! file per subcommand — `pretrain`, `import-torch`, `features`, `curves`, `ceiling`, `export`,
//! `eval`, `ship`, `checksums`; errors print as one line and exit 1.

#![deny(missing_docs)]

mod ceiling;
mod checksums;
mod curves;
mod eval;
mod export;
mod features;
mod import_torch;
mod pretrain;
mod shared;
mod ship;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// mimalloc instead of glibc's malloc: the training loops allocate and free tensors of the same
/// large sizes step after step (SE-ANN's 134 MB weight and its gradient, the optimizer's
/// buffers); glibc returns each to the kernel and maps it afresh, zeroed page by page, where
/// mimalloc hands the freed memory back out.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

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

#[derive(Subcommand)]
enum Command {
    /// Pretrain the encoder on segmentation + affordance targets of a dataset.
    Pretrain(pretrain::PretrainArgs),
    /// Import the encoder from a PyTorch state_dict of the same architecture.
    ImportTorch(import_torch::ImportTorchArgs),
    /// Extract the features of every IM of a dataset.
    Features(features::FeaturesArgs),
    /// F1 learning curves of both heads on both splits.
    Curves(curves::CurvesArgs),
    /// The perception ceiling: F1 from the ground-truth affordances and the merge direction (what
    /// a perfect encoder would give the heads), on the curves' splits and sixths.
    Ceiling(ceiling::CeilingArgs),
    /// Train a head on D_train and export its estimator bundle.
    Export(export::ExportArgs),
    /// Score an estimator bundle on a dataset.
    Eval(eval::EvalArgs),
    /// Ship an export as a repository carries it: one shared encoder (half precision by
    /// default), the heads, and a SHA256SUMS that loading checks. Replaces OUT.
    Ship(ship::ShipArgs),
    /// Rewrite DIR/SHA256SUMS over every file under DIR (after adding to a shipped directory).
    Checksums(checksums::ChecksumsArgs),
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
        Command::Pretrain(a) => pretrain::run(a),
        Command::ImportTorch(a) => import_torch::run(a),
        Command::Features(a) => features::run(a),
        Command::Curves(a) => curves::run(a),
        Command::Ceiling(a) => ceiling::run(a),
        Command::Export(a) => export::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Ship(a) => ship::run(a),
        Command::Checksums(a) => checksums::run(a),
    }
}
