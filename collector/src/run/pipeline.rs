//! The stages of a run, all at once: instances simulated on a pool of workers, rendered in batches on the
//! calling thread, image chunks compressed on worker threads, and part files written in index order
//! on a writer thread, joined by bounded channels.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use glad::dataset::{compress_chunk, DatasetMeta, DatasetWriter, InstanceRecord};
use glad::map::Map;
use glad::render::{PendingBatch, RenderedInstance, Renderer};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::iter::{ParallelBridge, ParallelIterator};

use super::parts::part_path;
use super::report::{add, Clocks};
use super::source::{self, Instance};
use crate::config::CollectConfig;

/// A simulated instance and its index.
type Simulated = (u64, Instance);

/// An instance with its rendered images, on its way to compression.
struct Rendered {
    index: u64,
    instance: Instance,
    images: RenderedInstance,
}

/// What the stages share.
pub(super) struct Pipeline<'a> {
    /// The map.
    pub(super) map: &'a Map,
    /// The configuration.
    pub(super) cfg: &'a CollectConfig,
    /// The work folder the part files go to.
    pub(super) dir: &'a Path,
    /// The attributes of every part file.
    pub(super) meta: &'a DatasetMeta,
    /// The parts to write, in order.
    pub(super) todo: &'a [Range<u64>],
    /// The instances of `todo`, in order.
    pub(super) indices: &'a [u64],
    /// Worker threads for simulation, and as many for compression.
    pub(super) threads: usize,
    /// Time per stage.
    pub(super) clocks: &'a Clocks,
    /// Progress, one step per instance written.
    pub(super) bar: &'a ProgressBar,
}

