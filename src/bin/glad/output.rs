//! The text the subcommands print: summaries, result lines and tables (JSON goes through serde in
//! each subcommand). One place for every column layout.

use glad::map::{Map, MapSummary};
use glad::trial::batch::BatchSummary;
use glad::trial::TrialOutcome;

/// `glad map`: name, counts, the merge roads and the POIs.
pub fn print_map(map: &Map, summary: &MapSummary) {
    println!(
        "map         {} (sha256 {})",
        summary.name,
        &summary.sha256[..16]
    );
    println!("roads       {}", summary.roads);
    println!("lanes       {}", summary.lanes);
    println!("junctions   {}", summary.junctions);
    println!("merge roads {}", summary.merge_roads);
    for r in &map.merge_roads {
        println!(
            "  M{:<3} {:<10} {} lanes, {:.0} m",
            r.index,
            r.name,
            r.lanes.len(),
            r.length
        );
    }
    println!(
        "pois        {}",
        if summary.pois.is_empty() {
            "none".into()
        } else {
            summary.pois.join(", ")
        }
    );
}

/// `glad trial`: one line with the outcome and the label.
pub fn print_trial(out: &TrialOutcome) {
    println!(
        "seed {} road {} {} ({} → {}), {} vehicles: {}, min gap {:.2} m at t+{:.1} s, label {}",
        out.seed,
        out.road,
        out.behavior.name(),
        out.ego_lane,
        out.target_lane,
        out.vehicles,
        if out.collision {
            "collision"
        } else {
            "no collision"
        },
        out.min_gap,
        out.min_gap_time_s,
        if out.label { "UNSAFE" } else { "safe" }
    );
}

/// `glad trials`: the shares over the run, then one line per merge road.
pub fn print_trials(map: &Map, summary: &BatchSummary) {
    println!(
        "{} trials on {} ({} merge roads): unsafe share {:.3} (paper rule), {:.3} (centre 5 m), collisions {:.3}, {:.1} trials/s",
        summary.count,
        map.name,
        map.merge_roads.len(),
        summary.unsafe_share,
        summary.unsafe_share_center5m,
        summary.collision_share,
        summary.trials_per_s
    );
    for r in &summary.per_road {
        println!(
            "  {:<10} {:>4} trials, unsafe {:.2}",
            r.road, r.count, r.unsafe_share
        );
    }
}

/// `glad paper`: the authors' F1 curves, Fig. 5 and Table I, one table each.
pub fn print_paper(r: &glad::paper::Reference) {
    println!("F1 of the unsafe class on D_test after training on k/6 of D_train (Fig. 4):");
    println!(
        "  {:<7} {:<10} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "head", "split", "1/6", "2/6", "3/6", "4/6", "5/6", "6/6"
    );
    for c in &r.f1_curves {
        let f1: Vec<String> = c.f1.iter().map(|f| format!("{f:>6.3}")).collect();
        println!("  {:<7} {:<10} {}", c.head, c.split, f1.join(" "));
    }
    println!(
        "abstract simulation, mean utility per method and λ (Fig. 5; {} trials a point), with the \
         error bar and collision rate of their result folders:",
        r.trials_per_point
    );
    println!(
        "  {:<9} {:>6} {:>9} {:>9} {:>9}",
        "method", "λ", "utility", "err bar", "collide"
    );
    for e in &r.fig5 {
        let (bar, collide) = e.authors.map_or(("—".to_owned(), "—".to_owned()), |a| {
            (
                format!("{:.1}", a.error_bar),
                format!("{:.4}", a.collision_rate),
            )
        });
        println!(
            "  {:<9} {:>6.2} {:>9.0} {:>9} {:>9}",
            e.method, e.lambda, e.published.utility, bar, collide
        );
    }
    println!("full simulation, mean utility and its terms (Table I):");
    println!(
        "  {:<9} {:>9} {:>9} {:>7} {:>8}",
        "method", "utility", "cost", "pref", "safe"
    );
    for e in &r.table_i {
        println!(
            "  {:<9} {:>9.1} {:>9.1} {:>7.1} {:>8.1}",
            e.method, e.row.utility, e.row.cost, e.row.pref, e.row.safe
        );
    }
    for (head, c) in &r.confusion {
        println!(
            "{head} test counts (of {}): TP {} TN {} FP {} FN {}, F1 {:.3}",
            r.test_instances,
            c.tp,
            c.tn,
            c.fp,
            c.fn_,
            c.f1()
        );
    }
    println!("price of merge risk: {} a percent", r.risk_per_percent);
}

