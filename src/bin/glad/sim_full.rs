//! `glad sim full`: the full simulation — loads the exported estimators, renders at their image
//! size, runs every method on the same traffic, and prints the paper's Table I (text or JSON) with a
//! Fig. 2-style picture of one trip.

use std::path::PathBuf;

use anyhow::Result;
use glad::planner::{LegSolver, Method};
use glad::sim::full::loaded::LoadedEstimators;

/// Options of `glad sim full`.
#[derive(clap::Args)]
pub struct FullArgs {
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
    solver: LegSolver,
    #[command(flatten)]
    pricing: super::pricing::PricingArgs,
    /// Exported estimators: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm) or one bundle;
    /// or `oracle`: GLAD and MINI look each merge up in a copy of the world run 10 s ahead (μ = 0
    /// when it turns out unsafe by the paper's label) — perfect perception, the bound an estimator
    /// could reach (GLAD-SVM does not run).
    #[arg(long)]
    estimator: super::estimates::Estimates,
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
    methods: Vec<Method>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write a Fig. 2-style picture of GLAD's first trip here, and Table I as bars beside it
    /// (`OUT-table.png`).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Run shard I of N only (0-based): a contiguous block of the trips, each on its seed of the
    /// whole run; needs --shard-out. `glad sim merge-full` puts the shard files together.
    #[arg(long, value_parser = glad::parallel::Shard::parse)]
    shard: Option<glad::parallel::Shard>,
    /// Where a shard writes its trips (JSON).
    #[arg(long)]
    shard_out: Option<PathBuf>,
}

/// A renderer of the four cameras at `image_size` px on `map`.
pub fn renderer_at(map: &glad::map::Map, image_size: u32) -> Result<glad::render::Renderer> {
    Ok(glad::sim::full::loaded::renderer_at(map, image_size)?)
}

