//! Estimator bundles: a directory with `estimator.toml`, the encoder record, the head record (both
//! burnpack) and a safetensors copy of all weights. [`EstimatorBundle`] loads one and maps IMs to
//! P(unsafe) — and, for the planner, to μ = 1 − P(unsafe).

use std::path::{Path, PathBuf};

use burn::prelude::*;
use burn::store::{
    BurnpackStore, FloatCastAdapter, HalfPrecisionAdapter, ModuleAdapter, ModuleSnapshot,
    SafetensorsStore,
};

use super::ann::SeAnn;
use super::encoder::{feature_len, im_batch, Encoder};
use super::manifest::{
    find_bundles, BundleError, EstimatorKind, EstimatorManifest, PerHead, ENCODER_FILE, HEAD_FILE,
    SAFETENSORS_FILE,
};
use super::svm::{SvmModel, SvmScalars};

/// A safety head.
#[derive(Debug)]
pub enum Head {
    /// SE-ANN.
    Ann(SeAnn),
    /// SE-SVM with its scalars.
    Svm(SvmModel, SvmScalars),
}

impl Head {
    /// P(unsafe) of a batch of features.
    ///
    /// # Shapes
    /// `[B, F]` → `B` probabilities
    pub fn unsafe_probability(&self, features: Tensor<2>) -> Vec<f32> {
        match self {
            Head::Ann(m) => m.unsafe_probability(features),
            Head::Svm(m, s) => m.unsafe_probability(features, s),
        }
    }
}

/// SHA-256 (hex) of a file's bytes ([`super::checksums::sha256_hex`], streamed).
pub fn file_sha256(path: &Path) -> std::io::Result<String> {
    super::checksums::sha256_hex(path)
}

/// The error when a record loaded into `path`'s module left tensors missing or mis-shaped;
/// `what` names the module the record should have been of.
fn check_complete(
    path: &Path,
    r: &burn::store::ApplyResult,
    what: impl FnOnce() -> String,
) -> Result<(), BundleError> {
    if r.errors.is_empty() && r.missing.is_empty() {
        return Ok(());
    }
    Err(invalid(
        path,
        format!(
            "not a {}: {} tensors missing, {} mis-shaped",
            what(),
            r.missing.len(),
            r.errors.len()
        ),
    ))
}

fn invalid(path: &Path, reason: impl Into<String>) -> BundleError {
    BundleError::Invalid {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BundleError + '_ {
    move |source| BundleError::Io {
        path: path.to_owned(),
        source,
    }
}

/// burn's store errors, kept as the source of a [`BundleError::Record`].
fn record_error<'a, E: std::fmt::Display>(
    path: &'a Path,
    what: &'static str,
) -> impl FnOnce(E) -> BundleError + 'a {
    move |e| BundleError::Record {
        path: path.to_owned(),
        what,
        source: e.to_string().into(),
    }
}

/// Loads an encoder record (burnpack) into a fresh encoder, failing on any missing, extra or
/// mis-shaped tensor.
pub fn load_encoder(path: &Path, device: &Device) -> Result<Encoder, BundleError> {
    if !path.exists() {
        return Err(BundleError::Missing {
            path: path.to_owned(),
        });
    }
    let mut encoder = Encoder::new(device);
    // A record in half precision (a shipped encoder) is widened to the network's f32.
    let mut store = BurnpackStore::from_file(path)
        .with_from_adapter(FloatCastAdapter::to(burn::tensor::DType::F32))
        .allow_partial(false);
    let result = encoder
        .load_from(&mut store)
        .map_err(record_error(path, "not an encoder record"))?;
    check_complete(path, &result, || "record of this encoder".into())?;
    Ok(encoder)
}

/// Every weight of a bundle under one root, for the safetensors copy (`encoder.*`, `ann.*` or
/// `svm.*`).
#[derive(Module, Debug)]
pub struct BundleWeights {
    /// The encoder.
    pub encoder: Encoder,
    /// SE-ANN, when the bundle is one.
    pub ann: Option<SeAnn>,
    /// SE-SVM, when the bundle is one.
    pub svm: Option<SvmModel>,
}

