//! One trip of the abstract simulation: the ego drives its service plan on the lane graph, meeting
//! jammed merges; the utility weights and the outcome of a trip.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::map::LaneIdx;
use crate::planner::safety::{MergePerception, RiskPricing};
use crate::planner::{
    Behavior, ChosenPlan, Method, Planner, ResolvedRequest, SafetyTable, SolveError,
};
use crate::trial::instance_seed;

/// Weights of the evaluation utility.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UtilityWeights {
    /// Per metre driven.
    pub distance: f64,
    /// Per violated preference.
    pub violation: f64,
    /// For a collision.
    pub collision: f64,
}

impl Default for UtilityWeights {
    fn default() -> Self {
        Self {
            distance: 1.0,
            violation: crate::planner::vocab::PREFERENCE_PENALTY,
            collision: crate::planner::vocab::COLLISION_COST,
        }
    }
}

/// The outcome of one trip of one method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TripResult {
    /// Metres driven.
    pub distance: f64,
    /// Preferences violated by the executed order.
    pub violations: u32,
    /// Whether a jammed merge was taken.
    pub collision: bool,
    /// Merges taken.
    pub merges: u32,
    /// Times the plan changed after an estimate.
    pub replans: u32,
    /// Whether the trip hit [`MAX_REPLANS_PER_TRIP`] and drove the rest of its plan without
    /// further estimates.
    pub replan_capped: bool,
}

/// Replans a trip may make before it stops estimating and drives its plan as it stands. Without a
/// bound a method that re-estimates every merge it meets (and, under the authors' pricing, assumes
/// unseen merges safe) can wander
/// for ever when every route to the goal merges and each estimate calls the merge risky.
pub const MAX_REPLANS_PER_TRIP: u32 = 1000;

impl TripResult {
    /// The utility under `w`.
    pub fn utility(&self, w: &UtilityWeights) -> f64 {
        -w.distance * self.distance
            - w.violation * self.violations as f64
            - if self.collision { w.collision } else { 0.0 }
    }
}

fn jammed(seed: u64, from: LaneIdx, to: LaneIdx, visit: u32, lambda: f64) -> bool {
    let h = instance_seed(
        seed ^ ((from.index() as u64) << 32 | to.index() as u64),
        visit as u64 + 1,
    );
    ((h >> 11) as f64 / (1u64 << 53) as f64) < lambda
}

/// Keeps the perception's stream apart from the jams'.
const PERCEPTION_STREAM: u64 = 0x7065_7263_6569_7665;

/// The random stream the perception of one merge visit draws its verdict and μ from: keyed by the
/// trip, the merge and the visit, like the jam, and not by the method — methods that perceive
/// alike (GLAD and MINI share SE-ANN) get the same verdict at the same merge visit, so a paired
/// difference between them measures their planning, not their draws (common random numbers).
fn perception_rng(seed: u64, from: LaneIdx, to: LaneIdx, visit: u32) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(instance_seed(
        seed ^ PERCEPTION_STREAM ^ ((from.index() as u64) << 32 | to.index() as u64),
        visit as u64 + 1,
    ))
}

/// What the trips of one method at one jam rate share: the planner and request, the method, the
/// plan it starts from and what it knows of the merges then, how it perceives a merge and how
/// its estimates are priced, and the jam rate λ.
#[derive(Clone, Copy)]
pub struct TripSetup<'a> {
    /// The planner.
    pub planner: &'a Planner<'a>,
    /// The service request.
    pub req: &'a ResolvedRequest,
    /// The method driving.
    pub method: Method,
    /// The plan it starts from (made with `prior`).
    pub initial: &'a ChosenPlan,
    /// What it knows of the merges before estimating any.
    pub prior: &'a SafetyTable,
    /// How it perceives a merge (`None`: it does not).
    pub perception: Option<&'a dyn MergePerception>,
    /// How a verdict becomes the planner's μ.
    pub pricing: RiskPricing,
    /// The jam rate λ.
    pub lambda: f64,
}

/// Runs one trip of `setup`'s method from its initial plan (made with its `prior`, what it knows
/// of the merges before estimating any), seeded by `seed`, as the authors' `main_abstract.py`
/// does: the ego drives its plan behavior by behavior; at each merge a method that weighs safety
/// perceives it, remembers μ for that merge for the rest of the trip (a later visit re-estimates
/// and overwrites it) and replans the rest of the service (order and POIs of the remaining tasks)
/// with everything it remembers — μ as its `pricing` turns the verdict into the planner's input
/// (the posterior P(safe | verdict) at the jam rate λ by default). If the new plan still starts
/// with the merge, the ego takes it, and a jammed merge taken is a collision; the ego then drives
/// on to the destination (the distance counts), as in the authors' simulator.
pub fn run_trip(setup: &TripSetup<'_>, seed: u64) -> Result<TripResult, SolveError> {
    let TripSetup {
        planner,
        req,
        method,
        initial,
        prior,
        perception,
        pricing,
        lambda,
    } = *setup;
    let mut r = TripResult {
        distance: 0.0,
        violations: 0,
        collision: false,
        merges: 0,
        replans: 0,
        replan_capped: false,
    };
    let mut visits: std::collections::HashMap<(LaneIdx, LaneIdx), u32> =
        std::collections::HashMap::new();
    let mut memory = prior.clone();
    let lengths = |l: LaneIdx| planner.map().graph.lanes[l].length as f64;
    // Tasks done so far, in order; the plan being driven covers the rest.
    let mut done: Vec<usize> = Vec::new();
    let mut plan = initial.clone();
    let (mut leg, mut k) = (0, 0);
    while leg < plan.legs.len() {
        let Some(&step) = plan.legs[leg].get(k) else {
            // Arrived at this leg's waypoint: its task is done (the last leg ends at the destination).
            if let Some(&task) = plan.service.order.get(done.len()) {
                done.push(task);
            }
            leg += 1;
            k = 0;
            continue;
        };
        if step.behavior.is_merge() {
            let visit = visits.entry((step.from, step.to)).or_insert(0);
            *visit += 1;
            let jam = jammed(seed, step.from, step.to, *visit, lambda);
            if r.replans >= MAX_REPLANS_PER_TRIP {
                r.replan_capped = true;
            }
            if let (true, false, Some(p)) = (method.uses_safety(), r.replan_capped, perception) {
                let mut rng = perception_rng(seed, step.from, step.to, *visit);
                let (verdict, mu) = p.perceive(jam, &mut rng);
                memory.insert(
                    (step.from, step.to),
                    pricing.planner_mu(p, verdict, mu, lambda),
                );
                let replanned = planner.replan_service(
                    req,
                    method,
                    step.from,
                    &done,
                    &memory,
                    &crate::planner::UnseenPrices::free(),
                )?;
                let keeps_merge = replanned.legs[0].first() == Some(&step);
                plan = replanned;
                (leg, k) = (0, 0);
                if !keeps_merge {
                    r.replans += 1;
                    continue;
                }
            }
            r.merges += 1;
            r.collision |= jam;
        } else if !matches!(step.behavior, Behavior::Park | Behavior::Stop) {
            r.distance += lengths(step.to);
        }
        k += 1;
    }
    r.violations = req.violations(&done).0;
    Ok(r)
}