pub use planner_tables::*;

mod planner_tables {
    use glad::map::Map;
    use glad::planner::safety::ConfusionModel;
    use glad::planner::{ChosenPlan, Method, ResolvedRequest, ServiceRequest};
    use glad::sim::abstract_sim::authors::{AuthorsConfig, AuthorsSummary, MAX_LANE_MOVES};
    use glad::sim::abstract_sim::{authors_result, MethodResult, MAX_REPLANS_PER_TRIP};

    /// `glad plan`: the chosen order, its cost and its legs, behavior by behavior.
    pub fn print_plan(
        map: &Map,
        req: &ServiceRequest,
        resolved: &ResolvedRequest,
        method: Method,
        plan: &ChosenPlan,
        names: &[&str],
        seconds: f64,
    ) {
        println!(
            "{} on {}: {} service plans considered in {:.3} s",
            method.label(),
            map.name,
            resolved.service_plans().len(),
            seconds
        );
        println!(
            "order: {} ({})",
            names.join(" → "),
            plan.service.pois.join(", ")
        );
        println!(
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
            println!("  leg {} to {to}: {}", k + 1, steps.join(" "));
        }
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
    pub fn print_abstract(
        map: &Map,
        trials: usize,
        seconds: f64,
        p: &AbstractPerceptions<'_>,
        results: &[MethodResult],
    ) {
        println!(
            "abstract simulation on {}: {trials} trials per method and λ in {seconds:.1} s",
            map.name
        );
        println!(
            "TMPUD perception: {} (F1 {:.3}); SE-ANN F1 {:.3}, SE-SVM F1 {:.3}",
            p.tmpud.name,
            p.tmpud.f1(),
            p.ann.f1(),
            p.svm.f1()
        );
        println!(
            "{:<9} {:>6} {:>16} {:>10} {:>10} {:>10} {:>9} {:>14}",
            "method", "λ", "utility", "cost", "pref", "safety", "collide", "authors (coll)"
        );
        for r in results {
            let authors = authors_result(r.method, r.lambda);
            println!(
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
        super::print_paired(
            results
                .iter()
                .map(|r| (r.method.label(), Some(r.lambda), r.glad_minus_this)),
        );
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
            println!(
                "trials that hit {} replans and drove on without estimates: {}",
                MAX_REPLANS_PER_TRIP,
                capped.join(", ")
            );
        }
    }

    /// `glad sim abstract authors`: ours (mean utility ± their error bar, standard
    /// error, cost, pref, collisions) beside their recomputed points.
    pub fn print_authors_abstract(
        cfg: &AuthorsConfig,
        order: &str,
        seconds: f64,
        results: &[AuthorsSummary],
    ) {
        println!(
            "authors' protocol on their Town05 graph: {} × {} trials per method and λ, {:?} requests, {order}, seed {}, {seconds:.1} s",
            cfg.batches, cfg.epochs, cfg.requests, cfg.seed
        );
        println!(
            "utility = −cost − pref − 15000·[collision]; ± is their error bar (std of the per-index batch means / 2), se the standard error"
        );
        println!(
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
            println!(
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
                if r.approximation { "  approximation (authors' code unpublished)" } else { "" }
            );
        }
        let stalled: usize = results.iter().map(|r| r.stalled).sum();
        if stalled > 0 {
            println!(
                "{stalled} trials stopped after {MAX_LANE_MOVES} lanes without reaching home (their code has no bound and would loop on); their cost so far is in the means"
            );
        }
    }
}

/// GLAD's margin over each method, trip by trip on the same seeds: mean, 95 % interval and the
/// shares of trips GLAD did better and worse; rows are `(method, λ, difference)`.
pub fn print_paired<'a>(
    rows: impl Iterator<
        Item = (
            &'a str,
            Option<f64>,
            Option<glad::sim::paired::PairedDifference>,
        ),
    >,
) {
    let mut header = false;
    for (method, lambda, d) in rows {
        let Some(d) = d else { continue };
        if !header {
            println!("GLAD − method, paired over the same trips (95 % interval; shares of trips GLAD did better / worse):");
            header = true;
        }
        println!(
            "  GLAD − {:<9}{} {:>8.1} [{:>8.1}, {:>8.1}]  better {:>5.1} %  worse {:>5.1} %{}",
            method,
            lambda.map_or(String::new(), |l| format!(" λ {l:.2}")),
            d.mean,
            d.ci95_low,
            d.ci95_high,
            100.0 * d.better_share,
            100.0 * d.worse_share,
            if d.a_better() {
                "  GLAD ahead"
            } else if d.ci95_high < 0.0 {
                "  GLAD behind"
            } else {
                "  within chance"
            }
        );
    }
}

pub use full_tables::*;

mod full_tables {
    use glad::map::Map;
    use glad::planner::{ChosenPlan, Method, ResolvedRequest};
    use glad::sim::full::{authors_table_i, FullMethodResult, FullTripResult};