/// A loaded bundle.
#[derive(Debug)]
pub struct EstimatorBundle {
    /// The bundle's directory.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: EstimatorManifest,
    /// The encoder, in inference mode.
    pub encoder: Encoder,
    /// The head, in inference mode.
    pub head: Head,
    device: Device,
}

/// The encoder record of the bundle in `dir`: its own, or — in a shipped directory whose
/// bundles share one encoder — the one in the directory above it.
pub fn encoder_path(dir: &Path) -> PathBuf {
    let own = dir.join(ENCODER_FILE);
    match dir.parent().map(|p| p.join(ENCODER_FILE)) {
        Some(shared) if !own.exists() && shared.exists() => shared,
        _ => own,
    }
}

impl EstimatorBundle {
    /// Loads every bundle `dir` names ([`super::manifest::find_bundles`]: one bundle, or a
    /// directory with `se-ann/` and `se-svm/`) on `device`, each in the slot of its kind.
    pub fn load_all(dir: &Path, device: &Device) -> Result<PerHead<Self>, BundleError> {
        find_bundles(dir)?.try_map(|(d, _)| Self::load(&d, device))
    }

    /// [`Self::load_all`] for a simulation that labels merges by `rule`: refuses a bundle trained
    /// on a dataset labelled by another rule ([`EstimatorManifest::check_label_rule`]).
    pub fn load_all_for(
        dir: &Path,
        device: &Device,
        rule: &crate::trial::MergeRule,
    ) -> Result<PerHead<Self>, BundleError> {
        find_bundles(dir)?.try_map(|(d, _)| {
            EstimatorManifest::load(&d)?.check_label_rule(&d, rule)?;
            Self::load(&d, device)
        })
    }

    /// Loads `dir` on `device`, checking that the encoder is the one the head was trained on and
    /// that every record is complete.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, BundleError> {
        if !dir.is_dir() {
            return Err(BundleError::Missing {
                path: dir.to_owned(),
            });
        }
        super::checksums::verify_for_bundle(dir)?;
        let manifest = EstimatorManifest::load(dir)?;
        let enc_path = encoder_path(dir);
        let sha = file_sha256(&enc_path).map_err(|_| BundleError::Missing {
            path: enc_path.clone(),
        })?;
        if sha != manifest.encoder_sha256 {
            return Err(invalid(
                &enc_path,
                format!(
                    "encoder record {sha:.12}… is not the encoder this head was trained on ({:.12}…)",
                    manifest.encoder_sha256
                ),
            ));
        }
        let expected = feature_len(manifest.image_size as usize);
        if manifest.feature_len != expected {
            return Err(invalid(
                &dir.join(super::manifest::MANIFEST_FILE),
                format!(
                    "feature_len {} does not match {} px images ({expected})",
                    manifest.feature_len, manifest.image_size
                ),
            ));
        }
        let encoder = load_encoder(&enc_path, device)?.valid();
        let head = load_head(&dir.join(HEAD_FILE), &manifest, device)?;
        Ok(Self {
            dir: dir.to_owned(),
            manifest,
            encoder,
            head,
            device: device.clone(),
        })
    }

    /// P(unsafe) of IMs, each `[4 frames][4 cameras][S][S][3]` bytes at the bundle's image size,
    /// for the merges `sides` (one per IM; dataset codes 0 = mergeleft, 1 = mergeright). The sides
    /// reach the head only when the bundle takes the direction.
    ///
    /// # Panics
    /// When `sides` and `ims` differ in length.
    pub fn unsafe_probability(&self, ims: &[&[u8]], sides: &[u8]) -> Vec<f32> {
        assert_eq!(ims.len(), sides.len(), "one merge side per IM");
        let x = im_batch(ims, self.manifest.image_size as usize, &self.device);
        let features = self.encoder.features(x);
        let input = if self.manifest.direction_input {
            let one_hot: Vec<f32> = sides
                .iter()
                .flat_map(|&s| super::direction_one_hot(s))
                .collect();
            let d = Tensor::<2>::from_data(
                TensorData::new(one_hot, [sides.len(), super::DIRECTION_COLUMNS]),
                &self.device,
            );
            Tensor::cat(vec![features, d], 1)
        } else {
            features
        };
        self.head.unsafe_probability(input)
    }
}

