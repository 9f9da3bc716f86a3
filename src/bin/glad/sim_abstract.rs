//! `glad sim abstract`: the abstract simulation — jammed merges with probability λ, perception from
//! confusion matrices (the authors' counts, or exported bundles'), every method on the same seeds.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glad::map::Map;
use glad::planner::authors::{AuthorsGraph, LegOrder};
use glad::planner::safety::{ConfusionModel, RiskDraw, RiskPricing};
use glad::planner::{LegSolver, Method, Planner, ServiceRequest};
use glad::sim::abstract_sim::authors::{run_authors, summarise_authors, AuthorsConfig, Requests};
use glad::sim::abstract_sim::{authors_result, tmpud_confusion, UtilityWeights};

/// Options of `glad sim abstract`: the project's protocol, or with the `authors` subcommand the
/// authors' (clap refuses the options of one given to the other).
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct AbstractArgs {
    /// The authors' protocol instead of the project's.
    #[command(subcommand)]
    authors: Option<Protocol>,
    #[command(flatten)]
    project: ProjectArgs,
}

/// The protocols besides the project's own.
#[derive(clap::Subcommand)]
enum Protocol {
    /// The authors' `main_abstract.py`: their 156-lane Town05 graph (`maps/Town05.authors.toml`),
    /// enumerated leg plans under their 9,999 cap, numpy's random stream, 20 × 100 trials a point.
    Authors(AuthorsArgs),
}

/// Options both protocols share.
#[derive(clap::Args)]
struct Common {
    /// Jam probabilities.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.08")]
    lambda: Vec<f64>,
    /// Seed.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write the Fig. 5-style bar chart here.
    #[arg(long)]
    png: Option<PathBuf>,
}

