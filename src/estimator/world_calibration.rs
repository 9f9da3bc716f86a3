//! An estimator's P(unsafe) calibrated on the world's own merges: P(the merge is unsafe | the
//! estimate), fitted by Platt scaling on the logit of the estimate over merges driven in the full
//! simulation (`glad sim calibrate`), with the paper's label of what followed each merge as the
//! outcome (a contact, or another body within 1.0 m, in the 10 s from its beginning).
//!
//! The dataset's labels are not the deployment's: its instances are forced merges next to traffic
//! (46.5 % unsafe by the paper's rule, which also counts a body gap under 1 m), while the merges a
//! planner meets on a trip are unsafe a few percent of the time. A network that is confident on
//! the dataset stays confident on the world's merges, and even moved to the world's prior by Bayes'
//! rule ([`super::shift_prior`]) a P(unsafe) of 0.9 prices a merge above any detour. Fitting the map
//! from the estimate to the outcome on the world's merges themselves prices a merge at what the
//! evaluation utility charges for it: P(unsafe | estimate) × the collision cost.
//!
//! The file `world-calibration.json` sits in the bundle's directory and names the bundle it was
//! fitted for (SHA-256 of its encoder and head records), the world (map, vehicles, ego speed) and
//! the seed of its trips, which evaluation runs must not share.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// File name of a bundle's world calibration.
pub const WORLD_CALIBRATION_FILE: &str = "world-calibration.json";

/// Schema of [`WORLD_CALIBRATION_FILE`].
pub const WORLD_CALIBRATION_SCHEMA: u32 = 3;

/// Estimates are clamped to [ε, 1 − ε] before their logit is taken.
const LOGIT_EPS: f64 = 1e-6;

/// The logit of `p`, clamped to [`LOGIT_EPS`].
fn logit(p: f64) -> f64 {
    let p = p.clamp(LOGIT_EPS, 1.0 - LOGIT_EPS);
    (p / (1.0 - p)).ln()
}

/// The logistic function.
fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

/// What a run records and reports of the world calibration it priced a bundle's estimates by:
/// the map used, the merges it was fitted on, and the seed of its trips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSummary {
    /// [`WorldCalibration::platt`].
    pub platt: PlattScaling,
    /// [`WorldCalibration::merges`].
    pub merges: usize,
    /// [`WorldCalibration::unsafe_merges`].
    pub unsafe_merges: usize,
    /// The seed of the calibration's trips ([`CalibrationProvenance::seed`]).
    pub seed: u64,
}

/// Platt scaling of an estimate p: P(outcome) = σ(a · logit(p) + b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlattScaling {
    /// Slope on logit(p); ≥ 0 (an estimate never counts against the outcome it estimates).
    pub a: f64,
    /// Intercept.
    pub b: f64,
    /// Standard error of `a` (from the inverse Hessian of the fit; 0 when `a` was held at 0).
    pub a_se: f64,
}

impl PlattScaling {
    /// P(outcome | the estimate `p`).
    pub fn apply(&self, p: f64) -> f64 {
        sigmoid(self.a * logit(p) + self.b)
    }

    /// Fits the scaling to `(estimate, outcome)` pairs by maximum likelihood (Newton's method with
    /// a backtracking line search), on Platt's smoothed targets — (N₊ + 1)/(N₊ + 2) for an outcome,
    /// 1/(N₋ + 2) for none — which keep the fit finite on separable or tiny samples. When the best
    /// slope is negative (the estimate runs against the outcomes), the slope is held at 0 and every
    /// estimate gets the smoothed outcome share. Returns `None` for an empty sample.
    pub fn fit(samples: &[(f64, bool)]) -> Option<Self> {
        let (data, prior_b) = smoothed(samples)?;
        let (a, b, a_se) = newton(&data, prior_b);
        if a >= 0.0 {
            return Some(Self { a, b, a_se });
        }
        Self::fit_constant(samples)
    }