/// The head record of a bundle (`head_path`), as its manifest describes it: SE-ANN's MLP of its
/// hidden units, or SE-SVM's support vectors with its scalars. Every tensor must be there and of
/// the manifest's shape.
fn load_head(
    head_path: &Path,
    manifest: &EstimatorManifest,
    device: &Device,
) -> Result<Head, BundleError> {
    if !head_path.exists() {
        return Err(BundleError::Missing {
            path: head_path.to_owned(),
        });
    }
    // A head shipped in half precision is widened to the network's f32.
    let mut store = BurnpackStore::from_file(head_path)
        .with_from_adapter(FloatCastAdapter::to(burn::tensor::DType::F32))
        .allow_partial(false);
    let check = |r: Result<burn::store::ApplyResult, String>| -> Result<(), BundleError> {
        let r = r.map_err(record_error(head_path, "not a head record"))?;
        check_complete(head_path, &r, || {
            format!(
                "{} record for {} features",
                manifest.kind.as_str(),
                manifest.head_input_len()
            )
        })
    };
    Ok(match manifest.kind {
        EstimatorKind::SeAnn => {
            let mut m = SeAnn::new(
                manifest.head_input_len(),
                manifest.hidden_units.unwrap_or(1024),
                device,
            );
            check(m.load_from(&mut store).map_err(|e| e.to_string()))?;
            Head::Ann(m.valid())
        }
        EstimatorKind::SeSvm => {
            let s = manifest.svm.expect("checked by the manifest");
            let mut m = SvmModel::zeros(manifest.head_input_len(), s.support_len, device);
            check(m.load_from(&mut store).map_err(|e| e.to_string()))?;
            Head::Svm(
                m.valid().widened(),
                SvmScalars {
                    gamma: s.gamma,
                    rho: s.rho,
                    platt_a: s.platt_a,
                    platt_b: s.platt_b,
                },
            )
        }
    })
}

/// The precision of an encoder record's weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// As trained: what `export` writes.
    F32,
    /// Half precision, half the bytes: what a repository ships (BatchNorm's statistics stay
    /// f32, as their variances underflow in f16). Loading widens it back to f32.
    F16,
}

/// Writes `encoder` to `path` in `precision`, without parameter ids (the same weights give the
/// same bytes); returns the record's SHA-256.
pub fn save_encoder(
    path: &Path,
    encoder: &Encoder,
    precision: Precision,
) -> Result<String, BundleError> {
    let store = BurnpackStore::from_file(path).overwrite(true);
    let mut store = match precision {
        Precision::F32 => store.with_to_adapter(super::WithoutParamIds),
        Precision::F16 => {
            store.with_to_adapter(HalfPrecisionAdapter::new().chain(super::WithoutParamIds))
        }
    };
    encoder
        .save_into(&mut store)
        .map_err(record_error(path, "cannot write the encoder record"))?;
    file_sha256(path).map_err(io_error(path))
}

/// How a head record stores an SE-SVM's support vectors, its bulk (an SE-ANN has none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupportPrecision {
    /// In the head's precision, as its other floats.
    AsHead,
    /// In 8 bits, blocks of values sharing a scale ([`SvmModel::with_support_q8`]): a quarter of
    /// f32's bytes. Loading widens them to f32 once.
    Q8,
}

