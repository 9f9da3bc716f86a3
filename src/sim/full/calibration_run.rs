//! One run of `glad sim calibrate` as data: the trips it drives ([`CalibrationRun::drive`], the
//! posterior pricing's planner with a random price on every merge, every merge taken and probed by
//! every estimator), the first line of its samples file that names it, reading that file back
//! ([`parse_samples`]), the provenance of the calibrations fitted on it, and where the world's risk
//! was ([`merge_tallies`]). The fit itself is [`super::calibrate::fit_world_calibration`].

use std::collections::BTreeMap;

use super::calibrate::{samples_header, ProbedMerge};
use super::config::{FullConfig, FullPerception, FullRun, FullSimError};
use super::result::FullTripResult;
use crate::estimator::manifest::BundleIdentity;
use crate::estimator::world_calibration::CalibrationProvenance;
use crate::estimator::SafetyEstimator;
use crate::map::{LaneIdx, Map};
use crate::planner::Method;

/// What a calibration run drives: the traffic, the ego, the trips and how far their routes spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationRun {
    /// Other vehicles on the map (the full simulation's must match).
    pub vehicles: usize,
    /// The ego's cruise speed (m/s).
    pub speed: f32,
    /// Seed of the trips (trip t runs on `instance_seed(seed, t)`).
    pub seed: u64,
    /// Trips to drive.
    pub trials: usize,
    /// Simulated seconds after which a trip is abandoned.
    pub max_seconds: f64,
    /// Before planning, each trip prices every merge at a random risk of up to this many percent,
    /// so the routes (and the merges calibrated on) vary over the map's merges.
    pub route_spread: f64,
}

impl CalibrationRun {
    /// The samples file's first line: the run on `map` and the bundles probed (kind and head
    /// SHA-256), so that a refit is of these.
    pub fn samples_line(&self, map: &str, bundles: &[BundleIdentity]) -> String {
        let mut line = format!(
            "# map={map} vehicles={} speed={} seed={} trials={} max_seconds={} route_spread={}",
            self.vehicles, self.speed, self.seed, self.trials, self.max_seconds, self.route_spread
        );
        for id in bundles {
            line += &format!(" {}={:.16}", id.kind, id.head_sha256);
        }
        line
    }

    /// The provenance of a calibration of the bundle `id` fitted on this run on `map`.
    pub fn provenance(&self, map: &str, id: BundleIdentity) -> CalibrationProvenance {
        let BundleIdentity {
            kind,
            encoder_sha256,
            head_sha256,
        } = id;
        CalibrationProvenance {
            kind,
            encoder_sha256,
            head_sha256,
            map: map.to_owned(),
            vehicles: self.vehicles,
            ego_speed_mps: self.speed,
            seed: self.seed,
            trips: self.trials,
            route_spread_percent: self.route_spread,
        }
    }

    /// Drives the trips of the request `req` on `map` on `threads` threads: the plans of
    /// `glad sim full`'s default planner (the posterior pricing's price of risk, legs by the exact
    /// search: clingo may list another of equally short plans, with other merges), every merge
    /// probed by each of `estimators` on IMs from `renderer`. `progress` is called after each trip.
    pub fn drive(
        &self,
        map: &Map,
        req: &crate::planner::ResolvedRequest,
        estimators: &[&dyn SafetyEstimator],
        renderer: &crate::render::Renderer,
        threads: usize,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<FullTripResult>, FullSimError> {
        let planner = crate::planner::Planner::with_risk_price(
            map,
            crate::planner::safety::RiskPricing::Posterior.default_risk_per_percent(),
        )
        .with_leg_solver(crate::planner::LegSolver::Search);
        let cfg = FullConfig {
            vehicles: self.vehicles,
            ego_speed_mps: self.speed,
            max_seconds: self.max_seconds,
            ..Default::default()
        };
        Ok(super::run::run_full(
            &FullRun {
                map,
                planner: &planner,
                req,
                cfg: &cfg,
            },
            &[(
                Method::Glad,
                FullPerception::Probe {
                    estimators,
                    renderer,
                    route_spread_percent: self.route_spread,
                },
            )],
            self.trials,
            self.seed,
            threads,
            progress,
        )?
        .swap_remove(0))
    }
}

/// A samples file that cannot be read back for this run.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum SamplesError {
    /// Its first line names another run.
    #[error("written by another run (its first line is {found:?}, this run's {expected:?})")]
    OtherRun {
        /// Its first line.
        found: String,
        /// This run's.
        expected: String,
    },
    /// Its second line is not the header.
    #[error(
        "line 2 is {found:?}, not the header {expected:?} (truncated, written by an older \
         version, or not a --samples file)"
    )]
    Header {
        /// Its second line.
        found: String,
        /// The header.
        expected: String,
    },
    /// A row that is not a probed merge.
    #[error("line {line}: not a probed merge ({header}): {row:?}")]
    Row {
        /// Its line number (from 1).
        line: usize,
        /// The header.
        header: String,
        /// The row.
        row: String,
    },
}

/// The probed merges of each of the estimators of kinds `kinds` read back from the text of a
/// samples file, whose first line must be `run_line` ([`CalibrationRun::samples_line`]); rows of
/// other kinds are skipped.
pub fn parse_samples(
    text: &str,
    run_line: &str,
    kinds: &[&str],
) -> Result<Vec<Vec<ProbedMerge>>, SamplesError> {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or_default();
    if first != run_line {
        return Err(SamplesError::OtherRun {
            found: first.to_owned(),
            expected: run_line.to_owned(),
        });
    }
    let header = lines.next().unwrap_or_default();
    let expected = samples_header();
    if header != expected {
        return Err(SamplesError::Header {
            found: header.to_owned(),
            expected,
        });
    }
    let mut out = vec![Vec::new(); kinds.len()];
    for (n, line) in lines.enumerate() {
        let Some((kind, m)) = ProbedMerge::parse_csv_row(line) else {
            return Err(SamplesError::Row {
                line: n + 3,
                header: expected,
                row: line.to_owned(),
            });
        };
        if let Some(k) = kinds.iter().position(|&x| x == kind) {
            out[k].push(m);
        }
    }
    Ok(out)
}

