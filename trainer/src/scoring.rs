//! Scoring a head at one point of a learning curve, in one place for the heads' curves
//! ([`crate::curves`]), the perception ceiling ([`crate::ceiling`]) and the exported bundles
//! ([`crate::export`]): the verdict threshold on P(unsafe), the verdicts it gives, and the
//! [`CurvePoint`] that records a point's scores.

use glad::estimator::manifest::{Confusion, Metrics};
use serde::{Deserialize, Serialize};

/// Verdict threshold on P(unsafe) of the curves and of exported bundles.
pub const THRESHOLD: f32 = 0.5;

/// Verdicts (1 = unsafe) at P(unsafe) ≥ `threshold`.
pub fn verdicts(p: &[f32], threshold: f32) -> Vec<u8> {
    p.iter().map(|&v| (v >= threshold) as u8).collect()
}

/// One point of a learning curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurvePoint {
    /// `se-ann` or `se-svm`.
    pub head: String,
    /// `same-road` or `cross-road`.
    pub split: String,
    /// k of k/6.
    pub sixths: usize,
    /// Training rows used.
    pub train_len: usize,
    /// Test rows.
    pub test_len: usize,
    /// Scores.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Confusion matrix.
    pub confusion: Confusion,
    /// The authors' F1 at this point.
    pub authors_f1: f64,
    /// Fit time (s).
    pub fit_seconds: f64,
}
