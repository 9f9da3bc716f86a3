//! Safety estimates for the planner. The planner sees perception only through these traits: a
//! [`SafetyEstimator`] maps an IM (4 frames × 4 cameras) to μ, the probability that the merge is safe;
//! a [`MergePerception`] is the abstract simulation's stand-in, drawing a verdict and μ from a
//! confusion matrix given the ground truth.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// An estimator of merge safety from images.
pub trait SafetyEstimator: Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &str;
    /// μ ∈ [0, 1] for an IM: `[4 frames][4 cameras][size][size][3]` bytes.
    fn estimate(&self, im: &[u8], size: u32) -> f64;
}

/// Perception of one merge in the abstract simulation.
pub trait MergePerception: Send + Sync {
    /// A short name.
    fn name(&self) -> &str;
    /// `(verdict_unsafe, μ)` for a merge that is `jammed` or not.
    fn perceive(&self, jammed: bool, rng: &mut ChaCha8Rng) -> (bool, f64);
}

/// How the risk 1 − μ of a verdict is drawn when the estimator's μ histograms are not known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum RiskDraw {
    /// Uniform in the clamped range of the cell (DESIGN.md §2): [0.7, 1] unsafe, [0, 0.3] safe.
    #[default]
    Uniform,
    /// A fully confident estimator: risk 1 for an unsafe verdict, 0 for a safe one (a bound, for
    /// sensitivity checks).
    Confident,
}

/// A confusion matrix of an estimator on its test set, with the way its μ is drawn per cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfusionModel {
    /// Name for reports.
    pub name: String,
    /// How μ is drawn within a cell.
    #[serde(default)]
    pub risk_draw: RiskDraw,
    /// Unsafe merges called unsafe.
    pub tp: u64,
    /// Safe merges called safe.
    pub tn: u64,
    /// Safe merges called unsafe.
    pub fp: u64,
    /// Unsafe merges called safe.
    pub fn_: u64,
    /// The estimator's P(unsafe) histograms per cell, from its bundle: when present, μ is drawn from
    /// them (clamped as DESIGN.md §2: risk ≥ 0.7 for an unsafe verdict, ≤ 0.3 for a safe one) and
    /// `risk_draw` is not used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub histograms: Option<crate::estimator::manifest::RiskHistograms>,
}

impl ConfusionModel {
    /// The confusion matrix and μ histograms of an exported estimator bundle.
    pub fn from_manifest(name: &str, m: &crate::estimator::manifest::EstimatorManifest) -> Self {
        Self {
            name: name.into(),
            risk_draw: RiskDraw::Uniform,
            tp: m.confusion.tp,
            tn: m.confusion.tn,
            fp: m.confusion.fp,
            fn_: m.confusion.fn_,
            histograms: Some(m.histograms.clone()),
        }
    }

    /// The authors' SE-ANN test counts (DESIGN.md §2).
    pub fn authors_ann() -> Self {
        Self {
            name: "SE-ANN (authors' counts)".into(),
            risk_draw: RiskDraw::Uniform,
            tp: 1387,
            tn: 1564,
            fp: 252,
            fn_: 257,
            histograms: None,
        }
    }

    /// The authors' SE-SVM test counts.
    pub fn authors_svm() -> Self {
        Self {
            name: "SE-SVM (authors' counts)".into(),
            risk_draw: RiskDraw::Uniform,
            tp: 1321,
            tn: 1469,
            fp: 318,
            fn_: 352,
            histograms: None,
        }
    }

    /// F1 of the unsafe class.
    pub fn f1(&self) -> f64 {
        2.0 * self.tp as f64 / (2 * self.tp + self.fp + self.fn_).max(1) as f64
    }
}

impl MergePerception for ConfusionModel {
    fn name(&self) -> &str {
        &self.name
    }

    /// The verdict follows the confusion matrix (TP/FN when jammed, TN/FP when not); the risk 1 − μ
    /// is drawn from the estimator's histogram of that cell when known, else per [`RiskDraw`] (the
    /// authors' μ histograms are not public).
    fn perceive(&self, jammed: bool, rng: &mut ChaCha8Rng) -> (bool, f64) {
        let unsafe_verdict = if jammed {
            rng.random_range(0..(self.tp + self.fn_).max(1)) < self.tp
        } else {
            rng.random_range(0..(self.tn + self.fp).max(1)) < self.fp
        };
        if let Some(h) = &self.histograms {
            let (u, v) = (rng.random::<f64>(), rng.random::<f64>());
            if let Some(r) = h.draw(jammed, unsafe_verdict, u, v) {
                let risk = if unsafe_verdict {
                    r.max(0.7)
                } else {
                    r.min(0.3)
                };
                return (unsafe_verdict, 1.0 - risk);
            }
        }
        let risk = match (self.risk_draw, unsafe_verdict) {
            (RiskDraw::Uniform, true) => rng.random_range(0.7..=1.0),
            (RiskDraw::Uniform, false) => rng.random_range(0.0..=0.3),
            (RiskDraw::Confident, true) => 1.0,
            (RiskDraw::Confident, false) => 0.0,
        };
        (unsafe_verdict, 1.0 - risk)
    }
}

/// Perfect perception: jammed merges get μ = 0, others μ = 1.
#[derive(Debug, Clone, Copy, Default)]
pub struct Oracle;

impl MergePerception for Oracle {
    fn name(&self) -> &str {
        "oracle"
    }
    fn perceive(&self, jammed: bool, _: &mut ChaCha8Rng) -> (bool, f64) {
        (jammed, if jammed { 0.0 } else { 1.0 })
    }
}
