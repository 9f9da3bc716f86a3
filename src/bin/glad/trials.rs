//! `glad trials`: N merge trials over the merge roads on all cores, and the unsafe share.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use glad::map::Map;
use glad::trial::batch;

/// Options of `glad trials`.
#[derive(clap::Args)]
pub struct TrialsArgs {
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
}

/// Runs `glad trials`.
pub fn run(a: TrialsArgs) -> Result<()> {
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let cfg = super::trial::load_config(a.config.as_deref())?;
    let threads = a.threads.unwrap_or_else(glad::parallel::default_threads);
    let start = Instant::now();
    let outcomes = batch::run_trials(&map, &cfg, a.seed, a.count, threads, &|_| {})?;
    let summary = batch::summarise(&map, &outcomes, start.elapsed().as_secs_f64());
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", glad::report::trials_table(&map, &summary));
    }
    Ok(())
}
