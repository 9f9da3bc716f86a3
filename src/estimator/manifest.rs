//! `estimator.toml`, the manifest of an estimator bundle: what the estimator is, what input it
//! takes, which encoder it was trained on, and how it scored on its test split — the confusion
//! matrix and the histograms of its P(unsafe) per confusion cell that the abstract simulation
//! draws μ from. Readable without the `estimator` feature (no network needed to read it).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Version of the bundle layout.
pub const BUNDLE_SCHEMA: u32 = 1;
/// File name of the manifest inside a bundle directory.
pub const MANIFEST_FILE: &str = "estimator.toml";
/// Encoder record inside a bundle (burnpack).
pub const ENCODER_FILE: &str = "encoder.bpk";
/// Head record inside a bundle (burnpack).
pub const HEAD_FILE: &str = "head.bpk";
/// Safetensors copy of the encoder and head weights.
pub const SAFETENSORS_FILE: &str = "weights.safetensors";

/// Which head a bundle carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// The 1024-unit MLP.
    SeAnn,
    /// The RBF SVC.
    SeSvm,
}

impl EstimatorKind {
    /// `"se-ann"` / `"se-svm"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::SeAnn => "se-ann",
            Self::SeSvm => "se-svm",
        }
    }
}

pub use crate::metrics::{Confusion, Metrics};

/// Histograms of P(unsafe) over `[0, 1]` in equal bins, one per confusion cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RiskHistograms {
    /// Number of equal bins over [0, 1].
    pub bins: usize,
    /// Counts for true positives.
    pub tp: Vec<u64>,
    /// Counts for true negatives.
    pub tn: Vec<u64>,
    /// Counts for false positives.
    pub fp: Vec<u64>,
    /// Counts for false negatives.
    #[serde(rename = "fn")]
    pub fn_: Vec<u64>,
}

impl RiskHistograms {
    /// Histograms of `probabilities` (P(unsafe)) by cell, with verdict = p ≥ `threshold`.
    pub fn from_scores(labels: &[u8], probabilities: &[f32], threshold: f32, bins: usize) -> Self {
        let mut h = Self {
            bins,
            tp: vec![0; bins],
            tn: vec![0; bins],
            fp: vec![0; bins],
            fn_: vec![0; bins],
        };
        for (&y, &p) in labels.iter().zip(probabilities) {
            let bin = ((p.clamp(0.0, 1.0) * bins as f32) as usize).min(bins - 1);
            let cell = match (y != 0, p >= threshold) {
                (true, true) => &mut h.tp,
                (false, false) => &mut h.tn,
                (false, true) => &mut h.fp,
                (true, false) => &mut h.fn_,
            };
            cell[bin] += 1;
        }
        h
    }

    /// The cell of a verdict on a merge that is unsafe or not.
    pub fn cell(&self, truly_unsafe: bool, verdict_unsafe: bool) -> &[u64] {
        match (truly_unsafe, verdict_unsafe) {
            (true, true) => &self.tp,
            (false, false) => &self.tn,
            (false, true) => &self.fp,
            (true, false) => &self.fn_,
        }
    }

    /// Draws a risk (P(unsafe)) from a cell's histogram given a uniform `u ∈ [0, 1)` for the bin and
    /// `v ∈ [0, 1)` within it; `None` when the cell is empty.
    pub fn draw(&self, truly_unsafe: bool, verdict_unsafe: bool, u: f64, v: f64) -> Option<f64> {
        let cell = self.cell(truly_unsafe, verdict_unsafe);
        let total: u64 = cell.iter().sum();
        if total == 0 {
            return None;
        }
        let target = (u * total as f64) as u64;
        let mut acc = 0;
        for (i, &c) in cell.iter().enumerate() {
            acc += c;
            if target < acc {
                return Some((i as f64 + v) / self.bins as f64);
            }
        }
        Some(1.0)
    }
}

/// The SVC's scalars (the tensors are in the head record).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SvmManifest {
    /// RBF γ.
    pub gamma: f64,
    /// Decision bias.
    pub rho: f64,
    /// Platt slope.
    pub platt_a: f64,
    /// Platt offset.
    pub platt_b: f64,
    /// Number of support vectors.
    pub support_len: usize,
}