/// Writes `head` to `path` in `precision` (an SE-SVM's support vectors in `support`), without
/// parameter ids; returns the record's SHA-256. Loading widens a half-precision or 8-bit record
/// back to f32, as an encoder's.
pub fn save_head(
    path: &Path,
    head: &Head,
    precision: Precision,
    support: SupportPrecision,
) -> Result<String, BundleError> {
    let store = BurnpackStore::from_file(path).overwrite(true);
    // Every float of a head is cast (an SE-SVM's support vectors, scaler and coefficients are
    // plain parameters, which the encoder's module-wise half-precision adapter leaves alone);
    // the cast passes 8-bit support vectors through as they are.
    let mut store = match precision {
        Precision::F32 => store.with_to_adapter(super::WithoutParamIds),
        Precision::F16 => store.with_to_adapter(
            FloatCastAdapter::to(burn::tensor::DType::F16).chain(super::WithoutParamIds),
        ),
    };
    match (head, support) {
        (Head::Ann(m), _) => m.save_into(&mut store),
        (Head::Svm(m, _), SupportPrecision::AsHead) => m.save_into(&mut store),
        (Head::Svm(m, _), SupportPrecision::Q8) => {
            m.clone().with_support_q8().save_into(&mut store)
        }
    }
    .map_err(record_error(path, "cannot write the head record"))?;
    file_sha256(path).map_err(io_error(path))
}

/// Writes a bundle: the records, the safetensors copy and the manifest (last, so that a directory
/// without a manifest is visibly incomplete). Fills in `manifest.encoder_sha256`.
pub fn save_bundle(
    dir: &Path,
    manifest: &mut EstimatorManifest,
    encoder: &Encoder,
    head: &Head,
) -> Result<(), BundleError> {
    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    let _ = std::fs::remove_file(dir.join(super::manifest::MANIFEST_FILE));
    remove_leftovers(dir)?;

    let enc_path = dir.join(ENCODER_FILE);
    manifest.encoder_sha256 = save_encoder(&enc_path, encoder, Precision::F32)?;
    save_head(
        &dir.join(HEAD_FILE),
        head,
        Precision::F32,
        SupportPrecision::AsHead,
    )?;
    let st_path = dir.join(SAFETENSORS_FILE);
    let mut st = SafetensorsStore::from_file(st_path.clone())
        .overwrite(true)
        .with_to_adapter(super::WithoutParamIds)
        .metadata("kind", manifest.kind.as_str())
        .metadata("encoder_sha256", manifest.encoder_sha256.clone());
    let (ann, svm) = match head {
        Head::Ann(m) => (Some(m.clone()), None),
        Head::Svm(m, _) => (None, Some(m.clone())),
    };
    let all = BundleWeights {
        encoder: encoder.clone(),
        ann,
        svm,
    };
    all.save_into(&mut st)
        .map_err(record_error(&st_path, "cannot write the safetensors copy"))?;
    sort_safetensors_header(&st_path)?;
    // The store writes through a temporary file (mode 0600); give the copy the mode the other
    // records were created with (the umask's), so whoever can read the bundle can read it.
    let mode = std::fs::metadata(&enc_path)
        .map_err(io_error(&enc_path))?
        .permissions();
    std::fs::set_permissions(&st_path, mode).map_err(io_error(&st_path))?;
    manifest.save(dir).map_err(io_error(dir))?;
    Ok(())
}

/// Rewrites a safetensors file's JSON header with every object's keys in sorted order, in place
/// and at its length (the format allows trailing spaces): the store writes its metadata from a
/// hash map, in an order that changes from run to run, and the same weights must give the same
/// bytes.
fn sort_safetensors_header(path: &Path) -> Result<(), BundleError> {
    use std::collections::BTreeMap;
    use std::io::{Read, Seek, SeekFrom, Write};
    let bad = |reason: &str| BundleError::Invalid {
        path: path.to_owned(),
        reason: format!("safetensors header: {reason}"),
    };
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(io_error(path))?;
    let mut len = [0u8; 8];
    file.read_exact(&mut len).map_err(io_error(path))?;
    let len = u64::from_le_bytes(len) as usize;
    let mut header = vec![0u8; len];
    file.read_exact(&mut header).map_err(io_error(path))?;
    let parsed: BTreeMap<String, BTreeMap<String, serde_json::Value>> =
        serde_json::from_slice(&header).map_err(|_| bad("not an object of objects"))?;
    let mut sorted = serde_json::to_vec(&parsed).map_err(|_| bad("cannot write it"))?;
    if sorted.len() > len {
        return Err(bad("longer once sorted"));
    }
    sorted.resize(len, b' ');
    file.seek(SeekFrom::Start(8)).map_err(io_error(path))?;
    file.write_all(&sorted).map_err(io_error(path))?;
    Ok(())
}

