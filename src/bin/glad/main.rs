//! The `glad` command line: parses the flags and dispatches to one file per subcommand. Maps,
//! merge trials, the planner and its simulations; errors print as one line and exit 1.

#![deny(missing_docs)]

mod estimates;
mod make_town;
mod map;
mod paper;
mod plan;
mod pricing;
mod sim_abstract;
mod sim_calibrate;
mod sim_full;
mod sim_merge;
mod trial;
mod trials;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "glad",
    version,
    about = "GLAD merge-safety toolkit: maps, traffic, labelled merge trials"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a map: roads, lanes, junctions, merge roads, POIs.
    Map(map::MapArgs),
    /// Run one merge trial.
    Trial(trial::TrialArgs),
    /// Run N merge trials spread over the merge roads and report the unsafe share.
    Trials(trials::TrialsArgs),
    /// Plan a service request with the GLAD layered planner.
    Plan(plan::PlanArgs),
    /// Simulations of GLAD and its baselines.
    Sim {
        #[command(subcommand)]
        kind: SimKind,
    },
    /// Print the default trial configuration as TOML.
    DefaultConfig,
    /// Print the authors' reference numbers: F1 per head and split, Fig. 5, Table I (`--json` for
    /// other tools).
    Paper(paper::PaperArgs),
    /// Regenerate the built-in town (`glad-town.xodr` and `glad-town.pois.toml`) into a folder.
    MakeTown(make_town::MakeTownArgs),
}

#[derive(Subcommand)]
enum SimKind {
    /// The abstract simulation (paper Fig. 5): jammed merges with probability λ, perception from
    /// confusion matrices (the authors' SE-ANN and SE-SVM counts), every method on the same seeds.
    Abstract(sim_abstract::AbstractArgs),
    /// The full simulation (paper Table I): the ego drives its plan through traffic with the
    /// motion layer; GLAD renders the IM before each merge and runs the exported estimator on it.
    Full(sim_full::FullArgs),
    /// Fit the exported estimators' P(unsafe) to the contacts that follow the world's own merges
    /// (TPAD's trips, every merge taken): writes `world-calibration.json` into each bundle, which
    /// the full simulation's posterior pricing uses.
    Calibrate(sim_calibrate::CalibrateArgs),
    /// Put the shard files of one `glad sim full --shard I/N` run together into its table.
    MergeFull(sim_merge::MergeArgs),
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Map(a) => map::run(a),
        Command::Trial(a) => trial::run(a),
        Command::Trials(a) => trials::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Sim {
            kind: SimKind::Abstract(a),
        } => sim_abstract::run(a),
        Command::Sim {
            kind: SimKind::Full(a),
        } => sim_full::run(a),
        Command::Sim {
            kind: SimKind::Calibrate(a),
        } => sim_calibrate::run(a),
        Command::Sim {
            kind: SimKind::MergeFull(a),
        } => sim_merge::run(a),
        Command::DefaultConfig => {
            print!("{}", glad::trial::TrialConfig::default().to_toml());
            Ok(())
        }
        Command::Paper(a) => paper::run(a),
        Command::MakeTown(a) => make_town::run(a),
    }
}

fn main() {
    glad::files::die_quietly_on_closed_pipe();
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
