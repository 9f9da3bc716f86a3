//! Features files: every IM of a dataset through the encoder Ψ, `/features f32 [N, F]` with
//! `/label`, `/road` and the encoder's identity (ARCHITECTURE.md, *Data contracts*), computed in
//! parts that a killed extraction resumes from, assembled into a temporary file and renamed into
//! place when complete.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use burn::prelude::*;
use glad::dataset::attrs::{create_file, read_str, write_str};
use glad::estimator::encoder::{feature_len, im_batch, Encoder};
use indicatif::{ProgressBar, ProgressStyle};

use crate::data::ImData;
use crate::provenance::{leak, EncoderProvenance, Leak, ScoredSet};

/// Value of the `kind` attribute of a features file.
pub const FEATURES_KIND: &str = "glad-features";

/// The features file's schema: 2 is schema 1 in the container of the IM datasets' schema 2
/// ([`glad::dataset::attrs`]: checksummed metadata, fixed-length text); both are read.
pub const FEATURES_SCHEMA: u32 = 2;

/// Columns the merge direction adds to a head's input: the one-hot `[mergeleft, mergeright]`.
pub const DIRECTION_COLUMNS: usize = glad::estimator::DIRECTION_COLUMNS;

/// A features file in memory.
pub struct Features {
    /// Rows.
    pub n: usize,
    /// Columns.
    pub f: usize,
    /// Row-major `[n, f]`.
    pub data: Vec<f32>,
    /// 1 = unsafe.
    pub labels: Vec<u8>,
    /// Road index per row.
    pub roads: Vec<u16>,
    /// Merge direction per row (`/behavior`: 0 = mergeleft, 1 = mergeright); empty in files
    /// written before the direction was kept.
    pub behaviors: Vec<u8>,
    /// Whether the last [`DIRECTION_COLUMNS`] columns are the direction one-hot
    /// ([`Features::with_direction`]) rather than encoder features.
    pub direction: bool,
    /// Road names.
    pub road_names: Vec<String>,
    /// SHA-256 of the encoder record.
    pub encoder_sha256: String,
    /// Image side (px) of the source dataset.
    pub image_size: u32,
    /// The dataset the features came from.
    pub source: String,
    /// SHA-256 of that dataset's map (empty when not recorded).
    pub map_sha256: String,
    /// Trial seed per row (empty in files written before seeds were kept).
    pub seeds: Vec<u64>,
    /// What the encoder was pretrained on, when it recorded it.
    pub encoder_provenance: Option<EncoderProvenance>,
    /// The label rule of the source dataset (its `label_rule` attribute; empty in files
    /// written before it was kept).
    pub label_rule: String,
}

impl Features {
    /// `rows × width` synthetic features for tests and benchmarks: uniform values in [0, 1), the
    /// label (unsafe with probability 0.465, the paper's share) adding `shift` to every `every`-th
    /// column — a signal a classifier can learn, the weaker the smaller `shift`. All on road 0.
    pub fn synthetic(rows: usize, width: usize, every: usize, shift: f32, seed: u64) -> Self {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let labels: Vec<u8> = (0..rows).map(|_| rng.random_bool(0.465) as u8).collect();
        let mut data = Vec::with_capacity(rows * width);
        for &l in &labels {
            for k in 0..width {
                let signal = if k % every == 0 {
                    l as f32 * shift
                } else {
                    0.0
                };
                data.push(rng.random::<f32>() + signal);
            }
        }
        Self {
            n: rows,
            f: width,
            data,
            labels,
            roads: vec![0; rows],
            behaviors: Vec::new(),
            direction: false,
            road_names: vec![],
            encoder_sha256: String::new(),
            image_size: 0,
            source: "synthetic".into(),
            map_sha256: String::new(),
            seeds: Vec::new(),
            encoder_provenance: None,
            label_rule: String::new(),
        }
    }

