//! The scores of a binary safety classifier, in one place: the confusion counts (unsafe is the
//! positive class) and the F1, precision, recall and accuracy derived from them — shared by the
//! paper's reference counts, the estimator bundles, the trainer's curves and the simulations'
//! confusion-matrix perception.

use serde::{Deserialize, Serialize};

/// Counts of a binary confusion matrix (positive = unsafe).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confusion {
    /// Unsafe called unsafe.
    pub tp: u64,
    /// Safe called safe.
    pub tn: u64,
    /// Safe called unsafe.
    pub fp: u64,
    /// Unsafe called safe.
    #[serde(rename = "fn")]
    pub fn_: u64,
}

impl Confusion {
    /// Counts from labels and verdicts (1 = unsafe).
    pub fn from_pairs(labels: &[u8], verdicts: &[u8]) -> Self {
        let mut c = Self::default();
        for (&y, &p) in labels.iter().zip(verdicts) {
            match (y != 0, p != 0) {
                (true, true) => c.tp += 1,
                (false, false) => c.tn += 1,
                (false, true) => c.fp += 1,
                (true, false) => c.fn_ += 1,
            }
        }
        c
    }

    /// Instances counted.
    pub fn total(&self) -> u64 {
        self.tp + self.tn + self.fp + self.fn_
    }

    /// Share of unsafe instances (`None` for no instances).
    pub fn unsafe_share(&self) -> Option<f64> {
        let n = self.total();
        (n > 0).then(|| (self.tp + self.fn_) as f64 / n as f64)
    }

    /// F1 of the unsafe class: 2·TP / (2·TP + FP + FN), 0 when there is nothing to score.
    pub fn f1(&self) -> f64 {
        self.metrics().f1
    }

    /// Scores of the unsafe class.
    pub fn metrics(&self) -> Metrics {
        let (tp, tn, fp, fn_) = (
            self.tp as f64,
            self.tn as f64,
            self.fp as f64,
            self.fn_ as f64,
        );
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        Metrics {
            f1: ratio(2.0 * tp, 2.0 * tp + fp + fn_),
            precision: ratio(tp, tp + fp),
            recall: ratio(tp, tp + fn_),
            accuracy: ratio(tp + tn, tp + tn + fp + fn_),
        }
    }
}

/// Scores of the unsafe class on a test set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// F1 of the unsafe class.
    pub f1: f64,
    /// Precision of the unsafe class.
    pub precision: f64,
    /// Recall of the unsafe class.
    pub recall: f64,
    /// Share of correct verdicts.
    pub accuracy: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_follow_their_definitions() {
        let c = Confusion::from_pairs(&[1, 1, 1, 0, 0, 0, 0], &[1, 1, 0, 1, 0, 0, 0]);
        assert_eq!(
            c,
            Confusion {
                tp: 2,
                tn: 3,
                fp: 1,
                fn_: 1
            }
        );
        let m = c.metrics();
        assert_eq!(m.f1, 4.0 / 6.0);
        assert_eq!((m.precision, m.recall), (2.0 / 3.0, 2.0 / 3.0));
        assert_eq!(m.accuracy, 5.0 / 7.0);
        assert_eq!(c.unsafe_share(), Some(3.0 / 7.0));
        assert_eq!(Confusion::default().f1(), 0.0);
        assert_eq!(Confusion::default().unsafe_share(), None);
    }
}
