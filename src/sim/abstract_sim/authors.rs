//! The authors' protocol of the abstract simulation (`glad sim abstract authors`): their
//! `main_abstract.py` loop on their 156-lane graph with the planner of
//! [`crate::planner::authors`], numpy's random stream ([`NpRandom`], seed 42 per method and λ),
//! their exact risk histograms, 20 batches × 100 trials per point, and their statistics.
//!
//! A trial (their `main_abstract.py:98-251`): the car starts on the start lane with no risk
//! remembered and the cost-optimal plan. On a lane it is planned to merge from, it draws a jam
//! (probability λ), a verdict (TP/FN when jammed, TN/FP otherwise) and a risk bin, remembers
//! `int(100 p)` for that lane, and replans the rest of the service from there. If the new plan
//! still merges from this lane the car merges, and a jam is a collision; otherwise it follows the
//! new plan. Arriving on a lane of the current milestone list records a visit (the start and home
//! excepted; a milestone passed through on the way counts). Evaluation: cost = Σ cost of the lanes
//! entered (the start excluded, both lanes of every merge included, no turn cost); preference
//! penalty of the visited order; utility = −cost − pref − 15000 · \[collision\].
//!
//! GLAD and GLAD-SVM are their code. **TPAD, TMPUD and MINI are approximations** (their code is
//! unpublished): TPAD weighs risk 0 (it still perceives, so the random stream stays as theirs);
//! TMPUD plans without the preference term (penalty 0 in planning, 300 in evaluation; their results
//! folder for TMPUD is `nopref_ANN_*` and their plot labels "NoPref" as TMPUD); MINI chooses legs by
//! `utils.min_cost_risk_2lanes_nocost` as written (mixed units). All three perceive with SE-ANN.
//!
//! Where their code would stop with an error (a replan finds no plan), the car keeps its current
//! plan; a trial that has not reached home after [`MAX_LANE_MOVES`] lanes stops and is counted as
//! stalled. Neither happens with the fixed request.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::np_random::NpRandom;
use crate::metrics::Confusion;
use crate::paper::{self, CellRiskBins, RiskBins};
use crate::planner::authors::{
    get_taskplan, visited_penalty, AuthorsGraph, AuthorsRequest, LaneNo, LegCache, LegOrder,
    LegOrderError, Library, Selector, Weights,
};
use crate::planner::Method;
use crate::trial::instance_seed;

/// Lanes a trial may enter before it is stopped as stalled (a trip of the fixed request enters
/// about 25). Their code has no such bound: with some random requests a method can replan round a
/// loop of its library for ever. A stalled trial keeps the cost it has driven so far.
pub const MAX_LANE_MOVES: u32 = 1_000;

/// Collision price of the evaluation utility.
pub const COLLISION_PRICE: f64 = crate::planner::vocab::COLLISION_COST;

/// A perception as their simulator draws it: confusion shares and per-cell risk bins.
#[derive(Debug, Clone, Serialize)]
pub struct AuthorsPerception {
    /// Name.
    pub name: String,
    /// TP, TN, FP, FN as shares of the test set (`count / 3460.`).
    pub shares: [f64; 4],
    /// Per cell (TP, TN, FP, FN), the risk percent `int(100 · clamp(edge))` and the share of
    /// each bin.
    pub cells: [[(u32, f64); 5]; 4],
}

impl AuthorsPerception {
    /// From confusion counts and exact bins: TP/FP risks are raised to at least 0.7, TN/FN risks
    /// lowered to at most 0.3 (their `transform_risk`), then truncated to percent.
    pub fn new(name: &str, c: &Confusion, bins: &CellRiskBins) -> Self {
        let cell = |b: &RiskBins, positive: bool| {
            let mut out = [(0u32, 0.0f64); 5];
            for (o, (&e, &share)) in out.iter_mut().zip(b.edges.iter().zip(&b.shares)) {
                let p = if positive {
                    if e <= 0.7 {
                        0.7
                    } else {
                        e
                    }
                } else if e >= 0.3 {
                    0.3
                } else {
                    e
                };
                *o = ((p * 100.0) as u32, share);
            }
            out
        };
        let n = paper::AUTHORS_TEST_INSTANCES;
        Self {
            name: name.to_owned(),
            shares: [
                c.tp as f64 / n,
                c.tn as f64 / n,
                c.fp as f64 / n,
                c.fn_ as f64 / n,
            ],
            cells: [
                cell(&bins.tp, true),
                cell(&bins.tn, false),
                cell(&bins.fp, true),
                cell(&bins.fn_, false),
            ],
        }
    }

