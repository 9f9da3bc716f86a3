//! Shipping estimators: `glad-train ship` turns an export (`DIR/se-ann`, `DIR/se-svm`, each with
//! its own copy of the encoder) into the directory a repository carries — one encoder record
//! shared by both heads (in half precision by default) and the heads' records (optionally so), their reports, and a
//! `SHA256SUMS` over every file that loading checks. `glad-train checksums` rewrites that file
//! after something is added (the world calibrations of `glad sim calibrate`, the F1 table).
//!
//! Left out of the shipped heads: `weights.safetensors` (a second copy of every weight, for other
//! tools: `export` writes it) and any `world-calibration.json` (fitted to the exported encoder's
//! outputs, which a half-precision encoder changes: calibrate the shipped bundles).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use glad::estimator::bundle::{
    save_encoder, save_head, EstimatorBundle, Precision, SupportPrecision,
};
use glad::estimator::checksums::{write_checksums, CHECKSUM_FILE};
use glad::estimator::manifest::{
    find_bundles, EstimatorManifest, ENCODER_FILE, HEAD_FILE, MANIFEST_FILE, SAFETENSORS_FILE,
};
use glad::estimator::world_calibration::WORLD_CALIBRATION_FILE;

/// What `ship` wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ShipReport {
    /// The shipped directory.
    pub out: PathBuf,
    /// SHA-256 of the shared encoder record.
    pub encoder_sha256: String,
    /// SHA-256 of the exported encoder it was written from.
    pub exported_encoder_sha256: String,
    /// Bytes of every file in the directory.
    pub bytes: u64,
    /// The heads shipped (`se-ann`, `se-svm`).
    pub heads: Vec<String>,
}

/// Files of an exported head that the shipped directory does not carry.
fn left_out(name: &str) -> bool {
    [ENCODER_FILE, SAFETENSORS_FILE, WORLD_CALIBRATION_FILE].contains(&name)
        || name.ends_with(".tmp")
}

/// Ships the export in `bundles` to `out` (replacing it: built beside it as `OUT.tmp`, then
/// renamed) with the encoder in `precision`, the heads in `head_precision` and an SE-SVM's
/// support vectors in `support`.
pub fn ship(
    bundles: &Path,
    out: &Path,
    precision: Precision,
    head_precision: Precision,
    support: SupportPrecision,
) -> Result<ShipReport> {
    let heads = exported_heads(bundles)?;
    let exported_sha = heads[0].1.encoder_sha256.clone();
    refuse_nested(bundles, out)?;
    let tmp = fresh_temp_dir(out)?;
    // Loaded through the bundle loader's checks: the encoder is the one the heads were trained on.
    let device = glad::estimator::default_device();
    let exported = EstimatorBundle::load(&heads[0].0, &device)?;
    let encoder_sha256 = save_encoder(&tmp.join(ENCODER_FILE), &exported.encoder, precision)?;
    let mut names = Vec::new();
    for (dir, manifest) in &heads {
        let shipped = EstimatorManifest {
            encoder_sha256: encoder_sha256.clone(),
            ..manifest.clone()
        };
        ship_head(dir, &shipped, &tmp, (head_precision, support), &device)?;
        names.push(manifest.kind.as_str().to_owned());
    }
    write_all_checksums(&tmp)?;
    glad::files::replace_dir(&tmp, out).with_context(|| {
        format!(
            "{}: cannot replace it with {}",
            out.display(),
            tmp.display()
        )
    })?;
    Ok(ShipReport {
        out: out.to_owned(),
        encoder_sha256,
        exported_encoder_sha256: exported_sha,
        bytes: files_under(out)?
            .iter()
            .map(|f| out.join(f).metadata().map_or(0, |m| m.len()))
            .sum(),
        heads: names,
    })
}

