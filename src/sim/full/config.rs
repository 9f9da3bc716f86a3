//! How the full simulation is set up: the trip settings, what every trip of a run shares, how each
//! method perceives a merge, and why a trip can fail.

use serde::Serialize;

use crate::estimator::world_calibration::{RuleCalibration, WorldCalibration};
use crate::estimator::SafetyEstimator;
use crate::planner::motion::MotionError;
use crate::planner::safety::RiskPricing;
use crate::planner::unseen::UnseenPricing;
use crate::planner::SolveError;
use crate::trial::MergeRule;

/// What every trip of a full-simulation run shares: the map, the planner, the service request and
/// the settings (the trips differ in method, perception and seed only).
#[derive(Clone, Copy)]
pub struct FullRun<'a> {
    /// The map.
    pub map: &'a crate::map::Map,
    /// The planner.
    pub planner: &'a crate::planner::Planner<'a>,
    /// The service request.
    pub req: &'a crate::planner::ResolvedRequest,
    /// The trips' settings.
    pub cfg: &'a FullConfig,
}

/// How a full trip is set up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FullConfig {
    /// Other vehicles spawned over the map (the paper: 120).
    pub vehicles: usize,
    /// The ego's cruise speed (m/s).
    pub ego_speed_mps: f32,
    /// Range of the traffic's desired speeds (m/s).
    pub traffic_speeds_mps: (f32, f32),
    /// Simulated seconds after which a trip is abandoned.
    pub max_seconds: f64,
    /// TMPUD's rule: a vehicle within this many metres (body to body) ahead or behind in the
    /// target lane makes the merge unsafe.
    pub tmpud_gap_m: f32,
    /// How an estimate reaches the planner: [`RiskPricing::Posterior`] maps the estimator's
    /// P(unsafe) to P(unsafe in this world) with its world calibration when it has one, otherwise moves it
    /// from its training prior to [`FullConfig::merge_unsafe_prior`]
    /// ([`crate::estimator::shift_prior`]); the planner prices it at the collision cost;
    /// [`RiskPricing::Authors`] passes μ as estimated.
    pub pricing: RiskPricing,
    /// How a merge not yet looked at is priced under the posterior pricing
    /// ([`crate::planner::unseen`]); the authors' pricing leaves it free, as their Algorithm 1.
    pub unseen: UnseenPricing,
    /// The world's own share of unsafe merges (the paper's label) at this traffic density (an
    /// estimate, see the constant):
    /// [`MERGE_UNSAFE_SHARE_120`] at 120 vehicles.
    pub merge_unsafe_prior: f64,
    /// How a merge is labelled ([`MergeRule::labels`]): the merge watches, the oracle and the
    /// utility's safety term use it, and an estimator trained on a dataset labelled by another
    /// rule is refused.
    pub label: MergeRule,
}

pub use crate::sim::MERGE_UNSAFE_SHARE_120;

impl FullConfig {
    /// How a merge not yet looked at is priced: free under the authors' pricing, else
    /// [`FullConfig::unseen`].
    pub fn unseen_pricing(&self) -> UnseenPricing {
        match self.pricing {
            RiskPricing::Authors => UnseenPricing::Free,
            RiskPricing::Posterior => self.unseen,
        }
    }
}

impl Default for FullConfig {
    fn default() -> Self {
        Self {
            vehicles: crate::sim::WORLD_VEHICLES,
            ego_speed_mps: crate::sim::EGO_SPEED_MPS,
            traffic_speeds_mps: crate::sim::TRAFFIC_SPEEDS_MPS,
            max_seconds: 900.0,
            tmpud_gap_m: 5.0,
            pricing: RiskPricing::Posterior,
            unseen: UnseenPricing::LookAhead,
            merge_unsafe_prior: MERGE_UNSAFE_SHARE_120,
            label: MergeRule::PAPER,
        }
    }
}