    /// SE-ANN (`ANN_100`).
    pub fn ann() -> Self {
        Self::new(
            "SE-ANN (authors' ANN_100)",
            &paper::SE_ANN_CONFUSION,
            &paper::SE_ANN_RISK_BINS_EXACT,
        )
    }

    /// SE-SVM (`SVM_100`).
    pub fn svm() -> Self {
        Self::new(
            "SE-SVM (authors' SVM_100)",
            &paper::SE_SVM_CONFUSION,
            &paper::SE_SVM_RISK_BINS_EXACT,
        )
    }

    /// One perception of a merge: the verdict draw, then the bin draw; the risk percent.
    fn perceive(&self, jam: bool, rng: &mut NpRandom) -> u32 {
        let [tp, tn, fp, fn_] = self.shares;
        // utils.abstract_simulator_TP_FN / _TN_FP, to the last bit.
        let (first, second, cells) = if jam {
            (tp, fn_, [0, 3])
        } else {
            (tn, fp, [1, 2])
        };
        let alpha = 1.0 / (first + second);
        let a = first * alpha;
        let cell = cells[rng.choice(&[a, 1.0 - a])];
        let probs: Vec<f64> = self.cells[cell].iter().map(|c| c.1).collect();
        self.cells[cell][rng.choice(&probs)].0
    }
}

/// How `m` plans and perceives in the authors' protocol (see the module doc).
pub fn method_setup(m: Method) -> (Weights, AuthorsPerception) {
    let glad = Weights {
        alpha: u64::from(paper::RISK_PER_PERCENT),
        penalty: 300,
        selector: Selector::CostRisk,
    };
    match m {
        Method::Glad => (glad, AuthorsPerception::ann()),
        Method::GladSvm => (glad, AuthorsPerception::svm()),
        Method::Tpad => (Weights { alpha: 0, ..glad }, AuthorsPerception::ann()),
        Method::Tmpud => (Weights { penalty: 0, ..glad }, AuthorsPerception::ann()),
        Method::Mini => (
            Weights {
                selector: Selector::NoCost,
                ..glad
            },
            AuthorsPerception::ann(),
        ),
    }
}

/// Whether `m` is an approximation in this protocol (its authors' code is unpublished).
pub fn is_approximation(m: Method) -> bool {
    match m {
        Method::Glad | Method::GladSvm => false,
        Method::Tpad | Method::Tmpud | Method::Mini => true,
    }
}

/// One trial's outcome (their saved row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct AuthorsTrial {
    /// Σ cost of the lanes entered (≈ m).
    pub cost: u32,
    /// Preference penalty of the visited order.
    pub pref: u32,
    /// Whether any jammed merge was taken.
    pub collided: bool,
    /// Jammed merges met (their `num_collision`).
    pub jams: u32,
    /// Jammed merges taken (their `has_collision`).
    pub collisions: u32,
    /// Merges perceived (replans).
    pub replans: u32,
    /// Whether the trial stopped at [`MAX_LANE_MOVES`].
    pub stalled: bool,
}

impl AuthorsTrial {
    /// −cost − pref − 15000 · \[collision\].
    pub fn utility(&self) -> f64 {
        -f64::from(self.cost)
            - f64::from(self.pref)
            - if self.collided { COLLISION_PRICE } else { 0.0 }
    }
}

/// Runs one trial of a method with `w` and `per` on `lib` (see the module doc); `None` when the
/// request has no initial plan.
pub fn run_authors_trial(
    g: &AuthorsGraph,
    lib: &Library,
    req: &AuthorsRequest,
    w: &Weights,
    per: &AuthorsPerception,
    lambda: f64,
    rng: &mut NpRandom,
) -> Option<AuthorsTrial> {
    let mut lane_risk = vec![0u32; g.lane_count() + 1];
    let mut visited: Vec<LaneNo> = Vec::new();
    let first = get_taskplan(lib, req, req.start, &visited, &lane_risk, w)?;
    let (mut site, mut flags, mut milestones) = (first.lanes, first.merge, first.milestones);
    let mut at = 0usize;
    let mut t = AuthorsTrial {
        cost: 0,
        pref: 0,
        collided: false,
        jams: 0,
        collisions: 0,
        replans: 0,
        stalled: false,
    };
    let mut moves = 0u32;
    let mut curr = site[0];
    let mut flag = flags[0];
    // take_action: drop the head of the site, enter the next lane, record a milestone visit.
    let advance = |site: &[LaneNo],
                   flags: &[bool],
                   at: &mut usize,
                   milestones: &[LaneNo],
                   visited: &mut Vec<LaneNo>,
                   t: &mut AuthorsTrial|
     -> (LaneNo, bool) {
        *at += 1;
        let l = site[*at];
        t.cost += g.cost(l);
        if milestones.contains(&l) && l != req.start && l != req.home {
            visited.push(l);
        }
        (l, flags[*at])
    };
    while curr != req.home {
        if moves >= MAX_LANE_MOVES {
            t.stalled = true;
            break;
        }
        if !flag {
            (curr, flag) = advance(&site, &flags, &mut at, &milestones, &mut visited, &mut t);
            moves += 1;
            continue;
        }
        let jam = rng.choice(&[lambda, 1.0 - lambda]) == 0;
        if jam {
            t.jams += 1;
        }
        lane_risk[curr as usize] = per.perceive(jam, rng);
        t.replans += 1;
        if let Some(p) = get_taskplan(lib, req, curr, &visited, &lane_risk, w) {
            (site, flags, milestones) = (p.lanes, p.merge, p.milestones);
            at = 0;
        }
        flag = flags[at];
        if flag {
            if jam {
                t.collisions += 1;
            }
            (curr, flag) = advance(&site, &flags, &mut at, &milestones, &mut visited, &mut t);
            moves += 1;
        }
    }
    t.collided = t.collisions > 0;
    t.pref = visited_penalty(req, &visited, req.penalty);
    Some(t)
}

