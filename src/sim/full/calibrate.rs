//! Calibrating estimators on the world's own merges (`glad sim calibrate`): trips in which the ego
//! drives TPAD's plans and takes every merge, the probe ([`super::FullPerception::Probe`])
//! recording each estimator's raw P(unsafe) of the merge's IM; the outcome of a merge is whether
//! the ego touched another vehicle within 10 s of beginning it (the utility's collision rule).
//! A Platt scaling fitted on (estimate, outcome) pairs is the estimator's
//! [`WorldCalibration`]: the posterior pricing of the full simulation then charges a merge
//! P(contact | estimate) × the collision cost.

use crate::estimator::world_calibration::{
    CalibrationModel, CalibrationProvenance, ForecastScores, PlattScaling, WorldCalibration,
    WORLD_CALIBRATION_SCHEMA,
};

use super::result::FullTripResult;

/// Seconds after the ego begins a merge within which a contact is the merge's (the collision
/// window of the utility and of the dataset's labels).
pub const MERGE_WINDOW_S: f64 = 10.0;

/// Per merge event of `trip`, whether the ego touched another vehicle within [`MERGE_WINDOW_S`]
/// of beginning it and before beginning the next merge (the trip charges a contact to the last
/// merge begun). `None` for a merge the ego did not take.
pub fn merge_outcomes(trip: &FullTripResult) -> Vec<Option<bool>> {
    let taken: Vec<f64> = trip
        .merge_events
        .iter()
        .filter(|e| e.taken)
        .map(|e| e.time_s)
        .collect();
    let mut next_taken = 0;
    trip.merge_events
        .iter()
        .map(|e| {
            if !e.taken {
                return None;
            }
            next_taken += 1;
            let until = taken
                .get(next_taken)
                .copied()
                .unwrap_or(f64::INFINITY)
                .min(e.time_s + MERGE_WINDOW_S);
            Some(
                trip.collisions
                    .iter()
                    .any(|c| c.after_merge && c.time_s >= e.time_s && c.time_s <= until),
            )
        })
        .collect()
}

/// One probed merge: the estimator's raw P(unsafe), the outcome, and the trip it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbedMerge {
    /// Raw P(unsafe) of the merge's IM.
    pub p_unsafe: f64,
    /// Whether a contact followed within the merge window.
    pub contact: bool,
    /// Index of the trip in the run.
    pub trip: usize,
}

/// The probed merges of estimator `k` (its place in the probe) over `trips`.
pub fn probed_merges(trips: &[FullTripResult], k: usize) -> Vec<ProbedMerge> {
    let mut out = Vec::new();
    for (t, trip) in trips.iter().enumerate() {
        for (outcome, p) in merge_outcomes(trip).into_iter().zip(&trip.probes) {
            if let (Some(contact), Some(&p_unsafe)) = (outcome, p.get(k)) {
                out.push(ProbedMerge {
                    p_unsafe,
                    contact,
                    trip: t,
                });
            }
        }
    }
    out
}