/// Where a bundle's estimator was trained and tested.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The dataset file it was trained on.
    pub dataset: String,
    /// `same-road` or `cross-road`.
    pub split: String,
    /// Split seed.
    pub seed: u64,
    /// Training instances.
    pub train_len: usize,
    /// Test instances.
    pub test_len: usize,
    /// The label rule of the dataset it was trained on ([`crate::trial::MergeRule::describe`]);
    /// `None` in bundles written before it was recorded, all of which were trained on datasets
    /// labelled by the paper's rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label_rule: Option<String>,
}

/// `estimator.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorManifest {
    /// [`BUNDLE_SCHEMA`].
    pub schema: u32,
    /// The head.
    pub kind: EstimatorKind,
    /// Image side (px) the encoder expects.
    pub image_size: u32,
    /// Length of the encoder's feature vector.
    pub feature_len: usize,
    /// Whether the head's input is the features followed by the merge direction as a one-hot
    /// pair `[mergeleft, mergeright]` (`feature_len + 2` inputs); bundles written before the
    /// direction was an input have none.
    #[serde(default)]
    pub direction_input: bool,
    /// Input layout, in words.
    pub input_layout: String,
    /// Camera order in the feature vector.
    pub feature_cameras: Vec<String>,
    /// SHA-256 of the encoder record (identifies the encoder the head was trained on).
    pub encoder_sha256: String,
    /// Verdict threshold on P(unsafe).
    pub threshold: f64,
    /// Hidden units (SE-ANN).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hidden_units: Option<usize>,
    /// The SVC's scalars (SE-SVM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub svm: Option<SvmManifest>,
    /// Test metrics.
    pub metrics: Metrics,
    /// Test confusion matrix.
    pub confusion: Confusion,
    /// The perception ceiling on the same test rows: gradient-boosted trees on the ground-truth
    /// affordances and the merge direction, trained on the same D_train (absent when the dataset
    /// was not at hand at export).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<Metrics>,
    /// Test P(unsafe) histograms per cell.
    pub histograms: RiskHistograms,
    /// Where it was trained.
    pub provenance: Provenance,
}

