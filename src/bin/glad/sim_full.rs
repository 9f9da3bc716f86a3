//! `glad sim full`: the full simulation — loads the exported estimators, renders at their image
//! size, runs every method on the same traffic, and prints the paper's Table I (text or JSON) with a
//! Fig. 2-style picture of one trip.

use std::path::PathBuf;

use anyhow::Result;
use glad::planner::{LegSolver, Method};

/// Options of `glad sim full`.
#[derive(clap::Args)]
#[cfg_attr(not(all(feature = "render", feature = "estimator")), allow(dead_code))]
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
    /// How an estimate is priced: `posterior` — the estimator's P(unsafe) moved from its
    /// training prior to the world's share of unsafe merges (a contact, or another body within 1.0 m)
    /// (`--merge-unsafe-prior`), at the collision cost (150 a percent); `authors` — μ as
    /// estimated, at 500 a percent.
    #[arg(long, value_enum, default_value = "posterior")]
    pricing: glad::planner::safety::RiskPricing,
    /// The world's share of unsafe merges (default: measured at 120 vehicles).
    #[arg(long, default_value_t = glad::sim::MERGE_UNSAFE_SHARE_120)]
    merge_unsafe_prior: f64,
    /// Price of one percent of merge risk in the planning objective, overriding the pricing's
    /// own (posterior: 150; authors: 500; the paper's Eq. 1: 5).
    #[arg(long)]
    risk_per_percent: Option<u32>,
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

#[cfg(not(all(feature = "render", feature = "estimator")))]
pub fn run(_: FullArgs) -> Result<()> {
    anyhow::bail!(
        "glad sim full renders IMs and runs the exported estimators: build glad with \
         `--features render,estimator` (the quickstart's `cargo build -p glad -p collector -p trainer` does)"
    )
}

/// A renderer of the four cameras at `image_size` px on `map`.
#[cfg(all(feature = "render", feature = "estimator"))]
pub fn renderer_at(map: &glad::map::Map, image_size: u32) -> Result<glad::render::Renderer> {
    Ok(glad::render::Renderer::new(
        map,
        glad::render::CameraConfig {
            image_size,
            ..Default::default()
        },
    )?)
}