/// How a method perceives a merge in the full simulation.
pub enum FullPerception<'a> {
    /// Renders the IM and runs an estimator on it.
    Vision {
        /// The estimator (an exported bundle).
        estimator: &'a dyn SafetyEstimator,
        /// The renderer, at the estimator's image size.
        renderer: &'a crate::render::Renderer,
        /// The estimator's P(unsafe) mapped to P(unsafe) on the world's own merges
        /// (`glad sim calibrate`); the posterior pricing uses it when present.
        calibration: Option<&'a WorldCalibration>,
    },
    /// The calibration run's probe: renders the IM of every merge due, records each estimator's
    /// raw P(unsafe) of it in [`super::FullTripResult::probes`] and takes the merge whatever they
    /// say, never replanning: every merge of the trip's first plan is driven and its outcome seen.
    Probe {
        /// The estimators probed, in the order of each probe record.
        estimators: &'a [&'a dyn SafetyEstimator],
        /// The renderer, at their image size.
        renderer: &'a crate::render::Renderer,
        /// For a method that weighs safety: before its first plan each trip prices every merge of
        /// the map at a risk drawn uniformly from 0 to this many percent (a stream of the trip's
        /// seed apart from the traffic's), so the plan — and the merges probed — vary from trip to
        /// trip over the map's merges rather than repeating the shortest route's few. 0: the
        /// shortest plan every trip.
        route_spread_percent: f64,
    },
    /// TMPUD's non-visual rule: a vehicle within [`FullConfig::tmpud_gap_m`] in the target lane
    /// flags the merge. Under the posterior pricing a verdict is priced at the share of the
    /// world's merges with that verdict that were unsafe (`calibration`); under the authors' the
    /// rule is used raw (μ = 0 flagged, 1 clear).
    TargetLaneGap {
        /// The rule on the world's merges (`glad sim calibrate`).
        calibration: Option<&'a RuleCalibration>,
    },
    /// Never estimates (TPAD).
    None,
    /// Perfect perception: a copy of the world runs the merge 10 s ahead and μ is 0 when the
    /// paper's label calls it unsafe (a contact, or a body gap under 1 m), else 1 — an upper bound.
    Oracle,
}

/// One head's means of seeing a merge: its estimator, the renderer at its image size and its
/// world calibration (where it has one).
#[derive(Clone, Copy)]
pub struct VisionHead<'a> {
    /// The estimator (an exported bundle).
    pub estimator: &'a dyn SafetyEstimator,
    /// The renderer, at the estimator's image size.
    pub renderer: &'a crate::render::Renderer,
    /// Its world calibration.
    pub calibration: Option<&'a WorldCalibration>,
}

/// What a full simulation perceives merges with: the exported heads, or the oracle.
#[derive(Clone, Copy)]
pub enum Estimators<'a> {
    /// The world run ahead (GLAD and MINI see the truth; SE-SVM has no oracle of its own).
    Oracle,
    /// The SE-ANN and SE-SVM heads found, each where there is one.
    Heads {
        /// SE-ANN, for the methods perceiving with it.
        se_ann: Option<VisionHead<'a>>,
        /// SE-SVM, for the methods perceiving with it.
        se_svm: Option<VisionHead<'a>>,
    },
}

impl<'a> Estimators<'a> {
    /// TMPUD's rule on the world's merges, from the world calibration of a head (SE-ANN's first;
    /// both heads' calibrations see the same merges when `glad sim calibrate` fitted them
    /// together).
    pub fn rule_calibration(&self) -> Option<&'a RuleCalibration> {
        match self {
            Estimators::Oracle => None,
            Estimators::Heads { se_ann, se_svm } => [se_ann, se_svm]
                .into_iter()
                .flatten()
                .find_map(|h| h.calibration.map(|c| &c.target_lane_gap)),
        }
    }
}

/// Why a method cannot run with the estimators given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unavailable {
    /// It perceives with SE-SVM, which the oracle does not stand in for.
    NotWithTheOracle,
    /// It perceives with a head that was not found.
    NoBundle,
    /// Its rule (TMPUD's) has no world calibration to be priced by under the posterior pricing:
    /// none of the bundles has one, or the oracle stands in for them.
    NoRuleCalibration,
}

impl<'a> Estimators<'a> {
    /// How `method` perceives merges with these estimators, priced by `pricing`.
    pub fn perception_of(
        &self,
        method: crate::planner::Method,
        pricing: RiskPricing,
    ) -> Result<FullPerception<'a>, Unavailable> {
        use crate::planner::Perception;
        let vision = |head: Option<VisionHead<'a>>| {
            head.map(|h| FullPerception::Vision {
                estimator: h.estimator,
                renderer: h.renderer,
                calibration: h.calibration,
            })
            .ok_or(Unavailable::NoBundle)
        };
        match (method.perception(), self) {
            (Some(Perception::SeAnn), Estimators::Oracle) => Ok(FullPerception::Oracle),
            (Some(Perception::SeAnn), Estimators::Heads { se_ann, .. }) => vision(*se_ann),
            (Some(Perception::SeSvm), Estimators::Oracle) => Err(Unavailable::NotWithTheOracle),
            (Some(Perception::SeSvm), Estimators::Heads { se_svm, .. }) => vision(*se_svm),
            (Some(Perception::TargetLaneGap), _) => match (self.rule_calibration(), pricing) {
                (None, RiskPricing::Posterior) => Err(Unavailable::NoRuleCalibration),
                (calibration, _) => Ok(FullPerception::TargetLaneGap { calibration }),
            },
            (None, _) => Ok(FullPerception::None),
        }
    }
}

/// Why a full trip could not run.
#[derive(Debug, thiserror::Error)]
pub enum FullSimError {
    /// The behavior layer failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// The motion layer could not lay out a plan.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// Rendering the IM failed.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
}
