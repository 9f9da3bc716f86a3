//! Running the abstract simulation over methods, λ values and trips, on all cores.

use super::perception::Perceptions;
use super::summary::{summarise, MethodResult};
use super::trip::{run_trip, TripResult, TripSetup, UtilityWeights};
use crate::planner::safety::unseen_merges;
use crate::planner::{Method, Planner, ResolvedRequest, SafetyTable, SolveError};
use crate::trial::instance_seed;

/// What every trip of an abstract-simulation run shares: the planner, the service request, the
/// methods' perceptions and the utility's weights (the trips differ in method, λ and seed only).
#[derive(Clone, Copy)]
pub struct AbstractRun<'a> {
    /// The planner.
    pub planner: &'a Planner<'a>,
    /// The service request.
    pub req: &'a ResolvedRequest,
    /// What each method perceives with, and how its estimates are priced.
    pub perceptions: &'a Perceptions,
    /// The weights of the utility the trips are scored by.
    pub weights: &'a UtilityWeights,
}

/// Runs `trials` trips of `run` for every method at every λ of `lambdas` on `threads` threads.
/// Trip `t` uses seed `instance_seed(seed, t)` for every method, so all methods meet the same
/// jams. Under the posterior pricing a perceiving method plans with every merge it has not
/// estimated at the jam rate λ ([`unseen_merges`]); under the authors' at μ = 1.
pub fn run_abstract(
    run: &AbstractRun<'_>,
    lambdas: &[f64],
    trials: usize,
    seed: u64,
    threads: usize,
) -> Result<Vec<MethodResult>, SolveError> {
    let AbstractRun {
        planner,
        req,
        perceptions,
        weights,
    } = *run;
    let mut out = Vec::new();
    for &lambda in lambdas {
        let mut glad_utilities: Option<Vec<f64>> = None;
        // What a perceiving method knows before its first estimate: every merge at λ under the
        // posterior pricing, nothing (μ = 1) under the authors'.
        let unseen = unseen_merges(&planner.map().graph, perceptions.pricing, lambda);
        for method in Method::ALL {
            let prior = if method.uses_safety() {
                unseen.clone()
            } else {
                SafetyTable::new()
            };
            let initial = planner.plan(req, method, &prior)?;
            let setup = TripSetup {
                planner,
                req,
                method,
                initial: &initial,
                prior: &prior,
                perception: perceptions.of(method),
                pricing: perceptions.pricing,
                lambda,
            };
            let results: Vec<TripResult> = crate::parallel::map_indexed(trials, threads, |t| {
                run_trip(&setup, instance_seed(seed, t as u64))
            })?;
            let mut summary = summarise(method, lambda, &results, weights);
            let utilities: Vec<f64> = results.iter().map(|r| r.utility(weights)).collect();
            match &glad_utilities {
                None if method == Method::Glad => glad_utilities = Some(utilities),
                Some(glad) => {
                    summary.glad_minus_this =
                        Some(crate::sim::paired::paired_difference(glad, &utilities))
                }
                None => {}
            }
            out.push(summary);
        }
    }
    Ok(out)
}
