//! The text the subcommands print of the map, the trials and the paper (JSON goes through serde in
//! each subcommand); the simulations' tables are the library's (`glad::sim::report`).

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
