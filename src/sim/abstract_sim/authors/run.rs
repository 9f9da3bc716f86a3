//! Every method at every λ, batch by batch, on the worker pool.

use super::requests::{random_request, Requests};
use super::setup::method_setup;
use super::trial::{run_authors_trial, AuthorsTrial};
use crate::planner::authors::{
    AuthorsGraph, AuthorsRequest, LegCache, LegOrder, LegOrderError, Library,
};
use crate::planner::Method;
use crate::sim::abstract_sim::np_random::NpRandom;

/// What to run.
#[derive(Debug, Clone)]
pub struct AuthorsConfig {
    /// Jam probabilities.
    pub lambdas: Vec<f64>,
    /// Batches per point.
    pub batches: usize,
    /// Trials per batch.
    pub epochs: usize,
    /// numpy seed of every (method, λ) stream; also seeds random requests.
    pub seed: u32,
    /// Fixed or random requests.
    pub requests: Requests,
    /// A leg order for the fixed request's library (default: the enumerator's).
    pub leg_order: Option<LegOrder>,
    /// Worker threads (one (method, λ) stream each at a time).
    pub threads: usize,
}

/// An authors' protocol run that cannot start.
#[derive(Debug, thiserror::Error)]
pub enum AuthorsSimError {
    /// The leg order file does not fit the request's library.
    #[error(transparent)]
    LegOrder(#[from] LegOrderError),
    /// A leg order was given with random requests.
    #[error("a leg order file orders the fixed request's library; it cannot be used with random requests")]
    OrderWithRandom,
    /// The fixed request has no plan.
    #[error("the fixed request has no initial plan on this graph")]
    NoInitialPlan,
}

/// All trials of one method at one λ, batch by batch.
#[derive(Debug, Clone)]
pub struct AuthorsRun {
    /// The method.
    pub method: Method,
    /// Jam probability.
    pub lambda: f64,
    /// `batches × epochs` trials, batch-major.
    pub trials: Vec<AuthorsTrial>,
}

/// Runs every method at every λ (see the module doc).
pub fn run_authors(
    g: &AuthorsGraph,
    cfg: &AuthorsConfig,
) -> Result<Vec<AuthorsRun>, AuthorsSimError> {
    let n = cfg.batches * cfg.epochs;
    // One (request, library) per trial; the fixed request shares one.
    let libs: Vec<(AuthorsRequest, Library)> = match cfg.requests {
        Requests::Fixed => {
            let lib = match &cfg.leg_order {
                Some(o) => Library::with_order(g, &g.request, o)?,
                None => Library::build(g, &g.request),
            };
            vec![(g.request, lib)]
        }
        Requests::Random => {
            if cfg.leg_order.is_some() {
                return Err(AuthorsSimError::OrderWithRandom);
            }
            let mut cache = LegCache::new();
            (0..n as u64)
                .map(|t| random_request(g, u64::from(cfg.seed), t, &mut cache))
                .collect()
        }
    };
    let jobs: Vec<(f64, Method)> = cfg
        .lambdas
        .iter()
        .flat_map(|&l| Method::ALL.into_iter().map(move |m| (l, m)))
        .collect();
    crate::parallel::map_indexed(jobs.len(), cfg.threads.min(jobs.len()), |j| {
        let (lambda, method) = jobs[j];
        let (w, per) = method_setup(method);
        let mut rng = NpRandom::seed(cfg.seed);
        let trials = (0..n)
            .map(|t| {
                let (req, lib) = &libs[t.min(libs.len() - 1)];
                run_authors_trial(g, lib, req, &w, &per, lambda, &mut rng)
            })
            .collect::<Option<Vec<AuthorsTrial>>>()
            .ok_or(AuthorsSimError::NoInitialPlan)?;
        Ok(AuthorsRun {
            method,
            lambda,
            trials,
        })
    })
}
