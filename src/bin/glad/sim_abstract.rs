//! `glad sim abstract`: the abstract simulation — jammed merges with probability λ, perception from
//! confusion matrices (the authors' counts, or exported bundles'), every method on the same seeds.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glad::estimator::manifest::EstimatorManifest;
use glad::map::Map;
use glad::planner::authors::{AuthorsGraph, LegOrder};
use glad::planner::safety::{ConfusionModel, RiskDraw, RiskPricing};
use glad::planner::{LegSolver, Method, Planner, ServiceRequest};
use glad::sim::abstract_sim::authors::{run_authors, summarise_authors, AuthorsConfig, Requests};
use glad::sim::abstract_sim::{authors_result, tmpud_confusion, UtilityWeights};

/// Which protocol `glad sim abstract` follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Protocol {
    /// The project's: its own map, optimal legs, per-trial jams shared by all methods.
    #[default]
    Project,
    /// The authors' `main_abstract.py`: their 156-lane Town05 graph (`maps/Town05.authors.toml`),
    /// enumerated leg plans under their 9,999 cap, numpy's random stream, 20 × 100 trials a point.
    Authors,
}

/// Options of `glad sim abstract`.
#[derive(clap::Args)]
pub struct AbstractArgs {
    /// The protocol: the project's own, or the authors' (`--protocol authors`; then `--map`,
    /// `--trials`, `--tmpud-trials`, `--risk-draw`, `--solver`, `--pricing`, `--risk-per-percent` and
    /// `--estimator` do not apply).
    #[arg(long, value_enum, default_value = "project")]
    protocol: Protocol,
    /// OpenDRIVE file with POIs (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Trials per method and λ [default: 6400].
    #[arg(long)]
    trials: Option<usize>,
    /// Jam probabilities.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.08")]
    lambda: Vec<f64>,
    /// Seed.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Merge trials run to measure TMPUD's non-visual perception [default: 400].
    #[arg(long)]
    tmpud_trials: Option<usize>,
    /// How μ is drawn within a confusion cell without an estimator's own histograms: the
    /// authors' binned SE-ANN/SE-SVM histograms (their public code), uniform in the clamped
    /// range, or fully confident [default: authors].
    #[arg(long, value_enum)]
    risk_draw: Option<RiskDraw>,
    /// Who solves the legs when replanning: the exact search (the same optimum as clingo,
    /// checked by the tests) or clingo itself (much slower) [default: search].
    #[arg(long, value_enum)]
    solver: Option<LegSolver>,
    /// How a perceived merge is priced: `posterior` — P(jam | verdict) by Bayes' rule at the
    /// jam rate λ, priced at the evaluation's collision cost (150 a percent); `authors` — the
    /// estimator's μ as drawn, at the authors' 500 a percent [default: posterior].
    #[arg(long, value_enum)]
    pricing: Option<RiskPricing>,
    /// Price of one percent of merge risk in the planning objective, overriding the pricing's
    /// own (posterior: 150, the evaluation's collision cost; authors: 500; the paper's Eq. 1: 5).
    #[arg(long)]
    risk_per_percent: Option<u32>,
    /// Exported estimators (`glad-train export --out DIR`: DIR/se-ann and DIR/se-svm, or one
    /// bundle): their test confusion matrices and μ histograms replace the authors' counts.
    #[arg(long)]
    estimator: Option<PathBuf>,
    /// Authors' protocol: batches per point [default: 20].
    #[arg(long)]
    batches: Option<usize>,
    /// Authors' protocol: trials per batch [default: 100].
    #[arg(long)]
    epochs: Option<usize>,
    /// Authors' protocol: their figure's fixed request, or six random POI lanes per trial
    /// [default: fixed].
    #[arg(long, value_enum)]
    requests: Option<Requests>,
    /// Authors' protocol: list each pair's leg plans in this file's order (`src dst: lane lane …`
    /// a line; `scripts/authors-leg-order.py` writes their stored order from a clone of their
    /// repository) instead of the enumerator's.
    #[arg(long)]
    leg_order: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write the Fig. 5-style bar chart here.
    #[arg(long)]
    png: Option<PathBuf>,
}

