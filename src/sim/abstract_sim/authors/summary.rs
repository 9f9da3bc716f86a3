//! The statistics of a run, as their scripts compute them, beside the paper's points.

use serde::Serialize;

use super::run::AuthorsRun;
use super::setup::is_approximation;
use super::trial::AuthorsTrial;
use crate::paper;
use crate::planner::Method;

/// Sums over one batch, to compare with one of their `*_our_batch_k.npy` files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BatchTotals {
    /// Σ cost.
    pub cost: u64,
    /// Σ preference penalty.
    pub pref: u64,
    /// Trials with a collision.
    pub collided: u32,
    /// Σ jams met.
    pub jams: u32,
    /// Σ jammed merges taken.
    pub collisions: u32,
}

impl BatchTotals {
    /// The totals of `trials`.
    pub fn of(trials: &[AuthorsTrial]) -> Self {
        Self {
            cost: trials.iter().map(|t| u64::from(t.cost)).sum(),
            pref: trials.iter().map(|t| u64::from(t.pref)).sum(),
            collided: trials.iter().filter(|t| t.collided).count() as u32,
            jams: trials.iter().map(|t| t.jams).sum(),
            collisions: trials.iter().map(|t| t.collisions).sum(),
        }
    }
}

/// One method at one λ, summed up as the authors do, beside their published point.
#[derive(Debug, Clone, Serialize)]
pub struct AuthorsSummary {
    /// The method (written by its label).
    pub method: Method,
    /// Whether the method is an approximation here (authors' code unpublished).
    pub approximation: bool,
    /// Jam probability.
    pub lambda: f64,
    /// Trials.
    pub trials: usize,
    /// Mean utility.
    pub utility_mean: f64,
    /// Their error bar: std of the per-index batch means / 2.
    pub utility_err_fig: f64,
    /// Standard error of the mean utility (sample std / √n).
    pub utility_se: f64,
    /// Standard deviation of the trial utilities.
    pub utility_std: f64,
    /// Mean cost (≈ m).
    pub cost: f64,
    /// Mean preference penalty.
    pub pref: f64,
    /// Share of trials with a collision.
    pub collision_rate: f64,
    /// Mean jams met.
    pub jams_mean: f64,
    /// Mean jams avoided (met − taken).
    pub avoided_mean: f64,
    /// Trials stopped as stalled.
    pub stalled: usize,
    /// Batch 1's totals.
    pub first_batch: BatchTotals,
    /// The authors' point beside it; `None` for a method the paper does not know.
    #[serde(flatten)]
    pub paper: Option<PaperPoint>,
}

/// The authors' published point of one method at one λ, as their folders give it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PaperPoint {
    /// The authors' published utility ([`paper::fig5_abstract`]).
    pub paper_utility: f64,
    /// Their error bar, recomputed from their folders.
    pub paper_err_fig: f64,
    /// Their mean cost.
    pub paper_cost: f64,
    /// Their mean preference penalty.
    pub paper_pref: f64,
    /// Their collision rate.
    pub paper_collision_rate: f64,
    /// Their trials for this point.
    pub paper_trials: usize,
}

/// Sums up a run of `epochs` trials a batch.
pub fn summarise_authors(run: &AuthorsRun, epochs: usize) -> AuthorsSummary {
    let t = &run.trials;
    let n = t.len().max(1) as f64;
    let u: Vec<f64> = t.iter().map(|x| x.utility()).collect();
    let (mean, var) = crate::sim::stats::mean_var(&u);
    let sample_var = if t.len() > 1 {
        var * n / (n - 1.0)
    } else {
        0.0
    };
    let epochs = epochs.max(1);
    let batches = (t.len() / epochs).max(1);
    let idx_means: Vec<f64> = (0..epochs.min(t.len()))
        .map(|e| (0..batches).map(|b| u[b * epochs + e]).sum::<f64>() / batches as f64)
        .collect();
    let (_, iv) = crate::sim::stats::mean_var(&idx_means);
    let published = paper::fig5_abstract(run.method, run.lambda);
    let recomputed = paper::authors_abstract_point(run.method, run.lambda);
    let paper = published.zip(recomputed).map(|(fig, point)| PaperPoint {
        paper_utility: fig.utility,
        paper_err_fig: point.error_bar,
        paper_cost: point.cost,
        paper_pref: point.pref,
        paper_collision_rate: point.collision_rate,
        paper_trials: point.trials,
    });
    let mean_of = |f: &dyn Fn(&AuthorsTrial) -> f64| t.iter().map(f).sum::<f64>() / n;
    AuthorsSummary {
        method: run.method,
        approximation: is_approximation(run.method),
        lambda: run.lambda,
        trials: t.len(),
        utility_mean: mean,
        utility_err_fig: iv.sqrt() / 2.0,
        utility_se: (sample_var / n).sqrt(),
        utility_std: var.sqrt(),
        cost: mean_of(&|x| f64::from(x.cost)),
        pref: mean_of(&|x| f64::from(x.pref)),
        collision_rate: mean_of(&|x| f64::from(u8::from(x.collided))),
        jams_mean: mean_of(&|x| f64::from(x.jams)),
        avoided_mean: mean_of(&|x| f64::from(x.jams - x.collisions)),
        stalled: t.iter().filter(|x| x.stalled).count(),
        first_batch: BatchTotals::of(&t[..epochs.min(t.len())]),
        paper,
    }
}
