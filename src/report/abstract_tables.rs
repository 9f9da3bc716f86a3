//! The abstract simulation's tables: the plan of `glad plan`, the project's protocol beside the
//! paper's Fig. 5, and the authors' protocol beside their recomputed points.

use std::fmt::Write;

use crate::map::Map;
use crate::planner::safety::ConfusionModel;
use crate::planner::{ChosenPlan, Method, ResolvedRequest, ServiceRequest};
use crate::sim::abstract_sim::authors::{AuthorsConfig, AuthorsSummary, MAX_LANE_MOVES};
use crate::sim::abstract_sim::{authors_result, MethodResult, MAX_REPLANS_PER_TRIP};

/// `glad plan`: the chosen order, its cost and its legs, behavior by behavior.
pub fn plan_report(
    map: &Map,
    req: &ServiceRequest,
    resolved: &ResolvedRequest,
    method: Method,
    plan: &ChosenPlan,
    names: &[&str],
    seconds: f64,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} on {}: {} service plans considered in {:.3} s",
        method.label(),
        map.name,
        resolved.service_plans().len(),
        seconds
    );
    let _ = writeln!(
        out,
        "order: {} ({})",
        names.join(" → "),
        plan.service.pois.join(", ")
    );
    let _ = writeln!(
        out,
        "cost {:.0} m + {} turns, {} preference(s) violated ({:.0}), objective {:.0}",
        plan.cost.distance, plan.cost.turns, plan.violations, plan.penalty, plan.objective
    );
    for (k, leg) in plan.legs.iter().enumerate() {
        let to = plan
            .service
            .pois
            .get(k)
            .map_or(req.destination.as_str(), |s| s.as_str());
        let steps: Vec<String> = leg
            .iter()
            .map(|s| format!("{}→{}", s.behavior.name(), map.graph.lanes[s.to].name()))
            .collect();
        let _ = writeln!(out, "  leg {} to {to}: {}", k + 1, steps.join(" "));
    }
    out
}

/// The abstract simulation's first line: how an estimate is priced, and at what.
pub fn pricing_line(pricing: crate::planner::safety::RiskPricing, risk_per_percent: u32) -> String {
    use crate::planner::safety::RiskPricing;
    format!(
        "pricing: {} ({} a percent of risk)\n",
        match pricing {
            RiskPricing::Posterior =>
                "P(jam | verdict) at λ, the expected collision cost; merges not yet estimated at λ",
            RiskPricing::Authors =>
                "the estimator's μ as drawn, the authors' price; merges not yet estimated at μ = 1",
        },
        risk_per_percent
    )
}

/// The perceptions the abstract simulation ran with.
pub struct AbstractPerceptions<'a> {
    /// GLAD's (SE-ANN).
    pub ann: &'a ConfusionModel,
    /// GLAD-SVM's.
    pub svm: &'a ConfusionModel,
    /// TMPUD's non-visual one.
    pub tmpud: &'a ConfusionModel,
}

/// `glad sim abstract`: the perceptions, then one row per method and λ beside the authors'.
pub fn abstract_table(
    map: &Map,
    trials: usize,
    seconds: f64,
    p: &AbstractPerceptions<'_>,
    results: &[MethodResult],
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "abstract simulation on {}: {trials} trials per method and λ in {seconds:.1} s",
        map.name
    );
    let _ = writeln!(
        out,
        "TMPUD perception: {} (F1 {:.3}); SE-ANN F1 {:.3}, SE-SVM F1 {:.3}",
        p.tmpud.name,
        p.tmpud.f1(),
        p.ann.f1(),
        p.svm.f1()
    );
    let _ = writeln!(
        out,
        "{:<9} {:>6} {:>16} {:>10} {:>10} {:>10} {:>9} {:>14}",
        "method", "λ", "utility", "cost", "pref", "safety", "collide", "authors (coll)"
    );
    for r in results {
        let authors = authors_result(r.method, r.lambda);
        let _ = writeln!(
            out,
            "{:<9} {:>6.2} {:>8.0} ± {:<5.0} {:>10.0} {:>10.0} {:>10.0} {:>9.3} {:>8} {}",
            r.method,
            r.lambda,
            r.utility_mean,
            r.utility_std,
            r.cost.mean,
            r.preference.mean,
            r.safety.mean,
            r.collision_rate,
            authors.map_or(String::new(), |a| format!("{:>8.0}", a.utility)),
            authors
                .and_then(|a| a.collision_rate)
                .map_or(String::new(), |c| format!("({c:.3})"))
        );
    }
    out.push_str(&super::paired::paired_table(
        results
            .iter()
            .map(|r| (r.method.label(), Some(r.lambda), r.glad_minus_this)),
    ));
    let capped: Vec<String> = results
        .iter()
        .filter(|r| r.replan_capped_rate > 0.0)
        .map(|r| {
            format!(
                "{} λ={} {:.1} %",
                r.method,
                r.lambda,
                100.0 * r.replan_capped_rate
            )
        })
        .collect();
    if !capped.is_empty() {
        let _ = writeln!(
            out,
            "trials that hit {} replans and drove on without estimates: {}",
            MAX_REPLANS_PER_TRIP,
            capped.join(", ")
        );
    }
    out
}