/// A bundle that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum BundleError {
    /// Missing directory or file.
    #[error("{path}: no such file (an estimator bundle is a directory with {MANIFEST_FILE}, {ENCODER_FILE} and {HEAD_FILE})")]
    Missing {
        /// The path.
        path: PathBuf,
    },
    /// Inconsistent content: a wrong schema, shapes that do not match, a foreign encoder.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A file that exists but cannot be read or written.
    #[error("cannot read or write {path}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `estimator.toml` is not TOML of a manifest's shape.
    #[error("{path}: not an estimator manifest")]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// A file of a shipped directory whose bytes are not those its checksum file lists.
    #[error("{path}: SHA-256 {found:.12}… does not match {expected:.12}… listed in {sums}: the file was changed or damaged")]
    Checksum {
        /// The file.
        path: PathBuf,
        /// The checksum file.
        sums: PathBuf,
        /// The listed SHA-256.
        expected: String,
        /// The file's SHA-256.
        found: String,
    },
    /// A weight record that burn cannot read or write.
    #[error("{path}: {what}")]
    Record {
        /// The record.
        path: PathBuf,
        /// What it should have been (`not an encoder record`, …).
        what: &'static str,
        /// What burn's store said.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// The estimator bundles a directory names: the directory itself when it holds an
/// `estimator.toml`, otherwise those of its `se-ann/` and `se-svm/` (what `glad-train export`
/// writes) that hold one. An error when there is none.
pub fn bundle_dirs(dir: &Path) -> Result<Vec<PathBuf>, BundleError> {
    if dir.join(MANIFEST_FILE).exists() {
        return Ok(vec![dir.to_owned()]);
    }
    let found: Vec<PathBuf> = ["se-ann", "se-svm"]
        .iter()
        .map(|head| dir.join(head))
        .filter(|d| d.join(MANIFEST_FILE).exists())
        .collect();
    if found.is_empty() {
        return Err(BundleError::Invalid {
            path: dir.to_owned(),
            reason: format!(
                "no estimator bundle here ({MANIFEST_FILE}, or se-ann/ and se-svm/ with one each)"
            ),
        });
    }
    Ok(found)
}

/// One value per head kind: what a bundle directory holds for SE-ANN and for SE-SVM.
#[derive(Debug, Clone)]
pub struct PerHead<T> {
    /// The SE-ANN slot.
    pub se_ann: Option<T>,
    /// The SE-SVM slot.
    pub se_svm: Option<T>,
}

impl<T> Default for PerHead<T> {
    fn default() -> Self {
        Self {
            se_ann: None,
            se_svm: None,
        }
    }
}

impl<T> PerHead<T> {
    /// Applies `f` to each filled slot, stopping at the first error.
    pub fn try_map<U, E>(self, mut f: impl FnMut(T) -> Result<U, E>) -> Result<PerHead<U>, E> {
        Ok(PerHead {
            se_ann: self.se_ann.map(&mut f).transpose()?,
            se_svm: self.se_svm.map(&mut f).transpose()?,
        })
    }
}

/// The bundles a directory names ([`bundle_dirs`]), each with its manifest, in the slot of its
/// kind (read from the manifest, not from the folder's name; of two bundles of one kind the later
/// wins). Every command that takes `--estimator DIR` walks the directory through this. The two
/// bundles of one directory must take one image size: a simulation renders each merge's IM once,
/// at that size, for every method.
pub fn find_bundles(dir: &Path) -> Result<PerHead<(PathBuf, EstimatorManifest)>, BundleError> {
    let mut found = PerHead::default();
    for d in bundle_dirs(dir)? {
        let m = EstimatorManifest::load(&d)?;
        match m.kind {
            EstimatorKind::SeAnn => found.se_ann = Some((d, m)),
            EstimatorKind::SeSvm => found.se_svm = Some((d, m)),
        }
    }
    if let (Some((ann_dir, ann)), Some((svm_dir, svm))) = (&found.se_ann, &found.se_svm) {
        if ann.image_size != svm.image_size {
            return Err(BundleError::Invalid {
                path: dir.to_owned(),
                reason: format!(
                    "{} takes {} px images but {} takes {} px: export both heads from one features file",
                    ann_dir.display(),
                    ann.image_size,
                    svm_dir.display(),
                    svm.image_size
                ),
            });
        }
    }
    Ok(found)
}

impl EstimatorManifest {
    /// Inputs of the head: the encoder's features, then the direction one-hot when the bundle
    /// takes it.
    pub fn head_input_len(&self) -> usize {
        self.feature_len
            + if self.direction_input {
                super::DIRECTION_COLUMNS
            } else {
                0
            }
    }

    /// Reads and checks `DIR/estimator.toml`.
    pub fn load(dir: &Path) -> Result<Self, BundleError> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| match source.kind() {
            std::io::ErrorKind::NotFound => BundleError::Missing { path: path.clone() },
            _ => BundleError::Io {
                path: path.clone(),
                source,
            },
        })?;
        let m: Self = toml::from_str(&text).map_err(|source| BundleError::Manifest {
            path: path.clone(),
            source,
        })?;
        let bad = |reason: String| BundleError::Invalid {
            path: path.clone(),
            reason,
        };
        if m.schema != BUNDLE_SCHEMA {
            return Err(bad(format!(
                "bundle schema {} (this build reads {BUNDLE_SCHEMA})",
                m.schema
            )));
        }
        if m.histograms.bins == 0
            || [
                &m.histograms.tp,
                &m.histograms.tn,
                &m.histograms.fp,
                &m.histograms.fn_,
            ]
            .iter()
            .any(|c| c.len() != m.histograms.bins)
        {
            return Err(bad("histograms do not have `bins` counts per cell".into()));
        }
        match (m.kind, m.hidden_units, m.svm) {
            (EstimatorKind::SeAnn, Some(_), None) | (EstimatorKind::SeSvm, None, Some(_)) => {}
            _ => {
                return Err(bad(format!(
                    "a {} bundle needs {}",
                    m.kind.as_str(),
                    match m.kind {
                        EstimatorKind::SeAnn => "`hidden_units` and no `[svm]`",
                        EstimatorKind::SeSvm => "an `[svm]` table and no `hidden_units`",
                    }
                )))
            }
        }
        Ok(m)
    }

    /// Checks that the bundle in `dir` was trained on merges labelled as `rule` labels them: its
    /// recorded label rule (the paper's for a bundle that records none) describes `rule`.
    pub fn check_label_rule(
        &self,
        dir: &Path,
        rule: &crate::trial::MergeRule,
    ) -> Result<(), BundleError> {
        let trained = self
            .provenance
            .label_rule
            .clone()
            .unwrap_or_else(|| crate::trial::MergeRule::PAPER.describe());
        let here = rule.describe();
        if trained != here {
            return Err(BundleError::Invalid {
                path: dir.join(MANIFEST_FILE),
                reason: format!(
                    "trained on merges labelled \"{trained}\", but this simulation labels them \"{here}\""
                ),
            });
        }
        Ok(())
    }

    /// Writes `DIR/estimator.toml`.
    pub fn save(&self, dir: &Path) -> std::io::Result<()> {
        let text = toml::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(dir.join(MANIFEST_FILE), text)
    }
}