    /// What a full-simulation run was, for its table's heading.
    pub struct FullRun<'a> {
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
        calibrations: [Option<glad::estimator::world_calibration::CalibrationSummary>; 2],
    ) -> serde_json::Value {
        let [ann, svm] = calibrations;
        serde_json::json!({ "se-ann": ann, "se-svm": svm })
    }

    /// `glad sim full`: Table I, ours beside the paper's.
    pub fn print_full(run: &FullRun<'_>, table: &[FullMethodResult], methods: &[Method]) {
        println!(
            "unsafe: trips with a merge followed within 10 s by a contact or another body within 1.0 m \
             (the paper's label), collide: of them with a contact; events: unsafe merges and other \
             contacts a trip, each charged 15000 (safe); junction: the other contacts a trip"
        );
        let perception = match run.rendering {
            None => "the oracle's look ahead (nothing rendered)".to_owned(),
            Some((size, adapter)) => format!("IMs at {size} px on {adapter}"),
        };
        println!(
            "full simulation on {}: {} trials per method, {} vehicles, {perception}, {:.0} s",
            run.map_name, run.trials, run.vehicles, run.seconds
        );
        println!(
            "{:<9} {:>16} {:>8} {:>7} {:>8} {:>7} {:>8} {:>7} {:>7} {:>8} {:>8} {:>9}   paper (utility, cost, pref, safe)",
            "method", "utility", "cost", "pref", "safe", "unsafe", "collide", "events", "merges", "replans", "timeout", "junction"
        );
        for (r, m) in table.iter().zip(methods) {
            let paper = authors_table_i(*m).map_or(String::new(), |t| {
                format!(
                    "{:.1}, {:.1}, {:.1}, {:.1}",
                    t.utility, t.cost, t.pref, t.safe
                )
            });
            println!(
                "{:<9} {:>8.1} ± {:<6.0} {:>8.1} {:>7.1} {:>8.1} {:>7.3} {:>8.3} {:>7.2} {:>7.2} {:>8.2} {:>8.2} {:>9.2}   {paper}",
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
        super::print_paired(
            table
                .iter()
                .map(|r| (r.method.label(), None, r.glad_minus_this)),
        );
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
        pub estimator: &'a crate::estimates::Estimates,
        /// Other vehicles.
        pub vehicles: usize,
        /// The traffic's seed.
        pub seed: u64,
        /// What came of the trip.
        pub trip: &'a FullTripResult,
    }

    /// `glad plan --estimator`: the plan before any estimate, each merge's μ and what came of it.
    pub fn print_trip(driven: &DrivenTrip<'_>) {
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
        println!(
            "{} plan before any estimate: {} ({}), {:.0} m",
            method.label(),
            names(&plan.service.order).join(" → "),
            plan.service.pois.join(", "),
            plan.cost.distance
        );
        println!("driven with {estimator} among {vehicles} vehicles (seed {seed}):");
        for m in &trip.merge_events {
            println!(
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
        println!(
            "{:.0} m in {:.0} s, {} merges, {} replans, {} preference(s) violated, unsafe merge: {} (contact: {}){}",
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
    }
}
