//! The full simulation's tables: Table I beside the paper's, the world calibrations a run records,
//! one driven trip and its picture's caption.

use std::fmt::Write;

use crate::map::Map;
use crate::planner::{ChosenPlan, Method, ResolvedRequest};
use crate::sim::full::{authors_table_i, FullMethodResult, FullTripResult};

/// What a full-simulation run was, for its table's heading.
pub struct FullHeading<'a> {
    /// The map's name.
    pub map_name: &'a str,
    /// Trips per method.
    pub trials: usize,
    /// Other vehicles.
    pub vehicles: usize,
    /// The IM size (px) and the renderer's adapter; `None` when the oracle perceives (nothing
    /// rendered).
    pub rendering: Option<(u32, &'a str)>,
    /// Wall time (s).
    pub seconds: f64,
}

/// The JSON of a run's world calibrations, SE-ANN's and SE-SVM's (`null` where a head has
/// none): the same in `glad sim full --json` and in `glad sim merge-full --json`.
pub fn calibrations_json(
    calibrations: [Option<crate::estimator::world_calibration::CalibrationSummary>; 2],
) -> serde_json::Value {
    let [ann, svm] = calibrations;
    serde_json::json!({ "se-ann": ann, "se-svm": svm })
}

/// `glad sim full`: Table I, ours beside the paper's.
pub fn full_table(run: &FullHeading<'_>, table: &[FullMethodResult], methods: &[Method]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "unsafe: trips with a merge followed within 10 s by a contact or another body within 1.0 m \
         (the paper's label), collide: of them with a contact; events: unsafe merges and other \
         contacts a trip, each charged 15000 (safe); junction: the other contacts a trip"
    );
    let perception = match run.rendering {
        None => "the oracle's look ahead (nothing rendered)".to_owned(),
        Some((size, adapter)) => format!("IMs at {size} px on {adapter}"),
    };
    let _ = writeln!(
        out,
        "full simulation on {}: {} trials per method, {} vehicles, {perception}, {:.0} s",
        run.map_name, run.trials, run.vehicles, run.seconds
    );
    let _ = writeln!(out, "{:<9} {:>16} {:>8} {:>7} {:>8} {:>7} {:>8} {:>7} {:>7} {:>8} {:>8} {:>9}   paper (utility, cost, pref, safe)",
        "method", "utility", "cost", "pref", "safe", "unsafe", "collide", "events", "merges", "replans", "timeout", "junction"
    );
    for (r, m) in table.iter().zip(methods) {
        let paper = authors_table_i(*m).map_or(String::new(), |t| {
            format!(
                "{:.1}, {:.1}, {:.1}, {:.1}",
                t.utility, t.cost, t.pref, t.safe
            )
        });
        let _ = writeln!(out, "{:<9} {:>8.1} ± {:<6.0} {:>8.1} {:>7.1} {:>8.1} {:>7.3} {:>8.3} {:>7.2} {:>7.2} {:>8.2} {:>8.2} {:>9.2}   {paper}",
            r.method,
            r.utility_mean,
            r.utility_std,
            r.cost,
            r.pref,
            r.safe,
            r.unsafe_rate,
            r.collision_rate,
            r.safety_events_mean,
            r.merges_mean,
            r.replans_mean,
            r.timed_out_rate,
            r.other_contacts_mean
        );
    }
    out.push_str(&super::paired::paired_table(
        table
            .iter()
            .map(|r| (r.method.label(), None, r.glad_minus_this)),
    ));
    out
}

/// The caption of a trip's picture: `head` (the method and what it ran with), the traffic, and
/// what came of the trip, over the legend.
pub fn trip_caption(head: &str, seed: u64, vehicles: usize, trip: &FullTripResult) -> String {
    format!(
        "{head} (seed {seed}), {vehicles} vehicles: {:.0} m, {} merges, {} replans, unsafe merges: {} (contact: {})\n\
         blue: first plan · orange: driven · green ring: merged · red cross: replanned instead",
        trip.totals.distance, trip.totals.merges, trip.totals.replans, trip.totals.unsafe_merges, trip.totals.collision
    )
}

