//! The final file: a run's part files assembled into `OUT`, and shard files of one run merged into
//! a file equal to a single run's.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glad::dataset::{DatasetFile, DatasetMeta, DatasetWriter};

use super::parts::part_path;
use super::report::{add, Clocks};

/// Assembles the part files of `parts` (in order) from the work folder `dir` into `out`, a file of
/// `total` instances written through a rename, then removes the work folder.
pub(super) fn assemble_parts(
    out: &Path,
    dir: &Path,
    meta: &DatasetMeta,
    parts: &[Range<u64>],
    total: usize,
    clocks: &Clocks,
) -> Result<()> {
    let t = Instant::now();
    let mut w = DatasetWriter::create(out, meta, total)?;
    for p in parts {
        let f = DatasetFile::open(&part_path(dir, p.start))?;
        append(&mut w, &f)?;
    }
    w.finish()?;
    add(&clocks.write, t);
    std::fs::remove_dir_all(dir).with_context(|| format!("cannot remove {}", dir.display()))?;
    Ok(())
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
    let files = open_in_run_order(shards)?;
    let meta = files[0].1.meta().clone();
    let count = check_cover(&files, &meta)?;
    let mut w = DatasetWriter::create(out, &meta, count as usize)?;
    for (_, f) in &files {
        append(&mut w, f)?;
    }
    w.finish()?;
    Ok(count as usize)
}

/// Opens the shard files, each with its first instance index, sorted by it.
fn open_in_run_order(shards: &[PathBuf]) -> Result<Vec<(u64, DatasetFile)>> {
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
    Ok(files)
}

/// Checks that the shards `files` (sorted, with their first indices) come from the run of `meta`
/// and cover it without gap or overlap; returns the instances they hold.
fn check_cover(files: &[(u64, DatasetFile)], meta: &DatasetMeta) -> Result<u64> {
    let mut expect = 0u64;
    let mut previous: Option<&DatasetFile> = None;
    for (first, f) in files {
        if f.meta().source != meta.source {
            bail!(
                "{} holds {} instances and {} holds {} instances: shards of a world-drawn run and of a trial run cannot be merged",
                f.path().display(),
                f.meta().source.name(),
                files[0].1.path().display(),
                meta.source.name()
            );
        }
        if f.meta() != meta {
            bail!(
                "{} comes from another run than {} (seed, config, map or size differ)",
                f.path().display(),
                files[0].1.path().display()
            );
        }
        if *first < expect {
            let prev = previous.expect("a shard before this one ends at `expect` > 0");
            let same =
                std::fs::canonicalize(f.path()).ok() == std::fs::canonicalize(prev.path()).ok();
            if same {
                bail!("{} is given twice", f.path().display());
            }
            bail!(
                "{} and {} overlap: both hold instances {first}..{} (the same shard twice?)",
                prev.path().display(),
                f.path().display(),
                expect.min(first + f.len() as u64)
            );
        }
        if *first > expect {
            bail!("shards do not cover the run: instances {expect}..{first} are missing (next file: {})", f.path().display());
        }
        expect = first + f.len() as u64;
        previous = Some(f);
    }
    if expect != meta.run_count {
        bail!(
            "shards cover instances 0..{expect} of {}: some shard is missing",
            meta.run_count
        );
    }
    Ok(expect)
}

/// Appends every instance of `f`, in order, to `w`.
fn append(w: &mut DatasetWriter, f: &DatasetFile) -> Result<()> {
    for i in 0..f.len() {
        w.push(&f.record(i)?)?;
    }
    Ok(())
}