/// The exported heads under `bundles` (at least one), all trained on one encoder.
fn exported_heads(bundles: &Path) -> Result<Vec<(PathBuf, EstimatorManifest)>> {
    let found = find_bundles(bundles)?;
    let heads: Vec<(PathBuf, EstimatorManifest)> =
        [found.se_ann, found.se_svm].into_iter().flatten().collect();
    if heads.is_empty() {
        bail!(
            "{}: no estimator bundle (se-ann/, se-svm/) to ship",
            bundles.display()
        );
    }
    let exported_sha = &heads[0].1.encoder_sha256;
    if let Some((dir, _)) = heads
        .iter()
        .find(|(_, m)| &m.encoder_sha256 != exported_sha)
    {
        bail!(
            "{} was trained on another encoder than {}: export both heads from one features file",
            dir.display(),
            heads[0].0.display()
        );
    }
    Ok(heads)
}

/// Refuses a shipped directory that holds, or is inside, the export (shipping replaces it).
fn refuse_nested(bundles: &Path, out: &Path) -> Result<()> {
    // `out` need not exist yet: its absolute path then stands for it.
    let full = |p: &Path| p.canonicalize().or_else(|_| std::path::absolute(p));
    let inside = |a: &Path, b: &Path| match (full(a), full(b)) {
        (Ok(a), Ok(b)) => a.starts_with(&b) || b.starts_with(&a),
        _ => false,
    };
    if inside(bundles, out) {
        bail!(
            "{}: the shipped directory may not hold, or be inside, the export {} (it is replaced)",
            out.display(),
            bundles.display()
        );
    }
    Ok(())
}

/// The empty temporary directory beside `out` that the shipped directory is built in.
fn fresh_temp_dir(out: &Path) -> Result<PathBuf> {
    let tmp = glad::files::temp_path(out);
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)
            .with_context(|| format!("{}: cannot remove", tmp.display()))?;
    }
    std::fs::create_dir_all(&tmp).with_context(|| format!("{}: cannot create", tmp.display()))?;
    Ok(tmp)
}

/// Ships the exported head in `dir` into `tmp/<kind>`: its record in `precision` (support vectors
/// in `support`), its reports (not the files [`left_out`]) and the manifest `shipped` (which
/// names the shared encoder).
fn ship_head(
    dir: &Path,
    shipped: &EstimatorManifest,
    tmp: &Path,
    (precision, support): (Precision, SupportPrecision),
    device: &burn::prelude::Device,
) -> Result<()> {
    let target = tmp.join(shipped.kind.as_str());
    std::fs::create_dir_all(&target)?;
    let bundle = EstimatorBundle::load(dir, device)?;
    save_head(&target.join(HEAD_FILE), &bundle.head, precision, support)?;
    for entry in std::fs::read_dir(dir).with_context(|| format!("{}", dir.display()))? {
        let path = entry?.path();
        let file = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if path.is_file() && !left_out(file) && file != MANIFEST_FILE && file != HEAD_FILE {
            std::fs::copy(&path, target.join(file))
                .with_context(|| format!("{}: cannot copy", path.display()))?;
        }
    }
    shipped
        .save(&target)
        .with_context(|| format!("{}: cannot write", target.join(MANIFEST_FILE).display()))?;
    Ok(())
}

/// Every file under `dir` but its checksum file, relative to it, sorted.
fn files_under(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let here = dir.join(&rel);
        for entry in std::fs::read_dir(&here).with_context(|| format!("{}", here.display()))? {
            let entry = entry?;
            let rel = rel.join(entry.file_name());
            if entry.file_type()?.is_dir() {
                stack.push(rel);
            } else if rel != Path::new(CHECKSUM_FILE) {
                out.push(rel);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Writes `dir/SHA256SUMS` over every file under `dir`; returns how many it lists.
pub fn write_all_checksums(dir: &Path) -> Result<usize> {
    if !dir.is_dir() {
        bail!("{}: no such directory", dir.display());
    }
    let files = files_under(dir)?;
    write_checksums(dir, &files)?;
    Ok(files.len())
}
