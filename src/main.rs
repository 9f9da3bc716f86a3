//! The `glad` command line: inspect maps, run single merge trials and batches of them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};

#[cfg(feature = "planner")]
mod sim_full_cli;
use clap::{Parser, Subcommand};

use glad::map::Map;
use glad::trial::{self, batch, Behavior, TrialConfig, TrialSpec};

#[derive(Parser)]
#[command(
    name = "glad",
    version,
    about = "GLAD merge-safety toolkit: maps, traffic, labelled merge trials"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a map: roads, lanes, junctions, merge roads, POIs.
    Map {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Write a bird's-eye PNG of the map here.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Print the ASP facts of the lane graph (lane, leftof, lturn, rturn, passsignal, next).
        #[arg(long)]
        facts: bool,
    },
    /// Run one merge trial.
    Trial {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Trial seed.
        #[arg(long)]
        seed: u64,
        /// Merge road index (default: drawn from the seed).
        #[arg(long)]
        road: Option<usize>,
        /// Merge direction (default: drawn from the seed).
        #[arg(long, value_enum)]
        behavior: Option<Behavior>,
        /// TOML config (default: the built-in defaults; see `glad default-config`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Write a bird's-eye PNG of the trial here.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run N merge trials spread over the merge roads and report the unsafe share.
    Trials {
        /// OpenDRIVE file (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Number of trials.
        #[arg(long, default_value_t = 500)]
        count: usize,
        /// Run seed; instance i gets its own seed derived from it.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Worker threads (default: all cores). The results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// TOML config.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Plan a service request with the GLAD layered planner.
    #[cfg(feature = "planner")]
    Plan {
        /// OpenDRIVE file with a POI file beside it (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Service request TOML (default: the paper's request).
        #[arg(long)]
        request: Option<PathBuf>,
        /// Planning method.
        #[arg(long, value_enum, default_value = "glad")]
        method: glad::planner::Method,
        /// Drive the plan through traffic with the GLAD loop: an exported estimator (a bundle, or
        /// `glad-train export`'s directory) on rendered IMs before each merge, or `oracle` (a copy
        /// of the world runs each merge ahead).
        #[arg(long)]
        estimator: Option<String>,
        /// Seed of the traffic for `--estimator`.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// Other vehicles for `--estimator`.
        #[arg(long, default_value_t = 120)]
        vehicles: usize,
        /// Draw the chosen plan on the map here (with `--estimator`: the trip driven).
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Simulations of GLAD and its baselines.
    #[cfg(feature = "planner")]
    Sim {
        #[command(subcommand)]
        kind: SimKind,
    },
    /// Print the default trial configuration as TOML.
    DefaultConfig,
    /// Regenerate the built-in town (`glad-town.xodr` and `glad-town.pois.toml`) into a folder.
    MakeTown {
        /// Output folder.
        #[arg(long, default_value = "maps")]
        out_dir: PathBuf,
    },
}

#[cfg(feature = "planner")]
#[derive(Subcommand)]
enum SimKind {
    /// The abstract simulation (paper Fig. 4): jammed merges with probability λ, perception from
    /// confusion matrices (the authors' SE-ANN and SE-SVM counts), every method on the same seeds.
    Abstract {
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
        risk_draw: glad::planner::safety::RiskDraw,
        /// Who solves the legs when replanning: the exact search (the same optimum as clingo,
        /// checked by the tests) or clingo itself (much slower).
        #[arg(long, value_enum, default_value = "search")]
        solver: glad::planner::LegSolver,
        /// Price of one percent of merge risk in the planning objective (the authors' code: 500;
        /// the paper's Eq. 1: 5; the evaluation utility's own collision price: 150).
        #[arg(long, default_value_t = glad::planner::AUTHORS_RISK_PER_PERCENT)]
        risk_per_percent: u32,
        /// Exported estimators (`glad-train export --out DIR`: DIR/se-ann and DIR/se-svm, or one
        /// bundle): their test confusion matrices and μ histograms replace the authors' counts.
        #[arg(long)]
        estimator: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write the Fig. 4-style bar chart here.
        #[arg(long)]
        png: Option<PathBuf>,
    },
    /// The full simulation (paper Table I): the ego drives its plan through traffic with the
    /// motion layer; GLAD renders the IM before each merge and runs the exported estimator on it.
    Full {
        /// OpenDRIVE file with POIs (default: the built-in town).
        #[arg(long)]
        map: Option<PathBuf>,
        /// Trials per method.
        #[arg(long, default_value_t = 100)]
        trials: usize,
        /// Other vehicles on the map.
        #[arg(long, default_value_t = 120)]
        vehicles: usize,
        /// Who solves the legs when replanning: the exact search (the same optimum as clingo,
        /// checked by the tests) or clingo itself (much slower).
        #[arg(long, value_enum, default_value = "search")]
        solver: glad::planner::LegSolver,
        /// Price of one percent of merge risk in the planning objective (the authors' code: 500;
        /// the paper's Eq. 1: 5; the evaluation utility's own collision price: 150).
        #[arg(long, default_value_t = glad::planner::AUTHORS_RISK_PER_PERCENT)]
        risk_per_percent: u32,
        /// Exported estimators: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm) or one bundle.
        #[arg(long)]
        estimator: PathBuf,
        /// Seed.
        #[arg(long, default_value_t = 42)]
        seed: u64,
        /// The ego's cruise speed (m/s).
        #[arg(long, default_value_t = 8.0)]
        speed: f32,
        /// Simulated seconds after which a trip is abandoned.
        #[arg(long, default_value_t = 900.0)]
        max_seconds: f64,
        /// Methods to run (default: all).
        #[arg(long, value_enum, value_delimiter = ',')]
        methods: Vec<glad::planner::Method>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Write a Fig. 5-style picture of GLAD's first trip here, and Table I as bars beside it
        /// (`OUT-table.png`).
        #[arg(long)]
        png: Option<PathBuf>,
    },
}

/// SE-ANN and SE-SVM perceptions from exported bundles: `dir` is one bundle or holds `se-ann/`
/// and `se-svm/`; a missing head keeps the authors' counts for that slot.
#[cfg(feature = "planner")]
fn estimator_perceptions(
    dir: &Path,
) -> Result<(
    glad::planner::safety::ConfusionModel,
    glad::planner::safety::ConfusionModel,
)> {
    use glad::estimator::manifest::{bundle_dirs, EstimatorKind, EstimatorManifest};
    use glad::planner::safety::ConfusionModel;
    let mut ann = ConfusionModel::authors_ann();
    let mut svm = ConfusionModel::authors_svm();
    let dirs = bundle_dirs(dir)?;
    for d in dirs {
        let m = EstimatorManifest::load(&d)?;
        let name = format!("{} ({})", m.kind.as_str().to_uppercase(), d.display());
        match m.kind {
            EstimatorKind::SeAnn => ann = ConfusionModel::from_manifest(&name, &m),
            EstimatorKind::SeSvm => svm = ConfusionModel::from_manifest(&name, &m),
        }
    }
    Ok((ann, svm))
}

fn load_config(path: Option<&Path>) -> Result<TrialConfig> {
    Ok(match path {
        Some(p) => TrialConfig::load(p)?,
        None => TrialConfig::default(),
    })
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Map {
            map,
            png,
            json,
            facts,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            if facts {
                print!("{}", glad::map::facts::asp_facts(&map.graph));
                return Ok(());
            }
            let summary = map.summary();
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                println!(
                    "map         {} (sha256 {})",
                    summary.name,
                    &summary.sha256[..16]
                );
                println!("roads       {}", summary.roads);
                println!("lanes       {}", summary.lanes);
                println!("junctions   {}", summary.junctions);
                println!("merge roads {}", summary.merge_roads);
                for r in &map.merge_roads {
                    println!(
                        "  M{:<3} {:<10} {} lanes, {:.0} m",
                        r.index,
                        r.name,
                        r.lanes.len(),
                        r.length
                    );
                }
                println!(
                    "pois        {}",
                    if summary.pois.is_empty() {
                        "none".into()
                    } else {
                        summary.pois.join(", ")
                    }
                );
            }
            if let Some(png) = png {
                glad::picture::draw_map(&map, &png, 2000)?;
                eprintln!("wrote {}", png.display());
            }
        }
        Command::Trial {
            map,
            seed,
            road,
            behavior,
            config,
            png,
            json,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            let cfg = load_config(config.as_deref())?;
            let out = trial::run_trial(
                &map,
                &cfg,
                TrialSpec {
                    seed,
                    road,
                    behavior,
                },
            )?;
            if json {
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!(
                    "seed {} road {} {} ({} → {}), {} vehicles: {}, min gap {:.2} m at t+{:.1} s, label {}",
                    out.seed,
                    out.road,
                    out.behavior.name(),
                    out.ego_lane,
                    out.target_lane,
                    out.vehicles,
                    if out.collision { "collision" } else { "no collision" },
                    out.min_gap,
                    out.min_gap_time_s,
                    if out.label { "UNSAFE" } else { "safe" }
                );
            }
            if let Some(png) = png {
                glad::picture::draw_trial(&map, &out, &png, 1000)?;
                eprintln!("wrote {}", png.display());
            }
        }
        Command::Trials {
            map,
            count,
            seed,
            threads,
            config,
            json,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            let cfg = load_config(config.as_deref())?;
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let start = Instant::now();
            let outcomes = batch::run_trials(&map, &cfg, seed, count, threads, &|_| {})?;
            let summary = batch::summarise(&map, &outcomes, start.elapsed().as_secs_f64());
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                println!(
                    "{} trials on {} ({} merge roads): unsafe share {:.3} (paper rule), {:.3} (centre 5 m), collisions {:.3}, {:.1} trials/s",
                    summary.count,
                    map.name,
                    map.merge_roads.len(),
                    summary.unsafe_share,
                    summary.unsafe_share_center5m,
                    summary.collision_share,
                    summary.trials_per_s
                );
                for r in &summary.per_road {
                    println!(
                        "  {:<10} {:>4} trials, unsafe {:.2}",
                        r.road, r.count, r.unsafe_share
                    );
                }
            }
        }
        #[cfg(feature = "planner")]
        Command::Plan {
            map,
            request,
            method,
            estimator,
            seed,
            vehicles,
            png,
            json,
        } => {
            let map = Map::load_or_builtin(map.as_deref())?;
            let req = match &request {
                Some(p) => glad::planner::ServiceRequest::load(p)?,
                None => glad::planner::ServiceRequest::paper(),
            };
            let resolved = req.resolve(&map)?;
            let planner = glad::planner::Planner::new(&map);
            let start = Instant::now();
            let plan = planner
                .plan(&resolved, method, &Default::default())
                .map_err(|e| {
                    anyhow::anyhow!(
                        "{}: {}",
                        request
                            .as_deref()
                            .map_or("the paper's request".into(), |p| p.display().to_string()),
                        planner.describe(&e)
                    )
                })?;
            let seconds = start.elapsed().as_secs_f64();
            if let Some(est) = &estimator {
                return sim_full_cli::plan_trip(sim_full_cli::TripArgs {
                    map: &map,
                    req: &resolved,
                    planner: &planner,
                    method,
                    estimator: est,
                    seed,
                    vehicles,
                    json,
                    png: png.as_deref(),
                    plan: &plan,
                });
            }
            let names: Vec<&str> = plan
                .service
                .order
                .iter()
                .map(|&t| req.tasks[t].name.as_str())
                .collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&plan)?);
            } else {
                println!(
                    "{} on {}: {} service plans considered in {:.3} s",
                    method.label(),
                    map.name,
                    resolved.service_plans().len(),
                    seconds
                );
                println!(
                    "order: {} ({})",
                    names.join(" → "),
                    plan.service.pois.join(", ")
                );
                println!(
                    "cost {:.0} m + {} turns, {} preference(s) violated ({:.0}), objective {:.0}",
                    plan.cost.distance,
                    plan.cost.turns,
                    plan.violations,
                    plan.penalty,
                    plan.objective
                );
                for (k, leg) in plan.legs.iter().enumerate() {
                    let to = plan
                        .service
                        .pois
                        .get(k)
                        .map_or(req.destination.as_str(), |s| s.as_str());
                    let steps: Vec<String> = leg
                        .iter()
                        .map(|s| format!("{}→{}", s.behavior.name(), map.graph.lanes[s.to].name()))
                        .collect();
                    println!("  leg {} to {to}: {}", k + 1, steps.join(" "));
                }
            }
            if let Some(png) = png {
                let caption = format!(
                    "{} on {}: {} → {} → {}\n{:.0} m, {} turns, {} preference(s) violated; colours: legs, rings: merges",
                    method.label(),
                    map.name,
                    req.start,
                    names.join(" → "),
                    req.destination,
                    plan.cost.distance,
                    plan.cost.turns,
                    plan.violations
                );
                glad::picture::draw_plan(&map, &plan, &caption, &png, 1600)?;
                eprintln!("wrote {}", png.display());
            }
        }
        #[cfg(feature = "planner")]
        Command::Sim {
            kind:
                SimKind::Full {
                    map,
                    solver,
                    risk_per_percent,
                    trials,
                    vehicles,
                    estimator,
                    seed,
                    speed,
                    max_seconds,
                    methods,
                    json,
                    png,
                },
        } => sim_full_cli::run(sim_full_cli::FullArgs {
            map,
            solver,
            risk_per_percent,
            trials,
            vehicles,
            estimator,
            seed,
            speed,
            max_seconds,
            methods,
            json,
            png,
        })?,
        #[cfg(feature = "planner")]
        Command::Sim {
            kind:
                SimKind::Abstract {
                    map,
                    trials,
                    lambda,
                    seed,
                    tmpud_trials,
                    risk_draw,
                    solver,
                    risk_per_percent,
                    estimator,
                    json,
                    png,
                },
        } => {
            use glad::planner::safety::ConfusionModel;
            use glad::sim::abstract_sim::{authors_result, tmpud_confusion, UtilityWeights};
            let map = Map::load_or_builtin(map.as_deref())?;
            let resolved = glad::planner::ServiceRequest::paper().resolve(&map)?;
            let planner = glad::planner::Planner::with_risk_price(&map, risk_per_percent)
                .with_leg_solver(solver);
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            let with = |mut m: ConfusionModel| {
                m.risk_draw = risk_draw;
                m
            };
            let tmpud = with(tmpud_confusion(&map, tmpud_trials, seed, 5.0)?);
            let (ann, svm) = match &estimator {
                None => (
                    with(ConfusionModel::authors_ann()),
                    with(ConfusionModel::authors_svm()),
                ),
                Some(dir) => estimator_perceptions(dir)?,
            };
            let perceptions = glad::sim::abstract_sim::Perceptions { ann, svm, tmpud };
            let start = Instant::now();
            let results = glad::sim::abstract_sim::run_abstract(
                &planner,
                &resolved,
                &perceptions,
                &lambda,
                trials,
                seed,
                threads,
                &UtilityWeights::default(),
            )?;
            let seconds = start.elapsed().as_secs_f64();
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({
                        "results": results,
                        "trials": trials,
                        "seconds": seconds,
                        "perception": { "glad": perceptions.ann, "glad_svm": perceptions.svm, "tmpud": perceptions.tmpud },
                    }))?
                );
            } else {
                println!(
                    "abstract simulation on {}: {trials} trials per method and λ in {seconds:.1} s",
                    map.name
                );
                println!(
                    "TMPUD perception: {} (F1 {:.3}); SE-ANN F1 {:.3}, SE-SVM F1 {:.3}",
                    perceptions.tmpud.name,
                    perceptions.tmpud.f1(),
                    perceptions.ann.f1(),
                    perceptions.svm.f1()
                );
                println!(
                    "{:<9} {:>6} {:>16} {:>10} {:>10} {:>10} {:>9} {:>14}",
                    "method", "λ", "utility", "cost", "pref", "safety", "collide", "authors (coll)"
                );
                for r in &results {
                    let m = glad::planner::Method::ALL
                        .iter()
                        .find(|m| m.label() == r.method)
                        .copied()
                        .unwrap_or(glad::planner::Method::Glad);
                    let (au, ac) = authors_result(m, r.lambda);
                    println!(
                        "{:<9} {:>6.2} {:>8.0} ± {:<5.0} {:>10.0} {:>10.0} {:>10.0} {:>9.3} {:>8.0} {}",
                        r.method, r.lambda, r.utility_mean, r.utility_std, r.cost.mean, r.preference.mean, r.safety.mean, r.collision_rate, au,
                        ac.map_or(String::new(), |c| format!("({c:.3})"))
                    );
                }
                let capped: Vec<String> = results
                    .iter()
                    .filter(|r| r.replan_capped_rate > 0.0)
                    .map(|r| {
                        format!(
                            "{} λ={} {:.1} %",
                            r.method,
                            r.lambda,
                            100.0 * r.replan_capped_rate
                        )
                    })
                    .collect();
                if !capped.is_empty() {
                    println!(
                        "trials that hit {} replans and drove on without estimates: {}",
                        glad::sim::abstract_sim::MAX_REPLANS_PER_TRIP,
                        capped.join(", ")
                    );
                }
            }
            if let Some(png) = png {
                use glad::picture::bars::{draw_bars, BarGroup};
                let mut groups = Vec::new();
                for m in glad::planner::Method::ALL {
                    let mut values = Vec::new();
                    for &l in &lambda {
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
                let series: Vec<String> = lambda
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
        }
        Command::DefaultConfig => print!("{}", TrialConfig::default().to_toml()),
        Command::MakeTown { out_dir } => {
            std::fs::create_dir_all(&out_dir)
                .with_context(|| format!("cannot create {}", out_dir.display()))?;
            let spec = glad::map::town::TownSpec::default();
            for (name, text) in [
                ("glad-town.xodr", glad::map::town::generate(&spec)),
                ("glad-town.pois.toml", glad::map::town::pois_toml()),
            ] {
                let path = out_dir.join(name);
                std::fs::write(&path, text)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                eprintln!("wrote {}", path.display());
            }
        }
    }
    Ok(())
}

fn main() {
    // Die quietly on a closed pipe (`glad map --facts | head`), as command-line tools do.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