/// What identifies a bundle: its kind and the SHA-256 of its encoder and head records (what a
/// world calibration is fitted for).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BundleIdentity {
    /// The bundle's kind (`se-ann`, `se-svm`).
    pub kind: String,
    /// SHA-256 of its encoder record.
    pub encoder_sha256: String,
    /// SHA-256 of its head record.
    pub head_sha256: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confusion_metrics() {
        let c = Confusion::from_pairs(&[1, 1, 0, 0, 1], &[1, 0, 0, 1, 1]);
        assert_eq!((c.tp, c.tn, c.fp, c.fn_), (2, 1, 1, 1));
        let m = c.metrics();
        assert!((m.f1 - 4.0 / 6.0).abs() < 1e-12);
        assert!((m.accuracy - 0.6).abs() < 1e-12);
    }

    #[test]
    fn histogram_draws_stay_in_their_bins() {
        let h = RiskHistograms::from_scores(&[1, 1, 0], &[0.95, 0.85, 0.05], 0.5, 10);
        assert_eq!(h.tp.iter().sum::<u64>(), 2);
        let r = h.draw(true, true, 0.0, 0.5).unwrap();
        assert!((0.8..0.9).contains(&r), "{r}");
        assert!(h.draw(true, false, 0.3, 0.3).is_none());
    }

    /// A bundle is used only where merges are labelled by the rule its dataset was labelled by:
    /// the shipped bundles (which record no rule: the paper's) and a bundle recording the paper's
    /// rule pass under it; a bundle trained under the centre rule is refused naming its manifest,
    /// and so is one trained under the paper's rule where the simulation labels by another.
    #[test]
    fn a_bundle_trained_under_another_label_rule_is_refused() {
        use crate::trial::{LabelRule, MergeRule};
        let dir = Path::new("checkpoints/glad-town-96px/se-ann");
        let shipped = EstimatorManifest::load(dir).unwrap();
        assert_eq!(shipped.provenance.label_rule, None);
        let paper = MergeRule::PAPER;
        let centre = MergeRule {
            rule: LabelRule::Centre5m,
            ..paper
        };
        shipped.check_label_rule(dir, &paper).unwrap();
        let mut recorded = shipped.clone();
        recorded.provenance.label_rule = Some(paper.describe());
        recorded.check_label_rule(dir, &paper).unwrap();
        let e = recorded
            .check_label_rule(dir, &centre)
            .unwrap_err()
            .to_string();
        assert!(e.contains("estimator.toml") && e.contains("centre"), "{e}");
        let mut other = shipped;
        other.provenance.label_rule = Some(centre.describe());
        let e = other.check_label_rule(dir, &paper).unwrap_err().to_string();
        assert!(
            e.contains("trained on merges labelled \"centre") && e.contains("paper"),
            "{e}"
        );
    }
}
