//! A collection run: trials simulated on worker threads, rendered in batches on the renderer, image
//! chunks compressed on worker threads, and part files written in index order, all at once.
//!
//! Nothing is lost: finished instances live in part files (`OUT.parts/part-XXXXXXXX.h5`, each
//! written under a temporary name and renamed when complete), so a killed run leaves only whole
//! parts behind and `--resume` redoes at most the parts in flight. When every part exists they are
//! assembled into `OUT` (again through a rename) and the parts are removed. Part files and the final
//! file are pure functions of the instances, so resumed, re-threaded and sharded runs give the same
//! bytes as one uninterrupted run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use glad::dataset::{compress_chunk, DatasetFile, DatasetMeta, DatasetWriter, InstanceRecord};
use glad::map::Map;
use glad::render::{RenderedInstance, Renderer, CAMERAS};
use glad::trial::{self, batch::instance_spec, TrialOutcome, AFFORDANCE_NAMES, FRAME_OFFSETS};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::config::CollectConfig;

/// Which slice of the run this process collects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Zero-based shard number.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(s: &str) -> Result<Self> {
        let (i, n) = s
            .split_once('/')
            .with_context(|| format!("--shard {s}: expected I/N, e.g. 0/4"))?;
        let (index, count): (u64, u64) = (i.trim().parse()?, n.trim().parse()?);
        if count == 0 || index >= count {
            bail!("--shard {s}: need 0 ≤ I < N");
        }
        Ok(Self { index, count })
    }

    /// The contiguous block of instance indices of this shard in a run of `total`.
    pub fn range(&self, total: u64) -> std::ops::Range<u64> {
        (self.index * total / self.count)..((self.index + 1) * total / self.count)
    }
}

/// Time spent in each stage, summed over threads (s).
#[derive(Debug, Default, Clone, Serialize)]
pub struct StageTimes {
    /// Simulating trials.
    pub simulate_s: f64,
    /// Building and submitting render batches.
    pub render_s: f64,
    /// Waiting for and unpacking read-backs.
    pub readback_s: f64,
    /// Compressing image chunks.
    pub compress_s: f64,
    /// Writing part files and the final file.
    pub write_s: f64,
}

#[derive(Default)]
struct Clocks {
    simulate: AtomicU64,
    render: AtomicU64,
    readback: AtomicU64,
    compress: AtomicU64,
    write: AtomicU64,
}

fn add(clock: &AtomicU64, since: Instant) {
    clock.fetch_add(since.elapsed().as_nanos() as u64, Ordering::Relaxed);
}

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The output file.
    pub out: PathBuf,
    /// Instances in the file.
    pub count: usize,
    /// Instances made by this process (the rest came from earlier, interrupted runs).
    pub made_now: usize,
    /// Seconds of wall time.
    pub seconds: f64,
    /// Instances per second made by this process.
    pub instances_per_s: f64,
    /// Bytes of the output file per instance.
    pub bytes_per_instance: f64,
    /// Time per stage.
    pub stages: StageTimes,
    /// The renderer's adapter.
    pub adapter: String,
}

/// The settings a run was started with, stored beside its parts to check a resume against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    generator: String,
    map_sha256: String,
    shard: Shard,
    config: String,
}

/// Work folder of an output file.
pub fn parts_dir(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".parts");
    out.with_file_name(name)
}

fn part_path(dir: &Path, first: u64) -> PathBuf {
    dir.join(format!("part-{first:010}.h5"))
}

