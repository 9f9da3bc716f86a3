//! `glad trial`: one merge trial, printed as a line or JSON, drawn from above.

use std::path::{Path, PathBuf};

use anyhow::Result;
use glad::map::Map;
use glad::trial::{MergeSide, TrialConfig, TrialSpec};

/// Options of `glad trial`.
#[derive(clap::Args)]
pub struct TrialArgs {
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
    behavior: Option<MergeSide>,
    /// TOML config (default: the built-in defaults; see `glad default-config`).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write a bird's-eye PNG of the trial here.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The config file, or the built-in defaults.
pub fn load_config(path: Option<&Path>) -> Result<TrialConfig> {
    Ok(match path {
        Some(p) => TrialConfig::load(p)?,
        None => TrialConfig::default(),
    })
}

/// Runs `glad trial`.
pub fn run(a: TrialArgs) -> Result<()> {
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let cfg = load_config(a.config.as_deref())?;
    let spec = TrialSpec {
        seed: a.seed,
        road: a.road,
        behavior: a.behavior,
    };
    let out = glad::trial::run_trial(&map, &cfg, spec)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", glad::report::trial_line(&out));
    }
    if let Some(png) = a.png {
        glad::picture::draw_trial(&map, &out, &png, 1000)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
