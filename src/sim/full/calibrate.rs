//! Calibrating estimators on the world's own merges (`glad sim calibrate`): trips in which the ego
//! drives a plan made with a random price on every merge (so the merges driven vary over the
//! map's, [`super::FullPerception::Probe::route_spread_percent`]) and takes every merge, the probe ([`super::FullPerception::Probe`])
//! recording each estimator's raw P(unsafe) of the merge's IM; the outcome of a merge is the
//! paper's label of what followed it ([`super::MergeOutcome`]: a contact, or another body within
//! 1.0 m, in the 10 s from its beginning) — what the estimators were trained to predict and what
//! the utility charges. A Platt scaling fitted on (estimate, outcome) pairs is the estimator's
//! [`WorldCalibration`]: the posterior pricing of the full simulation then charges a merge
//! P(unsafe in this world | estimate) × the collision cost.

use crate::estimator::world_calibration::{
    CalibrationModel, CalibrationProvenance, ForecastScores, PlattScaling, RuleCalibration,
    WorldCalibration, WORLD_CALIBRATION_SCHEMA,
};

use super::result::{FullTripResult, MergeOutcome};
use crate::trial::Affordance;

/// Per merge event of `trip`, whether it was unsafe by the paper's label; `None` for a merge the
/// ego did not take.
pub fn merge_outcomes(trip: &FullTripResult) -> Vec<Option<bool>> {
    trip.merge_events
        .iter()
        .map(|e| e.outcome.map(|o| o.unsafe_behavior))
        .collect()
}

/// One probed merge: the estimator's raw P(unsafe), what followed, the ground truth at its
/// beginning, and the trip it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbedMerge {
    /// Raw P(unsafe) of the merge's IM.
    pub p_unsafe: f64,
    /// What followed it in the merge window.
    pub outcome: MergeOutcome,
    /// The ego's affordances as it began, towards the target lane.
    pub affordance: Affordance,
    /// Index of the trip in the run.
    pub trip: usize,
    /// The merge: the lane it leaves and the lane it enters.
    pub lanes: (crate::map::LaneIdx, crate::map::LaneIdx),
    /// Its side, as the estimators were told.
    pub side: crate::trial::MergeSide,
}

impl ProbedMerge {
    /// Whether it was unsafe by the paper's label (a contact, or another body within 1.0 m, in the
    /// merge window).
    pub fn unsafe_behavior(&self) -> bool {
        self.outcome.unsafe_behavior
    }

    /// Its row of the samples CSV ([`samples_header`]), probed by the estimator of kind
    /// `estimator`.
    pub fn csv_row(&self, estimator: &str) -> String {
        let o = &self.outcome;
        let mut row = format!(
            "{},{estimator},{},{},{},{:.6},{},{},{:.3},{:.2},{:.2}",
            self.trip,
            self.lanes.0,
            self.lanes.1,
            self.side.code(),
            self.p_unsafe,
            o.unsafe_behavior as u8,
            o.contact_after_s
                .map_or(String::new(), |t| format!("{t:.2}")),
            o.min_gap_m,
            o.closest_after_s,
            o.watched_s,
        );
        for v in self.affordance.0 {
            row += &format!(",{v:.3}");
        }
        row
    }

    /// Reads a row of the samples CSV back: the estimator's kind and the merge; `None` when the
    /// row is not one.
    pub fn parse_csv_row(row: &str) -> Option<(&str, ProbedMerge)> {
        let f: Vec<&str> = row.split(',').collect();
        let [trip, kind, from, to, side, p, unsafe_behavior, contact, gap, closest, watched, aff @ ..] =
            &f[..]
        else {
            return None;
        };
        let mut affordance = Affordance([0.0; crate::trial::AFFORDANCE_LEN]);
        if aff.len() != affordance.0.len() {
            return None;
        }
        for (v, a) in affordance.0.iter_mut().zip(aff) {
            *v = a.parse().ok().filter(|v: &f32| v.is_finite())?;
        }
        let p_unsafe: f64 = p.parse().ok().filter(|p| (0.0..=1.0).contains(p))?;
        let seconds = |s: &str| {
            s.parse()
                .ok()
                .filter(|t: &f32| (0.0..=crate::trial::MergeRule::PAPER.window_s + 1.0).contains(t))
        };
        let outcome = MergeOutcome {
            contact_after_s: match *contact {
                "" => None,
                t => Some(seconds(t)?),
            },
            min_gap_m: gap.parse().ok().filter(|g: &f32| *g >= 0.0)?,
            closest_after_s: seconds(closest)?,
            watched_s: seconds(watched)?,
            unsafe_behavior: match *unsafe_behavior {
                "0" => false,
                "1" => true,
                _ => return None,
            },
        };
        let lane = |s: &str| s.parse().ok().map(crate::map::LaneIdx::new);
        Some((
            kind,
            ProbedMerge {
                p_unsafe,
                outcome,
                affordance,
                trip: trip.parse().ok()?,
                lanes: (lane(from)?, lane(to)?),
                side: match *side {
                    "0" => crate::trial::MergeSide::Left,
                    "1" => crate::trial::MergeSide::Right,
                    _ => return None,
                },
            },
        ))
    }
}

