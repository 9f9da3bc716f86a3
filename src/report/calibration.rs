//! What `glad sim calibrate` found: where the world's risk was (the merges taken most, the riskiest
//! first) and each estimator's fit with its forecast scores.

use std::fmt::Write;

use crate::estimator::world_calibration::{CalibrationModel, WorldCalibration};
use crate::map::Map;
use crate::sim::full::calibrate::ProbedMerge;
use crate::sim::full::calibration_run::{merge_tallies, riskiest_merges};

/// Merges taken fewer times than this are left out of the riskiest.
const MIN_TAKEN: usize = 10;

/// The riskiest merges listed at most.
const MAX_LISTED: usize = 8;

/// How many distinct merges the trips took, and the merges taken at least 10 times by their
/// unsafe share, the riskiest first (at most eight).
pub fn merges_report(map: &Map, merges: &[ProbedMerge]) -> String {
    let mut out = String::new();
    let tallies = merge_tallies(merges);
    let name = |i: crate::map::LaneIdx| {
        map.graph
            .lanes
            .get(i.index())
            .map_or(format!("lane {i}"), |l| l.name())
    };
    let _ = writeln!(
        out,
        "merges taken: {} of {} distinct merges; those taken at least {MIN_TAKEN} times, the riskiest first:",
        merges.len(),
        tallies.len()
    );
    let common = riskiest_merges(&tallies, MIN_TAKEN);
    if common.is_empty() {
        let _ = writeln!(out, "  (none: a calibration takes a few hundred trips)");
    }
    for ((from, to), t) in common.into_iter().take(MAX_LISTED) {
        let _ = writeln!(
            out,
            "  {} → {}: {} unsafe of {} ({:.1} %)",
            name(from),
            name(to),
            t.unsafe_merges,
            t.taken,
            100.0 * t.unsafe_share()
        );
    }
    out
}

/// One estimator's fit, its forecast scores, TMPUD's rule beside it, and where it was saved.
pub fn fit_report(c: &WorldCalibration, path: &std::path::Path) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} merges, {} unsafe by the paper's label ({:.1} %)",
        c.provenance.kind,
        c.merges,
        c.unsafe_merges,
        100.0 * c.unsafe_share()
    );
    let f = &c.platt_fit;
    let _ = writeln!(
        out,
        "  Platt: P(unsafe in the world | p) = σ({:.3} (± {:.3}) · logit p {:+.3})",
        f.a, f.a_se, f.b
    );
    let _ = writeln!(
        out,
        "  used ({}): p = 0.1 → {:.4}, 0.5 → {:.4}, 0.9 → {:.4}",
        match c.model {
            CalibrationModel::Platt => "Platt's scaling",
            CalibrationModel::Constant =>
                "the unsafe share: the slope is under two standard errors or forecasts no better out of fold",
        },
        c.unsafe_probability(0.1),
        c.unsafe_probability(0.5),
        c.unsafe_probability(0.9)
    );
    let _ = writeln!(
        out,
        "  forecast of the outcome        Brier   log loss  mean"
    );
    for (name, s) in [
        ("raw P(unsafe)", &c.raw),
        ("Platt (out of fold)", &c.platt_out_of_fold),
        ("share (out of fold)", &c.constant_out_of_fold),
        ("share (in sample)", &c.constant),
    ] {
        let _ = writeln!(
            out,
            "  {name:<30} {:.4}  {:.4}    {:.3}",
            s.brier, s.log_loss, s.mean
        );
    }
    let r = &c.target_lane_gap;
    let _ = writeln!(
        out,
        "  TMPUD's rule (a vehicle within {} m in the target lane): flags {} merges, {} unsafe \
         (P = {:.4}); clears {}, {} unsafe (P = {:.4})",
        r.gap_m,
        r.flagged,
        r.flagged_unsafe,
        r.unsafe_probability(true),
        r.cleared,
        r.cleared_unsafe,
        r.unsafe_probability(false)
    );
    let _ = writeln!(out, "  → {}", path.display());
    out
}