    /// The scaling with the slope held at 0: every estimate gets the smoothed outcome share of
    /// `samples` ([`smoothed_share`]: the maximum-likelihood intercept on Platt's targets is the
    /// logit of their mean). `None` when empty.
    pub fn fit_constant(samples: &[(f64, bool)]) -> Option<Self> {
        if samples.is_empty() {
            return None;
        }
        let k = samples.iter().filter(|s| s.1).count();
        Some(Self {
            a: 0.0,
            b: logit(smoothed_share(samples.len(), k)),
            a_se: 0.0,
        })
    }
}

/// The mean of Platt's smoothed targets for `k` outcomes in `n` samples,
/// (k·(k+1)/(k+2) + (n−k)/(n−k+2)) / n: the share a constant forecast fitted on them gives.
/// 0.5 for an empty sample.
pub fn smoothed_share(n: usize, k: usize) -> f64 {
    if n == 0 {
        return 0.5;
    }
    let (n, k) = (n as f64, k as f64);
    (k * (k + 1.0) / (k + 2.0) + (n - k) / (n - k + 2.0)) / n
}

/// Platt's smoothed targets of `samples` as `(logit p, target)` pairs, and the intercept of the
/// outcome share to start from; `None` when empty.
fn smoothed(samples: &[(f64, bool)]) -> Option<(Vec<(f64, f64)>, f64)> {
    if samples.is_empty() {
        return None;
    }
    let pos = samples.iter().filter(|s| s.1).count() as f64;
    let neg = samples.len() as f64 - pos;
    let (t_pos, t_neg) = ((pos + 1.0) / (pos + 2.0), 1.0 / (neg + 2.0));
    let data = samples
        .iter()
        .map(|&(p, y)| (logit(p), if y { t_pos } else { t_neg }))
        .collect();
    Some((data, ((pos + 1.0) / (neg + 1.0)).ln()))
}

/// Which map a calibration uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CalibrationModel {
    /// Platt's scaling on the estimate.
    Platt,
    /// The smoothed unsafe share, whatever the estimate: chosen when the scaling's slope is under
    /// twice its standard error or it forecasts the outcomes no better out of fold than the share
    /// does (the estimate carries nothing the sample can confirm).
    Constant,
}

/// Cross-entropy of σ(a·x + b) against the soft targets.
fn loss(data: &[(f64, f64)], a: f64, b: f64) -> f64 {
    data.iter()
        .map(|&(x, t)| {
            let z = a * x + b;
            // −t·log σ(z) − (1 − t)·log(1 − σ(z)) = log(1 + e^z) − t·z, computed stably.
            let softplus = if z > 0.0 {
                z + (-z).exp().ln_1p()
            } else {
                z.exp().ln_1p()
            };
            softplus - t * z
        })
        .sum()
}

/// Newton's method on (a, b) from (0, `b0`). Returns `(a, b, se(a))`.
fn newton(data: &[(f64, f64)], b0: f64) -> (f64, f64, f64) {
    let (mut a, mut b) = (0.0, b0);
    let mut f = loss(data, a, b);
    let mut h = [0.0; 3];
    for _ in 0..100 {
        // Gradient and Hessian of the loss.
        let (mut ga, mut gb) = (0.0, 0.0);
        h = [0.0; 3]; // [aa, ab, bb]
        for &(x, t) in data {
            let p = sigmoid(a * x + b);
            let d = p - t;
            let w = (p * (1.0 - p)).max(1e-12);
            ga += d * x;
            gb += d;
            h[0] += w * x * x;
            h[1] += w * x;
            h[2] += w;
        }
        // Solve H·δ = g (2 × 2, regularised a little as Lin et al. do).
        let (haa, hab, hbb) = (h[0] + 1e-12, h[1], h[2] + 1e-12);
        let det = haa * hbb - hab * hab;
        if det.abs() < 1e-300 {
            break;
        }
        let (da, db) = ((hbb * ga - hab * gb) / det, (haa * gb - hab * ga) / det);
        if da.abs() < 1e-12 && db.abs() < 1e-12 {
            break;
        }
        // Backtracking line search: halve the step until the loss falls.
        let mut step = 1.0;
        let mut improved = false;
        while step > 1e-10 {
            let (na, nb) = (a - step * da, b - step * db);
            let nf = loss(data, na, nb);
            if nf < f {
                (a, b, f, improved) = (na, nb, nf, true);
                break;
            }
            step /= 2.0;
        }
        if !improved {
            break;
        }
    }
    // se(a) from the inverse Hessian at the optimum: (H⁻¹)_aa = h_bb / det.
    let det = h[0] * h[2] - h[1] * h[1];
    let a_se = if det > 0.0 { (h[2] / det).sqrt() } else { 0.0 };
    (a, b, a_se)
}

