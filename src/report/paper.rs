//! What `glad paper` prints: the authors' F1 curves, Fig. 5 and Table I ([`crate::paper::reference`]),
//! one table each.

use std::fmt::Write;

/// `glad paper`: the authors' F1 curves, Fig. 5 and Table I, one table each.
pub fn paper_tables(r: &crate::paper::Reference) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "F1 of the unsafe class on D_test after training on k/6 of D_train (Fig. 4):"
    );
    let _ = writeln!(
        out,
        "  {:<7} {:<10} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "head", "split", "1/6", "2/6", "3/6", "4/6", "5/6", "6/6"
    );
    for c in &r.f1_curves {
        let f1: Vec<String> = c.f1.iter().map(|f| format!("{f:>6.3}")).collect();
        let _ = writeln!(out, "  {:<7} {:<10} {}", c.head, c.split, f1.join(" "));
    }
    let _ = writeln!(
        out,
        "abstract simulation, mean utility per method and λ (Fig. 5; {} trials a point), with the \
         error bar and collision rate of their result folders:",
        r.trials_per_point
    );
    let _ = writeln!(
        out,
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
        let _ = writeln!(
            out,
            "  {:<9} {:>6.2} {:>9.0} {:>9} {:>9}",
            e.method, e.lambda, e.published.utility, bar, collide
        );
    }
    let _ = writeln!(
        out,
        "full simulation, mean utility and its terms (Table I):"
    );
    let _ = writeln!(
        out,
        "  {:<9} {:>9} {:>9} {:>7} {:>8}",
        "method", "utility", "cost", "pref", "safe"
    );
    for e in &r.table_i {
        let _ = writeln!(
            out,
            "  {:<9} {:>9.1} {:>9.1} {:>7.1} {:>8.1}",
            e.method, e.row.utility, e.row.cost, e.row.pref, e.row.safe
        );
    }
    for (head, c) in &r.confusion {
        let _ = writeln!(
            out,
            "{head} test counts (of {}): TP {} TN {} FP {} FN {}, F1 {:.3}",
            r.test_instances,
            c.tp,
            c.tn,
            c.fp,
            c.fn_,
            c.f1()
        );
    }
    let _ = writeln!(out, "price of merge risk: {} a percent", r.risk_per_percent);
    out
}
