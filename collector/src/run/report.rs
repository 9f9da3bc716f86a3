//! What a run reports: time per stage (summed over threads, from the stages' clocks) and the
//! [`RunReport`] of the whole run.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use serde::Serialize;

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

/// Nanoseconds spent in each stage so far, added to by every thread.
#[derive(Default)]
pub(super) struct Clocks {
    pub(super) simulate: AtomicU64,
    pub(super) render: AtomicU64,
    pub(super) readback: AtomicU64,
    pub(super) compress: AtomicU64,
    pub(super) write: AtomicU64,
}

impl Clocks {
    /// The clocks' times in seconds.
    pub(super) fn stage_times(&self) -> StageTimes {
        StageTimes {
            simulate_s: self.simulate.load(Ordering::Relaxed) as f64 * 1e-9,
            render_s: self.render.load(Ordering::Relaxed) as f64 * 1e-9,
            readback_s: self.readback.load(Ordering::Relaxed) as f64 * 1e-9,
            compress_s: self.compress.load(Ordering::Relaxed) as f64 * 1e-9,
            write_s: self.write.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }
}

/// Adds the time elapsed `since` to `clock`.
pub(super) fn add(clock: &AtomicU64, since: Instant) {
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

/// The report of a run started at `start` that left `count` instances in `out`, `made` of them now.
pub(super) fn report(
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