/// Runs `glad sim full`: checks the options, loads the estimators with their renderer and world
/// calibrations, runs every method that can run on the same trips, then writes the shard file,
/// the table and the pictures asked for.
pub fn run(a: FullArgs) -> Result<()> {
    use glad::sim::abstract_sim::UtilityWeights;
    use glad::sim::full::{run_full_trips, summarise_full_all, FullRun};

    check(&a)?;
    let shard = a.shard.unwrap_or(glad::sim::full::Shard::WHOLE);
    let trips = shard.block(a.trials);
    let risk_per_percent = a.pricing.risk_per_percent();
    let map = glad::map::Map::load_or_builtin(a.map.as_deref())?;
    let req = glad::planner::ServiceRequest::paper().resolve(&map)?;
    let planner =
        glad::planner::Planner::with_risk_price(&map, risk_per_percent).with_leg_solver(a.solver);
    let loaded = load(&a, &map)?;
    let estimators = loaded.estimators();
    let methods = methods_to_run(&a, &estimators);
    anyhow::ensure!(
        !methods.is_empty(),
        "--estimator {}: none of the methods asked for can run with it (the reasons are above)",
        a.estimator
    );
    let threads = glad::parallel::default_threads();
    let progress = Progress::new(methods.len() * trips.len(), a.json);
    let start = std::time::Instant::now();
    let results = run_full_trips(
        &FullRun {
            map: &map,
            planner: &planner,
            req: &req,
            cfg: &full_config(&a),
        },
        &methods,
        trips.clone(),
        a.seed,
        threads,
        &|| progress.tick(),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    progress.finish();
    let runs: Vec<(Method, &[glad::sim::full::FullTripResult])> = methods
        .iter()
        .zip(&results)
        .map(|((m, _), r)| (*m, r.as_slice()))
        .collect();
    let table = summarise_full_all(&runs, &UtilityWeights::default());
    let order: Vec<Method> = methods.iter().map(|(m, _)| *m).collect();
    if let Some(out) = &a.shard_out {
        let settings = shard_settings(&a, &loaded, &map, risk_per_percent);
        let file = glad::sim::full::ShardFile::new(
            shard,
            a.trials,
            settings,
            order.clone(),
            &results,
            seconds,
        );
        write_shard(&file, out)?;
        eprintln!(
            "shard {}/{}: trips {}..{} of {} → {}",
            shard.index,
            shard.count,
            trips.start,
            trips.end,
            a.trials,
            out.display()
        );
    }
    if a.json {
        print_json(&a, &loaded, &table, trips.len(), seconds)?;
    } else {
        let run = glad::report::FullHeading {
            map_name: &map.name,
            trials: trips.len(),
            vehicles: a.vehicles,
            rendering: loaded.image_size().zip(loaded.adapter()),
            seconds,
        };
        print!("{}", glad::report::full_table(&run, &table, &order));
    }
    if let Some(png) = &a.png {
        draw(&a, &map, &methods, &table, &results, png)?;
    }
    Ok(())
}

/// The traffic and pricing of every trip, from the options.
fn full_config(a: &FullArgs) -> glad::sim::full::FullConfig {
    glad::sim::full::FullConfig {
        vehicles: a.vehicles,
        ego_speed_mps: a.speed,
        max_seconds: a.max_seconds,
        pricing: a.pricing.pricing,
        unseen: a.pricing.unseen,
        merge_unsafe_prior: a.pricing.merge_unsafe_prior,
        ..Default::default()
    }
}

/// What a shard file records of its run, so that `glad sim merge-full` puts together only shards
/// of one run.
fn shard_settings(
    a: &FullArgs,
    loaded: &LoadedEstimators,
    map: &glad::map::Map,
    risk_per_percent: u32,
) -> glad::sim::full::RunSettings {
    glad::sim::full::RunSettings {
        estimator: a.estimator.to_string(),
        image_size: loaded.image_size(),
        map: map.name.clone(),
        max_seconds: a.max_seconds,
        merge_unsafe_prior: a.pricing.merge_unsafe_prior,
        pricing: a.pricing.pricing,
        renderer: loaded.adapter().map(str::to_owned),
        risk_per_percent,
        seed: a.seed,
        solver: a.solver,
        speed: a.speed,
        unseen: full_config(a).unseen_pricing(),
        vehicles: a.vehicles,
        world_calibration: loaded.calibrations(),
    }
}

/// Prints the table as JSON, with the run's size, rendering, pricing and world calibrations.
fn print_json(
    a: &FullArgs,
    loaded: &LoadedEstimators,
    table: &impl serde::Serialize,
    trials: usize,
    seconds: f64,
) -> Result<()> {
    println!(
        "{}",
        serde_json::to_string_pretty(&serde_json::json!({
            "results": table,
            "trials": trials,
            "vehicles": a.vehicles,
            "image_size": loaded.image_size(),
            "seconds": seconds,
            "renderer": loaded.adapter(),
            "pricing": a.pricing.pricing,
            "unseen": full_config(a).unseen_pricing(),
            "world_calibration": glad::report::calibrations_json(loaded.calibrations()),
        }))?
    );
    Ok(())
}

/// Refuses a cruise speed or a trip length that cannot make a trip (`glad sim full` and
/// `glad sim calibrate` drive the same trips).
pub fn check_trip(speed: f32, max_seconds: f64) -> Result<()> {
    anyhow::ensure!(
        speed > 0.5 && speed.is_finite(),
        "--speed {speed} m/s: the ego needs a cruise speed above 0.5 m/s"
    );
    anyhow::ensure!(max_seconds > 0.0, "--max-seconds must be positive");
    Ok(())
}

/// Refuses options that cannot make a run, before anything is loaded.
fn check(a: &FullArgs) -> Result<()> {
    anyhow::ensure!(a.trials >= 1, "--trials must be at least 1");
    check_trip(a.speed, a.max_seconds)?;
    anyhow::ensure!(
        a.shard.is_none() || a.shard_out.is_some(),
        "--shard needs --shard-out FILE (where the shard's trips go, for glad sim merge-full)"
    );
    a.pricing.check()
}

/// The estimators of `--estimator` ([`LoadedEstimators`]), a line on stderr for each bundle's world
/// calibration as `--pricing` uses it (none with `--json`).
fn load(a: &FullArgs, map: &glad::map::Map) -> Result<LoadedEstimators> {
    use super::estimates::Estimates;
    Ok(match &a.estimator {
        Estimates::Oracle => LoadedEstimators::oracle(),
        Estimates::Bundles(dir) => {
            LoadedEstimators::load(dir, map, (a.vehicles, a.seed), |b, c| {
                a.pricing.note_calibration(b, c, a.json)
            })?
        }
    })
}

/// The methods asked for (all by default) that can run with `estimators`, each with how it
/// perceives; the others are named on stderr.
fn methods_to_run<'a>(
    a: &FullArgs,
    estimators: &glad::sim::full::Estimators<'a>,
) -> Vec<(Method, glad::sim::full::FullPerception<'a>)> {
    use glad::sim::full::Unavailable;
    let wanted = |m: Method| a.methods.is_empty() || a.methods.contains(&m);
    let mut methods = Vec::new();
    for m in Method::ALL.into_iter().filter(|&m| wanted(m)) {
        match estimators.perception_of(m, a.pricing.pricing) {
            Ok(p) => methods.push((m, p)),
            Err(Unavailable::NotWithTheOracle) => {
                eprintln!("{}: does not run with the oracle", m.label())
            }
            Err(Unavailable::NoBundle) => {
                eprintln!("{}: no bundle for it in {}", m.label(), a.estimator)
            }
            Err(Unavailable::NoRuleCalibration) => eprintln!(
                "{}: its rule has no world calibration in {} (`glad sim calibrate` fits one \
                 beside a bundle's), so the posterior pricing cannot price it",
                m.label(),
                a.estimator
            ),
        }
    }
    methods
}