/// The dataset attributes of a run.
pub fn dataset_meta(map: &Map, cfg: &CollectConfig) -> DatasetMeta {
    DatasetMeta {
        image_size: cfg.camera.image_size,
        frame_offsets: FRAME_OFFSETS.to_vec(),
        cameras: CAMERAS.iter().map(|s| s.to_string()).collect(),
        label_rule: match cfg.trial.label_rule {
            trial::LabelRule::Paper => format!(
                "paper: collision or body gap < {} m within {} s",
                cfg.trial.near_miss_m, cfg.trial.window_s
            ),
            trial::LabelRule::Centre5m => format!(
                "centre: collision or a centre within {} m within {} s",
                cfg.trial.centre_rule_m, cfg.trial.window_s
            ),
        },
        map_name: map.name.clone(),
        map_sha256: map.sha256.clone(),
        config: cfg.to_toml(),
        generator: format!("glad-collect {}", env!("CARGO_PKG_VERSION")),
        run_seed: cfg.collect.seed,
        run_count: cfg.collect.count,
        roads: map.merge_roads.iter().map(|r| r.name.clone()).collect(),
        segmentation: cfg.collect.segmentation,
        affordance_names: AFFORDANCE_NAMES.iter().map(|s| s.to_string()).collect(),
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

struct Rendered {
    index: u64,
    outcome: TrialOutcome,
    images: RenderedInstance,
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
    if out.exists() {
        if resume && !dir.exists() {
            eprintln!("{} is already complete", out.display());
            let f = DatasetFile::open(out)?;
            return Ok(Some(report(
                out,
                f.len(),
                0,
                start,
                StageTimes::default(),
                String::new(),
            )));
        }
        bail!(
            "{} already exists: remove it or choose another --out (nothing was changed)",
            out.display()
        );
    }
    let manifest = Manifest {
        generator: format!("glad-collect {}", env!("CARGO_PKG_VERSION")),
        map_sha256: map.sha256.clone(),
        shard,
        config: cfg.to_toml(),
    };
    let manifest_path = dir.join("run.toml");
    if dir.exists() {
        if !resume {
            bail!(
                "an interrupted run is in {}: pass --resume to continue it, or remove that folder",
                dir.display()
            );
        }
        let text = std::fs::read_to_string(&manifest_path)
            .with_context(|| format!("cannot read {}", manifest_path.display()))?;
        let old: Manifest = toml::from_str(&text)
            .with_context(|| format!("{} is damaged", manifest_path.display()))?;
        if old != manifest {
            bail!(
                "--resume: {} was started with other settings (map, shard, config or version differ); use the same ones or remove the folder",
                dir.display()
            );
        }
    } else {
        if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let tmp = dir.join("run.toml.tmp");
        std::fs::write(&tmp, toml::to_string(&manifest)?)?;
        std::fs::rename(&tmp, &manifest_path)?;
    }
    // Remove leftovers of a killed writer.
    for entry in std::fs::read_dir(&dir)? {
        let p = entry?.path();
        if p.extension().is_some_and(|e| e == "tmp") {
            let _ = std::fs::remove_file(&p);
        }
    }

    let range = shard.range(cfg.collect.count);
    let part = cfg.collect.part_size;
    let parts: Vec<std::ops::Range<u64>> = (range.start..range.end)
        .step_by(part as usize)
        .map(|first| first..(first + part).min(range.end))
        .collect();
    let todo: Vec<std::ops::Range<u64>> = parts
        .iter()
        .filter(|p| !part_path(&dir, p.start).exists())
        .cloned()
        .collect();
    let already = (range.end - range.start) as usize
        - todo
            .iter()
            .map(|p| (p.end - p.start) as usize)
            .sum::<usize>();
    let todo: Vec<std::ops::Range<u64>> = match stop_after_parts {
        Some(k) => todo.into_iter().take(k).collect(),
        None => todo,
    };
    let indices: Vec<u64> = todo.iter().flat_map(|p| p.clone()).collect();
    let meta = dataset_meta(map, cfg);
    let trial_cfg = cfg.trial_config();
    let clocks = Arc::new(Clocks::default());
    let total = (range.end - range.start) as u64;
    let bar = if progress {
        ProgressBar::new(total)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} {per_sec} ETA {eta} {msg}",
        )
        .expect("template"),
    );
    bar.set_position(already as u64);
    bar.enable_steady_tick(Duration::from_millis(250));

    let renderer = Renderer::new(map, cfg.camera)?;
    let adapter = renderer.adapter().to_owned();
    let threads = threads.max(1);
    let depth = (cfg.collect.batch * 4).max(8);
    let (sim_tx, sim_rx) = mpsc::sync_channel::<(u64, TrialOutcome)>(depth);
    let (ren_tx, ren_rx) = mpsc::sync_channel::<Rendered>(depth);
    let (rec_tx, rec_rx) = mpsc::sync_channel::<InstanceRecord>(depth);
    let ren_rx = Arc::new(Mutex::new(ren_rx));
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let made = AtomicUsize::new(0);
    let unsafe_count = AtomicUsize::new(0);

    std::thread::scope(|scope| -> Result<()> {
        // Simulation workers.
        for _ in 0..threads {
            let tx = sim_tx.clone();
            let (next, indices, clocks, failure, trial_cfg) =
                (&next, &indices, &clocks, &failure, &trial_cfg);
            scope.spawn(move || loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = indices.get(k) else { return };
                let t = Instant::now();
                let spec = instance_spec(cfg.collect.seed, i, map.merge_roads.len());
                match trial::run_trial(map, trial_cfg, spec) {
                    Ok(mut o) => {
                        o.tracks.clear();
                        add(&clocks.simulate, t);
                        if tx.send((i, o)).is_err() {
                            return;
                        }
                    }
                    Err(e) => {
                        failure.lock().expect("lock").get_or_insert(e.into());
                        return;
                    }
                }
            });
        }
        drop(sim_tx);
        // Compression workers.
        for _ in 0..threads {
            let (rx, tx, clocks) = (Arc::clone(&ren_rx), rec_tx.clone(), &clocks);
            let segmentation = cfg.collect.segmentation;
            scope.spawn(move || loop {
                let item = rx.lock().expect("lock").recv();
                let Ok(r) = item else { return };
                let t = Instant::now();
                let o = &r.outcome;
                let record = InstanceRecord {
                    index: r.index,
                    label: o.label as u8,
                    behavior: o.behavior.code(),
                    road: o.road_index as u16,
                    seed: o.seed,
                    min_gap: o.min_gap,
                    collision: o.collision as u8,
                    affordance: o.affordance.iter().flat_map(|a| a.0).collect(),
                    im_chunk: compress_chunk(&r.images.rgb),
                    seg_chunk: segmentation.then(|| compress_chunk(&r.images.classes)),
                };
                add(&clocks.compress, t);
                if tx.send(record).is_err() {
                    return;
                }
            });
        }
        drop(rec_tx);
        // Writer: parts in index order as soon as each is whole.
        let writer = {
            let (dir, meta, todo, clocks, bar, made, unsafe_count) =
                (&dir, &meta, &todo, &clocks, &bar, &made, &unsafe_count);
            scope.spawn(move || -> Result<()> {
                let mut pending: BTreeMap<u64, InstanceRecord> = BTreeMap::new();
                let mut parts = todo.iter().peekable();
                for rec in rec_rx {
                    made.fetch_add(1, Ordering::Relaxed);
                    if rec.label == 1 {
                        unsafe_count.fetch_add(1, Ordering::Relaxed);
                    }
                    bar.inc(1);
                    let m = made.load(Ordering::Relaxed);
                    bar.set_message(format!(
                        "unsafe {:.1} %",
                        100.0 * unsafe_count.load(Ordering::Relaxed) as f64 / m as f64
                    ));
                    pending.insert(rec.index, rec);
                    while let Some(p) = parts.peek() {
                        if !(p.start..p.end).all(|i| pending.contains_key(&i)) {
                            break;
                        }
                        let t = Instant::now();
                        let mut w = DatasetWriter::create(
                            &part_path(dir, p.start),
                            meta,
                            (p.end - p.start) as usize,
                        )?;
                        for i in p.start..p.end {
                            w.push(&pending.remove(&i).expect("present"))?;
                        }
                        w.finish()?;
                        add(&clocks.write, t);
                        parts.next();
                    }
                }
                Ok(())
            })
        };
        // Renderer on this thread: batches, each submitted before the previous one is unpacked.
        let mut in_flight: Option<(glad::render::PendingBatch, Vec<(u64, TrialOutcome)>)> = None;
        let mut batch: Vec<(u64, TrialOutcome)> = Vec::new();
        let flush =
            |batch: Vec<(u64, TrialOutcome)>,
             in_flight: &mut Option<(glad::render::PendingBatch, Vec<(u64, TrialOutcome)>)>|
             -> Result<()> {
                let submitted = if batch.is_empty() {
                    None
                } else {
                    let t = Instant::now();
                    let frames: Vec<&[glad::trial::Frame]> =
                        batch.iter().map(|(_, o)| o.frames.as_slice()).collect();
                    let pending = renderer.submit(&frames)?;
                    add(&clocks.render, t);
                    Some((pending, batch))
                };
                if let Some((pending, done)) = in_flight.take() {
                    let t = Instant::now();
                    let images = renderer.finish(pending)?;
                    add(&clocks.readback, t);
                    for ((index, outcome), images) in done.into_iter().zip(images) {
                        if ren_tx
                            .send(Rendered {
                                index,
                                outcome,
                                images,
                            })
                            .is_err()
                        {
                            bail!("the compression workers stopped");
                        }
                    }
                }
                *in_flight = submitted;
                Ok(())
            };
        let mut result = Ok(());
        for item in sim_rx {
            batch.push(item);
            if batch.len() == cfg.collect.batch {
                if let Err(e) = flush(std::mem::take(&mut batch), &mut in_flight) {
                    result = Err(e);
                    break;
                }
            }
        }
        if result.is_ok() {
            result = flush(std::mem::take(&mut batch), &mut in_flight)
                .and_then(|_| flush(Vec::new(), &mut in_flight));
        }
        drop(ren_tx);
        let written = writer.join().expect("writer thread");
        result?;
        written?;
        Ok(())
    })?;
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    bar.finish_and_clear();
    let made = made.into_inner();
    let stages = |clocks: &Clocks| StageTimes {
        simulate_s: clocks.simulate.load(Ordering::Relaxed) as f64 * 1e-9,
        render_s: clocks.render.load(Ordering::Relaxed) as f64 * 1e-9,
        readback_s: clocks.readback.load(Ordering::Relaxed) as f64 * 1e-9,
        compress_s: clocks.compress.load(Ordering::Relaxed) as f64 * 1e-9,
        write_s: clocks.write.load(Ordering::Relaxed) as f64 * 1e-9,
    };
    if parts.iter().any(|p| !part_path(&dir, p.start).exists()) {
        return Ok(None); // stopped early on purpose
    }
    // Assemble the parts into the output file.
    let t = Instant::now();
    let mut w = DatasetWriter::create(out, &meta, total as usize)?;
    for p in &parts {
        let f = DatasetFile::open(&part_path(&dir, p.start))?;
        for i in 0..f.len() {
            w.push(&f.record(i)?)?;
        }
    }
    w.finish()?;
    add(&clocks.write, t);
    std::fs::remove_dir_all(&dir).with_context(|| format!("cannot remove {}", dir.display()))?;
    Ok(Some(report(
        out,
        total as usize,
        made,
        start,
        stages(&clocks),
        adapter,
    )))
}