/// Runs `glad sim full`.
#[cfg(all(feature = "render", feature = "estimator"))]
pub fn run(a: FullArgs) -> Result<()> {
    use super::estimates::Estimates;
    use glad::estimator::bundle::EstimatorBundle;
    use glad::planner::Perception;
    use glad::sim::abstract_sim::UtilityWeights;
    use glad::sim::full::{run_full_trips, summarise_full_all, FullConfig, FullPerception};

    anyhow::ensure!(a.trials >= 1, "--trials must be at least 1");
    anyhow::ensure!(
        a.speed > 0.5 && a.speed.is_finite(),
        "--speed {} m/s: the ego needs a cruise speed above 0.5 m/s",
        a.speed
    );
    anyhow::ensure!(a.max_seconds > 0.0, "--max-seconds must be positive");
    let shard = a.shard.unwrap_or(glad::sim::full::Shard::WHOLE);
    anyhow::ensure!(
        a.shard.is_none() || a.shard_out.is_some(),
        "--shard needs --shard-out FILE (where the shard's trips go, for glad sim merge-full)"
    );
    let trips = shard.block(a.trials);
    anyhow::ensure!(
        (0.0..1.0).contains(&a.merge_unsafe_prior),
        "--merge-unsafe-prior {}: a share in [0, 1)",
        a.merge_unsafe_prior
    );
    let risk_per_percent = a
        .risk_per_percent
        .unwrap_or(a.pricing.default_risk_per_percent());
    let map = glad::map::Map::load_or_builtin(a.map.as_deref())?;
    let req = glad::planner::ServiceRequest::paper().resolve(&map)?;
    let planner =
        glad::planner::Planner::with_risk_price(&map, risk_per_percent).with_leg_solver(a.solver);
    let device = glad::estimator::default_device();
    let (ann, svm) = match &a.estimator {
        Estimates::Oracle => (None, None),
        Estimates::Bundles(dir) => {
            let found = EstimatorBundle::load_all(dir, &device)?;
            (found.se_ann, found.se_svm)
        }
    };
    let oracle = a.estimator == Estimates::Oracle;
    // The IM size; none for the oracle, which renders nothing.
    let size = ann.as_ref().or(svm.as_ref()).map(|b| b.manifest.image_size);
    if let (Some(x), Some(y)) = (&ann, &svm) {
        anyhow::ensure!(
            x.manifest.image_size == y.manifest.image_size,
            "{}: SE-ANN takes {} px IMs but SE-SVM {} px; export both from one features file",
            a.estimator,
            x.manifest.image_size,
            y.manifest.image_size
        );
    }
    let renderer = size.map(|s| renderer_at(&map, s)).transpose()?;
    let adapter = renderer.as_ref().map(|r| r.adapter());
    let calibration = |b: &Option<EstimatorBundle>| -> Result<_> {
        let Some(b) = b else { return Ok(None) };
        let c = b.world_calibration((&map.name, a.vehicles), a.seed)?;
        if a.pricing == glad::planner::safety::RiskPricing::Posterior && !a.json {
            match &c {
                Some(c) => eprintln!(
                    "{}: priced by its world calibration ({} merges, {} unsafe, seed {}; \
                     P(unsafe in the world) = σ({:.3}·logit p {:+.3}))",
                    b.manifest.kind.as_str(),
                    c.merges,
                    c.unsafe_merges,
                    c.provenance.seed,
                    c.platt.a,
                    c.platt.b
                ),
                None => eprintln!(
                    "{}: no world calibration in {} (`glad sim calibrate` fits one): P(unsafe) \
                     moved to a prior of {}",
                    b.manifest.kind.as_str(),
                    b.dir.display(),
                    a.merge_unsafe_prior
                ),
            }
        }
        Ok(c)
    };
    let (ann_cal, svm_cal) = (calibration(&ann)?, calibration(&svm)?);
    let wanted = |m: Method| a.methods.is_empty() || a.methods.contains(&m);
    let mut methods: Vec<(Method, FullPerception<'_>)> = Vec::new();
    fn vision<'a>(
        b: &'a Option<EstimatorBundle>,
        renderer: Option<&'a glad::render::Renderer>,
        calibration: &'a Option<glad::estimator::world_calibration::WorldCalibration>,
    ) -> Option<FullPerception<'a>> {
        Some(FullPerception::Vision {
            estimator: b.as_ref()?,
            renderer: renderer?,
            calibration: calibration.as_ref(),
        })
    }
    for m in Method::ALL.into_iter().filter(|&m| wanted(m)) {
        let p = match m.perception() {
            Some(Perception::SeAnn) if oracle => Some(FullPerception::Oracle),
            Some(Perception::SeAnn) => vision(&ann, renderer.as_ref(), &ann_cal),
            Some(Perception::SeSvm) if oracle => None,
            Some(Perception::SeSvm) => vision(&svm, renderer.as_ref(), &svm_cal),
            Some(Perception::TargetLaneGap) => Some(FullPerception::TargetLaneGap),
            None => Some(FullPerception::None),
        };
        match p {
            Some(p) => methods.push((m, p)),
            None if oracle => eprintln!("{}: does not run with the oracle", m.label()),
            None => eprintln!("{}: no bundle for it in {}", m.label(), a.estimator),
        }
    }
    let cfg = FullConfig {
        vehicles: a.vehicles,
        ego_speed_mps: a.speed,
        max_seconds: a.max_seconds,
        pricing: a.pricing,
        merge_unsafe_prior: a.merge_unsafe_prior,
        ..Default::default()
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let progress = Progress::new(methods.len() * trips.len(), a.json);
    let start = std::time::Instant::now();
    let results = run_full_trips(
        &map,
        &planner,
        &req,
        &methods,
        trips.clone(),
        a.seed,
        &cfg,
        threads,
        &|| progress.tick(),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    progress.finish();
    let w = UtilityWeights::default();
    let runs: Vec<(Method, &[glad::sim::full::FullTripResult])> = methods
        .iter()
        .zip(&results)
        .map(|((m, _), r)| (*m, r.as_slice()))
        .collect();
    let table = summarise_full_all(&runs, &w);
    if let Some(out) = &a.shard_out {
        let mut settings = glad::sim::full::RunSettings::new();
        for (k, v) in [
            ("map", serde_json::json!(map.name)),
            ("estimator", serde_json::json!(a.estimator.to_string())),
            ("image_size", serde_json::json!(size)),
            ("renderer", serde_json::json!(adapter)),
            ("vehicles", serde_json::json!(a.vehicles)),
            ("seed", serde_json::json!(a.seed)),
            ("speed", serde_json::json!(a.speed)),
            ("max_seconds", serde_json::json!(a.max_seconds)),
            ("solver", serde_json::json!(a.solver)),
            ("pricing", serde_json::json!(a.pricing)),
            (
                "merge_unsafe_prior",
                serde_json::json!(a.merge_unsafe_prior),
            ),
            ("risk_per_percent", serde_json::json!(risk_per_percent)),
            (
                "world_calibration",
                serde_json::json!([&ann_cal, &svm_cal].map(|c| c.as_ref().map(|c| c.platt))),
            ),
        ] {
            settings.insert(k.into(), v);
        }
        let file = glad::sim::full::ShardFile::new(
            shard,
            a.trials,
            settings,
            methods.iter().map(|(m, _)| *m).collect(),
            &results,
            seconds,
        );
        let tmp = out.with_extension("json.tmp");
        std::fs::write(&tmp, serde_json::to_string_pretty(&file)?)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", tmp.display()))?;
        std::fs::rename(&tmp, out)?;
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
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": table,
                "trials": trips.len(),
                "vehicles": a.vehicles,
                "image_size": size,
                "seconds": seconds,
                "renderer": adapter,
                "pricing": a.pricing,
                "world_calibration": {
                    "se-ann": ann_cal.as_ref().map(|c| (c.platt, c.merges, c.unsafe_merges, c.provenance.seed)),
                    "se-svm": svm_cal.as_ref().map(|c| (c.platt, c.merges, c.unsafe_merges, c.provenance.seed)),
                },
            }))?
        );
    } else {
        let run = super::output::FullRun {
            map_name: &map.name,
            trials: trips.len(),
            vehicles: a.vehicles,
            rendering: size.zip(adapter),
            seconds,
        };
        let order: Vec<Method> = methods.iter().map(|(m, _)| *m).collect();
        super::output::print_full(&run, &table, &order);
    }
    if let Some(png) = &a.png {
        draw(&a, &map, &methods, &table, &results, png)?;
    }
    Ok(())
}