/// Removes the temporary files an export killed while writing left in `dir` (the record stores
/// write `NAME.PID-N.tmp` and `.tmpXXXXXX` files and rename them into place), so that a rerun
/// leaves exactly the bundle's files.
fn remove_leftovers(dir: &Path) -> Result<(), BundleError> {
    for entry in std::fs::read_dir(dir).map_err(io_error(dir))? {
        let path = entry.map_err(io_error(dir))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_file() && (name.ends_with(".tmp") || name.starts_with(".tmp")) {
            std::fs::remove_file(&path).map_err(io_error(&path))?;
        }
    }
    Ok(())
}

/// What identifies a bundle ([`super::manifest::BundleIdentity`]).
pub use super::manifest::BundleIdentity;

impl EstimatorBundle {
    /// What identifies the bundle: its kind and the SHA-256 of its encoder and head records.
    pub fn identity(&self) -> Result<BundleIdentity, BundleError> {
        let head = self.dir.join(HEAD_FILE);
        let head_sha256 = file_sha256(&head).map_err(|_| BundleError::Missing { path: head })?;
        Ok(BundleIdentity {
            kind: self.manifest.kind.as_str().to_owned(),
            encoder_sha256: self.manifest.encoder_sha256.clone(),
            head_sha256,
        })
    }

    /// The bundle's world calibration (`world-calibration.json` in its directory), checked to be
    /// this bundle's, fitted in the world `(map, vehicles)` on trips of another seed than
    /// `eval_seed`; `Ok(None)` when the bundle has none.
    pub fn world_calibration(
        &self,
        world: (&str, usize),
        eval_seed: u64,
    ) -> Result<Option<super::world_calibration::WorldCalibration>, CalibratedBundleError> {
        use super::world_calibration::{WorldCalibration, WORLD_CALIBRATION_FILE};
        let Some(c) = WorldCalibration::load(&self.dir)? else {
            return Ok(None);
        };
        c.check_for(
            &self.dir.join(WORLD_CALIBRATION_FILE),
            &self.identity()?,
            world,
            eval_seed,
        )?;
        Ok(Some(c))
    }
}

/// A bundle whose world calibration cannot be used ([`EstimatorBundle::world_calibration`]).
#[derive(Debug, thiserror::Error)]
pub enum CalibratedBundleError {
    /// The bundle's own files.
    #[error(transparent)]
    Bundle(#[from] BundleError),
    /// Its world calibration.
    #[error(transparent)]
    Calibration(#[from] super::world_calibration::WorldCalibrationError),
}

/// The planner's view of a bundle: μ = 1 − P(unsafe) of one IM.
impl super::SafetyEstimator for EstimatorBundle {
    fn name(&self) -> &str {
        self.manifest.kind.as_str()
    }

    /// # Panics
    /// When `size` is not the bundle's image size (the caller renders at the bundle's size).
    fn estimate(&self, im: &[u8], size: u32, side: crate::trial::MergeSide) -> f64 {
        assert_eq!(
            size, self.manifest.image_size,
            "IM of {size} px for an estimator of {} px",
            self.manifest.image_size
        );
        1.0 - self.unsafe_probability(&[im], &[side.code()])[0] as f64
    }

    /// The unsafe share of the bundle's test split (its split keeps the dataset's share).
    fn calibration_prior(&self) -> Option<f64> {
        self.manifest.confusion.unsafe_share()
    }
}
