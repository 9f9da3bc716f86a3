//! `glad sim full`: the full simulation from the command line — loads the exported estimators,
//! renders at their image size, runs every method on the same traffic, and prints the paper's
//! Table I (text or JSON) with a Fig. 5-style picture of one trip.

use std::path::PathBuf;

use anyhow::Result;

/// Options of `glad sim full`.
#[cfg_attr(not(all(feature = "render", feature = "estimator")), allow(dead_code))]
pub struct FullArgs {
    /// Map (default: the built-in town).
    pub map: Option<PathBuf>,
    /// Price of one percent of merge risk.
    pub risk_per_percent: u32,
    /// Who solves the legs.
    pub solver: glad::planner::LegSolver,
    /// Trials per method.
    pub trials: usize,
    /// Other vehicles.
    pub vehicles: usize,
    /// Exported estimators: a bundle, or a directory with `se-ann/` and `se-svm/`.
    pub estimator: PathBuf,
    /// Seed.
    pub seed: u64,
    /// Ego cruise speed (m/s).
    pub speed: f32,
    /// Simulated seconds before a trip is abandoned.
    pub max_seconds: f64,
    /// Methods to run (all when empty).
    pub methods: Vec<glad::planner::Method>,
    /// Print JSON.
    pub json: bool,
    /// Picture of trial 0 of GLAD.
    pub png: Option<PathBuf>,
}

#[cfg(not(all(feature = "render", feature = "estimator")))]
pub fn run(_: FullArgs) -> Result<()> {
    anyhow::bail!(
        "glad sim full renders IMs and runs the exported estimators: build glad with \
         `--features render,estimator` (the quickstart's `cargo build -p glad -p collector -p trainer` does)"
    )
}

/// Loads `dir/se-ann` and `dir/se-svm` (or `dir` alone as the SE-ANN slot when it is one bundle).
#[cfg(all(feature = "render", feature = "estimator"))]
fn load_bundles(
    dir: &std::path::Path,
    device: &burn::prelude::Device,
) -> Result<(
    Option<glad::estimator::bundle::EstimatorBundle>,
    Option<glad::estimator::bundle::EstimatorBundle>,
)> {
    use glad::estimator::bundle::EstimatorBundle;
    use glad::estimator::manifest::{bundle_dirs, EstimatorKind};
    let (mut ann, mut svm) = (None, None);
    for d in bundle_dirs(dir)? {
        let b = EstimatorBundle::load(&d, device)?;
        match b.manifest.kind {
            EstimatorKind::SeAnn => ann = Some(b),
            EstimatorKind::SeSvm => svm = Some(b),
        }
    }
    Ok((ann, svm))
}

