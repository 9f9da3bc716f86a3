//! Perceiving, deciding and replanning at a merge in the full simulation: the scenes the IM is
//! rendered from, μ as each method perceives it, whether the replanned service still takes the
//! merge, and the trip's plan replaced by the replanned one.

use crate::planner::safety::RiskPricing;
use std::collections::VecDeque;

use super::config::{FullConfig, FullPerception, FullSimError};
use super::state::{TripContext, TripState};
use crate::planner::{ChosenPlan, Step};
use crate::sim::abstract_sim::MAX_REPLANS_PER_TRIP;
use crate::trial::affordance::{self, Affordance, AFFORDANCE_LEN};
use crate::trial::{Frame, VehiclePose, FRAME_OFFSETS};
use crate::world::{VehicleId, World};

/// The scene now: the ego first, then every other active vehicle.
pub(super) fn poses(world: &World<'_>, ego: VehicleId) -> Vec<VehiclePose> {
    let mut out = vec![VehiclePose::of(world.vehicle(ego))];
    out.extend(
        world
            .vehicles()
            .iter()
            .filter(|v| v.active && v.id != ego)
            .map(VehiclePose::of),
    );
    out
}

/// μ of the merge `step` as `perception` sees it now; `history` holds the scenes of the last
/// ticks, the newest last.
pub fn perceive(
    perception: &FullPerception<'_>,
    world: &World<'_>,
    ego: VehicleId,
    step: Step,
    history: &VecDeque<Vec<VehiclePose>>,
    cfg: &FullConfig,
) -> Result<Option<f64>, FullSimError> {
    match perception {
        FullPerception::None => Ok(None),
        FullPerception::Oracle => {
            use crate::trial::monitor::MergeMonitor;
            let mut ahead = world.fork();
            let dur = crate::planner::motion::MERGE_LENGTH_M / cfg.ego_speed_mps.max(1.0);
            ahead.start_lane_change(ego, step.to, dur);
            let mut monitor = MergeMonitor::new(ego);
            let dt = ahead.config().tick_s / ahead.config().substeps.max(1) as f32;
            let steps = (cfg.label.window_s / dt).round() as u32;
            for k in 0..steps {
                let contacts = ahead.substep(dt);
                monitor.observe(&ahead, &contacts, (k + 1) as f32 * dt);
            }
            Ok(Some(if cfg.label.labels(&monitor).label {
                0.0
            } else {
                1.0
            }))
        }
        FullPerception::TargetLaneGap { calibration } => {
            let a = affordance::measure(world, ego, step.to);
            let flagged = a.target_lane_vehicle_within(cfg.tmpud_gap_m);
            Ok(Some(match (cfg.pricing, calibration) {
                (RiskPricing::Posterior, Some(c)) => 1.0 - c.unsafe_probability(flagged),
                _ => f64::from(u8::from(!flagged)),
            }))
        }
        FullPerception::Vision {
            estimator,
            renderer,
            calibration,
        } => {
            let im = render_im(renderer, history)?;
            let mu = estimator.estimate(&im, renderer.config().image_size, merge_side(step));
            Ok(Some(
                match (cfg.pricing, calibration, estimator.calibration_prior()) {
                    (RiskPricing::Posterior, Some(c), _) => 1.0 - c.unsafe_probability(1.0 - mu),
                    (RiskPricing::Posterior, None, Some(trained)) => {
                        1.0 - crate::estimator::shift_prior(
                            1.0 - mu,
                            trained,
                            cfg.merge_unsafe_prior,
                        )
                    }
                    _ => mu,
                },
            ))
        }
        FullPerception::Probe { .. } => Ok(None),
    }
}

/// The side of the merge `step`.
fn merge_side(step: Step) -> crate::trial::MergeSide {
    step.behavior
        .merge_side()
        .expect("perceive is asked about merges only")
}

/// The IM now: the scenes at the dataset's frame offsets from `history` (the newest last), through
/// the four cameras; `[4 frames][4 cameras][size][size][3]` bytes.
fn render_im(
    renderer: &crate::render::Renderer,
    history: &VecDeque<Vec<VehiclePose>>,
) -> Result<Vec<u8>, FullSimError> {
    let newest = history.len() as i32 - 1;
    let frames: Vec<Frame> = FRAME_OFFSETS
        .iter()
        .map(|&o| Frame {
            offset: o,
            // Early in a trip the history is shorter than 10 ticks: use the oldest scene.
            vehicles: history[(newest + o).max(0) as usize].clone(),
            affordance: Affordance([0.0; AFFORDANCE_LEN]),
        })
        .collect();
    Ok(renderer.render(&[&frames])?.swap_remove(0).rgb)
}

