//! Safety estimates for the planner. The planner sees perception only through two traits: a
//! [`SafetyEstimator`](crate::estimator::SafetyEstimator) (the estimator layer's) maps an IM (4 frames × 4 cameras) to μ, the
//! probability that the merge is safe; a [`MergePerception`] is the abstract simulation's stand-in,
//! drawing a verdict and μ from a confusion matrix given the ground truth.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::metrics::Confusion;

/// Perception of one merge in the abstract simulation.
pub trait MergePerception: Send + Sync {
    /// A short name.
    fn name(&self) -> &str;
    /// `(verdict_unsafe, μ)` for a merge that is `jammed` or not.
    fn perceive(&self, jammed: bool, rng: &mut ChaCha8Rng) -> (bool, f64);
    /// P(the merge is unsafe | the verdict) where a share `prior` of merges is unsafe (the
    /// deployment's jam rate λ): Bayes' rule on the estimator's test confusion rates.
    fn posterior_unsafe(&self, verdict_unsafe: bool, prior: f64) -> f64;
}

/// How the planner prices the risk of a perceived merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum RiskPricing {
    /// The expected collision cost: μ = 1 − P(unsafe | verdict) at the deployment's prior
    /// ([`MergePerception::posterior_unsafe`]), priced at the evaluation's collision cost
    /// ([`POSTERIOR_RISK_PER_PERCENT`] a percent). No tuned constant.
    #[default]
    Posterior,
    /// The authors' protocol: the estimator's μ as drawn (clamped histograms, calibrated to the
    /// training set's 46.5 % unsafe share), priced at 500 a percent
    /// ([`super::AUTHORS_RISK_PER_PERCENT`]).
    Authors,
}

impl RiskPricing {
    /// The price of one percent of risk this pricing implies.
    pub fn default_risk_per_percent(self) -> u32 {
        match self {
            RiskPricing::Posterior => POSTERIOR_RISK_PER_PERCENT,
            RiskPricing::Authors => super::AUTHORS_RISK_PER_PERCENT,
        }
    }

    /// The μ the planner is given for a merge perceived as `(verdict_unsafe, mu)` by `p` where a
    /// share `prior` of merges is unsafe.
    pub fn planner_mu(
        self,
        p: &dyn MergePerception,
        verdict_unsafe: bool,
        mu: f64,
        prior: f64,
    ) -> f64 {
        match self {
            RiskPricing::Posterior => 1.0 - p.posterior_unsafe(verdict_unsafe, prior),
            RiskPricing::Authors => mu,
        }
    }
}

/// What a method knows of the merges before it has estimated any, under `pricing`: nothing under
/// the authors' pricing (μ = 1 for every merge, the paper's Algorithm 1); under the posterior
/// pricing, every merge of `graph`, both ways, at μ = 1 − `unsafe_share` — the share of the
/// deployment's merges that are unsafe (the jam rate λ in the abstract simulation, the world
/// calibration's smoothed share in the full one). A merge nobody has looked at then costs its
/// expected collision cost, like a perceived one, and the planner neither heads for merges only
/// because they are unseen nor avoids them beyond what they are expected to cost.
pub fn unseen_merges(
    graph: &crate::map::LaneGraph,
    pricing: RiskPricing,
    unsafe_share: f64,
) -> super::SafetyTable {
    let mut memory = super::SafetyTable::new();
    if pricing == RiskPricing::Posterior {
        let mu = 1.0 - unsafe_share;
        for (lane, left) in graph.merge_pairs() {
            memory.insert((lane, left), mu);
            memory.insert((left, lane), mu);
        }
    }
    memory
}

/// The evaluation utility's collision cost ([`COLLISION_COST`](super::vocab::COLLISION_COST))
/// per percent of P(unsafe): a plan then pays the expected collision cost of each merge it takes.
pub const POSTERIOR_RISK_PER_PERCENT: u32 = (super::vocab::COLLISION_COST / 100.0) as u32;