/// Writes a shard file whole ([`glad::files::write_whole`]).
fn write_shard(file: &glad::sim::full::ShardFile, out: &std::path::Path) -> Result<()> {
    glad::files::write_whole(out, serde_json::to_string_pretty(file)?.as_bytes())
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", out.display()))
}

/// Trips done so far, on stderr: on a terminal one line that updates, in a log a line every tenth
/// of the run; nothing with `--json`.
struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    quiet: bool,
    tty: bool,
    start: std::time::Instant,
}

impl Progress {
    fn new(total: usize, quiet: bool) -> Self {
        Self {
            total,
            done: std::sync::atomic::AtomicUsize::new(0),
            quiet,
            tty: std::io::IsTerminal::is_terminal(&std::io::stderr()),
            start: std::time::Instant::now(),
        }
    }

    fn tick(&self) {
        let k = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if self.quiet {
            return;
        }
        let (total, secs) = (self.total, self.start.elapsed().as_secs_f64());
        if self.tty {
            eprint!("\rfull simulation: {k}/{total} trips, {secs:.0} s");
        } else if k * 10 / total != (k - 1) * 10 / total || k == total {
            eprintln!("full simulation: {k}/{total} trips, {secs:.0} s");
        }
    }

    fn finish(&self) {
        if !self.quiet && self.tty {
            eprintln!();
        }
    }
}

/// Table I as bars beside the paper's (`OUT-table.png`), and GLAD's first trip from above (`OUT`).
fn draw(
    a: &FullArgs,
    map: &glad::map::Map,
    methods: &[(Method, glad::sim::full::FullPerception<'_>)],
    table: &[glad::sim::full::FullMethodResult],
    results: &[Vec<glad::sim::full::FullTripResult>],
    png: &std::path::Path,
) -> Result<()> {
    let table_png = png.with_file_name(format!(
        "{}-table.png",
        png.file_stem()
            .map_or("full".into(), |s| s.to_string_lossy())
    ));
    glad::picture::draw_table_i(
        &format!(
            "Full simulation on {}: mean utility ± std ({} trips, {} vehicles)",
            map.name, a.trials, a.vehicles
        ),
        table,
        &table_png,
    )?;
    eprintln!("wrote {}", table_png.display());
    let k = methods
        .iter()
        .position(|(m, _)| *m == Method::Glad)
        .unwrap_or(0);
    let trip = &results[k][0];
    let head = format!("{} trip 0", methods[k].0.label());
    let caption = glad::report::trip_caption(&head, a.seed, a.vehicles, trip);
    glad::picture::draw_full_trip(map, trip, &caption, png, 1600)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
