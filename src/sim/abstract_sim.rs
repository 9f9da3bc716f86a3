//! The abstract simulation of the paper (Fig. 4): the ego executes its service plan behavior by
//! behavior on the lane graph; every merge is jammed with probability λ; before a merge the
//! method's perception gives a verdict and μ, which is remembered for that merge, and the rest of
//! the service is replanned with all remembered risks; if the new plan still takes the merge and it
//! is jammed, the ego collides.
//!
//! Utility = −distance (m) − 300 · violated preferences − 15000 · [collision]. Every method sees the
//! same jams in the same trial: whether a merge is jammed is a hash of (trial seed, merge, visit).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::map::LaneIdx;
use crate::planner::safety::MergePerception;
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
            violation: 300.0,
            collision: 15_000.0,
        }
    }
}

/// The outcome of one trial of one method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialResult {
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
    /// Whether the trial hit [`MAX_REPLANS_PER_TRIAL`] and drove the rest of its plan without
    /// further estimates.
    pub replan_capped: bool,
}

/// Replans a trial may make before it stops estimating and drives its plan as it stands. Without a
/// bound a method that re-estimates every merge it meets (and assumes unseen merges safe) can wander
/// for ever when every route to the goal merges and each estimate calls the merge risky.
pub const MAX_REPLANS_PER_TRIAL: u32 = 1000;

impl TrialResult {
    /// The utility under `w`.
    pub fn utility(&self, w: &UtilityWeights) -> f64 {
        -w.distance * self.distance
            - w.violation * self.violations as f64
            - if self.collision { w.collision } else { 0.0 }
    }
}

fn jammed(seed: u64, from: LaneIdx, to: LaneIdx, visit: u32, lambda: f64) -> bool {
    let h = instance_seed(seed ^ ((from as u64) << 32 | to as u64), visit as u64 + 1);
    ((h >> 11) as f64 / (1u64 << 53) as f64) < lambda
}

