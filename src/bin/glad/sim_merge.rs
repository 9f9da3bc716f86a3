//! `glad sim merge-full`: the shard files of one `glad sim full --shard I/N` run put back together
//! into the table a single run gives (paired comparisons included).

use std::path::PathBuf;

use anyhow::Result;

/// Options of `glad sim merge-full`.
#[derive(clap::Args)]
#[cfg_attr(not(all(feature = "render", feature = "estimator")), allow(dead_code))]
pub struct MergeArgs {
    /// The shard files (`--shard-out` of each shard), in any order.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[cfg(not(all(feature = "render", feature = "estimator")))]
pub fn run(_: MergeArgs) -> Result<()> {
    anyhow::bail!("glad sim merge-full needs the full simulation: build glad with `--features render,estimator`")
}

/// Runs `glad sim merge-full`.
#[cfg(all(feature = "render", feature = "estimator"))]
pub fn run(a: MergeArgs) -> Result<()> {
    use glad::planner::Method;
    use glad::sim::abstract_sim::UtilityWeights;
    use glad::sim::full::{merge_shards, summarise_full_all, ShardFile};

    let files = a
        .shards
        .iter()
        .map(|p| Ok((p.clone(), ShardFile::load(p)?)))
        .collect::<Result<Vec<_>>>()?;
    let merged = merge_shards(&files)?;
    let runs: Vec<(Method, &[glad::sim::full::FullTripResult])> = merged
        .methods
        .iter()
        .zip(&merged.trips)
        .map(|(m, r)| (*m, r.as_slice()))
        .collect();
    let table = summarise_full_all(&runs, &UtilityWeights::default());
    let setting = |k: &str| merged.settings.get(k).cloned().unwrap_or_default();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": table,
                "trials": merged.trials,
                "vehicles": setting("vehicles"),
                "image_size": setting("image_size"),
                "seconds": merged.seconds,
                "renderer": setting("renderer"),
                "shards": files.len(),
            }))?
        );
    } else {
        let text = |k: &str| setting(k).as_str().unwrap_or("?").to_owned();
        let (map_name, adapter) = (text("map"), text("renderer"));
        let run = super::output::FullRun {
            map_name: &map_name,
            trials: merged.trials,
            vehicles: setting("vehicles").as_u64().unwrap_or(0) as usize,
            rendering: setting("image_size")
                .as_u64()
                .map(|size| (size as u32, adapter.as_str())),
            seconds: merged.seconds,
        };
        super::output::print_full(&run, &table, &merged.methods);
    }
    Ok(())
}
