//! How their simulator perceives a merge: the confusion shares of an estimator and the risk
//! bins of each confusion cell, drawn from numpy's stream.

use serde::Serialize;

use crate::metrics::Confusion;
use crate::paper::{self, CellRiskBins, RiskBins};
use crate::sim::abstract_sim::np_random::NpRandom;

/// A perception as their simulator draws it: confusion shares and per-cell risk bins.
#[derive(Debug, Clone, Serialize)]
pub struct AuthorsPerception {
    /// Name.
    pub name: String,
    /// TP, TN, FP, FN as shares of the test set (`count / 3460.`).
    pub shares: [f64; 4],
    /// Per cell (TP, TN, FP, FN), the risk percent `int(100 · clamp(edge))` and the share of
    /// each bin.
    pub cells: [[(u32, f64); 5]; 4],
}

impl AuthorsPerception {
    /// From confusion counts and exact bins: TP/FP risks are raised to at least 0.7, TN/FN risks
    /// lowered to at most 0.3 (their `transform_risk`), then truncated to percent.
    pub fn new(name: &str, c: &Confusion, bins: &CellRiskBins) -> Self {
        let cell = |b: &RiskBins, positive: bool| {
            let mut out = [(0u32, 0.0f64); 5];
            for (o, (&e, &share)) in out.iter_mut().zip(b.edges.iter().zip(&b.shares)) {
                let p = if positive {
                    if e <= 0.7 {
                        0.7
                    } else {
                        e
                    }
                } else if e >= 0.3 {
                    0.3
                } else {
                    e
                };
                *o = ((p * 100.0) as u32, share);
            }
            out
        };
        let n = paper::AUTHORS_TEST_INSTANCES;
        Self {
            name: name.to_owned(),
            shares: [
                c.tp as f64 / n,
                c.tn as f64 / n,
                c.fp as f64 / n,
                c.fn_ as f64 / n,
            ],
            cells: [
                cell(&bins.tp, true),
                cell(&bins.tn, false),
                cell(&bins.fp, true),
                cell(&bins.fn_, false),
            ],
        }
    }

    /// SE-ANN (`ANN_100`).
    pub fn ann() -> Self {
        Self::new(
            "SE-ANN (authors' ANN_100)",
            &paper::SE_ANN_CONFUSION,
            &paper::SE_ANN_RISK_BINS_EXACT,
        )
    }

    /// SE-SVM (`SVM_100`).
    pub fn svm() -> Self {
        Self::new(
            "SE-SVM (authors' SVM_100)",
            &paper::SE_SVM_CONFUSION,
            &paper::SE_SVM_RISK_BINS_EXACT,
        )
    }

    /// One perception of a merge: the verdict draw, then the bin draw; the risk percent.
    pub(super) fn perceive(&self, jam: bool, rng: &mut NpRandom) -> u32 {
        let [tp, tn, fp, fn_] = self.shares;
        // utils.abstract_simulator_TP_FN / _TN_FP, to the last bit.
        let (first, second, cells) = if jam {
            (tp, fn_, [0, 3])
        } else {
            (tn, fp, [1, 2])
        };
        let alpha = 1.0 / (first + second);
        let a = first * alpha;
        let cell = cells[rng.choice(&[a, 1.0 - a])];
        let probs: Vec<f64> = self.cells[cell].iter().map(|c| c.1).collect();
        self.cells[cell][rng.choice(&probs)].0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn risk_percents_of_the_exact_bins() {
        let ann = AuthorsPerception::ann();
        let pct = |c: usize| ann.cells[c].map(|x| x.0);
        assert_eq!(pct(0), [70, 70, 80, 90, 99]);
        assert_eq!(pct(1), [9, 19, 29, 30, 30]);
        assert_eq!(pct(2), [70, 70, 80, 90, 99]);
        assert_eq!(pct(3), [9, 19, 29, 30, 30]);
        let svm = AuthorsPerception::svm();
        let pct = |c: usize| svm.cells[c].map(|x| x.0);
        assert_eq!(pct(0), [70, 70, 79, 89, 98]);
        assert_eq!(pct(1), [10, 20, 30, 30, 30]);
        assert_eq!(pct(2), [70, 70, 78, 88, 97]);
        assert_eq!(pct(3), [11, 21, 30, 30, 30]);
    }
}