/// Header of the samples CSV of `glad sim calibrate --samples` (after its first line, which names
/// the run): per probed merge and estimator, the trip, the estimator's kind, the merge's lanes and
/// side (the dataset's code: 0 left, 1 right), the raw P(unsafe), the label, the outcome's
/// contact time (empty without one), smallest body gap (m), when it was seen and how long the
/// merge was watched (s), and the ego's affordances as the merge began.
pub fn samples_header() -> String {
    let mut h = String::from(
        "trip,estimator,from,to,side,p_unsafe,unsafe,contact_after_s,min_gap_m,closest_after_s,watched_s",
    );
    for name in crate::trial::AFFORDANCE_NAMES {
        h += ",";
        h += name;
    }
    h
}

/// The probed merges of estimator `k` (its place in the probe) over `trips`.
pub fn probed_merges(trips: &[FullTripResult], k: usize) -> Vec<ProbedMerge> {
    let mut out = Vec::new();
    for (t, trip) in trips.iter().enumerate() {
        for (probe, e) in trip.probes.iter().zip(&trip.merge_events) {
            if let (Some(outcome), Some(&p_unsafe)) = (e.outcome, probe.p_unsafe.get(k)) {
                out.push(ProbedMerge {
                    p_unsafe,
                    outcome,
                    affordance: probe.affordance,
                    trip: t,
                    lanes: (e.step.from, e.step.to),
                    side: e
                        .step
                        .behavior
                        .merge_side()
                        .expect("the probe sees merges only"),
                });
            }
        }
    }
    out
}

/// Fits the world calibration of one estimator on its probed merges: Platt's scaling and the
/// smoothed unsafe share (slope 0), each scored out of fold (fitted on the trips of one parity,
/// scored on the other); the scaling is used when its slope is at least twice its standard error
/// and its out-of-fold log loss is the lower, the share otherwise. The raw estimates and the in-sample share are scored beside them. `None` without
/// merges.
pub fn fit_world_calibration(
    merges: &[ProbedMerge],
    provenance: CalibrationProvenance,
    tmpud_gap_m: f32,
) -> Option<WorldCalibration> {
    let pairs: Vec<(f64, bool)> = merges
        .iter()
        .map(|m| (m.p_unsafe, m.unsafe_behavior()))
        .collect();
    let platt = PlattScaling::fit(&pairs)?;
    let constant = PlattScaling::fit_constant(&pairs)?;
    let outcomes: Vec<bool> = merges.iter().map(|m| m.unsafe_behavior()).collect();
    let unsafe_merges = outcomes.iter().filter(|&&c| c).count();
    let share = unsafe_merges as f64 / merges.len() as f64;
    let raw: Vec<f64> = merges.iter().map(|m| m.p_unsafe).collect();
    // Out of fold: each merge forecast by the map fitted on the other parity's trips.
    let out_of_fold = |fit: fn(&[(f64, bool)]) -> Option<PlattScaling>, whole: PlattScaling| {
        let folds: Vec<PlattScaling> = (0..2)
            .map(|parity| {
                let other: Vec<(f64, bool)> = merges
                    .iter()
                    .filter(|m| m.trip % 2 != parity)
                    .map(|m| (m.p_unsafe, m.unsafe_behavior()))
                    .collect();
                fit(&other).unwrap_or(whole)
            })
            .collect();
        let q: Vec<f64> = merges
            .iter()
            .map(|m| folds[m.trip % 2].apply(m.p_unsafe))
            .collect();
        ForecastScores::of(&q, &outcomes)
    };
    let platt_oof = out_of_fold(PlattScaling::fit, platt);
    let constant_oof = out_of_fold(PlattScaling::fit_constant, constant);
    // The estimate is kept only where the sample confirms it: a slope at least twice its standard
    // error (a Wald test at about 95 %) that forecasts better out of fold than the share.
    let (model, used) = if platt.a >= 2.0 * platt.a_se
        && platt.a > 0.0
        && platt_oof.log_loss < constant_oof.log_loss
    {
        (CalibrationModel::Platt, platt)
    } else {
        (CalibrationModel::Constant, constant)
    };
    let mut forecasts: Vec<f64> = merges.iter().map(|m| used.apply(m.p_unsafe)).collect();
    forecasts.sort_by(f64::total_cmp);
    Some(WorldCalibration {
        schema: WORLD_CALIBRATION_SCHEMA,
        platt: used,
        model,
        platt_fit: platt,
        merges: merges.len(),
        unsafe_merges,
        raw: ForecastScores::of(&raw, &outcomes),
        platt_out_of_fold: platt_oof,
        constant_out_of_fold: constant_oof,
        constant: ForecastScores::of(&vec![share; merges.len()], &outcomes),
        forecasts,
        target_lane_gap: fit_rule(merges, tmpud_gap_m),
        provenance,
    })
}