/// P(unsafe | verdict) by Bayes' rule from confusion counts, at a deployment where a share
/// `prior` of merges is unsafe: with TPR = TP / (TP + FN) and FPR = FP / (FP + TN),
/// `P(unsafe | "unsafe") = π·TPR / (π·TPR + (1 − π)·FPR)` and
/// `P(unsafe | "safe") = π·(1 − TPR) / (π·(1 − TPR) + (1 − π)·(1 − FPR))`.
pub fn verdict_posterior(c: &Confusion, verdict_unsafe: bool, prior: f64) -> f64 {
    let tpr = c.tp as f64 / (c.tp + c.fn_).max(1) as f64;
    let fpr = c.fp as f64 / (c.fp + c.tn).max(1) as f64;
    let (hit, false_alarm) = if verdict_unsafe {
        (tpr, fpr)
    } else {
        (1.0 - tpr, 1.0 - fpr)
    };
    let num = prior * hit;
    let den = num + (1.0 - prior) * false_alarm;
    if den <= 0.0 {
        // A verdict the counts never produce: fall back on the prior.
        prior
    } else {
        num / den
    }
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
    /// Uniform in the clamped range of the cell (ARCHITECTURE.md, *Reference numbers*): [0.7, 1] unsafe, [0, 0.3] safe.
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
    /// The binned risks of one of the authors' estimators ([`crate::paper::CellRiskBins`]).
    const fn from_paper(c: &crate::paper::CellRiskBins) -> BinnedRisk {
        BinnedRisk {
            tp: bins(c.tp.edges, c.tp.shares),
            tn: bins(c.tn.edges, c.tn.shares),
            fp: bins(c.fp.edges, c.fp.shares),
            fn_: bins(c.fn_.edges, c.fn_.shares),
        }
    }

    /// The authors' SE-ANN histograms ([`crate::paper::SE_ANN_RISK_BINS`]:
    /// `interaction/setting/{TP,TN,FP,FN}_{probs,bins}_ANN.npy`, upper edges and shares to 4 places).
    pub const AUTHORS_ANN: BinnedRisk = BinnedRisk::from_paper(&crate::paper::SE_ANN_RISK_BINS);

    /// The authors' SE-SVM histograms ([`crate::paper::SE_SVM_RISK_BINS`]: `…_SVM.npy`).
    pub const AUTHORS_SVM: BinnedRisk = BinnedRisk::from_paper(&crate::paper::SE_SVM_RISK_BINS);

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
/// Written (JSON reports) with the counts beside the name: `tp`, `tn`, `fp`, `fn_`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConfusionModel {
    /// Name for reports.
    pub name: String,
    /// How μ is drawn within a cell.
    pub risk_draw: RiskDraw,
    /// The estimator's test counts.
    #[serde(flatten, serialize_with = "report_counts")]
    pub confusion: Confusion,
    /// The estimator's P(unsafe) histograms per cell, from its bundle: when present, μ is drawn from
    /// them (clamped as the authors clamp them, ARCHITECTURE.md *Reference numbers*: risk ≥ 0.7 for an unsafe verdict, ≤ 0.3 for a safe one) and
    /// `risk_draw` is not used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub histograms: Option<crate::estimator::manifest::RiskHistograms>,
    /// Binned risk histograms (the authors'), used with [`RiskDraw::Authors`] when `histograms`
    /// is absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binned: Option<BinnedRisk>,
}

/// The counts as the reports have always named them (`fn_`, unlike a manifest's `fn`).
fn report_counts<S: serde::Serializer>(c: &Confusion, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(4))?;
    m.serialize_entry("tp", &c.tp)?;
    m.serialize_entry("tn", &c.tn)?;
    m.serialize_entry("fp", &c.fp)?;
    m.serialize_entry("fn_", &c.fn_)?;
    m.end()
}

impl ConfusionModel {
    /// The confusion matrix and μ histograms of an exported estimator bundle.
    pub fn from_manifest(name: &str, m: &crate::estimator::manifest::EstimatorManifest) -> Self {
        Self {
            name: name.into(),
            risk_draw: RiskDraw::Uniform,
            confusion: m.confusion,
            histograms: Some(m.histograms.clone()),
            binned: None,
        }
    }

    /// The authors' SE-ANN test counts ([`crate::paper::SE_ANN_CONFUSION`]).
    pub fn authors_ann() -> Self {
        let c = crate::paper::SE_ANN_CONFUSION;
        Self {
            name: "SE-ANN (authors' counts)".into(),
            risk_draw: RiskDraw::Uniform,
            confusion: c,
            histograms: None,
            binned: Some(BinnedRisk::AUTHORS_ANN),
        }
    }

    /// The authors' SE-SVM test counts ([`crate::paper::SE_SVM_CONFUSION`]).
    pub fn authors_svm() -> Self {
        let c = crate::paper::SE_SVM_CONFUSION;
        Self {
            name: "SE-SVM (authors' counts)".into(),
            risk_draw: RiskDraw::Uniform,
            confusion: c,
            histograms: None,
            binned: Some(BinnedRisk::AUTHORS_SVM),
        }
    }

    /// F1 of the unsafe class.
    pub fn f1(&self) -> f64 {
        self.confusion.f1()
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
            let c = &self.confusion;
            rng.random_range(0..(c.tp + c.fn_).max(1)) < c.tp
        } else {
            let c = &self.confusion;
            rng.random_range(0..(c.tn + c.fp).max(1)) < c.fp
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

    fn posterior_unsafe(&self, verdict_unsafe: bool, prior: f64) -> f64 {
        verdict_posterior(&self.confusion, verdict_unsafe, prior)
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
    fn posterior_unsafe(&self, verdict_unsafe: bool, _: f64) -> f64 {
        if verdict_unsafe {
            1.0
        } else {
            0.0
        }
    }
}