    /// The rows `idx`, in that order, as features of their own.
    pub fn select(&self, idx: &[usize]) -> Self {
        Self {
            n: idx.len(),
            f: self.f,
            data: idx
                .iter()
                .flat_map(|&i| self.row(i).iter().copied())
                .collect(),
            labels: idx.iter().map(|&i| self.labels[i]).collect(),
            roads: idx.iter().map(|&i| self.roads[i]).collect(),
            behaviors: if self.behaviors.is_empty() {
                Vec::new()
            } else {
                idx.iter().map(|&i| self.behaviors[i]).collect()
            },
            direction: self.direction,
            road_names: self.road_names.clone(),
            encoder_sha256: self.encoder_sha256.clone(),
            image_size: self.image_size,
            source: self.source.clone(),
            map_sha256: self.map_sha256.clone(),
            seeds: if self.seeds.is_empty() {
                Vec::new()
            } else {
                idx.iter().map(|&i| self.seeds[i]).collect()
            },
            encoder_provenance: self.encoder_provenance.clone(),
            label_rule: self.label_rule.clone(),
        }
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.f..][..self.f]
    }

    /// Rows `idx` as a `[len, f]` tensor.
    pub fn batch(&self, idx: &[usize], device: &Device) -> Tensor<2> {
        let mut v = Vec::with_capacity(idx.len() * self.f);
        for &i in idx {
            v.extend_from_slice(self.row(i));
        }
        Tensor::from_data(TensorData::new(v, [idx.len(), self.f]), device)
    }

    /// Reads and checks a features file.
    pub fn open(path: &Path) -> Result<Self> {
        if !path.exists() {
            bail!("{}: no such features file", path.display());
        }
        let file = hdf5::File::open(path)
            .map_err(|e| anyhow::anyhow!("{}: not an HDF5 file ({e})", path.display()))?;
        let s = |name: &str| -> Result<String> {
            read_str(&file, name).map_err(|_| {
                anyhow::anyhow!(
                    "{}: no `{name}` attribute (not a glad features file)",
                    path.display()
                )
            })
        };
        if s("kind")? != FEATURES_KIND {
            bail!("{}: not a glad features file", path.display());
        }
        let image_size: u32 = file
            .attr("image_size")
            .and_then(|a| a.read_scalar())
            .map_err(|e| anyhow::anyhow!("{}: image_size: {e}", path.display()))?;
        let (n, f, data) = read_matrix(&file, path, image_size)?;
        let required = |name: &str| anyhow::anyhow!("{}: /{name}: no such column", path.display());
        let labels: Vec<u8> = column(&file, path, "label", n)?.ok_or_else(|| required("label"))?;
        let roads: Vec<u16> = column(&file, path, "road", n)?.ok_or_else(|| required("road"))?;
        let seeds: Vec<u64> = column(&file, path, "seed", n)?.unwrap_or_default();
        let behaviors: Vec<u8> = column(&file, path, "behavior", n)?.unwrap_or_default();
        if let Some(b) = behaviors.iter().find(|&&b| b > 1) {
            bail!(
                "{}: /behavior holds {b}; expected 0 (mergeleft) or 1 (mergeright)",
                path.display()
            );
        }
        let encoder_provenance = match s("encoder_provenance") {
            Ok(text) => Some(toml::from_str(&text).with_context(|| {
                format!(
                    "{}: the encoder_provenance attribute is not a provenance record",
                    path.display()
                )
            })?),
            Err(_) => None,
        };
        Ok(Self {
            n,
            f,
            data,
            labels,
            roads,
            behaviors,
            direction: false,
            road_names: s("roads")?
                .split('\n')
                .filter(|s| !s.is_empty())
                .map(str::to_owned)
                .collect(),
            encoder_sha256: s("encoder_sha256")?,
            image_size,
            source: s("source")?,
            map_sha256: s("source_map_sha256").unwrap_or_default(),
            seeds,
            encoder_provenance,
            label_rule: s("source_label_rule").unwrap_or_default(),
        })
    }
}

/// The `/features` matrix of a features file: its rows, its width (checked against what
/// `image_size` px images give) and its values, every one finite.
fn read_matrix(
    file: &hdf5::File,
    path: &Path,
    image_size: u32,
) -> Result<(usize, usize, Vec<f32>)> {
    let ds = file
        .dataset("features")
        .map_err(|_| anyhow::anyhow!("{}: no /features", path.display()))?;
    let shape = ds.shape();
    if shape.len() != 2 {
        bail!(
            "{}: /features has shape {shape:?}, expected [N, F]",
            path.display()
        );
    }
    let (n, f) = (shape[0], shape[1]);
    let expected = feature_len(image_size as usize);
    if f != expected {
        bail!("{}: /features is {f} wide, but {image_size} px images give {expected} features (wrong encoder or a truncated file)", path.display());
    }
    let data: Vec<f32> = ds
        .read_raw()
        .with_context(|| format!("{}: /features", path.display()))?;
    if data.len() != n * f {
        bail!(
            "{}: /features holds {} values, expected {}",
            path.display(),
            data.len(),
            n * f
        );
    }
    // A NaN or an infinity would poison the scaler and the heads' sums without an error.
    if let Some(at) = data.iter().position(|v| !v.is_finite()) {
        bail!(
            "{}: /features holds {} at row {}, column {} (a damaged file, or an encoder that diverged)",
            path.display(),
            data[at],
            at / f.max(1),
            at % f.max(1)
        );
    }
    Ok((n, f, data))
}