impl AbstractArgs {
    /// The options given that `protocol` does not use, as their flags.
    fn misplaced(&self) -> Vec<&'static str> {
        let given = |set: bool, flag: &'static str| set.then_some(flag);
        match self.protocol {
            Protocol::Authors => [
                given(self.map.is_some(), "--map"),
                given(self.trials.is_some(), "--trials"),
                given(self.tmpud_trials.is_some(), "--tmpud-trials"),
                given(self.risk_draw.is_some(), "--risk-draw"),
                given(self.solver.is_some(), "--solver"),
                given(self.pricing.is_some(), "--pricing"),
                given(self.risk_per_percent.is_some(), "--risk-per-percent"),
                given(self.estimator.is_some(), "--estimator"),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Protocol::Project => [
                given(self.batches.is_some(), "--batches"),
                given(self.epochs.is_some(), "--epochs"),
                given(self.requests.is_some(), "--requests"),
                given(self.leg_order.is_some(), "--leg-order"),
            ]
            .into_iter()
            .flatten()
            .collect(),
        }
    }
}

/// SE-ANN and SE-SVM perceptions from exported bundles: `dir` is one bundle or holds `se-ann/`
/// and `se-svm/`; a missing head keeps the authors' counts for that slot.
fn estimator_perceptions(dir: &std::path::Path) -> Result<(ConfusionModel, ConfusionModel)> {
    let found = glad::estimator::manifest::find_bundles(dir)?;
    let model = |slot: Option<(PathBuf, EstimatorManifest)>, authors| match slot {
        Some((d, m)) => {
            let name = format!("{} ({})", m.kind.as_str().to_uppercase(), d.display());
            ConfusionModel::from_manifest(&name, &m)
        }
        None => authors,
    };
    Ok((
        model(found.se_ann, ConfusionModel::authors_ann()),
        model(found.se_svm, ConfusionModel::authors_svm()),
    ))
}

/// Runs `glad sim abstract`.
pub fn run(a: AbstractArgs) -> Result<()> {
    let misplaced = a.misplaced();
    if !misplaced.is_empty() {
        let (this, other) = match a.protocol {
            Protocol::Authors => ("--protocol authors (it runs on maps/Town05.authors.toml with the authors' own perception and planner)", "the project protocol"),
            Protocol::Project => ("the project protocol", "--protocol authors"),
        };
        bail!(
            "{} {} not apply to {this}; {} only for {other}",
            misplaced.join(", "),
            if misplaced.len() == 1 { "does" } else { "do" },
            if misplaced.len() == 1 {
                "it is"
            } else {
                "they are"
            },
        );
    }
    if a.protocol == Protocol::Authors {
        return run_authors_protocol(a);
    }
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let resolved = ServiceRequest::paper().resolve(&map)?;
    let pricing = a.pricing.unwrap_or_default();
    let risk_per_percent = a
        .risk_per_percent
        .unwrap_or(pricing.default_risk_per_percent());
    let planner = Planner::with_risk_price(&map, risk_per_percent)
        .with_leg_solver(a.solver.unwrap_or(LegSolver::Search));
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let risk_draw = a.risk_draw.unwrap_or_default();
    let with = |mut m: ConfusionModel| {
        m.risk_draw = risk_draw;
        m
    };
    let trials = a.trials.unwrap_or(6400);
    let tmpud = with(tmpud_confusion(
        &map,
        a.tmpud_trials.unwrap_or(400),
        a.seed,
        5.0,
    )?);
    let (ann, svm) = match &a.estimator {
        None => (
            with(ConfusionModel::authors_ann()),
            with(ConfusionModel::authors_svm()),
        ),
        Some(dir) => estimator_perceptions(dir)?,
    };
    let perceptions = glad::sim::abstract_sim::Perceptions {
        pricing,
        ann,
        svm,
        tmpud,
    };
    let start = Instant::now();
    let results = glad::sim::abstract_sim::run_abstract(
        &planner,
        &resolved,
        &perceptions,
        &a.lambda,
        trials,
        a.seed,
        threads,
        &UtilityWeights::default(),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": results,
                "trials": trials,
                "seconds": seconds,
                "pricing": pricing,
                "risk_per_percent": risk_per_percent,
                "perception": { "glad": perceptions.ann, "glad_svm": perceptions.svm, "tmpud": perceptions.tmpud },
            }))?
        );
    } else {
        let p = super::output::AbstractPerceptions {
            ann: &perceptions.ann,
            svm: &perceptions.svm,
            tmpud: &perceptions.tmpud,
        };
        println!(
            "pricing: {} ({} a percent of risk)",
            match pricing {
                RiskPricing::Posterior => "P(jam | verdict) at λ, the expected collision cost; merges not yet estimated at λ",
                RiskPricing::Authors => "the estimator's μ as drawn, the authors' price; merges not yet estimated at μ = 1",
            },
            risk_per_percent
        );
        super::output::print_abstract(&map, trials, seconds, &p, &results);
    }
    if let Some(png) = a.png {
        draw_utility_bars(
            &format!(
                "Abstract simulation on {}: mean utility ± std ({trials} trials)",
                map.name
            ),
            &a.lambda,
            &png,
            |m, l| {
                let r = results
                    .iter()
                    .find(|r| r.method == m && r.lambda.to_bits() == l.to_bits())?;
                let authors = authors_result(m, l).map_or(0.0, |a| a.utility);
                Some(((r.utility_mean, r.utility_std), (authors, 0.0)))
            },
        )?;
    }
    Ok(())
}

