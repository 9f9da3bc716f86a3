//! The parts of a run and resuming: which shard this process collects, the work folder
//! `OUT.parts/` with its manifest and part files, and which parts are already done.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use glad::dataset::DatasetFile;
use glad::map::Map;
use serde::{Deserialize, Serialize};

use crate::config::CollectConfig;

/// Which slice of the run this process collects: [`glad::parallel::Shard`], a block of the
/// instance indices.
pub use glad::parallel::Shard;

/// The contiguous block of instance indices of `shard` in a run of `total`.
pub fn shard_range(shard: Shard, total: u64) -> Range<u64> {
    let r = shard.block(total as usize);
    r.start as u64..r.end as u64
}

/// The settings a run was started with, stored beside its parts to check a resume against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Manifest {
    generator: String,
    map_sha256: String,
    shard: Shard,
    config: String,
}

impl Manifest {
    /// The manifest of a run of `shard` on `map` with `cfg`, by this version.
    pub(super) fn new(map: &Map, cfg: &CollectConfig, shard: Shard) -> Self {
        Self {
            generator: format!("glad-collect {}", env!("CARGO_PKG_VERSION")),
            map_sha256: map.sha256.clone(),
            shard,
            config: cfg.to_toml(),
        }
    }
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

/// The part file whose first instance is `first`.
pub(super) fn part_path(dir: &Path, first: u64) -> PathBuf {
    dir.join(format!("part-{first:010}.h5"))
}

/// What an existing output file means: with `resume` and no work folder `dir`, a run already
/// complete (returns its instance count); otherwise an error, as nothing is overwritten.
pub(super) fn existing_output(out: &Path, dir: &Path, resume: bool) -> Result<usize> {
    if resume && !dir.exists() {
        eprintln!("{} is already complete", out.display());
        let f = DatasetFile::open(out)?;
        return Ok(f.len());
    }
    bail!(
        "{} already exists: remove it or choose another --out (nothing was changed)",
        out.display()
    );
}

/// Opens the work folder `dir` of `out`: an interrupted run's folder is checked against
/// `manifest` (only with `resume`), a new one is created with it; then leftovers of a killed
/// writer are removed.
pub(super) fn open_work_dir(
    out: &Path,
    dir: &Path,
    manifest: &Manifest,
    resume: bool,
) -> Result<()> {
    let manifest_path = dir.join("run.toml");
    if dir.exists() {
        check_resume(dir, &manifest_path, manifest, resume)?;
    } else {
        create_work_dir(out, dir, &manifest_path, manifest)?;
    }
    remove_leftovers(dir)
}

/// Checks that the interrupted run in `dir` may be continued: `resume` is set and its manifest
/// equals this run's.
fn check_resume(dir: &Path, manifest_path: &Path, manifest: &Manifest, resume: bool) -> Result<()> {
    if !resume {
        bail!(
            "an interrupted run is in {}: pass --resume to continue it, or remove that folder",
            dir.display()
        );
    }
    let text = std::fs::read_to_string(manifest_path)
        .with_context(|| format!("cannot read {}", manifest_path.display()))?;
    // One line: toml's own Display quotes the offending lines under the message.
    let old: Manifest = toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!(" at byte {}", s.start))
            .unwrap_or_default();
        anyhow::anyhow!(
            "{} is damaged: {}{at}",
            manifest_path.display(),
            e.message().trim()
        )
    })?;
    if &old != manifest {
        bail!(
            "--resume: {} was started with other settings (map, shard, config or version differ); use the same ones or remove the folder",
            dir.display()
        );
    }
    Ok(())
}

/// Creates `out`'s folder and the work folder `dir`, and writes the manifest (through a rename).
fn create_work_dir(
    out: &Path,
    dir: &Path,
    manifest_path: &Path,
    manifest: &Manifest,
) -> Result<()> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    glad::files::write_whole(manifest_path, toml::to_string(manifest)?.as_bytes())
        .with_context(|| format!("{}: cannot write", manifest_path.display()))
}

/// Removes the `*.tmp` files a killed writer left in `dir`.
fn remove_leftovers(dir: &Path) -> Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let p = entry?.path();
        if p.extension().is_some_and(|e| e == "tmp") {
            let _ = std::fs::remove_file(&p);
        }
    }
    Ok(())
}

/// The parts of this process's share of the run, and those still to make.
pub(super) struct PartPlan {
    /// Every part of the shard, as instance index ranges, in order.
    pub(super) parts: Vec<Range<u64>>,
    /// The parts to make now: those without a part file, the first `stop_after_parts` of them.
    pub(super) todo: Vec<Range<u64>>,
    /// The instances of `todo`, in order.
    pub(super) indices: Vec<u64>,
    /// Instances already in part files.
    pub(super) already: usize,
    /// Instances of the shard.
    pub(super) total: u64,
}

impl PartPlan {
    /// Cuts `range` into parts of `part_size` instances and looks in `dir` for those done.
    pub(super) fn new(
        dir: &Path,
        range: Range<u64>,
        part_size: u64,
        stop_after_parts: Option<usize>,
    ) -> Self {
        let parts: Vec<Range<u64>> = (range.start..range.end)
            .step_by(part_size as usize)
            .map(|first| first..(first + part_size).min(range.end))
            .collect();
        let todo: Vec<Range<u64>> = parts
            .iter()
            .filter(|p| !part_path(dir, p.start).exists())
            .cloned()
            .collect();
        let already = (range.end - range.start) as usize
            - todo
                .iter()
                .map(|p| (p.end - p.start) as usize)
                .sum::<usize>();
        let todo: Vec<Range<u64>> = match stop_after_parts {
            Some(k) => todo.into_iter().take(k).collect(),
            None => todo,
        };
        let indices: Vec<u64> = todo.iter().flat_map(|p| p.clone()).collect();
        let total = range.end - range.start;
        Self {
            parts,
            todo,
            indices,
            already,
            total,
        }
    }

    /// Whether every part file exists in `dir` (not so when stopped early on purpose).
    pub(super) fn all_written(&self, dir: &Path) -> bool {
        !self.parts.iter().any(|p| !part_path(dir, p.start).exists())
    }
}