/// The calibration probe at the merge `step`, as it begins: every estimator's raw P(unsafe) of
/// the IM now, and the ego's affordances towards the target lane.
fn probe(
    estimators: &[&dyn crate::estimator::SafetyEstimator],
    renderer: &crate::render::Renderer,
    trip: &TripState<'_>,
    step: Step,
) -> Result<super::MergeProbe, FullSimError> {
    let im = render_im(renderer, &trip.history)?;
    let size = renderer.config().image_size;
    Ok(super::MergeProbe {
        p_unsafe: estimators
            .iter()
            .map(|e| 1.0 - e.estimate(&im, size, merge_side(step)))
            .collect(),
        affordance: affordance::measure(&trip.world, trip.ego, step.to),
    })
}

/// What the ego does at a merge that is due.
pub(super) enum MergeDecision {
    /// Take the merge; `new_rest` is the replanned service when it keeps the merge but its rest
    /// differs from the plan being driven.
    Take {
        /// μ, when estimated.
        mu: Option<f64>,
        /// The replanned service, when its rest differs.
        new_rest: Option<ChosenPlan>,
    },
    /// Leave the merge: the replanned service `new` starts elsewhere from the merge's lane.
    Avoid {
        /// μ, as estimated.
        mu: Option<f64>,
        /// The replanned service.
        new: ChosenPlan,
    },
}

/// Decides the merge `step`, behavior `i` of the layout being driven: a method that weighs safety
/// (and has replans left) perceives it, remembers μ for that merge and replans the rest of the
/// service with everything it remembers; the merge is taken when the new plan still starts with it.
pub(super) fn decide_at_merge(
    cx: &TripContext<'_>,
    trip: &mut TripState<'_>,
    i: usize,
    step: Step,
) -> Result<MergeDecision, FullSimError> {
    if let FullPerception::Probe {
        estimators,
        renderer,
        ..
    } = cx.perception
    {
        let p = probe(estimators, renderer, trip, step)?;
        trip.r.probes.push(p);
        return Ok(MergeDecision::Take {
            mu: None,
            new_rest: None,
        });
    }
    let mut mu = None;
    if cx.method.uses_safety() && trip.r.totals.replans < MAX_REPLANS_PER_TRIP {
        mu = perceive(
            cx.perception,
            &trip.world,
            trip.ego,
            step,
            &trip.history,
            cx.run.cfg,
        )?;
    }
    if let Some(m) = mu {
        trip.memory.insert((step.from, step.to), m);
        let new = cx.run.planner.replan_service(
            cx.run.req,
            cx.method,
            step.from,
            &trip.done,
            &trip.memory,
            &trip.unseen,
        )?;
        let taken = new.legs[0].first() == Some(&step);
        let rest_same = taken
            && new.legs[0][1..] == trip.steps[i + 1..]
            && new.legs[1..] == trip.plan.legs[trip.leg + 1..];
        if !taken {
            return Ok(MergeDecision::Avoid { mu, new });
        }
        if !rest_same {
            return Ok(MergeDecision::Take {
                mu,
                new_rest: Some(new),
            });
        }
    }
    Ok(MergeDecision::Take { mu, new_rest: None })
}

impl TripState<'_> {
    /// Replans around the merge `step`: drives `new` from the merge's lane.
    pub(super) fn replan_around(&mut self, new: ChosenPlan, step: Step) {
        self.plan = new;
        (self.leg, self.steps, self.from_lane) = (0, self.plan.legs[0].clone(), step.from);
    }

    /// Adopts `new`, which keeps the merge at behavior `i` but changes the rest: returns the index
    /// of the behavior after the merge and the new behaviors to re-lay from there.
    pub(super) fn adopt_rest(&mut self, new: ChosenPlan, i: usize) -> (usize, Vec<Step>) {
        self.plan = new;
        self.leg = 0;
        (i + 1, self.plan.legs[0][1..].to_vec())
    }
}