/// `glad sim abstract --protocol authors`.
fn run_authors_protocol(a: AbstractArgs) -> Result<()> {
    let g = AuthorsGraph::builtin();
    let seed = u32::try_from(a.seed)
        .context("--protocol authors seeds numpy's RandomState, which takes a seed below 2^32")?;
    let leg_order = a.leg_order.as_deref().map(LegOrder::load).transpose()?;
    let cfg = AuthorsConfig {
        lambdas: a.lambda.clone(),
        batches: a.batches.unwrap_or(glad::paper::AUTHORS_BATCHES),
        epochs: a.epochs.unwrap_or(glad::paper::AUTHORS_EPOCHS),
        seed,
        requests: a.requests.unwrap_or_default(),
        leg_order,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    if cfg.batches == 0 || cfg.epochs == 0 {
        bail!("--batches and --epochs must be at least 1");
    }
    let order = match &a.leg_order {
        Some(p) => format!("leg order of {}", p.display()),
        None => "leg order of glad's enumerator".to_owned(),
    };
    let start = Instant::now();
    let runs = run_authors(&g, &cfg)?;
    let seconds = start.elapsed().as_secs_f64();
    let results: Vec<_> = runs
        .iter()
        .map(|r| summarise_authors(r, cfg.epochs))
        .collect();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "protocol": "authors",
                "results": results,
                "batches": cfg.batches,
                "epochs": cfg.epochs,
                "trials": cfg.batches * cfg.epochs,
                "requests": cfg.requests,
                "leg_order": order,
                "seed": cfg.seed,
                "seconds": seconds,
            }))?
        );
    } else {
        super::output::print_authors_abstract(&cfg, &order, seconds, &results);
    }
    if let Some(png) = a.png {
        draw_utility_bars(
            &format!(
                "Authors' protocol: mean utility ± their error bar ({} trials, {order})",
                cfg.batches * cfg.epochs
            ),
            &a.lambda,
            &png,
            |m, l| {
                let r = results
                    .iter()
                    .find(|r| r.method == m && r.lambda.to_bits() == l.to_bits())?;
                let authors = r
                    .paper
                    .map_or((0.0, 0.0), |p| (p.paper_utility, p.paper_err_fig));
                Some(((r.utility_mean, r.utility_err_fig), authors))
            },
        )?;
    }
    Ok(())
}

/// The Fig. 5-style bar chart of either protocol: per method, per λ, ours then the authors', each
/// `(mean utility, its bar)` from `value(method, λ)` — the result of that method at that very λ
/// of `lambdas` (the same value, so compared bit for bit), or `None` when the run has none.
fn draw_utility_bars(
    title: &str,
    lambdas: &[f64],
    png: &std::path::Path,
    value: impl Fn(Method, f64) -> Option<((f64, f64), (f64, f64))>,
) -> Result<()> {
    use glad::picture::bars::{draw_bars, BarGroup};
    let groups: Vec<BarGroup> = Method::ALL
        .into_iter()
        .map(|m| {
            let values = lambdas
                .iter()
                .map(|&l| {
                    value(m, l)
                        .map(|(ours, authors)| [ours, authors])
                        .ok_or_else(|| {
                            anyhow::anyhow!("{}: no result for {m} at λ = {l}", png.display())
                        })
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(BarGroup {
                label: m.label().to_owned(),
                values: values.into_iter().flatten().collect(),
            })
        })
        .collect::<Result<_>>()?;
    let series: Vec<String> = lambdas
        .iter()
        .flat_map(|l| [format!("ours λ={l}"), format!("authors λ={l}")])
        .collect();
    let series: Vec<&str> = series.iter().map(|s| s.as_str()).collect();
    draw_bars(title, "utility", &series, &groups, png)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