/// Scores of a probability forecast against 0/1 outcomes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForecastScores {
    /// Mean squared error of the probability (Brier score; lower is better).
    pub brier: f64,
    /// Mean negative log-likelihood (nats; lower is better).
    pub log_loss: f64,
    /// Mean forecast.
    pub mean: f64,
}

impl ForecastScores {
    /// Scores forecasts `q` (each in [0, 1]) against outcomes `y`.
    pub fn of(q: &[f64], y: &[bool]) -> Self {
        assert_eq!(q.len(), y.len(), "one outcome per forecast");
        let n = q.len().max(1) as f64;
        let mut s = Self {
            brier: 0.0,
            log_loss: 0.0,
            mean: 0.0,
        };
        for (&q, &y) in q.iter().zip(y) {
            let t = if y { 1.0 } else { 0.0 };
            let qc = q.clamp(LOGIT_EPS, 1.0 - LOGIT_EPS);
            s.brier += (q - t) * (q - t);
            s.log_loss -= if y { qc.ln() } else { (1.0 - qc).ln() };
            s.mean += q;
        }
        s.brier /= n;
        s.log_loss /= n;
        s.mean /= n;
        s
    }
}

/// Which bundle, world and trips a calibration was fitted for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationProvenance {
    /// The bundle's kind (`se-ann`, `se-svm`).
    pub kind: String,
    /// SHA-256 of the bundle's encoder record.
    pub encoder_sha256: String,
    /// SHA-256 of the bundle's head record.
    pub head_sha256: String,
    /// The map's name.
    pub map: String,
    /// Other vehicles on the map.
    pub vehicles: usize,
    /// The ego's cruise speed (m/s).
    pub ego_speed_mps: f32,
    /// Seed of the calibration trips (trip t runs on `instance_seed(seed, t)`).
    pub seed: u64,
    /// Trips driven.
    pub trips: usize,
    /// Each calibration trip priced every merge at a random risk of up to this many percent
    /// before planning, so its route — and the merges it took — varied across the map's merges
    /// (0: the shortest route every trip).
    pub route_spread_percent: f64,
}

/// `world-calibration.json`: the Platt scaling of a bundle's P(unsafe) to P(the merge is unsafe
/// in this world: a contact, or another body within 1.0 m, in the 10 s from its beginning), fitted
/// on merges the ego took in the world, and how well it forecasts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldCalibration {
    /// [`WORLD_CALIBRATION_SCHEMA`].
    pub schema: u32,
    /// The map used: the scaling fitted on every merge, or — when [`WorldCalibration::model`] is
    /// [`CalibrationModel::Constant`] — the smoothed unsafe share (slope 0).
    pub platt: PlattScaling,
    /// Which map is used (see [`CalibrationModel`]).
    pub model: CalibrationModel,
    /// Platt's scaling fitted on every merge, whichever is used.
    pub platt_fit: PlattScaling,
    /// Merges the fit saw.
    pub merges: usize,
    /// Of them, merges unsafe by the paper's label.
    pub unsafe_merges: usize,
    /// The raw estimates as forecasts of the outcome (in the sample).
    pub raw: ForecastScores,
    /// Platt's scaling, scored on the half of the merges each fold's fit did not see (two folds
    /// by trip parity).
    pub platt_out_of_fold: ForecastScores,
    /// The smoothed unsafe share, scored the same way.
    pub constant_out_of_fold: ForecastScores,
    /// The world's unsafe share as a constant forecast (in the sample): what an estimate must
    /// beat to carry information about the world's merges.
    pub constant: ForecastScores,
    /// P(unsafe in this world) of each merge fitted, by the map used, in ascending order: what
    /// the planner will see of the world's merges, from which it prices a merge it has not looked
    /// at yet (`planner::unseen`).
    pub forecasts: Vec<f64>,
    /// TMPUD's rule (a vehicle within a gap in the target lane) on the same merges.
    pub target_lane_gap: RuleCalibration,
    /// Which bundle, world and trips.
    pub provenance: CalibrationProvenance,
}