/// How often a merge was taken and how often it was unsafe.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeTally {
    /// Times taken.
    pub taken: usize,
    /// Of them unsafe by the paper's label.
    pub unsafe_merges: usize,
}

impl MergeTally {
    /// The unsafe share of the times taken.
    pub fn unsafe_share(&self) -> f64 {
        self.unsafe_merges as f64 / self.taken as f64
    }
}

/// Per merge (the lane it leaves, the lane it enters), how often `merges` took it and how often
/// it was unsafe.
pub fn merge_tallies(merges: &[ProbedMerge]) -> BTreeMap<(LaneIdx, LaneIdx), MergeTally> {
    let mut per: BTreeMap<(LaneIdx, LaneIdx), MergeTally> = BTreeMap::new();
    for m in merges {
        let e = per.entry(m.lanes).or_default();
        e.taken += 1;
        e.unsafe_merges += m.unsafe_behavior() as usize;
    }
    per
}

/// The merges taken at least `min_taken` times, the riskiest first (ties: the more often taken
/// first).
pub fn riskiest_merges(
    tallies: &BTreeMap<(LaneIdx, LaneIdx), MergeTally>,
    min_taken: usize,
) -> Vec<((LaneIdx, LaneIdx), MergeTally)> {
    let mut common: Vec<_> = tallies
        .iter()
        .filter(|(_, t)| t.taken >= min_taken)
        .map(|(&k, &t)| (k, t))
        .collect();
    common.sort_by(|x, y| {
        y.1.unsafe_share()
            .total_cmp(&x.1.unsafe_share())
            .then(y.1.taken.cmp(&x.1.taken))
    });
    common
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::full::MergeOutcome;
    use crate::trial::{Affordance, MergeSide, AFFORDANCE_LEN};

    /// A probed merge of lane `from` into `from + 1`, unsafe when `u`.
    fn probed(from: usize, u: bool) -> ProbedMerge {
        ProbedMerge {
            p_unsafe: 0.25,
            outcome: MergeOutcome {
                contact_after_s: None,
                min_gap_m: if u { 0.5 } else { 3.0 },
                closest_after_s: 2.0,
                watched_s: 10.0,
                unsafe_behavior: u,
            },
            affordance: Affordance([0.0; AFFORDANCE_LEN]),
            trip: 0,
            lanes: (LaneIdx::new(from), LaneIdx::new(from + 1)),
            side: MergeSide::Left,
        }
    }

    const RUN: CalibrationRun = CalibrationRun {
        vehicles: 120,
        speed: 8.0,
        seed: 7,
        trials: 2,
        max_seconds: 900.0,
        route_spread: 4.0,
    };

    #[test]
    fn samples_read_back_as_written_and_refuse_another_run() {
        let id = BundleIdentity {
            kind: "se-ann".into(),
            encoder_sha256: "e".repeat(64),
            head_sha256: "0123456789abcdef0123".into(),
        };
        let line = RUN.samples_line("town", std::slice::from_ref(&id));
        assert_eq!(
            line,
            "# map=town vehicles=120 speed=8 seed=7 trials=2 max_seconds=900 route_spread=4 \
             se-ann=0123456789abcdef"
        );
        let merges = [probed(0, true), probed(2, false)];
        let mut text = format!("{line}\n{}\n", samples_header());
        for m in &merges {
            text += &m.csv_row("se-ann");
            text += "\n";
        }
        let back = parse_samples(&text, &line, &["se-svm", "se-ann"]).unwrap();
        assert!(back[0].is_empty());
        assert_eq!(back[1].len(), 2);
        assert_eq!(back[1][0].lanes, merges[0].lanes);
        assert!(back[1][0].unsafe_behavior() && !back[1][1].unsafe_behavior());
        let other = RUN.samples_line("elsewhere", &[id]);
        assert!(matches!(
            parse_samples(&text, &other, &["se-ann"]),
            Err(SamplesError::OtherRun { .. })
        ));
        let e = parse_samples(&format!("{line}\nx\n"), &line, &["se-ann"]).unwrap_err();
        assert!(e.to_string().starts_with("line 2 is \"x\""), "{e}");
        let e = parse_samples(&format!("{text}junk\n"), &line, &["se-ann"]).unwrap_err();
        assert!(matches!(e, SamplesError::Row { line: 5, .. }), "{e}");
    }

    #[test]
    fn the_riskiest_merges_come_first_among_those_taken_often() {
        let mut merges = vec![probed(0, false); 10];
        merges.extend(vec![probed(2, true); 3]);
        merges.extend(vec![probed(2, false); 7]);
        merges.extend(vec![probed(4, true); 2]);
        let tallies = merge_tallies(&merges);
        assert_eq!(tallies.len(), 3);
        let risky = riskiest_merges(&tallies, 10);
        assert_eq!(risky.len(), 2, "the merge taken twice is left out");
        assert_eq!(risky[0].0 .0, LaneIdx::new(2));
        assert_eq!(
            risky[0].1,
            MergeTally {
                taken: 10,
                unsafe_merges: 3
            }
        );
        assert_eq!(risky[1].1.unsafe_share(), 0.0);
    }
}
