//! The `glad` command line: inspect maps, run single merge trials and batches of them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use glad::map::Map;
use glad::trial::{self, batch, Behavior, TrialConfig, TrialSpec};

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
    Map {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Write a bird's-eye PNG of the map here.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Print the ASP facts of the lane graph (lane, leftof, lturn, rturn, passsignal, next).
        #[arg(long)]
        facts: bool,
    },
    /// Run one merge trial.
    Trial {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Trial seed.
        #[arg(long)]
        seed: u64,
        /// Merge road index (default: drawn from the seed).
        #[arg(long)]
        road: Option<usize>,
        /// Merge direction (default: drawn from the seed).
        #[arg(long, value_enum)]
        behavior: Option<Behavior>,
        /// TOML config (default: the built-in defaults; see `glad default-config`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write a bird's-eye PNG of the trial here.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run N merge trials spread over the merge roads and report the unsafe share.
    Trials {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Number of trials.
        #[arg(long, default_value_t = 500)]
        count: usize,
        /// Run seed; instance i gets its own seed derived from it.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Worker threads (default: all cores). The results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// TOML config.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print the default trial configuration as TOML.
    DefaultConfig,
    /// Regenerate the built-in town (`glad-town.xodr` and `glad-town.pois.toml`) into a folder.
    MakeTown {
        /// Output folder.
        #[arg(long, default_value = "maps")]
        out_dir: PathBuf,
    },
}

fn load_config(path: Option<&Path>) -> Result<TrialConfig> {
    Ok(match path {
        Some(p) => TrialConfig::load(p)?,
        None => TrialConfig::default(),
    })
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Map {
            map,
            png,
            json,
            facts,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            if facts {
                print!("{}", glad::map::facts::asp_facts(&map.graph));
                return Ok(());
            }
            let summary = map.summary();
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                println!(
                    "map         {} (sha256 {})",
                    summary.name,
                    &summary.sha256[..16]
                );
                println!("roads       {}", summary.roads);
                println!("lanes       {}", summary.lanes);
                println!("junctions   {}", summary.junctions);
                println!("merge roads {}", summary.merge_roads);
                for r in &map.merge_roads {
                    println!(
                        "  M{:<3} {:<10} {} lanes, {:.0} m",
                        r.index,
                        r.name,
                        r.lanes.len(),
                        r.length
                    );
                }
                println!(
                    "pois        {}",
                    if summary.pois.is_empty() {
                        "none".into()
                    } else {
                        summary.pois.join(", ")
                    }
                );
            }
            if let Some(png) = png {
                glad::picture::draw_map(&map, &png, 2000)?;
                eprintln!("wrote {}", png.display());
            }
        }
        Command::Trial {
            map,
            seed,
            road,
            behavior,
            config,
            png,
            json,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            let cfg = load_config(config.as_deref())?;
            let out = trial::run_trial(
                &map,
                &cfg,
                TrialSpec {
                    seed,
                    road,
                    behavior,
                },
            )?;
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!(
                    "seed {} road {} {} ({} → {}), {} vehicles: {}, min gap {:.2} m at t+{:.1} s, label {}",
                    out.seed,
                    out.road,
                    out.behavior.name(),
                    out.ego_lane,
                    out.target_lane,
                    out.vehicles,
                    if out.collision { "collision" } else { "no collision" },
                    out.min_gap,
                    out.min_gap_time_s,
                    if out.label { "UNSAFE" } else { "safe" }
                );
            }
            if let Some(png) = png {
                glad::picture::draw_trial(&map, &out, &png, 1000)?;
                eprintln!("wrote {}", png.display());
            }
        }
        Command::Trials {
            map,
            count,
            seed,
            threads,
            config,
            json,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            let cfg = load_config(config.as_deref())?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let start = Instant::now();
            let outcomes = batch::run_trials(&map, &cfg, seed, count, threads, &|_| {})?;
            let summary = batch::summarise(&map, &outcomes, start.elapsed().as_secs_f64());
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                println!(
                    "{} trials on {} ({} merge roads): unsafe share {:.3} (paper rule), {:.3} (centre 5 m), collisions {:.3}, {:.1} trials/s",
                    summary.count,
                    map.name,
                    map.merge_roads.len(),
                    summary.unsafe_share,
                    summary.unsafe_share_center5m,
                    summary.collision_share,
                    summary.trials_per_s
                );
                for r in &summary.per_road {
                    println!(
                        "  {:<10} {:>4} trials, unsafe {:.2}",
                        r.road, r.count, r.unsafe_share
                    );
                }
            }
        }
        Command::DefaultConfig => print!("{}", TrialConfig::default().to_toml()),
        Command::MakeTown { out_dir } => {
            std::fs::create_dir_all(&out_dir)
                .with_context(|| format!("cannot create {}", out_dir.display()))?;
            let spec = glad::map::town::TownSpec::default();
            for (name, text) in [
                ("glad-town.xodr", glad::map::town::generate(&spec)),
                ("glad-town.pois.toml", glad::map::town::pois_toml()),
            ] {
                let path = out_dir.join(name);
                std::fs::write(&path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                eprintln!("wrote {}", path.display());
            }
        }
    }
    Ok(())
}

fn main() {
    // Die quietly on a closed pipe (`glad map --facts | head`), as command-line tools do.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
