//! The `glad-collect` command line.

#![deny(missing_docs)]

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

use collector::config::{CollectConfig, Preset};
use collector::run::{self, RunOptions, Shard};
use glad::map::Map;

#[derive(Parser)]
#[command(
    name = "glad-collect",
    version,
    about = "Collect labelled merge instances (4 frames × 4 cameras) into HDF5 IM datasets"
)]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    collect: CollectArgs,
}

#[derive(clap::Args)]
struct CollectArgs {
    /// Starting point of the settings.
    #[arg(long, value_enum, default_value = "quick")]
    preset: Preset,
    /// TOML file over the preset (see `glad-collect config`).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Instances in the run.
    #[arg(long)]
    count: Option<u64>,
    /// Image width and height (px).
    #[arg(long)]
    image_size: Option<u32>,
    /// Run seed.
    #[arg(long)]
    seed: Option<u64>,
    /// OpenDRIVE map (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Worker threads for simulation and compression (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Collect only shard I of N (contiguous blocks of instance indices).
    #[arg(long)]
    shard: Option<String>,
    /// Continue an interrupted run with the same settings.
    #[arg(long)]
    resume: bool,
    /// Output file (default: datasets/<preset>.h5, or datasets/<preset>.shard-I-of-N.h5).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the final report as JSON.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Merge the shard files of one run into one file, equal to a single run's.
    Merge {
        /// Output file.
        #[arg(long)]
        out: PathBuf,
        /// Shard files, in any order.
        shards: Vec<PathBuf>,
    },
    /// Write a 4 × 4 montage (frames × cameras) of one instance.
    Inspect {
        /// Dataset file.
        file: PathBuf,
        /// Instance index.
        #[arg(long, default_value_t = 0)]
        index: usize,
        /// Output PNG.
        #[arg(long)]
        png: PathBuf,
    },
    /// Count instances per road and behaviour.
    Stats {
        /// Dataset file.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Print the full configuration of a preset as TOML.
    Config {
        /// Preset.
        #[arg(long, value_enum, default_value = "quick")]
        preset: Preset,
    },
}

fn collect(a: CollectArgs) -> Result<()> {
    let cfg = settings(&a)?;
    let shard = a
        .shard
        .as_deref()
        .map(|s| Shard::parse(s).map_err(anyhow::Error::msg))
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let preset = a.preset.name();
    let out = a.out.clone().unwrap_or_else(|| {
        if shard == Shard::WHOLE {
            PathBuf::from(format!("datasets/{preset}.h5"))
        } else {
            PathBuf::from(format!(
                "datasets/{preset}.shard-{}-of-{}.h5",
                shard.index, shard.count
            ))
        }
    });
    let threads = a.threads.unwrap_or_else(glad::parallel::default_threads);
    let report = run::run(RunOptions {
        map: &map,
        config: &cfg,
        out: &out,
        shard,
        threads,
        resume: a.resume,
        progress: !a.quiet && !a.json,
        stop_after_parts: None,
    })?;
    let report = report.expect("a run without a part limit finishes");
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print_report(&report)
}

/// The run's settings: the preset, the TOML file over it, then the flags over both; checked.
fn settings(a: &CollectArgs) -> Result<CollectConfig> {
    let mut cfg = match &a.config {
        Some(p) => CollectConfig::load(p, a.preset)?,
        None => CollectConfig::preset(a.preset),
    };
    if let Some(c) = a.count {
        cfg.collect.count = c;
    }
    if let Some(s) = a.image_size {
        cfg.camera.image_size = s;
    }
    if let Some(s) = a.seed {
        cfg.collect.seed = s;
    }
    cfg.validate().map_err(anyhow::Error::msg)?;
    Ok(cfg)
}

/// Prints what a run wrote, with the file's unsafe shares per behavior and per road.
fn print_report(report: &collector::run::RunReport) -> Result<()> {
    let s = collector::inspect::stats(&report.out)?;
    if report.made_now == 0 {
        // A resumed run with nothing left to render: no rate or renderer to speak of.
        println!(
            "{} holds {} instances, all made by earlier runs ({:.2} MB/instance)",
            report.out.display(),
            report.count,
            report.bytes_per_instance / 1e6
        );
    } else {
        println!(
            "wrote {} instances to {} ({:.0} s, {:.2} instances/s, {:.2} MB/instance) on {}",
            report.count,
            report.out.display(),
            report.seconds,
            report.instances_per_s,
            report.bytes_per_instance / 1e6,
            report.adapter
        );
    }
    println!(
        "unsafe share {:.3}, collisions {:.3}, {} px",
        s.unsafe_share, s.collision_share, s.image_size
    );
    for g in &s.per_behavior {
        println!(
            "  {:<10} {:>6} instances, unsafe {:.2}",
            g.name, g.count, g.unsafe_share
        );
    }
    for g in &s.per_road {
        println!(
            "  road {:<8} {:>6} instances, unsafe {:.2}",
            g.name, g.count, g.unsafe_share
        );
    }
    Ok(())
}

fn run_cli(cli: Cli) -> Result<()> {
    match cli.command {
        None => collect(cli.collect),
        Some(Command::Merge { out, shards }) => {
            let n = run::merge(&out, &shards)?;
            println!(
                "merged {} shards, {n} instances, into {}",
                shards.len(),
                out.display()
            );
            Ok(())
        }
        Some(Command::Inspect { file, index, png }) => {
            collector::inspect::inspect(&file, index, &png)?;
            eprintln!("wrote {}", png.display());
            Ok(())
        }
        Some(Command::Stats { file, json }) => {
            let s = collector::inspect::stats(&file)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                println!(
                    "{}: {} instances from {}, {} px, unsafe share {:.3}",
                    file.display(),
                    s.count,
                    s.map,
                    s.image_size,
                    s.unsafe_share
                );
                for g in s.per_behavior.iter().chain(&s.per_road) {
                    println!(
                        "  {:<10} {:>6} instances, unsafe {:.2}",
                        g.name, g.count, g.unsafe_share
                    );
                }
            }
            Ok(())
        }
        Some(Command::Config { preset }) => {
            print!("{}", CollectConfig::preset(preset).to_toml());
            Ok(())
        }
    }
}

fn main() {
    glad::files::die_quietly_on_closed_pipe();
    // (No XDG_RUNTIME_DIR workaround: the renderer itself keeps Mesa's device-select layer from
    // probing Wayland on a headless machine, see glad::render's device setup.)
    if let Err(e) = run_cli(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
