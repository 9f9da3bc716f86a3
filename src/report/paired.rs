//! GLAD's margin over each method, trip by trip on the same seeds, as a table.

use std::fmt::Write;

/// GLAD's margin over each method, trip by trip on the same seeds: mean, 95 % interval and the
/// shares of trips GLAD did better and worse; rows are `(method, λ, difference)`.
pub fn paired_table<'a>(
    rows: impl Iterator<
        Item = (
            &'a str,
            Option<f64>,
            Option<crate::sim::paired::PairedDifference>,
        ),
    >,
) -> String {
    let mut out = String::new();
    let mut header = false;
    for (method, lambda, d) in rows {
        let Some(d) = d else { continue };
        if !header {
            let _ = writeln!(out, "GLAD − method, paired over the same trips (95 % interval; shares of trips GLAD did better / worse):");
            header = true;
        }
        let _ = writeln!(
            out,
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
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paired_table_lists_only_the_methods_compared() {
        assert_eq!(paired_table([("GLAD", None, None)].into_iter()), "");
        let ahead = crate::sim::paired::paired_difference(&[10.0, 11.0, 12.0], &[0.0, 1.0, 2.0]);
        let text =
            paired_table([("GLAD", None, None), ("TPAD", Some(0.05), Some(ahead))].into_iter());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].starts_with("GLAD − method, paired"));
        assert!(lines[1].contains("GLAD − TPAD      λ 0.05") && lines[1].ends_with("GLAD ahead"));
    }
}
