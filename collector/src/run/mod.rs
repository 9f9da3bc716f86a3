//! A collection run: trials simulated on worker threads, rendered in batches on the renderer, image
//! chunks compressed on worker threads, and part files written in index order, all at once.
//!
//! Nothing is lost: finished instances live in part files (`OUT.parts/part-XXXXXXXX.h5`, each
//! written under a temporary name and renamed when complete), so a killed run leaves only whole
//! parts behind and `--resume` redoes at most the parts in flight. When every part exists they are
//! assembled into `OUT` (again through a rename) and the parts are removed. Part files and the final
//! file are pure functions of the instances, so resumed, re-threaded and sharded runs give the same
//! bytes as one uninterrupted run.
//!
//! The stages: `parts` finds the work folder and what is already done, `pipeline` makes the parts
//! still missing, `assemble` joins them into `OUT` (and merges shard files), `report` times it all.

mod assemble;
mod parts;
mod pipeline;
mod report;
mod source;

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Result};
use glad::dataset::DatasetMeta;
use glad::map::Map;
use glad::render::Renderer;
use glad::trial::layout::InstanceLayout;
use glad::trial::AFFORDANCE_NAMES;

use crate::config::CollectConfig;
use parts::{Manifest, PartPlan};
use pipeline::Pipeline;
use report::{report, Clocks};

pub use assemble::merge;
pub use parts::{parts_dir, Shard};
pub use report::{RunReport, StageTimes};

/// The dataset attributes of a run.
pub fn dataset_meta(map: &Map, cfg: &CollectConfig) -> DatasetMeta {
    DatasetMeta {
        image_size: cfg.camera.image_size,
        frame_offsets: InstanceLayout::paper().frame_offsets().to_vec(),
        cameras: InstanceLayout::paper().camera_names(),
        label_rule: cfg.trial.merge_rule().describe(),
        map_name: map.name.clone(),
        map_sha256: map.sha256.clone(),
        config: cfg.to_toml(),
        generator: format!("glad-collect {}", env!("CARGO_PKG_VERSION")),
        run_seed: cfg.collect.seed,
        run_count: cfg.collect.count,
        roads: map.merge_roads.iter().map(|r| r.name.clone()).collect(),
        segmentation: cfg.collect.segmentation,
        affordance_names: AFFORDANCE_NAMES.iter().map(|s| s.to_string()).collect(),
        source: cfg.collect.source,
    }
}

/// Options of one run.
pub struct RunOptions<'a> {
    /// The map.
    pub map: &'a Map,
    /// The configuration.
    pub config: &'a CollectConfig,
    /// The output file.
    pub out: &'a Path,
    /// The shard to collect.
    pub shard: Shard,
    /// Worker threads for simulation and compression.
    pub threads: usize,
    /// Continue an interrupted run.
    pub resume: bool,
    /// Show a progress bar.
    pub progress: bool,
    /// Stop after this many new parts (for tests of interruption); `None` = run to the end.
    pub stop_after_parts: Option<usize>,
}

/// Runs (or resumes) a collection. Returns `None` when stopped early by `stop_after_parts`.
pub fn run(opts: RunOptions<'_>) -> Result<Option<RunReport>> {
    let RunOptions {
        map,
        config: cfg,
        out,
        shard,
        threads,
        resume,
        progress,
        stop_after_parts,
    } = opts;
    let start = Instant::now();
    if map.merge_roads.is_empty() {
        bail!("map {} has no merge road: nothing to collect", map.name);
    }
    let dir = parts_dir(out);
    // Held until this run returns: a second process on the same output is refused here, before
    // it touches the parts (the kernel releases the lock of a process that dies).
    let _lock = glad::files::lock_output(out)?;
    if out.exists() {
        let count = parts::existing_output(out, &dir, resume)?;
        let stages = StageTimes::default();
        return Ok(Some(report(out, count, 0, start, stages, String::new())));
    }
    parts::open_work_dir(out, &dir, &Manifest::new(map, cfg, shard), resume)?;
    let plan = PartPlan::new(
        &dir,
        parts::shard_range(shard, cfg.collect.count),
        cfg.collect.part_size,
        stop_after_parts,
    );
    let meta = dataset_meta(map, cfg);
    let clocks = Clocks::default();
    let bar = pipeline::progress_bar(progress, plan.total, plan.already);
    let renderer = Renderer::new(map, cfg.camera)?;
    let adapter = renderer.adapter().to_owned();
    let stages = Pipeline {
        map,
        cfg,
        dir: &dir,
        meta: &meta,
        todo: &plan.todo,
        indices: &plan.indices,
        threads,
        clocks: &clocks,
        bar: &bar,
    };
    let made = pipeline::make_parts(&stages, &renderer)?;
    bar.finish_and_clear();
    if !plan.all_written(&dir) {
        return Ok(None); // stopped early on purpose
    }
    let total = plan.total as usize;
    assemble::assemble_parts(out, &dir, &meta, &plan.parts, total, &clocks)?;
    Ok(Some(report(
        out,
        total,
        made,
        start,
        clocks.stage_times(),
        adapter,
    )))
}
