//! The reliability of estimators on the world's merges (`glad sim calibrate --png`): per estimator,
//! the observed unsafe share in five bins of equal count against the bin's mean P(unsafe), and its
//! fitted world calibration beside it.

use std::path::Path;

use super::lines::{draw_lines, LineSeries};
use super::PictureError;
use crate::estimator::world_calibration::WorldCalibration;
use crate::sim::full::calibrate::ProbedMerge;

/// Bins of equal count of the observed shares.
const BINS: usize = 5;

/// Draws the reliability of each `(probed merges, their calibration)` of `fits` on `map` at
/// `vehicles` vehicles into `out`.
pub fn draw_world_reliability(
    fits: &[(Vec<ProbedMerge>, WorldCalibration)],
    map: &str,
    vehicles: usize,
    out: &Path,
) -> Result<(), PictureError> {
    let mut series = Vec::new();
    for (k, (merges, c)) in fits.iter().enumerate() {
        let rows: Vec<(f64, bool)> = merges
            .iter()
            .map(|m| (m.p_unsafe, m.unsafe_behavior()))
            .collect();
        let observed: Vec<(f64, f64)> = crate::metrics::equal_count_bins(&rows, BINS)
            .iter()
            .map(|t| (t.mean_p(), t.unsafe_share()))
            .collect();
        series.push(LineSeries {
            name: format!(
                "{}: observed unsafe share (5 bins of equal count)",
                c.provenance.kind
            ),
            points: observed,
            colour: k,
            dashed: false,
        });
        series.push(LineSeries {
            name: format!("{}: fitted P(unsafe in the world | p)", c.provenance.kind),
            points: (0..=50)
                .map(|i| {
                    let p = i as f64 / 50.0;
                    (p, c.unsafe_probability(p))
                })
                .collect(),
            colour: k,
            dashed: true,
        });
    }
    draw_lines(
        &format!("Estimators on the world's merges ({map}, {vehicles} vehicles)"),
        "estimator's P(unsafe)",
        "P(unsafe within 10 s: contact or < 1.0 m)",
        &series,
        None,
        (900, 600),
        out,
    )
}
