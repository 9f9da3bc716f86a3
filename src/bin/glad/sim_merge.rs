//! `glad sim merge-full`: the shard files of one `glad sim full --shard I/N` run put back together
//! into the table a single run gives (paired comparisons included).

use std::path::PathBuf;

use anyhow::Result;

/// Options of `glad sim merge-full`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shard files (`--shard-out` of each shard), in any order.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `glad sim merge-full`.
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
    let settings = &merged.settings;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": table,
                "trials": merged.trials,
                "vehicles": settings.vehicles,
                "image_size": settings.image_size,
                "seconds": merged.seconds,
                "renderer": settings.renderer,
                "pricing": settings.pricing,
                "unseen": settings.unseen,
                "world_calibration": glad::report::calibrations_json(settings.world_calibration),
                "shards": files.len(),
            }))?
        );
    } else {
        let adapter = settings.renderer.as_deref().unwrap_or("?");
        let run = glad::report::FullHeading {
            map_name: &settings.map,
            trials: merged.trials,
            vehicles: settings.vehicles,
            rendering: settings.image_size.map(|size| (size, adapter)),
            seconds: merged.seconds,
        };
        print!(
            "{}",
            glad::report::full_table(&run, &table, &merged.methods)
        );
    }
    Ok(())
}