/// The project's protocol: its own map, optimal legs, per-trial jams shared by all methods.
#[derive(clap::Args)]
struct ProjectArgs {
    /// OpenDRIVE file with POIs (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Trials per method and λ.
    #[arg(long, default_value_t = 6400)]
    trials: usize,
    /// Merge trials run to measure TMPUD's non-visual perception.
    #[arg(long, default_value_t = 400)]
    tmpud_trials: usize,
    /// How μ is drawn within a confusion cell without an estimator's own histograms: the
    /// authors' binned SE-ANN/SE-SVM histograms (their public code), uniform in the clamped
    /// range, or fully confident.
    #[arg(long, value_enum, default_value_t)]
    risk_draw: RiskDraw,
    /// Who solves the legs when replanning: the exact search (the same optimum as clingo,
    /// checked by the tests) or clingo itself (much slower).
    #[arg(long, value_enum, default_value = "search")]
    solver: LegSolver,
    /// How a perceived merge is priced: `posterior` — P(jam | verdict) by Bayes' rule at the
    /// jam rate λ, priced at the evaluation's collision cost (150 a percent); `authors` — the
    /// estimator's μ as drawn, at the authors' 500 a percent.
    #[arg(long, value_enum, default_value_t)]
    pricing: RiskPricing,
    /// Price of one percent of merge risk in the planning objective, overriding the pricing's
    /// own (posterior: 150, the evaluation's collision cost; authors: 500; the paper's Eq. 1: 5).
    #[arg(long)]
    risk_per_percent: Option<u32>,
    /// Exported estimators (`glad-train export --out DIR`: DIR/se-ann and DIR/se-svm, or one
    /// bundle): their test confusion matrices and μ histograms replace the authors' counts.
    #[arg(long)]
    estimator: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// The authors' protocol's options.
#[derive(clap::Args)]
struct AuthorsArgs {
    /// Batches per point.
    #[arg(long, default_value_t = glad::paper::AUTHORS_BATCHES)]
    batches: usize,
    /// Trials per batch.
    #[arg(long, default_value_t = glad::paper::AUTHORS_EPOCHS)]
    epochs: usize,
    /// Their figure's fixed request, or six random POI lanes per trial.
    #[arg(long, value_enum, default_value_t)]
    requests: Requests,
    /// List each pair's leg plans in this file's order (`src dst: lane lane …` a line;
    /// `scripts/authors-leg-order.py` writes their stored order from a clone of their
    /// repository) instead of the enumerator's.
    #[arg(long)]
    leg_order: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// Runs `glad sim abstract`.
pub fn run(args: AbstractArgs) -> Result<()> {
    let a = match args.authors {
        Some(Protocol::Authors(a)) => return run_authors_protocol(a),
        None => args.project,
    };
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let resolved = ServiceRequest::paper().resolve(&map)?;
    let pricing = a.pricing;
    let risk_per_percent = a
        .risk_per_percent
        .unwrap_or(pricing.default_risk_per_percent());
    let planner = Planner::with_risk_price(&map, risk_per_percent).with_leg_solver(a.solver);
    let threads = glad::parallel::default_threads();
    let trials = a.trials;
    let perceptions = perceptions(&a, &map)?;
    let start = Instant::now();
    let results = glad::sim::abstract_sim::run_abstract(
        &glad::sim::abstract_sim::AbstractRun {
            planner: &planner,
            req: &resolved,
            perceptions: &perceptions,
            weights: &UtilityWeights::default(),
        },
        &a.common.lambda,
        trials,
        a.common.seed,
        threads,
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if a.common.json {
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
        let p = glad::report::AbstractPerceptions {
            ann: &perceptions.ann,
            svm: &perceptions.svm,
            tmpud: &perceptions.tmpud,
        };
        print!("{}", glad::report::pricing_line(pricing, risk_per_percent));
        print!(
            "{}",
            glad::report::abstract_table(&map, trials, seconds, &p, &results)
        );
    }
    if let Some(png) = a.common.png {
        draw_utility_bars(
            &format!(
                "Abstract simulation on {}: mean utility ± std ({trials} trials)",
                map.name
            ),
            &a.common.lambda,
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

/// The perception of each method: GLAD's and GLAD-SVM's from the estimators given (their test
/// confusion matrices) or the authors' reported ones, TMPUD's measured on the map's own trials;
/// each drawing risks as `--risk-draw` says.
fn perceptions(a: &ProjectArgs, map: &Map) -> Result<glad::sim::abstract_sim::Perceptions> {
    let with = |mut m: ConfusionModel| {
        m.risk_draw = a.risk_draw;
        m
    };
    let tmpud = with(tmpud_confusion(map, a.tmpud_trials, a.common.seed, 5.0)?);
    let (ann, svm) = match &a.estimator {
        None => (
            with(ConfusionModel::authors_ann()),
            with(ConfusionModel::authors_svm()),
        ),
        Some(dir) => glad::sim::abstract_sim::bundle_confusions(dir)?,
    };
    Ok(glad::sim::abstract_sim::Perceptions {
        pricing: a.pricing,
        ann,
        svm,
        tmpud,
    })
}

/// `glad sim abstract authors`.
fn run_authors_protocol(a: AuthorsArgs) -> Result<()> {
    let g = AuthorsGraph::builtin();
    let seed = u32::try_from(a.common.seed).context(
        "glad sim abstract authors seeds numpy's RandomState, which takes a seed below 2^32",
    )?;
    let leg_order = a.leg_order.as_deref().map(LegOrder::load).transpose()?;
    let cfg = AuthorsConfig {
        lambdas: a.common.lambda.clone(),
        batches: a.batches,
        epochs: a.epochs,
        seed,
        requests: a.requests,
        leg_order,
        threads: glad::parallel::default_threads(),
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
    if a.common.json {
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
        print!(
            "{}",
            glad::report::authors_table(&cfg, &order, seconds, &results)
        );
    }
    if let Some(png) = a.common.png {
        draw_utility_bars(
            &format!(
                "Authors' protocol: mean utility ± their error bar ({} trials, {order})",
                cfg.batches * cfg.epochs
            ),
            &a.common.lambda,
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