#[cfg(all(feature = "render", feature = "estimator"))]
pub fn run(a: FullArgs) -> Result<()> {
    use glad::planner::Method;
    use glad::sim::abstract_sim::UtilityWeights;
    use glad::sim::full::{authors_table_i, run_full, summarise_full, FullConfig, FullPerception};
    use std::sync::atomic::{AtomicUsize, Ordering};

    anyhow::ensure!(a.trials >= 1, "--trials must be at least 1");
    anyhow::ensure!(
        a.speed > 0.5 && a.speed.is_finite(),
        "--speed {} m/s: the ego needs a cruise speed above 0.5 m/s",
        a.speed
    );
    anyhow::ensure!(a.max_seconds > 0.0, "--max-seconds must be positive");
    let map = glad::map::Map::load_or_builtin(a.map.as_deref())?;
    let req = glad::planner::ServiceRequest::paper().resolve(&map)?;
    let planner =
        glad::planner::Planner::with_risk_price(&map, a.risk_per_percent).with_leg_solver(a.solver);
    let device = glad::estimator::default_device();
    let (ann, svm) = load_bundles(&a.estimator, &device)?;
    let size = ann
        .as_ref()
        .or(svm.as_ref())
        .map(|b| b.manifest.image_size)
        .expect("one bundle");
    if let (Some(x), Some(y)) = (&ann, &svm) {
        anyhow::ensure!(
            x.manifest.image_size == y.manifest.image_size,
            "{}: SE-ANN takes {} px IMs but SE-SVM {} px; export both from one features file",
            a.estimator.display(),
            x.manifest.image_size,
            y.manifest.image_size
        );
    }
    let renderer = glad::render::Renderer::new(
        &map,
        glad::render::CameraConfig {
            image_size: size,
            ..Default::default()
        },
    )?;
    let wanted = |m: Method| a.methods.is_empty() || a.methods.contains(&m);
    let mut methods: Vec<(Method, FullPerception<'_>)> = Vec::new();
    fn vision<'a>(
        b: &'a Option<glad::estimator::bundle::EstimatorBundle>,
        renderer: &'a glad::render::Renderer,
    ) -> Option<FullPerception<'a>> {
        b.as_ref().map(|b| FullPerception::Vision {
            estimator: b,
            renderer,
        })
    }
    for m in Method::ALL.into_iter().filter(|&m| wanted(m)) {
        let p = match m {
            Method::Glad | Method::Mini => vision(&ann, &renderer),
            Method::GladSvm => vision(&svm, &renderer),
            Method::Tmpud => Some(FullPerception::TargetLaneGap),
            Method::Tpad => Some(FullPerception::None),
        };
        match p {
            Some(p) => methods.push((m, p)),
            None => eprintln!(
                "{}: no bundle for it in {}",
                m.label(),
                a.estimator.display()
            ),
        }
    }
    let cfg = FullConfig {
        vehicles: a.vehicles,
        ego_speed_mps: a.speed,
        max_seconds: a.max_seconds,
        ..Default::default()
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let total = methods.len() * a.trials;
    let done = AtomicUsize::new(0);
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let start = std::time::Instant::now();
    let results = run_full(
        &map,
        &planner,
        &req,
        &methods,
        a.trials,
        a.seed,
        &cfg,
        threads,
        &|| {
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            if a.json {
                return;
            }
            // On a terminal one line that updates; in a log a line every tenth of the run.
            let secs = start.elapsed().as_secs_f64();
            if tty {
                eprint!("\rfull simulation: {k}/{total} trips, {secs:.0} s");
            } else if k * 10 / total != (k - 1) * 10 / total || k == total {
                eprintln!("full simulation: {k}/{total} trips, {secs:.0} s");
            }
        },
    )?;
    let seconds = start.elapsed().as_secs_f64();
    if !a.json && tty {
        eprintln!();
    }
    let w = UtilityWeights::default();
    let table: Vec<_> = methods
        .iter()
        .zip(&results)
        .map(|((m, _), r)| summarise_full(*m, r, &w))
        .collect();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "results": table,
                "trials": a.trials,
                "vehicles": a.vehicles,
                "image_size": size,
                "seconds": seconds,
                "renderer": renderer.adapter(),
            }))?
        );
    } else {
        println!(
            "collide: a contact within 10 s of a merge (in the utility); junction: other contacts a trip (not)"
        );
        println!(
            "full simulation on {}: {} trials per method, {} vehicles, IMs at {size} px on {}, {seconds:.0} s",
            map.name,
            a.trials,
            a.vehicles,
            renderer.adapter()
        );
        println!(
            "{:<9} {:>16} {:>8} {:>7} {:>8} {:>8} {:>7} {:>8} {:>8} {:>9}   paper (utility, cost, pref, safe)",
            "method", "utility", "cost", "pref", "safe", "collide", "merges", "replans", "timeout", "junction"
        );
        for (r, (m, _)) in table.iter().zip(&methods) {
            let paper = authors_table_i(*m).map_or(String::new(), |(u, c, p, s)| {
                format!("{u:.1}, {c:.1}, {p:.1}, {s:.1}")
            });
            println!(
                "{:<9} {:>8.1} ± {:<6.0} {:>8.1} {:>7.1} {:>8.1} {:>8.3} {:>7.2} {:>8.2} {:>8.2} {:>9.2}   {paper}",
                r.method,
                r.utility_mean,
                r.utility_std,
                r.cost,
                r.pref,
                r.safe,
                r.collision_rate,
                r.merges_mean,
                r.replans_mean,
                r.timed_out_rate,
                r.other_contacts_mean
            );
        }
    }
    if let Some(png) = &a.png {
        // Table I as bars: our utility ± std beside the paper's, per method.
        use glad::picture::bars::{draw_bars, BarGroup};
        let groups: Vec<BarGroup> = table
            .iter()
            .zip(&methods)
            .map(|(r, (m, _))| BarGroup {
                label: r.method.clone(),
                values: vec![
                    (r.utility_mean, r.utility_std),
                    (authors_table_i(*m).map_or(0.0, |t| t.0), 0.0),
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
        let caption = format!(
            "{} trip 0 (seed {}), {} vehicles: {:.0} m, {} merges, {} replans, collision: {}\n\
             blue: first plan · orange: driven · green ring: merged · red cross: replanned instead",
            methods[k].0.label(),
            a.seed,
            a.vehicles,
            trip.distance,
            trip.merges,
            trip.replans,
            trip.collision
        );
        glad::picture::draw_full_trip(&map, trip, &caption, png, 1600)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}

/// Options of `glad plan --estimator`.
#[cfg_attr(not(all(feature = "render", feature = "estimator")), allow(dead_code))]
pub struct TripArgs<'a> {
    /// The map.
    pub map: &'a glad::map::Map,
    /// The request.
    pub req: &'a glad::planner::ResolvedRequest,
    /// The planner.
    pub planner: &'a glad::planner::Planner<'a>,
    /// The method.
    pub method: glad::planner::Method,
    /// A bundle directory, or `oracle`.
    pub estimator: &'a str,
    /// Traffic seed.
    pub seed: u64,
    /// Other vehicles.
    pub vehicles: usize,
    /// Print JSON.
    pub json: bool,
    /// Picture of the trip.
    pub png: Option<&'a std::path::Path>,
    /// The plan before any estimate.
    pub plan: &'a glad::planner::ChosenPlan,
}

#[cfg(not(all(feature = "render", feature = "estimator")))]
pub fn plan_trip(_: TripArgs<'_>) -> Result<()> {
    anyhow::bail!(
        "glad plan --estimator drives the plan with rendered IMs: build glad with \
         `--features render,estimator` (the quickstart's build does)"
    )
}

/// Drives the plan once through traffic with the GLAD loop and prints what happened.
#[cfg(all(feature = "render", feature = "estimator"))]
pub fn plan_trip(a: TripArgs<'_>) -> Result<()> {
    use glad::sim::full::{run_trip, FullConfig, FullPerception};
    let cfg = FullConfig {
        vehicles: a.vehicles,
        ..Default::default()
    };
    let device = glad::estimator::default_device();
    let bundle;
    let renderer;
    let perception = if a.estimator == "oracle" {
        FullPerception::Oracle
    } else {
        let dir = std::path::Path::new(a.estimator);
        let (ann, svm) = load_bundles(dir, &device)?;
        bundle = match a.method {
            glad::planner::Method::GladSvm => svm.or(ann),
            _ => ann.or(svm),
        }
        .expect("one bundle");
        renderer = glad::render::Renderer::new(
            a.map,
            glad::render::CameraConfig {
                image_size: bundle.manifest.image_size,
                ..Default::default()
            },
        )?;
        FullPerception::Vision {
            estimator: &bundle,
            renderer: &renderer,
        }
    };
    let trip = run_trip(a.map, a.planner, a.req, a.method, &perception, &cfg, a.seed)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "plan": a.plan, "trip": trip }))?
        );
    } else {
        let names = |order: &[usize]| -> Vec<String> {
            order
                .iter()
                .map(|&t| a.req.request.tasks[t].name.clone())
                .collect()
        };
        println!(
            "{} plan before any estimate: {} ({}), {:.0} m",
            a.method.label(),
            names(&a.plan.service.order).join(" → "),
            a.plan.service.pois.join(", "),
            a.plan.cost.distance
        );
        println!(
            "driven with {} among {} vehicles (seed {}):",
            a.estimator, a.vehicles, a.seed
        );
        for m in &trip.merge_events {
            println!(
                "  {} {} → {}: μ {} → {}",
                m.step.behavior.name(),
                a.map.graph.lanes[m.step.from].name(),
                a.map.graph.lanes[m.step.to].name(),
                m.mu.map_or("—".into(), |x| format!("{x:.2}")),
                if m.taken { "merged" } else { "replanned" }
            );
        }
        println!(
            "{:.0} m in {:.0} s, {} merges, {} replans, {} preference(s) violated, collision: {}{}",
            trip.distance,
            trip.seconds,
            trip.merges,
            trip.replans,
            trip.violations,
            trip.collision,
            if trip.timed_out {
                " (abandoned at the time limit)"
            } else {
                ""
            }
        );
    }
    if let Some(png) = a.png {
        let caption = format!(
            "{} with {} (seed {}), {} vehicles: {:.0} m, {} merges, {} replans, collision: {}\n\
             blue: first plan · orange: driven · green ring: merged · red cross: replanned instead",
            a.method.label(),
            a.estimator,
            a.seed,
            a.vehicles,
            trip.distance,
            trip.merges,
            trip.replans,
            trip.collision
        );
        glad::picture::draw_full_trip(a.map, &trip, &caption, png, 1600)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
