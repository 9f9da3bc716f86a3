//! Safety estimates for the planner. The planner sees perception only through two traits: a
//! [`SafetyEstimator`] (the estimator layer's) maps an IM (4 frames × 4 cameras) to μ, the
//! probability that the merge is safe; a [`MergePerception`] is the abstract simulation's stand-in,
//! drawing a verdict and μ from a confusion matrix given the ground truth.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

pub use crate::estimator::SafetyEstimator;

/// Perception of one merge in the abstract simulation.
pub trait MergePerception: Send + Sync {
    /// A short name.
    fn name(&self) -> &str;
    /// `(verdict_unsafe, μ)` for a merge that is `jammed` or not.
    fn perceive(&self, jammed: bool, rng: &mut ChaCha8Rng) -> (bool, f64);
}

/// How the risk 1 − μ of a verdict is drawn when the estimator's own μ histograms (from its
/// bundle) are not known.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum RiskDraw {
    /// The authors' binned histograms ([`BinnedRisk`]) where the model has them, else uniform.
    #[default]
    Authors,
    /// Uniform in the clamped range of the cell (DESIGN.md §2): [0.7, 1] unsafe, [0, 0.3] safe.
    Uniform,
    /// A fully confident estimator: risk 1 for an unsafe verdict, 0 for a safe one (a bound, for
    /// sensitivity checks).
    Confident,
}

/// A binned distribution of the risk 1 − μ per confusion cell: `(risk, probability)` pairs. The
/// authors' simulator (`utils.risk_TP` … in github.com/yding25/Test) draws a bin of the
/// estimator's histogram by its share and takes the bin's upper edge as the risk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BinnedRisk {
    /// Unsafe merges called unsafe.
    pub tp: [(f64, f64); 5],
    /// Safe merges called safe.
    pub tn: [(f64, f64); 5],
    /// Safe merges called unsafe.
    pub fp: [(f64, f64); 5],
    /// Unsafe merges called safe.
    #[serde(rename = "fn")]
    pub fn_: [(f64, f64); 5],
}

/// Pairs upper bin edges with shares.
const fn bins(edges: [f64; 5], shares: [f64; 5]) -> [(f64, f64); 5] {
    [
        (edges[0], shares[0]),
        (edges[1], shares[1]),
        (edges[2], shares[2]),
        (edges[3], shares[3]),
        (edges[4], shares[4]),
    ]
}

impl BinnedRisk {
    /// The authors' SE-ANN histograms (`interaction/setting/{TP,TN,FP,FN}_{probs,bins}_ANN.npy`,
    /// upper edges and shares to 4 places).
    pub const AUTHORS_ANN: BinnedRisk = BinnedRisk {
        tp: bins(
            [0.6, 0.7, 0.8, 0.9, 1.0],
            [0.0288, 0.0476, 0.0652, 0.0833, 0.7751],
        ),
        tn: bins(
            [0.1, 0.199, 0.299, 0.398, 0.498],
            [0.8729, 0.05, 0.0242, 0.0272, 0.0257],
        ),
        fp: bins(
            [0.604, 0.703, 0.802, 0.901, 1.0],
            [0.1403, 0.1835, 0.1655, 0.1655, 0.3453],
        ),
        fn_: bins(
            [0.099, 0.199, 0.298, 0.398, 0.497],
            [0.4844, 0.1556, 0.12, 0.1067, 0.1333],
        ),
    };

    /// The authors' SE-SVM histograms (`…_SVM.npy`).
    pub const AUTHORS_SVM: BinnedRisk = BinnedRisk {
        tp: bins(
            [0.602, 0.699, 0.796, 0.893, 0.99],
            [0.0828, 0.1089, 0.151, 0.3229, 0.3344],
        ),
        tn: bins(
            [0.106, 0.203, 0.3, 0.397, 0.494],
            [0.3984, 0.357, 0.1291, 0.0677, 0.0478],
        ),
        fp: bins(
            [0.6, 0.695, 0.789, 0.884, 0.978],
            [0.1878, 0.1667, 0.2196, 0.2725, 0.1534],
        ),
        fn_: bins(
            [0.116, 0.21, 0.304, 0.399, 0.493],
            [0.1605, 0.2247, 0.2272, 0.1827, 0.2049],
        ),
    };

    /// The risk of the bin that `u` ∈ [0, 1) falls in, for a cell.
    pub fn draw(&self, truly_unsafe: bool, verdict_unsafe: bool, u: f64) -> f64 {
        let cell = match (truly_unsafe, verdict_unsafe) {
            (true, true) => &self.tp,
            (false, false) => &self.tn,
            (false, true) => &self.fp,
            (true, false) => &self.fn_,
        };
        let total: f64 = cell.iter().map(|c| c.1).sum();
        let mut acc = 0.0;
        for &(risk, share) in cell {
            acc += share / total;
            if u < acc {
                return risk;
            }
        }
        cell[4].0
    }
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
    /// Binned risk histograms (the authors'), used with [`RiskDraw::Authors`] when `histograms`
    /// is absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binned: Option<BinnedRisk>,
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
            binned: None,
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
            binned: Some(BinnedRisk::AUTHORS_ANN),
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
            binned: Some(BinnedRisk::AUTHORS_SVM),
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
    /// is drawn from the estimator's own histogram of that cell when known, else per [`RiskDraw`]
    /// (the authors' binned histograms, uniform, or confident). Clamped as the authors do: risk ≥
    /// 0.7 for an unsafe verdict, ≤ 0.3 for a safe one.
    fn perceive(&self, jammed: bool, rng: &mut ChaCha8Rng) -> (bool, f64) {
        let unsafe_verdict = if jammed {
            rng.random_range(0..(self.tp + self.fn_).max(1)) < self.tp
        } else {
            rng.random_range(0..(self.tn + self.fp).max(1)) < self.fp
        };
        let clamp = |r: f64| {
            if unsafe_verdict {
                r.max(0.7)
            } else {
                r.min(0.3)
            }
        };
        if let Some(h) = &self.histograms {
            let (u, v) = (rng.random::<f64>(), rng.random::<f64>());
            if let Some(r) = h.draw(jammed, unsafe_verdict, u, v) {
                return (unsafe_verdict, 1.0 - clamp(r));
            }
        }
        if let (RiskDraw::Authors, Some(b)) = (self.risk_draw, &self.binned) {
            let risk = clamp(b.draw(jammed, unsafe_verdict, rng.random::<f64>()));
            return (unsafe_verdict, 1.0 - risk);
        }
        let risk = match (self.risk_draw, unsafe_verdict) {
            (RiskDraw::Authors | RiskDraw::Uniform, true) => rng.random_range(0.7..=1.0),
            (RiskDraw::Authors | RiskDraw::Uniform, false) => rng.random_range(0.0..=0.3),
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