/// Runs one trial of `method` from its initial plan, as the authors' `main_abstract.py` does: the
/// ego drives its plan behavior by behavior; at each merge a method that weighs safety perceives
/// it, remembers μ for that merge for the rest of the trip (a later visit re-estimates and
/// overwrites it) and replans the rest of the service (order and POIs of the remaining tasks)
/// with everything it remembers. If the new plan still starts with the merge, the ego takes it,
/// and a jammed merge taken is a collision; the ego then drives on to the destination (the
/// distance counts), as in the authors' simulator.
pub fn run_trial(
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    method: Method,
    initial: &ChosenPlan,
    perception: Option<&dyn MergePerception>,
    lambda: f64,
    seed: u64,
) -> Result<TrialResult, SolveError> {
    let mut rng = ChaCha8Rng::seed_from_u64(instance_seed(seed, method as u64 + 101));
    let mut r = TrialResult {
        distance: 0.0,
        violations: 0,
        collision: false,
        merges: 0,
        replans: 0,
        replan_capped: false,
    };
    let mut visits: std::collections::HashMap<(LaneIdx, LaneIdx), u32> =
        std::collections::HashMap::new();
    let mut memory = SafetyTable::new();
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
            if r.replans >= MAX_REPLANS_PER_TRIAL {
                r.replan_capped = true;
            }
            if let (true, false, Some(p)) = (method.uses_safety(), r.replan_capped, perception) {
                let (_, mu) = p.perceive(jam, &mut rng);
                memory.insert((step.from, step.to), mu);
                let replanned = planner.replan_service(req, method, step.from, &done, &memory)?;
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

/// Mean and standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

fn mean_std(v: &[f64]) -> MeanStd {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    MeanStd {
        mean,
        std: var.sqrt(),
    }
}

/// Results of one method at one λ.
#[derive(Debug, Clone, Serialize)]
pub struct MethodResult {
    /// Method name.
    pub method: String,
    /// Jam probability.
    pub lambda: f64,
    /// Mean utility.
    pub utility_mean: f64,
    /// Its standard deviation.
    pub utility_std: f64,
    /// Cost term (−distance).
    pub cost: MeanStd,
    /// Preference term (−300 · violations).
    pub preference: MeanStd,
    /// Safety term (−15000 · collision).
    pub safety: MeanStd,
    /// Share of trials with a collision.
    pub collision_rate: f64,
    /// Mean merges taken.
    pub merges_mean: f64,
    /// Mean replans.
    pub replans_mean: f64,
    /// Share of trials that hit [`MAX_REPLANS_PER_TRIAL`].
    pub replan_capped_rate: f64,
}

/// Summarises trial results.
pub fn summarise(
    method: Method,
    lambda: f64,
    results: &[TrialResult],
    w: &UtilityWeights,
) -> MethodResult {
    let u: Vec<f64> = results.iter().map(|r| r.utility(w)).collect();
    let us = mean_std(&u);
    let n = results.len().max(1) as f64;
    MethodResult {
        method: method.label().to_owned(),
        lambda,
        utility_mean: us.mean,
        utility_std: us.std,
        cost: mean_std(
            &results
                .iter()
                .map(|r| -w.distance * r.distance)
                .collect::<Vec<_>>(),
        ),
        preference: mean_std(
            &results
                .iter()
                .map(|r| -w.violation * r.violations as f64)
                .collect::<Vec<_>>(),
        ),
        safety: mean_std(
            &results
                .iter()
                .map(|r| if r.collision { -w.collision } else { 0.0 })
                .collect::<Vec<_>>(),
        ),
        collision_rate: results.iter().filter(|r| r.collision).count() as f64 / n,
        merges_mean: results.iter().map(|r| r.merges as f64).sum::<f64>() / n,
        replans_mean: results.iter().map(|r| r.replans as f64).sum::<f64>() / n,
        replan_capped_rate: results.iter().filter(|r| r.replan_capped).count() as f64 / n,
    }
}

/// The authors' abstract-simulation utilities (without their plotting offset) and collision rates
/// at λ = 0.05 and 0.08 (DESIGN.md §2); `None` where the paper gives none.
pub fn authors_result(method: Method, lambda: f64) -> (f64, Option<f64>) {
    let heavy = lambda > 0.065;
    match (method, heavy) {
        (Method::Glad, false) => (-3125.0, Some(0.058)),
        (Method::Glad, true) => (-3618.0, Some(0.090)),
        (Method::GladSvm, false) => (-3362.0, None),
        (Method::GladSvm, true) => (-4180.0, None),
        (Method::Tmpud, false) => (-3780.0, None),
        (Method::Tmpud, true) => (-4858.0, None),
        (Method::Tpad, false) => (-3847.0, None),
        (Method::Tpad, true) => (-5519.0, None),
        (Method::Mini, false) => (-4367.0, None),
        (Method::Mini, true) => (-5197.0, None),
    }
}

/// TMPUD's non-visual perception as a confusion matrix, measured on merge trials of the map: a merge
/// is called unsafe when, at the last kept frame, a vehicle in the target lane is within
/// `gap_m` metres (body to body) ahead or behind.
pub fn tmpud_confusion(
    map: &crate::map::Map,
    trials: usize,
    seed: u64,
    gap_m: f32,
) -> Result<crate::planner::safety::ConfusionModel, crate::trial::TrialError> {
    let cfg = crate::trial::TrialConfig::default();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let out = crate::trial::batch::run_trials(map, &cfg, seed, trials, threads, &|_| {})?;
    let (mut tp, mut tn, mut fp, mut fn_) = (0, 0, 0, 0);
    for o in &out {
        let a = o.affordance.last().expect("four frames").0;
        let called_unsafe = a[6] < gap_m || a[8] < gap_m;
        match (o.label, called_unsafe) {
            (true, true) => tp += 1,
            (true, false) => fn_ += 1,
            (false, true) => fp += 1,
            (false, false) => tn += 1,
        }
    }
    Ok(crate::planner::safety::ConfusionModel {
        name: format!("TMPUD target-lane gap < {gap_m} m ({trials} trials)"),
        risk_draw: Default::default(),
        histograms: None,
        binned: None,
        tp,
        tn,
        fp,
        fn_,
    })
}