/// A yes/no rule calibrated on the world's merges: how many of the merges it flagged and of those
/// it cleared turned out unsafe. TMPUD's rule is one; the planner prices its verdicts at these
/// shares, as it prices an estimator's P(unsafe) through its Platt scaling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleCalibration {
    /// The rule's gap (m, body to body, ahead or behind in the target lane).
    pub gap_m: f32,
    /// Merges it flagged.
    pub flagged: usize,
    /// Of them, unsafe by the paper's label.
    pub flagged_unsafe: usize,
    /// Merges it cleared.
    pub cleared: usize,
    /// Of them, unsafe.
    pub cleared_unsafe: usize,
}

impl RuleCalibration {
    /// P(unsafe | the verdict): the smoothed share of its merges ([`smoothed_share`], as the
    /// constant forecast smooths it), never 0 or 1 on a finite sample.
    pub fn unsafe_probability(&self, flagged: bool) -> f64 {
        if flagged {
            smoothed_share(self.flagged, self.flagged_unsafe)
        } else {
            smoothed_share(self.cleared, self.cleared_unsafe)
        }
    }

    /// The share of merges it flags.
    pub fn flagged_share(&self) -> f64 {
        self.flagged as f64 / (self.flagged + self.cleared).max(1) as f64
    }

    /// Whether the counts are counts of one sample.
    fn is_consistent(&self) -> bool {
        self.gap_m.is_finite()
            && self.gap_m >= 0.0
            && self.flagged_unsafe <= self.flagged
            && self.cleared_unsafe <= self.cleared
    }
}

/// A world calibration that cannot be read or does not belong where it is used.
#[derive(Debug, thiserror::Error)]
pub enum WorldCalibrationError {
    /// The file cannot be read or parsed.
    #[error("{path}: {reason}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The file was fitted for another bundle, map or traffic, or with the evaluation's seed.
    #[error("{path}: {reason} (rerun `glad sim calibrate` for this bundle and world)")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What does not match.
        reason: String,
    },
}

impl WorldCalibration {
    /// What a run records of this calibration.
    pub fn summary(&self) -> CalibrationSummary {
        CalibrationSummary {
            platt: self.platt,
            merges: self.merges,
            unsafe_merges: self.unsafe_merges,
            seed: self.provenance.seed,
        }
    }

    /// P(the merge is unsafe in this world | the estimator's P(unsafe) `p`).
    pub fn unsafe_probability(&self, p_unsafe: f64) -> f64 {
        self.platt.apply(p_unsafe)
    }

    /// The world's share of unsafe merges in the calibration trips.
    pub fn unsafe_share(&self) -> f64 {
        self.unsafe_merges as f64 / self.merges.max(1) as f64
    }

    /// P(unsafe) of a merge nobody has estimated yet: the smoothed share of the calibration's
    /// merges ([`smoothed_share`], what [`PlattScaling::fit_constant`] gives) — what an estimate
    /// that carries no information gives every merge, so seen and unseen merges are priced alike.
    pub fn unseen_merge_probability(&self) -> f64 {
        smoothed_share(self.merges, self.unsafe_merges)
    }

