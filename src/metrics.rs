//! The scores of a binary safety classifier, in one place: the confusion counts (unsafe is the
//! positive class) and the F1, precision, recall and accuracy derived from them — shared by the
//! paper's reference counts, the estimator bundles, the trainer's curves and the simulations'
//! confusion-matrix perception — and the reliability bins of its P(unsafe) (equal-width for the
//! trainer's ECE and diagram, equal-count for `glad sim calibrate`'s diagram).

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

/// One reliability bin: rows grouped by their P(unsafe), whose observed unsafe share is set
/// against their mean P(unsafe) (equal for a calibrated estimator).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReliabilityTally {
    /// Rows in the bin.
    pub count: usize,
    /// Their P(unsafe), summed.
    pub sum_p: f64,
    /// How many of them are unsafe.
    pub unsafe_count: usize,
}

impl ReliabilityTally {
    /// Their mean P(unsafe) (NaN when empty).
    pub fn mean_p(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.sum_p / self.count as f64
        }
    }

    /// The share of them that is unsafe (NaN when empty).
    pub fn unsafe_share(&self) -> f64 {
        if self.count == 0 {
            f64::NAN
        } else {
            self.unsafe_count as f64 / self.count as f64
        }
    }
}

/// `rows` (P(unsafe) in [0, 1], whether unsafe) in `bins` equal-width bins of P over [0, 1]
/// (P = 1 in the last), lowest first; a bin may be empty.
pub fn equal_width_bins(
    rows: impl IntoIterator<Item = (f64, bool)>,
    bins: usize,
) -> Vec<ReliabilityTally> {
    let mut tallies = vec![ReliabilityTally::default(); bins];
    for (p, is_unsafe) in rows {
        let t = &mut tallies[((p * bins as f64) as usize).min(bins - 1)];
        t.count += 1;
        t.sum_p += p;
        t.unsafe_count += usize::from(is_unsafe);
    }
    tallies
}

/// `rows` (P(unsafe), whether unsafe) in at most `bins` bins of equal count, lowest P first: the
/// rows sorted by P (ties in their given order) and cut every ⌈rows / bins⌉, so the last may
/// hold fewer; none when there are no rows. Every bin holds rows, wherever the P fall.
pub fn equal_count_bins(rows: &[(f64, bool)], bins: usize) -> Vec<ReliabilityTally> {
    let mut sorted = rows.to_vec();
    sorted.sort_by(|x, y| x.0.total_cmp(&y.0));
    let per = sorted.len().div_ceil(bins).max(1);
    sorted
        .chunks(per)
        .map(|b| ReliabilityTally {
            count: b.len(),
            sum_p: b.iter().map(|r| r.0).sum::<f64>(),
            unsafe_count: b.iter().filter(|r| r.1).count(),
        })
        .collect()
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

    #[test]
    fn reliability_bins_by_width_and_by_count() {
        let rows = [
            (0.05, false),
            (0.95, true),
            (1.0, true),
            (0.12, true),
            (0.1, false),
        ];
        let w = equal_width_bins(rows, 10);
        assert_eq!(w.len(), 10);
        assert_eq!((w[0].count, w[1].count, w[9].count), (1, 2, 2));
        assert_eq!((w[1].unsafe_share(), w[9].mean_p()), (0.5, 0.975));
        assert!(w[5].mean_p().is_nan() && w[5].unsafe_share().is_nan());
        let c = equal_count_bins(&rows, 2);
        let counts: Vec<usize> = c.iter().map(|t| t.count).collect();
        assert_eq!(counts, [3, 2]);
        assert_eq!((c[0].unsafe_count, c[1].unsafe_count), (1, 2));
        assert_eq!(c[1].mean_p(), 0.975);
        assert!(equal_count_bins(&[], 5).is_empty());
    }
}
