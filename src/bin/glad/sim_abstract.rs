//! `glad sim abstract`: the abstract simulation — jammed merges with probability λ, perception from
//! confusion matrices (the authors' counts, or exported bundles'), every method on the same seeds.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use glad::estimator::manifest::EstimatorManifest;
use glad::map::Map;
use glad::planner::safety::{ConfusionModel, RiskDraw, RiskPricing};
use glad::planner::{LegSolver, Method, Planner, ServiceRequest};
use glad::sim::abstract_sim::{authors_result, tmpud_confusion, UtilityWeights};

/// Options of `glad sim abstract`.
#[derive(clap::Args)]
pub struct AbstractArgs {
    /// OpenDRIVE file with POIs (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Trials per method and λ.
    #[arg(long, default_value_t = 6400)]
    trials: usize,
    /// Jam probabilities.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.08")]
    lambda: Vec<f64>,
    /// Seed.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Merge trials run to measure TMPUD's non-visual perception.
    #[arg(long, default_value_t = 400)]
    tmpud_trials: usize,
    /// How μ is drawn within a confusion cell without an estimator's own histograms: the
    /// authors' binned SE-ANN/SE-SVM histograms (their public code), uniform in the clamped
    /// range, or fully confident.
    #[arg(long, value_enum, default_value = "authors")]
    risk_draw: RiskDraw,
    /// Who solves the legs when replanning: the exact search (the same optimum as clingo,
    /// checked by the tests) or clingo itself (much slower).
    #[arg(long, value_enum, default_value = "search")]
    solver: LegSolver,
    /// How a perceived merge is priced: `posterior` — P(jam | verdict) by Bayes' rule at the
    /// jam rate λ, priced at the evaluation's collision cost (150 a percent); `authors` — the
    /// estimator's μ as drawn, at the authors' 500 a percent.
    #[arg(long, value_enum, default_value = "posterior")]
    pricing: RiskPricing,
    /// Price of one percent of merge risk in the planning objective, overriding the pricing's
    /// own (posterior: 150, the evaluation's collision cost; authors: 500; the paper's Eq. 1: 5).
    #[arg(long)]
    risk_per_percent: Option<u32>,
    /// Exported estimators (`glad-train export --out DIR`: DIR/se-ann and DIR/se-svm, or one
    /// bundle): their test confusion matrices and μ histograms replace the authors' counts.
    #[arg(long)]
    estimator: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write the Fig. 5-style bar chart here.
    #[arg(long)]
    png: Option<PathBuf>,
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
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let resolved = ServiceRequest::paper().resolve(&map)?;
    let risk_per_percent = a
        .risk_per_percent
        .unwrap_or(a.pricing.default_risk_per_percent());
    let planner = Planner::with_risk_price(&map, risk_per_percent).with_leg_solver(a.solver);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let with = |mut m: ConfusionModel| {
        m.risk_draw = a.risk_draw;
        m
    };
    let tmpud = with(tmpud_confusion(&map, a.tmpud_trials, a.seed, 5.0)?);
    let (ann, svm) = match &a.estimator {
        None => (
            with(ConfusionModel::authors_ann()),
            with(ConfusionModel::authors_svm()),
        ),
        Some(dir) => estimator_perceptions(dir)?,
    };
    let perceptions = glad::sim::abstract_sim::Perceptions {
        pricing: a.pricing,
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
        a.trials,
        a.seed,
        threads,
        &UtilityWeights::default(),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    let trials = a.trials;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": results,
                "trials": trials,
                "seconds": seconds,
                "pricing": a.pricing,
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
            match a.pricing {
                RiskPricing::Posterior => "P(jam | verdict) at λ, the expected collision cost",
                RiskPricing::Authors => "the estimator's μ as drawn, the authors' price",
            },
            risk_per_percent
        );
        super::output::print_abstract(&map, trials, seconds, &p, &results);
    }
    if let Some(png) = a.png {
        use glad::picture::bars::{draw_bars, BarGroup};
        let mut groups = Vec::new();
        for m in Method::ALL {
            let mut values = Vec::new();
            for &l in &a.lambda {
                let r = results
                    .iter()
                    .find(|r| r.method == m.label() && r.lambda == l)
                    .expect("result");
                values.push((r.utility_mean, r.utility_std));
                values.push((authors_result(m, l).0, 0.0));
            }
            groups.push(BarGroup {
                label: m.label().to_owned(),
                values,
            });
        }
        let series: Vec<String> = a
            .lambda
            .iter()
            .flat_map(|l| [format!("ours λ={l}"), format!("authors λ={l}")])
            .collect();
        let series: Vec<&str> = series.iter().map(|s| s.as_str()).collect();
        draw_bars(
            &format!(
                "Abstract simulation on {}: mean utility ± std ({trials} trials)",
                map.name
            ),
            "utility",
            &series,
            &groups,
            &png,
        )?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