/// A per-row column of a features file, `None` when the file has none; an error when it cannot
/// be read or does not hold `n` rows.
fn column<T: hdf5::H5Type>(
    file: &hdf5::File,
    path: &Path,
    name: &str,
    n: usize,
) -> Result<Option<Vec<T>>> {
    let Ok(ds) = file.dataset(name) else {
        return Ok(None);
    };
    let values: Vec<T> = ds
        .read_raw()
        .with_context(|| format!("{}: /{name}", path.display()))?;
    if values.len() != n {
        bail!("{}: /{name} does not have {n} rows", path.display());
    }
    Ok(Some(values))
}

fn str_attr(file: &hdf5::File, name: &str, value: &str) -> Result<()> {
    write_str(file, name, value).with_context(|| format!("attribute {name}"))
}

/// Batches of the encoder per part of an extraction in progress: a killed extraction loses at
/// most one part's work.
pub const PART_BATCHES: usize = 16;

/// What an extraction was started with, stored beside its parts (`OUT.parts/run.toml`) to check a
/// resume against: the same encoder on the same dataset in the same batches.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct ExtractionRun {
    generator: String,
    encoder_sha256: String,
    source: String,
    source_map_sha256: String,
    /// SHA-256 of the dataset's labels and seeds: another dataset at the same path differs here.
    source_rows_sha256: String,
    rows: usize,
    image_size: usize,
    batch: usize,
}

/// Whether an extraction may continue one that was interrupted, or keep a finished output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse an output or a work folder that is already there.
    Refuse,
    /// Continue the work folder's parts; a finished output of the same run is kept as it is.
    Resume,
}

/// Extracts the features of every IM of `data` into `out` (an HDF5 features file), in parts of
/// [`PART_BATCHES`] batches under `OUT.parts/`, each written whole before the next begins, then
/// assembled into a temporary file that is read back before it takes the name. A resumed
/// extraction computes only the missing parts, in the same batches, so its file is the bytes an
/// uninterrupted one writes. `OUT.lock` keeps a second process off the same output.
pub fn extract(
    data: &ImData,
    encoder: &Encoder,
    encoder_sha256: &str,
    provenance: Option<&EncoderProvenance>,
    batch: usize,
    out: &Path,
    existing: Existing,
) -> Result<()> {
    let s = data.image_size();
    glad::estimator::encoder::check_image_size(s)
        .with_context(|| format!("{}: cannot extract features", data.file.path().display()))?;
    let batch = batch.max(1);
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the directory", dir.display()))?;
    }
    let _lock = glad::files::lock_output(out)?;
    let run = ExtractionRun {
        generator: format!("glad-train {}", env!("CARGO_PKG_VERSION")),
        encoder_sha256: encoder_sha256.to_owned(),
        source: data.file.path().display().to_string(),
        source_map_sha256: data.file.meta().map_sha256.clone(),
        source_rows_sha256: rows_sha256(data)?,
        rows: data.len(),
        image_size: s,
        batch,
    };
    let parts = parts_dir(out);
    if out.exists() {
        return keep_finished(out, &parts, &run, existing);
    }
    start_or_resume(&parts, &run, existing)?;
    compute_parts(data, encoder, &run, &parts)?;
    assemble(data, &run, provenance, &parts, out)?;
    std::fs::remove_dir_all(&parts)
        .with_context(|| format!("{}: cannot remove the finished parts", parts.display()))?;
    Ok(())
}

/// `OUT.parts`, the work folder of an extraction into `out`.
fn parts_dir(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".parts");
    PathBuf::from(name)
}

