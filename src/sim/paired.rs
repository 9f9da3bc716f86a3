//! Paired comparisons of two methods over the same trips: every method meets the same seeds (the
//! same jams in the abstract simulation, the same traffic in the full one), so the difference of
//! their utilities trip by trip has far less variance than the difference of two independent means,
//! and its confidence interval says whether a margin is real.

use serde::Serialize;

/// z of a two-sided 95 % interval under the normal approximation (the trip counts here are ≥ 100).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Utilities (metres and penalties) that differ by less than this (1 cm) are a tie in the shares
/// of [`PairedDifference`]: two methods that drove the same route can differ by the rounding of
/// the world's single-precision positions (≈ 0.5 mm at 4 km) and the order their costs were
/// summed in — GLAD and MINI in the quickstart differ by ≈ 1e-4 on the same trips.
pub const TIE_TOLERANCE: f64 = 1e-2;

/// The mean of `a − b` over paired trips, with its standard error and 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairedDifference {
    /// Trips compared.
    pub trips: usize,
    /// Mean of `a[t] − b[t]` (utility units).
    pub mean: f64,
    /// Its standard error: the sample standard deviation of the differences (n − 1) over √n.
    pub std_error: f64,
    /// Lower end of the 95 % interval, `mean − 1.96 · std_error`.
    pub ci95_low: f64,
    /// Upper end.
    pub ci95_high: f64,
    /// Share of trips where `a` did better, and where it did worse (the rest are ties: equal
    /// within [`TIE_TOLERANCE`], the rounding of utilities summed in another order).
    pub better_share: f64,
    /// Share of trips where `a` did worse.
    pub worse_share: f64,
}

impl PairedDifference {
    /// Whether the interval lies above zero: `a` is better, beyond chance at 95 %.
    pub fn a_better(&self) -> bool {
        self.ci95_low > 0.0
    }
}

/// The paired difference `a − b` of per-trip values (trip `t` of both on the same seed).
///
/// # Panics
/// When the two differ in length.
pub fn paired_difference(a: &[f64], b: &[f64]) -> PairedDifference {
    assert_eq!(a.len(), b.len(), "paired trips");
    let n = a.len();
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let mean = d.iter().sum::<f64>() / n.max(1) as f64;
    let var = if n > 1 {
        d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let std_error = (var / n.max(1) as f64).sqrt();
    let share =
        |f: &dyn Fn(f64) -> bool| d.iter().filter(|&&x| f(x)).count() as f64 / n.max(1) as f64;
    PairedDifference {
        trips: n,
        mean,
        std_error,
        ci95_low: mean - Z_95 * std_error,
        ci95_high: mean + Z_95 * std_error,
        better_share: share(&|x| x > TIE_TOLERANCE),
        worse_share: share(&|x| x < -TIE_TOLERANCE),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Differences 1, 2, 3, 4: mean 2.5, sample standard deviation √(5/3) = 1.2910, standard
    /// error 0.6455, interval 2.5 ± 1.96 · 0.6455 = [1.2348, 3.7652] (1.96 = the normal 97.5 % point).
    #[test]
    fn the_interval_on_a_hand_computed_case() {
        let b = [10.0, -3.0, 7.5, 0.0];
        let a: Vec<f64> = b
            .iter()
            .zip([1.0, 2.0, 3.0, 4.0])
            .map(|(x, d)| x + d)
            .collect();
        let p = paired_difference(&a, &b);
        assert!((p.mean - 2.5).abs() < 1e-12);
        assert!((p.std_error - 0.645_497_224).abs() < 1e-8);
        assert!((p.ci95_low - 1.234_848_7).abs() < 1e-6, "{}", p.ci95_low);
        assert!((p.ci95_high - 3.765_151_3).abs() < 1e-6, "{}", p.ci95_high);
        assert!(p.a_better());
        assert_eq!((p.better_share, p.worse_share), (1.0, 0.0));
    }

    /// A constant offset has no spread; identical runs tie everywhere.
    #[test]
    fn a_constant_offset_and_a_tie() {
        let b = [5.0; 50];
        let a = [4.0; 50];
        let p = paired_difference(&a, &b);
        assert_eq!(
            (p.mean, p.std_error, p.ci95_low, p.ci95_high),
            (-1.0, 0.0, -1.0, -1.0)
        );
        let t = paired_difference(&b, &b);
        assert_eq!((t.mean, t.better_share, t.worse_share), (0.0, 0.0, 0.0));
        assert!(!t.a_better());
        // The same route's cost summed in another order, or a tenth of a millimetre apart, is a
        // tie, not a loss; a centimetre and more is not.
        let c = [0.1 + 0.2 + 0.3, -3854.1114, 7.0];
        let d = [0.3 + 0.2 + 0.1, -3854.1113, 7.02];
        assert_ne!(c[0], d[0]);
        let r = paired_difference(&c, &d);
        assert_eq!((r.better_share, r.worse_share), (0.0, 1.0 / 3.0));
    }

    /// Paired trips see a margin that two independent means would drown: a shared noise of ± 5,000
    /// a trip (the collision lottery both methods meet) with a steady margin of 30.
    #[test]
    fn pairing_removes_the_shared_noise() {
        let shared: Vec<f64> = (0..400)
            .map(|t| if t % 7 == 0 { -15_000.0 } else { 0.0 })
            .collect();
        let b: Vec<f64> = shared.iter().map(|s| s - 1_500.0).collect();
        let a: Vec<f64> = shared
            .iter()
            .enumerate()
            .map(|(t, s)| s - 1_470.0 + (t % 3) as f64)
            .collect();
        let p = paired_difference(&a, &b);
        assert!(p.a_better() && p.std_error < 1.0, "{p:?}");
    }
}
