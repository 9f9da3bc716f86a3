//! Running the abstract simulation over methods, λ values and trials, on all cores.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use super::abstract_sim::{run_trial, summarise, MethodResult, TrialResult, UtilityWeights};
use crate::planner::safety::{ConfusionModel, MergePerception};
use crate::planner::{Method, Planner, ResolvedRequest, SafetyTable, SolveError};
use crate::trial::instance_seed;

/// The perception each method uses.
pub struct Perceptions {
    /// GLAD's (SE-ANN).
    pub ann: ConfusionModel,
    /// GLAD-SVM's.
    pub svm: ConfusionModel,
    /// TMPUD's non-visual model; MINI uses SE-ANN.
    pub tmpud: ConfusionModel,
}

impl Perceptions {
    fn of(&self, m: Method) -> Option<&dyn MergePerception> {
        match m {
            Method::Glad | Method::Mini => Some(&self.ann),
            Method::GladSvm => Some(&self.svm),
            Method::Tmpud => Some(&self.tmpud),
            Method::Tpad => None,
        }
    }
}

/// Runs `trials` trials of every method at every λ. Trial `t` uses seed `instance_seed(seed, t)`
/// for every method, so all methods meet the same jams.
pub fn run_abstract(
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    perceptions: &Perceptions,
    lambdas: &[f64],
    trials: usize,
    seed: u64,
    threads: usize,
    weights: &UtilityWeights,
) -> Result<Vec<MethodResult>, SolveError> {
    let mut out = Vec::new();
    for &lambda in lambdas {
        for method in Method::ALL {
            let initial = planner.plan(req, method, &SafetyTable::new())?;
            let results: Mutex<Vec<Option<TrialResult>>> = Mutex::new(vec![None; trials]);
            let next = AtomicUsize::new(0);
            let failure: Mutex<Option<SolveError>> = Mutex::new(None);
            std::thread::scope(|s| {
                for _ in 0..threads.max(1) {
                    s.spawn(|| loop {
                        let t = next.fetch_add(1, Ordering::Relaxed);
                        if t >= trials {
                            return;
                        }
                        match run_trial(
                            planner,
                            req,
                            method,
                            &initial,
                            perceptions.of(method),
                            lambda,
                            instance_seed(seed, t as u64),
                        ) {
                            Ok(r) => results.lock().expect("lock")[t] = Some(r),
                            Err(e) => {
                                *failure.lock().expect("lock") = Some(e);
                                return;
                            }
                        }
                    });
                }
            });
            if let Some(e) = failure.into_inner().expect("lock") {
                return Err(e);
            }
            let results: Vec<TrialResult> = results
                .into_inner()
                .expect("lock")
                .into_iter()
                .map(|r| r.expect("ran"))
                .collect();
            out.push(summarise(method, lambda, &results, weights));
        }
    }
    Ok(out)
}