/// The progress bar of a run of `total` instances, `already` of them done.
pub(super) fn progress_bar(show: bool, total: u64, already: usize) -> ProgressBar {
    let bar = if show {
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
    bar
}

/// Makes every part of `p.todo`: runs all stages until the last part file is written. Returns the
/// number of instances made; the first error of any stage otherwise.
pub(super) fn make_parts(p: &Pipeline<'_>, renderer: &Renderer) -> Result<usize> {
    let threads = p.threads.max(1);
    let depth = (p.cfg.collect.batch * 4).max(8);
    let (sim_tx, sim_rx) = mpsc::sync_channel::<Simulated>(depth);
    let (ren_tx, ren_rx) = mpsc::sync_channel::<Rendered>(depth);
    let (rec_tx, rec_rx) = mpsc::sync_channel::<InstanceRecord>(depth);
    // Shared by the compression workers and owned by them alone: when the writer stops (a full
    // disk) the workers stop, the receiver goes with the last of them, and the renderer's next
    // send fails instead of waiting for room in the channel for ever.
    let ren_rx = Arc::new(Mutex::new(ren_rx));
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let made = AtomicUsize::new(0);

    std::thread::scope(|scope| -> Result<()> {
        {
            let failure = &failure;
            scope.spawn(move || simulate_instances(p, threads, failure, sim_tx));
        }
        for _ in 0..threads {
            let (rx, tx) = (Arc::clone(&ren_rx), rec_tx.clone());
            scope.spawn(move || compress_instances(&rx, tx, p.cfg.collect.segmentation, p.clocks));
        }
        drop((rec_tx, ren_rx));
        let writer = {
            let made = &made;
            scope.spawn(move || write_parts(p, rec_rx, made))
        };
        let rendered = render_batches(renderer, p.cfg.collect.batch, p.clocks, sim_rx, ren_tx);
        let written = writer.join().expect("writer thread");
        // The writer's error first: when it stops, the stages before it stop because of it.
        written?;
        rendered?;
        Ok(())
    })?;
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    Ok(made.into_inner())
}

/// The simulation stage: `threads` workers take the units that make the instances of
/// `p.indices` ([`source::units`]) in order (each the next one not yet taken), until none is left
/// or the renderer stops, and send each instance on. The first simulation error goes to `failure`
/// and stops the stage.
fn simulate_instances(
    p: &Pipeline<'_>,
    threads: usize,
    failure: &Mutex<Option<anyhow::Error>>,
    tx: SyncSender<Simulated>,
) {
    let units = source::units(p.cfg, p.indices);
    glad::parallel::in_pool(threads, || {
        // Err: stop taking units (the renderer is gone, or a simulation failed).
        let _ = units.iter().par_bridge().try_for_each_with(tx, |tx, unit| {
            let t = Instant::now();
            match source::simulate(p.map, p.cfg, unit) {
                Ok(made) => {
                    add(&p.clocks.simulate, t);
                    made.into_iter()
                        .try_for_each(|item| tx.send(item).map_err(|_| ()))
                }
                Err(e) => {
                    failure.lock().expect("lock").get_or_insert(e);
                    Err(())
                }
            }
        });
    });
}

/// Compression worker: turns rendered instances into records with deflated image chunks (and
/// segmentation chunks when `segmentation`) until the renderer is done or the writer stops.
fn compress_instances(
    rx: &Mutex<Receiver<Rendered>>,
    tx: SyncSender<InstanceRecord>,
    segmentation: bool,
    clocks: &Clocks,
) {
    loop {
        let item = rx.lock().expect("lock").recv();
        let Ok(r) = item else { return };
        let t = Instant::now();
        let o = &r.instance;
        let record = InstanceRecord {
            index: r.index,
            label: o.label as u8,
            behavior: o.behavior.code(),
            road: o.road as u16,
            seed: o.seed,
            min_gap: o.min_gap,
            collision: o.collision as u8,
            affordance: o.affordance(),
            im_chunk: compress_chunk(&r.images.rgb),
            seg_chunk: segmentation.then(|| compress_chunk(&r.images.classes)),
            weight: o.weight,
        };
        add(&clocks.compress, t);
        if tx.send(record).is_err() {
            return;
        }
    }
}

/// Writer: collects records (in any order), counts them in `made` and on the progress bar, and
/// writes each part of `p.todo`, in order, as soon as all its instances are in.
fn write_parts(
    p: &Pipeline<'_>,
    records: Receiver<InstanceRecord>,
    made: &AtomicUsize,
) -> Result<()> {
    let mut pending: BTreeMap<u64, InstanceRecord> = BTreeMap::new();
    let mut parts = p.todo.iter().peekable();
    let mut unsafe_count = 0usize;
    for rec in records {
        made.fetch_add(1, Ordering::Relaxed);
        if rec.label == 1 {
            unsafe_count += 1;
        }
        p.bar.inc(1);
        let m = made.load(Ordering::Relaxed);
        p.bar.set_message(format!(
            "unsafe {:.1} %",
            100.0 * unsafe_count as f64 / m as f64
        ));
        pending.insert(rec.index, rec);
        while let Some(part) = parts.peek() {
            if !(part.start..part.end).all(|i| pending.contains_key(&i)) {
                break;
            }
            let t = Instant::now();
            write_part(p.dir, p.meta, part, &mut pending)?;
            add(&p.clocks.write, t);
            parts.next();
        }
    }
    Ok(())
}

/// Writes the part file of `part`, taking its records out of `pending` (all must be there).
fn write_part(
    dir: &Path,
    meta: &DatasetMeta,
    part: &Range<u64>,
    pending: &mut BTreeMap<u64, InstanceRecord>,
) -> Result<()> {
    let mut w = DatasetWriter::create(
        &part_path(dir, part.start),
        meta,
        (part.end - part.start) as usize,
    )?;
    for i in part.start..part.end {
        w.push(&pending.remove(&i).expect("present"))?;
    }
    w.finish()?;
    Ok(())
}

/// Renderer, on the calling thread: renders the simulated instances in batches of `batch_size`, each
/// submitted before the previous one is read back, and sends the rendered instances on.
fn render_batches(
    renderer: &Renderer,
    batch_size: usize,
    clocks: &Clocks,
    sim_rx: Receiver<Simulated>,
    ren_tx: SyncSender<Rendered>,
) -> Result<()> {
    let mut stage = RenderStage {
        renderer,
        clocks,
        tx: ren_tx,
        in_flight: None,
    };
    let mut batch: Vec<Simulated> = Vec::new();
    for item in sim_rx {
        batch.push(item);
        if batch.len() == batch_size {
            stage.flush(std::mem::take(&mut batch))?;
        }
    }
    stage.flush(std::mem::take(&mut batch))?;
    stage.flush(Vec::new())
}

/// The renderer stage: at most one batch in flight on the renderer.
struct RenderStage<'a> {
    renderer: &'a Renderer,
    clocks: &'a Clocks,
    tx: SyncSender<Rendered>,
    in_flight: Option<(PendingBatch, Vec<Simulated>)>,
}

impl RenderStage<'_> {
    /// Submits `batch` (unless empty), then reads back the batch in flight before it and sends its
    /// instances on; `batch` is then the one in flight.
    fn flush(&mut self, batch: Vec<Simulated>) -> Result<()> {
        let submitted = if batch.is_empty() {
            None
        } else {
            let t = Instant::now();
            let frames: Vec<&[glad::trial::Frame]> =
                batch.iter().map(|(_, o)| o.frames.as_slice()).collect();
            let pending = self.renderer.submit(&frames)?;
            add(&self.clocks.render, t);
            Some((pending, batch))
        };
        if let Some((pending, done)) = self.in_flight.take() {
            let t = Instant::now();
            let images = self.renderer.finish(pending)?;
            add(&self.clocks.readback, t);
            for ((index, instance), images) in done.into_iter().zip(images) {
                if self
                    .tx
                    .send(Rendered {
                        index,
                        instance,
                        images,
                    })
                    .is_err()
                {
                    bail!("the compression workers stopped");
                }
            }
        }
        self.in_flight = submitted;
        Ok(())
    }
}
