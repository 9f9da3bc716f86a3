//! Means and spreads of per-trip values, the one place the simulations' summaries compute them
//! (the paired intervals between two methods are [`super::paired`]).

use serde::Serialize;

/// Mean and standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

/// The mean of `v` and its population variance (divided by n); both 0 for no values.
pub fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var)
}

/// The mean of `v` and its population standard deviation.
pub fn mean_std(v: &[f64]) -> MeanStd {
    let (mean, var) = mean_var(v);
    MeanStd {
        mean,
        std: var.sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn population_moments() {
        assert_eq!(mean_var(&[1.0, 3.0]), (2.0, 1.0));
        assert_eq!(
            mean_std(&[2.0, 2.0, 2.0]),
            MeanStd {
                mean: 2.0,
                std: 0.0
            }
        );
        assert_eq!(mean_var(&[]), (0.0, 0.0));
    }
}
