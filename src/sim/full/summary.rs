//! Summaries of the full simulation: mean utility terms per method, and the paper's Table I
//! beside them.

use serde::Serialize;

use super::result::FullTripResult;
use crate::planner::Method;
use crate::sim::abstract_sim::UtilityWeights;

/// Mean results of one method.
#[derive(Debug, Clone, Serialize)]
pub struct FullMethodResult {
    /// The method (written by its label).
    pub method: Method,
    /// Mean utility.
    pub utility_mean: f64,
    /// Its standard deviation.
    pub utility_std: f64,
    /// Mean cost term (−metres).
    pub cost: f64,
    /// Mean preference term.
    pub pref: f64,
    /// Mean safety term (the collision cost for each unsafe merge and each contact outside a
    /// merge window).
    pub safe: f64,
    /// Mean events the safety term charges a trip.
    pub safety_events_mean: f64,
    /// Share of trips with an unsafe merge by the paper's label (a contact, or another body
    /// within 1.0 m, in the 10 s from a merge's beginning): what the safety term charges.
    pub unsafe_rate: f64,
    /// Share of trips with a contact within 10 s of a merge (part of `unsafe_rate`).
    pub collision_rate: f64,
    /// Mean merges taken.
    pub merges_mean: f64,
    /// Mean replans.
    pub replans_mean: f64,
    /// Share of trips abandoned at the time limit.
    pub timed_out_rate: f64,
    /// Mean contacts a trip outside merge windows (junction traffic; charged as safety events).
    pub other_contacts_mean: f64,
    /// Mean simulated seconds a trip.
    pub seconds_mean: f64,
    /// Standard error of the mean utility.
    pub utility_se: f64,
    /// GLAD's utility minus this method's, trip by trip on the same traffic (`None` for GLAD, or
    /// when GLAD did not run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub glad_minus_this: Option<crate::sim::paired::PairedDifference>,
}

/// Summaries of every method's trips, GLAD's paired differences against each other method filled
/// in (trip `t` of every method ran on the same seed).
pub fn summarise_full_all(
    runs: &[(Method, &[FullTripResult])],
    w: &UtilityWeights,
) -> Vec<FullMethodResult> {
    let glad: Option<Vec<f64>> = runs
        .iter()
        .find(|(m, _)| *m == Method::Glad)
        .map(|(_, r)| r.iter().map(|t| t.utility(w)).collect());
    runs.iter()
        .map(|(m, r)| {
            let mut s = summarise_full(*m, r, w);
            if let (Some(g), false) = (&glad, *m == Method::Glad) {
                let u: Vec<f64> = r.iter().map(|t| t.utility(w)).collect();
                s.glad_minus_this = Some(crate::sim::paired::paired_difference(g, &u));
            }
            s
        })
        .collect()
}

/// Summarises the trips of one method.
pub fn summarise_full(
    method: Method,
    results: &[FullTripResult],
    w: &UtilityWeights,
) -> FullMethodResult {
    let n = results.len().max(1) as f64;
    let u: Vec<f64> = results.iter().map(|r| r.utility(w)).collect();
    let crate::sim::stats::MeanStd { mean, std } = crate::sim::stats::mean_std(&u);
    // `+ 0.0` turns the −0.0 of a sum of zeros (the start of `Iterator::sum`) into 0.
    let avg = |f: &dyn Fn(&FullTripResult) -> f64| results.iter().map(f).sum::<f64>() / n + 0.0;
    FullMethodResult {
        method,
        utility_mean: mean,
        utility_std: std,
        cost: avg(&|r| -w.distance * r.totals.distance),
        pref: avg(&|r| -w.violation * r.totals.violations as f64),
        safe: avg(&|r| -w.collision * r.safety_events() as f64),
        safety_events_mean: avg(&|r| r.safety_events() as f64),
        unsafe_rate: avg(&|r| r.totals.unsafe_behavior as u8 as f64),
        collision_rate: avg(&|r| r.totals.collision as u8 as f64),
        merges_mean: avg(&|r| r.totals.merges as f64),
        replans_mean: avg(&|r| r.totals.replans as f64),
        timed_out_rate: avg(&|r| r.totals.timed_out as u8 as f64),
        other_contacts_mean: avg(&|r| r.totals.other_contacts as f64),
        seconds_mean: avg(&|r| r.totals.seconds),
        utility_se: std / n.sqrt(),
        glad_minus_this: None,
    }
}

/// The paper's Table I row of `method` ([`crate::paper::table_i`]); `None` for a method the
/// table has not (GLAD-SVM, or one the paper does not know).
pub fn authors_table_i(method: Method) -> Option<crate::paper::TableIRow> {
    crate::paper::table_i(method)
}