/// TMPUD's rule — a vehicle within `gap_m` (body to body) ahead or behind in the target lane as
/// the merge began — counted on the probed merges: how many it flags and clears, and how many of
/// each were unsafe.
pub fn fit_rule(merges: &[ProbedMerge], gap_m: f32) -> RuleCalibration {
    let mut r = RuleCalibration {
        gap_m,
        flagged: 0,
        flagged_unsafe: 0,
        cleared: 0,
        cleared_unsafe: 0,
    };
    for m in merges {
        let u = usize::from(m.unsafe_behavior());
        if m.affordance.target_lane_vehicle_within(gap_m) {
            r.flagged += 1;
            r.flagged_unsafe += u;
        } else {
            r.cleared += 1;
            r.cleared_unsafe += u;
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::LaneIdx;
    use crate::planner::{Behavior, Step};
    use crate::sim::full::{MergeEvent, MergeOutcome};

    /// A merge at `time_s`, taken when `unsafe_behavior` is given (its watched outcome).
    fn merge(time_s: f64, unsafe_behavior: Option<bool>) -> MergeEvent {
        MergeEvent {
            at: [0.0, 0.0],
            time_s,
            step: Step {
                from: LaneIdx::new(0),
                behavior: Behavior::MergeLeft,
                to: LaneIdx::new(1),
            },
            mu: None,
            taken: unsafe_behavior.is_some(),
            outcome: unsafe_behavior.map(|u| MergeOutcome {
                contact_after_s: None,
                min_gap_m: if u { 0.5 } else { 3.0 },
                closest_after_s: 2.0,
                watched_s: 10.0,
                unsafe_behavior: u,
            }),
        }
    }

    /// A probed merge of lane 0 into lane 1 estimated at `p_unsafe`, unsafe when `u`.
    fn probed(p_unsafe: f64, u: bool, trip: usize) -> ProbedMerge {
        let e = merge(0.0, Some(u));
        ProbedMerge {
            p_unsafe,
            outcome: e.outcome.expect("taken"),
            affordance: Affordance([0.0; crate::trial::AFFORDANCE_LEN]),
            trip,
            lanes: (e.step.from, e.step.to),
            side: crate::trial::MergeSide::Left,
        }
    }

    fn trip(merges: Vec<MergeEvent>) -> FullTripResult {
        FullTripResult {
            probes: merges
                .iter()
                .map(|e| crate::sim::full::MergeProbe {
                    p_unsafe: vec![e.time_s / 100.0],
                    affordance: Affordance([0.0; crate::trial::AFFORDANCE_LEN]),
                })
                .collect(),
            merge_events: merges,
            ..Default::default()
        }
    }

    /// A merge's outcome is its own watch's label; merges not taken count for none, and the probe
    /// pairs each estimate with its merge.
    #[test]
    fn each_taken_merge_carries_its_own_label() {
        let t = trip(vec![
            merge(10.0, Some(false)),
            merge(15.0, Some(true)),
            merge(70.0, None),
            merge(80.0, Some(false)),
        ]);
        assert_eq!(
            merge_outcomes(&t),
            vec![Some(false), Some(true), None, Some(false)]
        );
        let probed = probed_merges(std::slice::from_ref(&t), 0);
        assert_eq!(
            probed
                .iter()
                .map(|m| (m.p_unsafe, m.unsafe_behavior(), m.lanes))
                .collect::<Vec<_>>(),
            [(0.1, false), (0.15, true), (0.8, false)]
                .map(|(p, u)| (p, u, (LaneIdx::new(0), LaneIdx::new(1))))
                .to_vec()
        );
        assert!(probed_merges(std::slice::from_ref(&t), 1).is_empty());
    }

    /// A probed merge's samples row reads back as the merge, to the row's precision, and a row
    /// with a field out of place or out of range reads as none.
    #[test]
    fn a_samples_row_reads_back_as_its_merge() {
        let mut m = probed(0.25, true, 3);
        m.outcome.contact_after_s = Some(4.5);
        m.affordance.0[6] = 12.5;
        let row = m.csv_row("se-ann");
        assert_eq!(row.split(',').count(), samples_header().split(',').count());
        assert_eq!(ProbedMerge::parse_csv_row(&row), Some(("se-ann", m)));
        m.outcome.contact_after_s = None;
        let row = m.csv_row("se-svm");
        assert_eq!(ProbedMerge::parse_csv_row(&row), Some(("se-svm", m)));
        for bad in [
            row.replacen(",0.250000,", ",1.5,", 1),
            row.replacen(",0.250000,1,", ",0.250000,2,", 1),
            row.replacen(",0,0.250000,", ",2,0.250000,", 1),
            format!("{row},0.0"),
            row.rsplit_once(',').unwrap().0.to_string(),
            row.replacen(",12.500,", ",NaN,", 1),
        ] {
            assert_eq!(ProbedMerge::parse_csv_row(&bad), None, "{bad}");
        }
    }

    /// The fitted calibration counts the merges and the unsafe ones and scores the constant share.
    #[test]
    fn the_fit_counts_merges_and_scores_the_constant_share() {
        let merges: Vec<ProbedMerge> = (0..40)
            .map(|i| probed(if i % 10 == 0 { 0.9 } else { 0.2 }, i % 10 == 0, i / 4))
            .collect();
        let prov = CalibrationProvenance {
            kind: "se-ann".into(),
            encoder_sha256: String::new(),
            head_sha256: String::new(),
            map: "glad-town".into(),
            vehicles: 120,
            ego_speed_mps: 8.0,
            seed: 7,
            trips: 10,
            route_spread_percent: 4.0,
        };
        let c = fit_world_calibration(&merges, prov, 5.0).unwrap();
        assert_eq!((c.merges, c.unsafe_merges), (40, 4));
        assert!((c.unsafe_share() - 0.1).abs() < 1e-12);
        // The constant forecast 0.1 on 4 of 40: Brier 0.1 · 0.9.
        assert!((c.constant.brier - 0.09).abs() < 1e-12);
        // The estimate separates them: the scaling beats the constant share out of fold and is used.
        assert!(
            c.platt_out_of_fold.log_loss < c.constant_out_of_fold.log_loss,
            "{c:?}"
        );
        assert_eq!(c.model, CalibrationModel::Platt);
        assert!(c.unsafe_probability(0.9) > 0.5 && c.unsafe_probability(0.2) < 0.1);
        // An estimate unrelated to the outcomes loses to the share out of fold: the share is used.
        let noise: Vec<ProbedMerge> = (0..400)
            .map(|i| probed(((i * 37) % 100) as f64 / 100.0 + 0.005, i % 50 == 7, i / 4))
            .collect();
        let n = fit_world_calibration(&noise, c.provenance.clone(), 5.0).unwrap();
        assert_eq!(n.model, CalibrationModel::Constant, "{n:?}");
        assert_eq!(n.platt.a, 0.0);
        let share = n.unsafe_probability(0.1);
        assert!((share - n.unsafe_probability(0.9)).abs() < 1e-12 && (share - 0.02).abs() < 0.01);
        assert!(fit_world_calibration(&[], c.provenance.clone(), 5.0).is_none());
    }
}