/// SHA-256 of a dataset's labels and seeds, in instance order.
fn rows_sha256(data: &ImData) -> Result<String> {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(&data.labels);
    for seed in data.file.seeds()? {
        h.update(seed.to_le_bytes());
    }
    Ok(format!("{:x}", h.finalize()))
}

/// An output that is already there: kept when resuming and it is this run's (its encoder, its
/// dataset and rows), refused otherwise — nothing is overwritten.
fn keep_finished(out: &Path, parts: &Path, run: &ExtractionRun, existing: Existing) -> Result<()> {
    if existing == Existing::Refuse {
        bail!(
            "{}: the file exists; pass --resume to keep it (it is checked against this run), or remove it",
            out.display()
        );
    }
    let done = Features::open(out)?;
    if done.encoder_sha256 != run.encoder_sha256 || done.source != run.source || done.n != run.rows
    {
        bail!(
            "{}: the file holds the features of another encoder or dataset ({} rows of {} by encoder {:.12}…); remove it to extract these",
            out.display(),
            done.n,
            done.source,
            done.encoder_sha256
        );
    }
    // An assembly killed after its rename but before the clean-up leaves the parts behind.
    if parts.exists() {
        std::fs::remove_dir_all(parts)
            .with_context(|| format!("{}: cannot remove the finished parts", parts.display()))?;
    }
    eprintln!("{}: already extracted (kept)", out.display());
    Ok(())
}

/// Creates the work folder with its `run.toml`, or checks the one there when resuming.
fn start_or_resume(parts: &Path, run: &ExtractionRun, existing: Existing) -> Result<()> {
    let manifest = parts.join("run.toml");
    // A run killed between creating the folder and writing its `run.toml` wrote no part yet.
    if parts.exists() && (manifest.exists() || existing == Existing::Refuse) {
        if existing == Existing::Refuse {
            bail!(
                "{}: an interrupted extraction is there; pass --resume to continue it, or remove it",
                parts.display()
            );
        }
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("{}: cannot read", manifest.display()))?;
        let was: ExtractionRun = toml::from_str(&text).map_err(|e| {
            let why = e.message().replace('\n', " ");
            anyhow::anyhow!("{} is damaged: {why}", manifest.display())
        })?;
        if &was != run {
            bail!(
                "--resume: {} was started with another encoder, dataset or --batch; remove it to start afresh",
                parts.display()
            );
        }
        return Ok(());
    }
    std::fs::create_dir_all(parts)
        .with_context(|| format!("{}: cannot create", parts.display()))?;
    write_whole(&manifest, toml::to_string(run)?.as_bytes())
}

/// Writes a file of the work folder whole ([`glad::files::write_whole`]).
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    glad::files::write_whole(path, bytes)
        .with_context(|| format!("{}: cannot write (disk full?)", path.display()))
}

/// The rows of part `k`.
fn part_rows(run: &ExtractionRun, k: usize) -> std::ops::Range<usize> {
    let rows = run.batch * PART_BATCHES;
    k * rows..((k + 1) * rows).min(run.rows)
}

/// Part `k`'s file: its rows' features, little-endian f32, row-major.
fn part_path(parts: &Path, k: usize) -> PathBuf {
    parts.join(format!("part-{k:05}.f32"))
}

