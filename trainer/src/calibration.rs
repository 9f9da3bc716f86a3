//! How far an estimator's P(unsafe) can be taken at its word: the Brier score, the expected
//! calibration error over equal-width bins, and a reliability diagram (observed unsafe share
//! against the mean P(unsafe) of each bin, the diagonal being perfect calibration). The planner
//! prices a merge's risk from P(unsafe), so these numbers say how honest that price is.

use std::path::Path;

use anyhow::Result;
use glad::metrics::equal_width_bins;
use glad::picture::lines::{draw_lines, LineSeries};
use serde::Serialize;

/// Bins of the reliability diagram and of the ECE.
pub const CALIBRATION_BINS: usize = 10;

/// One bin of the reliability diagram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReliabilityBin {
    /// Lower edge of P(unsafe).
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Test rows whose P(unsafe) falls here.
    pub count: usize,
    /// Their mean P(unsafe) (NaN when empty).
    pub mean_p: f64,
    /// The share of them that is unsafe (NaN when empty).
    pub unsafe_share: f64,
}

/// Calibration of P(unsafe) on labelled rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Rows scored.
    pub rows: usize,
    /// Mean squared error of P(unsafe) against the label (0 is perfect, 0.25 is a coin).
    pub brier: f64,
    /// Expected calibration error: Σ over bins of (count / rows) · |unsafe share − mean P|.
    pub ece: f64,
    /// The bins, lowest first.
    pub bins: Vec<ReliabilityBin>,
}

/// Calibration of `p` (P(unsafe) per row) against `labels` (1 = unsafe) over `bins` equal-width bins.
pub fn calibration(labels: &[u8], p: &[f32], bins: usize) -> Calibration {
    let n = labels.len().min(p.len());
    let rows = || {
        labels
            .iter()
            .zip(p)
            .map(|(&y, &q)| ((q as f64).clamp(0.0, 1.0), y as f64))
    };
    let brier: f64 = rows().fold(0.0, |b, (q, y)| b + (q - y) * (q - y));
    let tallies = equal_width_bins(rows().map(|(q, y)| (q, y > 0.5)), bins);
    let mut ece = 0.0;
    let bins_out = tallies
        .iter()
        .enumerate()
        .map(|(b, t)| {
            let (mean_p, share) = (t.mean_p(), t.unsafe_share());
            if t.count > 0 {
                ece += t.count as f64 / n as f64 * (share - mean_p).abs();
            }
            ReliabilityBin {
                lo: b as f64 / bins as f64,
                hi: (b + 1) as f64 / bins as f64,
                count: t.count,
                mean_p,
                unsafe_share: share,
            }
        })
        .collect();
    Calibration {
        rows: n,
        brier: if n == 0 { f64::NAN } else { brier / n as f64 },
        ece,
        bins: bins_out,
    }
}

/// Draws the reliability diagram of `cal` (with the diagonal) to `out`.
pub fn draw_reliability(cal: &Calibration, title: &str, out: &Path) -> Result<()> {
    let observed: Vec<(f64, f64)> = cal
        .bins
        .iter()
        .filter(|b| b.count > 0)
        .map(|b| (b.mean_p, b.unsafe_share))
        .collect();
    let series = [
        LineSeries {
            name: "perfect calibration".into(),
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            colour: 4,
            dashed: true,
        },
        LineSeries {
            name: format!(
                "observed (Brier {:.3}, ECE {:.3}, {} test rows)",
                cal.brier, cal.ece, cal.rows
            ),
            points: observed,
            colour: 0,
            dashed: false,
        },
    ];
    draw_lines(
        title,
        "mean P(unsafe) in the bin",
        "share unsafe in the bin",
        &series,
        Some((0.0, 1.0)),
        (700, 600),
        out,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrated_and_a_confident_estimator() {
        // Verdicts that are right 80 % of the time at P = 0.8 are calibrated.
        let labels: Vec<u8> = (0..100).map(|i| (i % 5 != 0) as u8).collect();
        let p = vec![0.8f32; 100];
        let c = calibration(&labels, &p, 10);
        assert!(c.ece < 1e-6, "{c:?}");
        assert!((c.brier - 0.16).abs() < 1e-6, "{}", c.brier);
        assert_eq!(c.bins[8].count, 100);
        // Always certain and half wrong: Brier 0.5, ECE 0.5.
        let labels: Vec<u8> = (0..100).map(|i| (i % 2) as u8).collect();
        let p = vec![1.0f32; 100];
        let c = calibration(&labels, &p, 10);
        assert!(
            (c.brier - 0.5).abs() < 1e-9 && (c.ece - 0.5).abs() < 1e-9,
            "{c:?}"
        );
    }
}