/// One trip of `glad plan --estimator`: the request driven, by whom, with what, in which
/// traffic, and what came of it.
pub struct DrivenTrip<'a> {
    /// The map.
    pub map: &'a Map,
    /// The request driven.
    pub req: &'a ResolvedRequest,
    /// The method that drove it.
    pub method: Method,
    /// Its plan before any estimate.
    pub plan: &'a ChosenPlan,
    /// What it perceived with.
    pub estimator: &'a str,
    /// Other vehicles.
    pub vehicles: usize,
    /// The traffic's seed.
    pub seed: u64,
    /// What came of the trip.
    pub trip: &'a FullTripResult,
}

/// `glad plan --estimator`: the plan before any estimate, each merge's μ and what came of it.
pub fn trip_report(driven: &DrivenTrip<'_>) -> String {
    let mut out = String::new();
    let DrivenTrip {
        map,
        req,
        method,
        plan,
        estimator,
        vehicles,
        seed,
        trip,
    } = *driven;
    let names = |order: &[usize]| -> Vec<String> {
        order
            .iter()
            .map(|&t| req.request.tasks[t].name.clone())
            .collect()
    };
    let _ = writeln!(
        out,
        "{} plan before any estimate: {} ({}), {:.0} m",
        method.label(),
        names(&plan.service.order).join(" → "),
        plan.service.pois.join(", "),
        plan.cost.distance
    );
    let _ = writeln!(
        out,
        "driven with {estimator} among {vehicles} vehicles (seed {seed}):"
    );
    for m in &trip.merge_events {
        let _ = writeln!(
            out,
            "  {} {} → {}: μ {} → {}",
            m.step.behavior.name(),
            map.graph.lanes[m.step.from].name(),
            map.graph.lanes[m.step.to].name(),
            m.mu.map_or("—".into(), |x| format!("{x:.2}")),
            match m.outcome {
                None => "replanned".to_owned(),
                Some(o) => format!(
                    "merged: {}, closest body {:.2} m{}",
                    if o.unsafe_behavior { "unsafe" } else { "safe" },
                    o.min_gap_m,
                    o.contact_after_s
                        .map_or(String::new(), |t| format!(", contact after {t:.1} s"))
                ),
            }
        );
    }
    let _ = writeln!(out, "{:.0} m in {:.0} s, {} merges, {} replans, {} preference(s) violated, unsafe merge: {} (contact: {}){}",
        trip.totals.distance,
        trip.totals.seconds,
        trip.totals.merges,
        trip.totals.replans,
        trip.totals.violations,
        trip.totals.unsafe_behavior,
        trip.totals.collision,
        if trip.totals.timed_out {
            " (abandoned at the time limit)"
        } else {
            ""
        }
    );
    out
}

/// How the posterior pricing prices `bundle`'s estimates: through its world calibration `c`, or
/// without one moved to the prior share `merge_unsafe_prior`.
#[cfg(feature = "estimator")]
pub fn pricing_note(
    bundle: &crate::estimator::bundle::EstimatorBundle,
    c: Option<&crate::estimator::world_calibration::WorldCalibration>,
    merge_unsafe_prior: f64,
) -> String {
    match c {
        Some(c) => format!(
            "{}: priced by its world calibration ({} merges, {} unsafe, seed {}; \
             P(unsafe in the world) = σ({:.3}·logit p {} {:.3}))",
            bundle.manifest.kind.as_str(),
            c.merges,
            c.unsafe_merges,
            c.provenance.seed,
            c.platt.a,
            if c.platt.b < 0.0 { '−' } else { '+' },
            c.platt.b.abs()
        ),
        None => format!(
            "{}: no world calibration in {} (`glad sim calibrate` fits one): P(unsafe) \
             moved to a prior of {}",
            bundle.manifest.kind.as_str(),
            bundle.dir.display(),
            merge_unsafe_prior
        ),
    }
}