/// Computes the parts not yet on disk, each from its batches, with a progress bar over the rows.
fn compute_parts(
    data: &ImData,
    encoder: &Encoder,
    run: &ExtractionRun,
    parts: &Path,
) -> Result<()> {
    let device = glad::estimator::default_device();
    let encoder = encoder.valid();
    let (s, f) = (run.image_size, feature_len(run.image_size));
    let count = run.rows.div_ceil(run.batch * PART_BATCHES);
    let done = |k: usize| {
        std::fs::metadata(part_path(parts, k))
            .is_ok_and(|m| m.len() == (part_rows(run, k).len() * f * 4) as u64)
    };
    let bar = ProgressBar::new(run.rows as u64).with_style(
        ProgressStyle::with_template("features [{bar:30}] {pos}/{len} {per_sec} eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    for k in 0..count {
        let rows = part_rows(run, k);
        if done(k) {
            bar.inc(rows.len() as u64);
            continue;
        }
        let mut bytes = Vec::with_capacity(rows.len() * f * 4);
        let all: Vec<usize> = rows.collect();
        for chunk in all.chunks(run.batch) {
            let ims = data.ims(chunk)?;
            let refs: Vec<&[u8]> = ims.iter().map(|v| v.as_slice()).collect();
            let v = encoder
                .features(im_batch(&refs, s, &device))
                .into_data()
                .try_to_vec::<f32>()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            bytes.extend(v.iter().flat_map(|x| x.to_le_bytes()));
            bar.inc(chunk.len() as u64);
        }
        write_whole(&part_path(parts, k), &bytes)?;
    }
    bar.finish_and_clear();
    Ok(())
}

/// Assembles the parts with the dataset's columns and the encoder's identity into a temporary
/// HDF5 file, reads it back, and renames it to `out` ([`glad::files::write_via_temp`]); a failure
/// removes the temporary.
fn assemble(
    data: &ImData,
    run: &ExtractionRun,
    provenance: Option<&EncoderProvenance>,
    parts: &Path,
    out: &Path,
) -> Result<()> {
    glad::files::write_via_temp(
        out,
        |tmp| write_file(data, run, provenance, parts, tmp, out),
        |tmp, e| anyhow::Error::new(e).context(format!("cannot move {} into place", tmp.display())),
    )
}

/// Copies the parts into `/features`, one encoder batch (one chunk) at a time.
fn write_parts(ds: &hdf5::Dataset, run: &ExtractionRun, parts: &Path) -> Result<()> {
    let f = feature_len(run.image_size);
    for k in 0..run.rows.div_ceil(run.batch * PART_BATCHES) {
        let rows = part_rows(run, k);
        let path = part_path(parts, k);
        let bytes =
            std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        if bytes.len() != rows.len() * f * 4 {
            bail!(
                "{}: {} bytes, expected {}",
                path.display(),
                bytes.len(),
                rows.len() * f * 4
            );
        }
        let values: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        for (i, block) in values.chunks(run.batch * f).enumerate() {
            let at = rows.start + i * run.batch;
            let arr = ndarray::ArrayView2::from_shape((block.len() / f, f), block)?;
            ds.write_slice(arr, ndarray::s![at..at + block.len() / f, ..])?;
        }
    }
    Ok(())
}

/// Writes the features file at `tmp` (named `out` in its errors) and checks that it reads back.
fn write_file(
    data: &ImData,
    run: &ExtractionRun,
    provenance: Option<&EncoderProvenance>,
    parts: &Path,
    tmp: &Path,
    out: &Path,
) -> Result<()> {
    let (n, f) = (run.rows, feature_len(run.image_size));
    let file = create_file(tmp).with_context(|| format!("{}: cannot create", tmp.display()))?;
    let ds = file
        .new_dataset::<f32>()
        .shape([n, f])
        .chunk([run.batch.min(n).max(1), f])
        .create("features")?;
    write_parts(&ds, run, parts)?;
    file.new_dataset_builder()
        .with_data(&data.labels)
        .create("label")?;
    file.new_dataset_builder()
        .with_data(&data.roads)
        .create("road")?;
    file.new_dataset_builder()
        .with_data(&data.file.seeds()?)
        .create("seed")?;
    file.new_dataset_builder()
        .with_data(&data.file.behaviors()?)
        .create("behavior")?;
    if let Some(p) = provenance {
        str_attr(&file, "encoder_provenance", &toml::to_string(p)?)?;
    }
    let cameras: Vec<&str> = glad::estimator::encoder::FEATURE_CAMERA_ORDER
        .iter()
        .map(|&c| glad::trial::layout::PAPER_CAMERAS[c].name)
        .collect();
    str_attr(&file, "kind", FEATURES_KIND)?;
    str_attr(&file, "encoder_sha256", &run.encoder_sha256)?;
    str_attr(&file, "source", &run.source)?;
    str_attr(&file, "source_map_sha256", &run.source_map_sha256)?;
    str_attr(&file, "source_label_rule", &data.file.meta().label_rule)?;
    str_attr(&file, "roads", &data.file.meta().roads.join("\n"))?;
    str_attr(&file, "feature_cameras", &cameras.join(","))?;
    file.new_attr::<u32>()
        .create("image_size")?
        .write_scalar(&(run.image_size as u32))?;
    file.new_attr::<u32>()
        .create("schema")?
        .write_scalar(&FEATURES_SCHEMA)?;
    // Everything on disk before the rename, and every write checked: libhdf5 defers writes to
    // its caches and a close reports none of their errors (a full disk left a truncated file
    // here, renamed into place as if complete). The file is read back before it takes the name.
    drop(ds);
    file.flush().map_err(|e| {
        let why = glad::dataset::one_line(&e);
        anyhow::anyhow!("{}: cannot write (disk full?): {why}", out.display())
    })?;
    file.close()?;
    Features::open(tmp).map(drop).with_context(|| {
        format!(
            "{}: the written features do not read back (disk full?)",
            out.display()
        )
    })
}

impl Features {
    /// Columns that came from the encoder (without the direction one-hot).
    pub fn encoder_len(&self) -> usize {
        self.f - if self.direction { DIRECTION_COLUMNS } else { 0 }
    }

    /// Takes the merge direction of every row from the dataset the features came from, for files
    /// extracted before `/behavior` was kept (the rows must be that dataset's, in its order).
    pub fn fill_behaviors_from(&mut self, dataset: &Path) -> Result<()> {
        let file = glad::dataset::DatasetFile::open(dataset)?;
        let behaviors = file
            .behaviors()
            .with_context(|| format!("{}: /behavior", dataset.display()))?;
        if behaviors.len() != self.n {
            bail!(
                "{}: {} instances, but the features hold {} rows",
                dataset.display(),
                behaviors.len(),
                self.n
            );
        }
        self.behaviors = behaviors;
        Ok(())
    }

    /// The heads' input with the question asked: every row followed by the merge direction as a
    /// one-hot pair `[mergeleft, mergeright]` (`[n, f]` → `[n, f + 2]`). The images alone do not
    /// say which merge is asked about (a car in the middle lane sees the same pictures for both).
    pub fn with_direction(&self) -> Result<Self> {
        if self.direction {
            return Ok(self.select(&(0..self.n).collect::<Vec<_>>()));
        }
        if self.behaviors.len() != self.n {
            bail!(
                "the features of {} hold no merge direction (/behavior): extract them again, or pass --no-direction",
                self.source
            );
        }
        let f = self.f + DIRECTION_COLUMNS;
        let mut data = Vec::with_capacity(self.n * f);
        for (i, &b) in self.behaviors.iter().enumerate() {
            data.extend_from_slice(self.row(i));
            data.extend_from_slice(&glad::estimator::direction_one_hot(b));
        }
        let mut out = self.select(&[]);
        out.n = self.n;
        out.f = f;
        out.data = data;
        out.labels = self.labels.clone();
        out.roads = self.roads.clone();
        out.behaviors = self.behaviors.clone();
        out.seeds = self.seeds.clone();
        out.direction = true;
        Ok(out)
    }

    /// What the encoder's pretraining shares with these rows (the split's `train_share` and `seed`
    /// decide the cross-road test roads); `None` when the encoder recorded no provenance or the file
    /// no seeds.
    pub fn leak(&self, train_share: f64, seed: u64) -> Option<Leak> {
        let prov = self.encoder_provenance.as_ref()?;
        if self.seeds.is_empty() {
            return None;
        }
        Some(leak(
            prov,
            &ScoredSet {
                map_sha256: &self.map_sha256,
                seeds: &self.seeds,
                roads: &self.roads,
                road_names: &self.road_names,
            },
            train_share,
            seed,
        ))
    }

    /// The leak-free protocol before scoring: refuses (`allow_leak` false) or loudly flags an
    /// encoder whose pretraining shares instances or cross-road test roads with these rows, and
    /// warns when that cannot be checked. Returns the leak found, if any.
    pub fn guard_leak(
        &self,
        path: &Path,
        train_share: f64,
        seed: u64,
        allow_leak: bool,
    ) -> Result<Option<Leak>> {
        match self.leak(train_share, seed) {
            None => {
                eprintln!(
                    "warning: {}: the encoder's pretraining set is not recorded; cannot check that it never saw a scored instance",
                    path.display()
                );
                Ok(None)
            }
            Some(l) if !l.any() => Ok(None),
            Some(l) if allow_leak => {
                eprintln!(
                    "WARNING: {}: scores are not leak-free: {} (--allow-leak)",
                    path.display(),
                    l.describe()
                );
                Ok(Some(l))
            }
            Some(l) => bail!(
                "{}: the encoder saw what it would be scored on: {}; pretrain on another collection seed with `--held-out {}` (or pass --allow-leak to score anyway, flagged)",
                path.display(),
                l.describe(),
                self.source
            ),
        }
    }
}