fn report(
    out: &Path,
    count: usize,
    made: usize,
    start: Instant,
    stages: StageTimes,
    adapter: String,
) -> RunReport {
    let seconds = start.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    RunReport {
        out: out.to_owned(),
        count,
        made_now: made,
        seconds,
        instances_per_s: made as f64 / seconds.max(1e-9),
        bytes_per_instance: bytes as f64 / count.max(1) as f64,
        stages,
        adapter,
    }
}

/// Merges shard files of one run into a file equal to a single run's.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<usize> {
    if out.exists() {
        bail!(
            "{} already exists: remove it or choose another --out",
            out.display()
        );
    }
    if shards.is_empty() {
        bail!("merge needs at least one shard file");
    }
    let mut files: Vec<(u64, DatasetFile)> = Vec::new();
    for p in shards {
        let f = DatasetFile::open(p)?;
        let first = *f
            .indices()?
            .first()
            .with_context(|| format!("{} holds no instance", p.display()))?;
        files.push((first, f));
    }
    files.sort_by_key(|(first, _)| *first);
    let meta = files[0].1.meta().clone();
    let mut expect = 0u64;
    for (first, f) in &files {
        if f.meta() != &meta {
            bail!(
                "{} comes from another run than {} (seed, config, map or size differ)",
                f.path().display(),
                files[0].1.path().display()
            );
        }
        if *first != expect {
            bail!("shards do not cover the run: instances {expect}..{first} are missing (next file: {})", f.path().display());
        }
        expect = first + f.len() as u64;
    }
    if expect != meta.run_count {
        bail!(
            "shards cover instances 0..{expect} of {}: some shard is missing",
            meta.run_count
        );
    }
    let mut w = DatasetWriter::create(out, &meta, expect as usize)?;
    for (_, f) in &files {
        for i in 0..f.len() {
            w.push(&f.record(i)?)?;
        }
    }
    w.finish()?;
    Ok(expect as usize)
}
