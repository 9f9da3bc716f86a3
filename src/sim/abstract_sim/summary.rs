//! Summaries of the abstract simulation: means and standard deviations of the utility terms per
//! method and λ, and the authors' results beside them.

use serde::Serialize;

use super::trip::{TripResult, UtilityWeights};
use crate::planner::Method;

use crate::sim::stats::mean_std;
pub use crate::sim::stats::MeanStd;

/// Results of one method at one λ.
#[derive(Debug, Clone, Serialize)]
pub struct MethodResult {
    /// The method (written by its label).
    pub method: Method,
    /// Jam probability.
    pub lambda: f64,
    /// Mean utility.
    pub utility_mean: f64,
    /// Its standard deviation.
    pub utility_std: f64,
    /// Cost term (−distance).
    pub cost: MeanStd,
    /// Preference term (−300 · violations).
    pub preference: MeanStd,
    /// Safety term (−15000 · collision).
    pub safety: MeanStd,
    /// Share of trips with a collision.
    pub collision_rate: f64,
    /// Mean merges taken.
    pub merges_mean: f64,
    /// Mean replans.
    pub replans_mean: f64,
    /// Share of trips that hit [`MAX_REPLANS_PER_TRIP`](super::MAX_REPLANS_PER_TRIP).
    pub replan_capped_rate: f64,
    /// Standard error of the mean utility.
    pub utility_se: f64,
    /// GLAD's utility minus this method's, trip by trip on the same seeds (`None` for GLAD).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub glad_minus_this: Option<crate::sim::paired::PairedDifference>,
}

/// Summarises the trips of one method at one λ.
pub fn summarise(
    method: Method,
    lambda: f64,
    results: &[TripResult],
    w: &UtilityWeights,
) -> MethodResult {
    let u: Vec<f64> = results.iter().map(|r| r.utility(w)).collect();
    let us = mean_std(&u);
    let n = results.len().max(1) as f64;
    MethodResult {
        method,
        lambda,
        utility_mean: us.mean,
        utility_std: us.std,
        cost: mean_std(
            &results
                .iter()
                .map(|r| -w.distance * r.distance)
                .collect::<Vec<_>>(),
        ),
        preference: mean_std(
            &results
                .iter()
                .map(|r| -w.violation * r.violations as f64)
                .collect::<Vec<_>>(),
        ),
        safety: mean_std(
            &results
                .iter()
                .map(|r| if r.collision { -w.collision } else { 0.0 })
                .collect::<Vec<_>>(),
        ),
        collision_rate: results.iter().filter(|r| r.collision).count() as f64 / n,
        merges_mean: results.iter().map(|r| r.merges as f64).sum::<f64>() / n,
        replans_mean: results.iter().map(|r| r.replans as f64).sum::<f64>() / n,
        replan_capped_rate: results.iter().filter(|r| r.replan_capped).count() as f64 / n,
        utility_se: us.std / n.sqrt(),
        glad_minus_this: None,
    }
}

/// The authors' abstract-simulation utility (without their plotting offset) and collision rate
/// at λ ([`crate::paper::fig5_abstract`]); `None` for a method the paper does not know.
pub fn authors_result(method: Method, lambda: f64) -> Option<crate::paper::AbstractResult> {
    crate::paper::fig5_abstract(method, lambda)
}