/// `glad sim abstract authors`: ours (mean utility ± their error bar, standard
/// error, cost, pref, collisions) beside their recomputed points.
pub fn authors_table(
    cfg: &AuthorsConfig,
    order: &str,
    seconds: f64,
    results: &[AuthorsSummary],
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "authors' protocol on their Town05 graph: {} × {} trials per method and λ, {:?} requests, {order}, seed {}, {seconds:.1} s",
        cfg.batches, cfg.epochs, cfg.requests, cfg.seed
    );
    let _ = writeln!(out, "utility = −cost − pref − 15000·[collision]; ± is their error bar (std of the per-index batch means / 2), se the standard error"
    );
    let _ = writeln!(
        out,
        "{:<10} {:>5} {:>17} {:>6} {:>7} {:>6} {:>7} {:>6} | {:>17} {:>7} {:>6} {:>7}",
        "method",
        "λ",
        "utility ± bar",
        "se",
        "cost",
        "pref",
        "collide",
        "avoid",
        "authors",
        "cost",
        "pref",
        "collide"
    );
    for r in results {
        let paper = r.paper.map_or_else(
            || "(not in the paper)".to_owned(),
            |p| {
                format!(
                    "{:>8.1} ± {:<6.1} {:>7.1} {:>6.1} {:>7.4}",
                    p.paper_utility,
                    p.paper_err_fig,
                    p.paper_cost,
                    p.paper_pref,
                    p.paper_collision_rate
                )
            },
        );
        let _ = writeln!(
            out,
            "{:<10} {:>5.2} {:>8.1} ± {:<6.1} {:>6.1} {:>7.1} {:>6.1} {:>7.4} {:>6.3} | {paper}{}",
            r.method,
            r.lambda,
            r.utility_mean,
            r.utility_err_fig,
            r.utility_se,
            r.cost,
            r.pref,
            r.collision_rate,
            r.avoided_mean,
            if r.approximation {
                "  approximation (authors' code unpublished)"
            } else {
                ""
            }
        );
    }
    let stalled: usize = results.iter().map(|r| r.stalled).sum();
    if stalled > 0 {
        let _ = writeln!(out, "{stalled} trials stopped after {MAX_LANE_MOVES} lanes without reaching home (their code has no bound and would loop on); their cost so far is in the means"
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_report_names_the_order_and_every_leg() {
        let map = Map::builtin();
        let req = ServiceRequest::paper();
        let resolved = req.resolve(&map).unwrap();
        let planner =
            crate::planner::Planner::new(&map).with_leg_solver(crate::planner::LegSolver::Search);
        let plan = planner
            .plan(&resolved, Method::Glad, &Default::default())
            .unwrap();
        let text = plan_report(&map, &req, &resolved, Method::Glad, &plan, &["a", "b"], 0.5);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("GLAD on "), "{text}");
        assert_eq!(lines[1].split(" (").next(), Some("order: a → b"));
        assert_eq!(lines.len(), 3 + plan.legs.len(), "{text}");
    }
}