    /// Loads `dir/world-calibration.json`; `Ok(None)` when there is none.
    pub fn load(dir: &Path) -> Result<Option<Self>, WorldCalibrationError> {
        let path = dir.join(WORLD_CALIBRATION_FILE);
        if !path.exists() {
            return Ok(None);
        }
        let unreadable = |reason: String| WorldCalibrationError::Unreadable {
            path: path.clone(),
            reason,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| unreadable(e.to_string()))?;
        // The schema first: a file of another schema has other fields, and says so better than
        // the first field serde would trip on.
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| unreadable(e.to_string()))?;
        let schema = value.get("schema").and_then(serde_json::Value::as_u64);
        if schema != Some(WORLD_CALIBRATION_SCHEMA as u64) {
            return Err(unreadable(format!(
                "schema {} (this version reads {WORLD_CALIBRATION_SCHEMA}; schema 1 counted contacts \
                 only, schema 2 kept no forecasts nor TMPUD's rule — rerun `glad sim calibrate`, \
                 or `--refit --samples CSV` from its merges)",
                schema.map_or("missing".to_owned(), |s| s.to_string())
            )));
        }
        let c: Self = serde_json::from_value(value).map_err(|e| unreadable(e.to_string()))?;
        let p = &c.platt;
        if !(p.a.is_finite() && p.b.is_finite() && p.a >= 0.0) || c.unsafe_merges > c.merges {
            return Err(unreadable(format!(
                "not a calibration: a = {}, b = {}, {} unsafe of {} merges",
                p.a, p.b, c.unsafe_merges, c.merges
            )));
        }
        let r = &c.target_lane_gap;
        if c.forecasts.len() != c.merges
            || c.forecasts.iter().any(|q| !(0.0..=1.0).contains(q))
            || !r.is_consistent()
            || r.flagged + r.cleared != c.merges
        {
            return Err(unreadable(format!(
                "not a calibration: {} forecasts (each a probability) and TMPUD's {} + {} merges \
                 for {} merges",
                c.forecasts.len(),
                r.flagged,
                r.cleared,
                c.merges
            )));
        }
        Ok(Some(c))
    }

    /// Writes `dir/world-calibration.json` (through a temporary file, so a reader never sees half
    /// of it).
    pub fn save(&self, dir: &Path) -> std::io::Result<PathBuf> {
        let path = dir.join(WORLD_CALIBRATION_FILE);
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::files::write_whole(&path, (text + "\n").as_bytes())?;
        Ok(path)
    }

    /// Checks that the calibration was fitted for the bundle `(kind, encoder, head)` in the world
    /// `(map, vehicles)`, on trips of another seed than `eval_seed`. `path` names the file in errors.
    pub fn check_for(
        &self,
        path: &Path,
        bundle: &super::manifest::BundleIdentity,
        world: (&str, usize),
        eval_seed: u64,
    ) -> Result<(), WorldCalibrationError> {
        let p = &self.provenance;
        let mismatch = |reason: String| WorldCalibrationError::Mismatch {
            path: path.to_owned(),
            reason,
        };
        if p.kind != bundle.kind
            || p.encoder_sha256 != bundle.encoder_sha256
            || p.head_sha256 != bundle.head_sha256
        {
            return Err(mismatch(format!(
                "fitted for another estimator ({} with encoder {:.12}… and head {:.12}…)",
                p.kind, p.encoder_sha256, p.head_sha256
            )));
        }
        if p.map != world.0 || p.vehicles != world.1 {
            return Err(mismatch(format!(
                "fitted on {} with {} vehicles, not {} with {}",
                p.map, p.vehicles, world.0, world.1
            )));
        }
        if p.seed == eval_seed {
            return Err(mismatch(format!(
                "fitted on trips of seed {eval_seed}, the seed of this run: an estimate must not be \
                 calibrated on the traffic it is scored on"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// On outcomes drawn from σ(1.5·logit(p) − 2) the fit finds the generating slope and intercept
    /// within a few standard errors, and its standard error is of the size the sample allows.
    #[test]
    fn platt_recovers_a_known_scaling() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let truth = PlattScaling {
            a: 1.5,
            b: -2.0,
            a_se: 0.0,
        };
        let samples: Vec<(f64, bool)> = (0..20_000)
            .map(|_| {
                let p: f64 = rng.random_range(0.02..0.98);
                (p, rng.random::<f64>() < truth.apply(p))
            })
            .collect();
        let fit = PlattScaling::fit(&samples).unwrap();
        assert!((fit.a - 1.5).abs() < 4.0 * fit.a_se, "{fit:?}");
        assert!((fit.b + 2.0).abs() < 0.1, "{fit:?}");
        assert!(fit.a_se > 0.005 && fit.a_se < 0.1, "{fit:?}");
    }

    /// An estimate that says nothing about the outcome gets (nearly) a flat map at the smoothed
    /// share: 3 unsafe of 100 merges, all estimated 0.9 → slope 0, σ(b) = (3 + 1)/(97 + 1 + 4 − 2)…
    #[test]
    fn an_uninformative_estimate_maps_to_the_smoothed_share() {
        let mut samples = vec![(0.9, false); 97];
        samples.extend([(0.9, true); 3]);
        let fit = PlattScaling::fit(&samples).unwrap();
        // One distinct x: the slope and intercept are not separately identified, but every merge
        // gets the smoothed share (3 + 1)/(3 + 2)·3/100 + 1/(97 + 2)·97/100 = 0.0338.
        let expected = (4.0 / 5.0 * 3.0 + 1.0 / 99.0 * 97.0) / 100.0;
        assert!((fit.apply(0.9) - expected).abs() < 1e-6, "{fit:?}");
        assert!(fit.a >= 0.0);
        // The share a merge nobody estimated gets is the same number.
        let mut c = calibration(7);
        (c.merges, c.unsafe_merges) = (100, 3);
        assert!((c.unseen_merge_probability() - expected).abs() < 1e-12);
        let constant = PlattScaling::fit_constant(&samples).unwrap();
        assert!((constant.apply(0.5) - expected).abs() < 1e-6);
    }

    /// Scores that run against the outcomes are not inverted: the slope is held at 0 and every
    /// estimate gets the smoothed share.
    #[test]
    fn a_scaling_never_inverts_the_estimate() {
        let mut samples: Vec<(f64, bool)> = (0..50).map(|_| (0.9, false)).collect();
        samples.extend((0..45).map(|_| (0.1, false)));
        samples.extend((0..5).map(|_| (0.1, true)));
        let fit = PlattScaling::fit(&samples).unwrap();
        assert_eq!(fit.a, 0.0);
        let expected = (6.0 / 7.0 * 5.0 + 1.0 / 97.0 * 95.0) / 100.0;
        assert!((fit.apply(0.1) - expected).abs() < 1e-6, "{fit:?}");
        assert!((fit.apply(0.9) - expected).abs() < 1e-6);
        assert!(PlattScaling::fit(&[]).is_none());
    }

    /// Perfectly separated outcomes give a finite fit (the smoothed targets) that ranks them.
    #[test]
    fn separable_outcomes_give_a_finite_fit() {
        let mut samples: Vec<(f64, bool)> = (0..30).map(|_| (0.2, false)).collect();
        samples.extend((0..10).map(|_| (0.8, true)));
        let fit = PlattScaling::fit(&samples).unwrap();
        assert!(
            fit.a.is_finite() && fit.b.is_finite() && fit.a > 0.0,
            "{fit:?}"
        );
        assert!((fit.apply(0.8) - 11.0 / 12.0).abs() < 1e-3, "{fit:?}");
        assert!((fit.apply(0.2) - 1.0 / 32.0).abs() < 1e-3, "{fit:?}");
    }

    /// Brier and log loss on hand-computed numbers.
    #[test]
    fn forecast_scores_on_hand_computed_numbers() {
        let s = ForecastScores::of(&[0.9, 0.2], &[true, false]);
        assert!((s.brier - (0.01 + 0.04) / 2.0).abs() < 1e-12);
        assert!((s.log_loss - (-(0.9f64.ln()) - 0.8f64.ln()) / 2.0).abs() < 1e-12);
        assert!((s.mean - 0.55).abs() < 1e-12);
    }

    fn calibration(seed: u64) -> WorldCalibration {
        let s = ForecastScores::of(&[0.1], &[false]);
        WorldCalibration {
            schema: WORLD_CALIBRATION_SCHEMA,
            platt: PlattScaling {
                a: 0.5,
                b: -3.0,
                a_se: 0.1,
            },
            model: CalibrationModel::Platt,
            platt_fit: PlattScaling {
                a: 0.5,
                b: -3.0,
                a_se: 0.1,
            },
            merges: 100,
            unsafe_merges: 4,
            raw: s,
            platt_out_of_fold: s,
            constant_out_of_fold: s,
            constant: s,
            forecasts: (0..100).map(|k| 0.01 + 0.0005 * k as f64).collect(),
            target_lane_gap: RuleCalibration {
                gap_m: 5.0,
                flagged: 30,
                flagged_unsafe: 3,
                cleared: 70,
                cleared_unsafe: 1,
            },
            provenance: CalibrationProvenance {
                kind: "se-ann".into(),
                encoder_sha256: "e".repeat(64),
                head_sha256: "h".repeat(64),
                map: "glad-town".into(),
                vehicles: 120,
                ego_speed_mps: 8.0,
                seed,
                trips: 25,
                route_spread_percent: 4.0,
            },
        }
    }

    /// A saved calibration loads back; a broken file, another bundle, another world and the
    /// evaluation's own seed are refused with the file's name.
    #[test]
    fn a_calibration_is_checked_against_its_bundle_world_and_seed() {
        let dir = std::env::temp_dir().join(format!("glad-wcal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = calibration(7);
        let path = c.save(&dir).unwrap();
        assert_eq!(WorldCalibration::load(&dir).unwrap(), Some(c.clone()));
        let (e, h) = ("e".repeat(64), "h".repeat(64));
        let id = |kind: &str, encoder: &str, head: &str| super::super::manifest::BundleIdentity {
            kind: kind.into(),
            encoder_sha256: encoder.into(),
            head_sha256: head.into(),
        };
        let bundle = id("se-ann", &e, &h);
        c.check_for(&path, &bundle, ("glad-town", 120), 42).unwrap();
        for (b, w, seed, needle) in [
            (
                id("se-svm", &e, &h),
                ("glad-town", 120),
                42,
                "another estimator",
            ),
            (
                id("se-ann", &h, &h),
                ("glad-town", 120),
                42,
                "another estimator",
            ),
            (bundle.clone(), ("Town05", 120), 42, "not Town05"),
            (bundle.clone(), ("glad-town", 60), 42, "with 60"),
            (bundle.clone(), ("glad-town", 120), 7, "seed 7"),
        ] {
            let err = c.check_for(&path, &b, w, seed).unwrap_err().to_string();
            assert!(
                err.contains(needle) && err.contains(WORLD_CALIBRATION_FILE),
                "{err}"
            );
        }
        std::fs::write(&path, "{ not json").unwrap();
        let err = WorldCalibration::load(&dir).unwrap_err().to_string();
        assert!(err.contains(WORLD_CALIBRATION_FILE), "{err}");
        // Calibrations of the earlier schemas (contacts only; no forecasts nor TMPUD's rule) are
        // refused by their schema, with what to do.
        let json = serde_json::to_string(&c).unwrap();
        for (schema, old) in [
            (
                1,
                json.replace("\"schema\":3", "\"schema\":1")
                    .replace("unsafe_merges", "contacts"),
            ),
            (2, json.replace("\"schema\":3", "\"schema\":2")),
        ] {
            std::fs::write(&path, old).unwrap();
            let err = WorldCalibration::load(&dir).unwrap_err().to_string();
            assert!(
                err.contains(&format!("schema {schema}")) && err.contains("--refit"),
                "{err}"
            );
        }
        // Forecasts that do not match the merges, or a rule counted on other merges, are refused.
        for broken in [
            WorldCalibration {
                forecasts: vec![0.5; 3],
                ..c.clone()
            },
            WorldCalibration {
                forecasts: vec![1.5; 100],
                ..c.clone()
            },
            WorldCalibration {
                target_lane_gap: RuleCalibration {
                    flagged: 31,
                    ..c.target_lane_gap
                },
                ..c.clone()
            },
        ] {
            broken.save(&dir).unwrap();
            let err = WorldCalibration::load(&dir).unwrap_err().to_string();
            assert!(
                err.contains("not a calibration") && err.contains(WORLD_CALIBRATION_FILE),
                "{err}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(WorldCalibration::load(&dir).unwrap(), None);
    }
}