/// Fits the world calibration of one estimator on its probed merges: Platt's scaling and the
/// smoothed contact share (slope 0), each scored out of fold (fitted on the trips of one parity,
/// scored on the other); the scaling is used when its slope is at least twice its standard error
/// and its out-of-fold log loss is the lower, the share otherwise. The raw estimates and the in-sample share are scored beside them. `None` without
/// merges.
pub fn fit_world_calibration(
    merges: &[ProbedMerge],
    provenance: CalibrationProvenance,
) -> Option<WorldCalibration> {
    let pairs: Vec<(f64, bool)> = merges.iter().map(|m| (m.p_unsafe, m.contact)).collect();
    let platt = PlattScaling::fit(&pairs)?;
    let constant = PlattScaling::fit_constant(&pairs)?;
    let outcomes: Vec<bool> = merges.iter().map(|m| m.contact).collect();
    let contacts = outcomes.iter().filter(|&&c| c).count();
    let share = contacts as f64 / merges.len() as f64;
    let raw: Vec<f64> = merges.iter().map(|m| m.p_unsafe).collect();
    // Out of fold: each merge forecast by the map fitted on the other parity's trips.
    let out_of_fold = |fit: fn(&[(f64, bool)]) -> Option<PlattScaling>, whole: PlattScaling| {
        let folds: Vec<PlattScaling> = (0..2)
            .map(|parity| {
                let other: Vec<(f64, bool)> = merges
                    .iter()
                    .filter(|m| m.trip % 2 != parity)
                    .map(|m| (m.p_unsafe, m.contact))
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
    Some(WorldCalibration {
        schema: WORLD_CALIBRATION_SCHEMA,
        platt: used,
        model,
        platt_fit: platt,
        merges: merges.len(),
        contacts,
        raw: ForecastScores::of(&raw, &outcomes),
        platt_out_of_fold: platt_oof,
        constant_out_of_fold: constant_oof,
        constant: ForecastScores::of(&vec![share; merges.len()], &outcomes),
        provenance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{Behavior, Step};
    use crate::sim::full::{CollisionEvent, MergeEvent};

    fn merge(time_s: f64, taken: bool) -> MergeEvent {
        MergeEvent {
            at: [0.0, 0.0],
            time_s,
            step: Step {
                from: 0,
                behavior: Behavior::MergeLeft,
                to: 1,
            },
            mu: None,
            taken,
        }
    }

    fn contact(time_s: f64, after_merge: bool) -> CollisionEvent {
        CollisionEvent {
            at: [0.0, 0.0],
            time_s,
            other: 3,
            after_merge,
            in_junction: false,
        }
    }

    fn trip(merges: Vec<MergeEvent>, collisions: Vec<CollisionEvent>) -> FullTripResult {
        FullTripResult {
            probes: merges.iter().map(|e| vec![e.time_s / 100.0]).collect(),
            merge_events: merges,
            collisions,
            ..Default::default()
        }
    }

    /// A contact belongs to the last merge begun before it, within 10 s; contacts outside every
    /// merge window, and merges not taken, count for none.
    #[test]
    fn a_contact_is_charged_to_the_last_merge_within_its_window() {
        let t = trip(
            vec![
                merge(10.0, true),
                merge(15.0, true),
                merge(40.0, true),
                merge(70.0, false),
                merge(80.0, true),
            ],
            vec![
                contact(17.0, true),  // 7 s after the merge at 15 (not the one at 10)
                contact(55.0, false), // 15 s after the merge at 40: outside its window
                contact(90.0, true),  // exactly 10 s after the merge at 80
            ],
        );
        assert_eq!(
            merge_outcomes(&t),
            vec![Some(false), Some(true), Some(false), None, Some(true)]
        );
        let probed = probed_merges(std::slice::from_ref(&t), 0);
        assert_eq!(probed.len(), 4);
        assert_eq!(
            probed.iter().map(|m| m.p_unsafe).collect::<Vec<_>>(),
            vec![0.1, 0.15, 0.4, 0.8]
        );
        assert!(probed_merges(std::slice::from_ref(&t), 1).is_empty());
    }

    /// The fitted calibration counts the merges and contacts and scores the constant share.
    #[test]
    fn the_fit_counts_merges_and_scores_the_constant_share() {
        let merges: Vec<ProbedMerge> = (0..40)
            .map(|i| ProbedMerge {
                p_unsafe: if i % 10 == 0 { 0.9 } else { 0.2 },
                contact: i % 10 == 0,
                trip: i / 4,
            })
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
        };
        let c = fit_world_calibration(&merges, prov).unwrap();
        assert_eq!((c.merges, c.contacts), (40, 4));
        assert!((c.contact_share() - 0.1).abs() < 1e-12);
        // The constant forecast 0.1 on 4 of 40: Brier 0.1 · 0.9.
        assert!((c.constant.brier - 0.09).abs() < 1e-12);
        // The estimate separates them: the scaling beats the constant share out of fold and is used.
        assert!(
            c.platt_out_of_fold.log_loss < c.constant_out_of_fold.log_loss,
            "{c:?}"
        );
        assert_eq!(c.model, CalibrationModel::Platt);
        assert!(c.contact_probability(0.9) > 0.5 && c.contact_probability(0.2) < 0.1);
        // An estimate unrelated to the outcomes loses to the share out of fold: the share is used.
        let noise: Vec<ProbedMerge> = (0..400)
            .map(|i| ProbedMerge {
                p_unsafe: ((i * 37) % 100) as f64 / 100.0 + 0.005,
                contact: i % 50 == 7,
                trip: i / 4,
            })
            .collect();
        let n = fit_world_calibration(&noise, c.provenance.clone()).unwrap();
        assert_eq!(n.model, CalibrationModel::Constant, "{n:?}");
        assert_eq!(n.platt.a, 0.0);
        let share = n.contact_probability(0.1);
        assert!((share - n.contact_probability(0.9)).abs() < 1e-12 && (share - 0.02).abs() < 0.01);
        assert!(fit_world_calibration(&[], c.provenance.clone()).is_none());
    }
}