/// Trips done so far, on stderr: on a terminal one line that updates, in a log a line every tenth
/// of the run; nothing with `--json`.
#[cfg(all(feature = "render", feature = "estimator"))]
struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    quiet: bool,
    tty: bool,
    start: std::time::Instant,
}

#[cfg(all(feature = "render", feature = "estimator"))]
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
#[cfg(all(feature = "render", feature = "estimator"))]
fn draw(
    a: &FullArgs,
    map: &glad::map::Map,
    methods: &[(Method, glad::sim::full::FullPerception<'_>)],
    table: &[glad::sim::full::FullMethodResult],
    results: &[Vec<glad::sim::full::FullTripResult>],
    png: &std::path::Path,
) -> Result<()> {
    use glad::picture::bars::{draw_bars, BarGroup};
    use glad::sim::full::authors_table_i;
    let groups: Vec<BarGroup> = table
        .iter()
        .zip(methods)
        .map(|(r, (m, _))| BarGroup {
            label: r.method.label().to_owned(),
            values: vec![
                (r.utility_mean, r.utility_std),
                (authors_table_i(*m).map_or(0.0, |t| t.utility), 0.0),
            ],
        })
        .collect();
    let table_png = png.with_file_name(format!(
        "{}-table.png",
        png.file_stem()
            .map_or("full".into(), |s| s.to_string_lossy())
    ));
    draw_bars(
        &format!(
            "Full simulation on {}: mean utility ± std ({} trips, {} vehicles)",
            map.name, a.trials, a.vehicles
        ),
        "utility",
        &["ours", "paper (Table I)"],
        &groups,
        &table_png,
    )?;
    eprintln!("wrote {}", table_png.display());
    let k = methods
        .iter()
        .position(|(m, _)| *m == Method::Glad)
        .unwrap_or(0);
    let trip = &results[k][0];
    let head = format!("{} trip 0", methods[k].0.label());
    let caption = super::output::trip_caption(&head, a.seed, a.vehicles, trip);
    glad::picture::draw_full_trip(map, trip, &caption, png, 1600)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