/// Which requests the trials serve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Requests {
    /// Their figure's fixed request (school 17, gas 107 / 60, grocery 72 / 138).
    #[default]
    Fixed,
    /// Six distinct lanes of the 76 candidates per trial (not their figure): school, gas 1, gas 2,
    /// -, grocery 1, grocery 2 as their `get_request.py` option 1 assigns them, drawn by ChaCha8 from
    /// (seed, trial); a draw without any plan is drawn again.
    Random,
}

/// The random request of trial `trial` (see [`Requests::Random`]), and the library for it.
pub fn random_request(
    g: &AuthorsGraph,
    seed: u64,
    trial: u64,
    cache: &mut LegCache,
) -> (AuthorsRequest, Library) {
    let mut rng = ChaCha8Rng::seed_from_u64(instance_seed(seed, trial));
    let (w, _) = method_setup(Method::Glad);
    loop {
        let idx = rand::seq::index::sample(&mut rng, g.candidates.len(), 6).into_vec();
        let c = |k: usize| g.candidates[idx[k]];
        let req = AuthorsRequest {
            school: c(0),
            gas: [c(1), c(2)],
            grocery: [c(4), c(5)],
            ..g.request
        };
        let lib = Library::build_cached(g, &req, cache);
        let zero = vec![0u32; g.lane_count() + 1];
        if get_taskplan(&lib, &req, req.start, &[], &zero, &w).is_some() {
            return (req, lib);
        }
    }
}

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
    let paper = run.method.spec().paper.map(|pm| {
        let point = paper::authors_abstract_point(pm, run.lambda);
        PaperPoint {
            paper_utility: paper::fig5_abstract(pm, run.lambda).utility,
            paper_err_fig: point.error_bar,
            paper_cost: point.cost,
            paper_pref: point.pref,
            paper_collision_rate: point.collision_rate,
            paper_trials: point.trials,
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn risk_percents_of_the_exact_bins() {
        let ann = AuthorsPerception::ann();
        let pct = |c: usize| ann.cells[c].map(|x| x.0);
        assert_eq!(pct(0), [70, 70, 80, 90, 99]);
        assert_eq!(pct(1), [9, 19, 29, 30, 30]);
        assert_eq!(pct(2), [70, 70, 80, 90, 99]);
        assert_eq!(pct(3), [9, 19, 29, 30, 30]);
        let svm = AuthorsPerception::svm();
        let pct = |c: usize| svm.cells[c].map(|x| x.0);
        assert_eq!(pct(0), [70, 70, 79, 89, 98]);
        assert_eq!(pct(1), [10, 20, 30, 30, 30]);
        assert_eq!(pct(2), [70, 70, 78, 88, 97]);
        assert_eq!(pct(3), [11, 21, 30, 30, 30]);
    }

    #[test]
    fn random_requests_are_reproducible_by_seed() {
        let g = AuthorsGraph::builtin();
        let mut cache = LegCache::new();
        let (a, _) = random_request(&g, 42, 3, &mut cache);
        let (b, _) = random_request(&g, 42, 3, &mut cache);
        let (c, _) = random_request(&g, 42, 4, &mut cache);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let six = [a.school, a.gas[0], a.gas[1], a.grocery[0], a.grocery[1]];
        let distinct: std::collections::HashSet<_> = six.iter().collect();
        assert_eq!(distinct.len(), 5);
        assert!(six.iter().all(|l| g.candidates.contains(l)));
        assert_eq!((a.start, a.home, a.penalty), (37, 47, 300));
    }
}
