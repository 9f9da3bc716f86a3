//! `glad plan`: plans a service request with the layered planner and prints or draws the plan; with
//! `--estimator`, drives it once through traffic with the GLAD loop.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use glad::map::Map;
use glad::planner::{Method, Planner, ResolvedRequest, ServiceRequest};

/// Options of `glad plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// OpenDRIVE file with a POI file beside it (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Service request TOML (default: the paper's request).
    #[arg(long)]
    request: Option<PathBuf>,
    /// Planning method.
    #[arg(long, value_enum, default_value = "glad")]
    method: Method,
    /// Leg solver: clingo on the ASP program, or the exact search over the same model (the same
    /// optimum, no grounding).
    #[arg(long, value_enum, default_value = "clingo")]
    solver: glad::planner::LegSolver,
    /// Drive the plan through traffic with the GLAD loop: an exported estimator (a bundle, or
    /// `glad-train export`'s directory) on rendered IMs before each merge, or `oracle` (a copy
    /// of the world runs each merge ahead).
    #[arg(long)]
    estimator: Option<super::estimates::Estimates>,
    /// Seed of the traffic for `--estimator`.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Other vehicles for `--estimator`.
    #[arg(long, default_value_t = 120)]
    vehicles: usize,
    /// How `--estimator`'s estimates are priced (as in `glad sim full`).
    #[command(flatten)]
    pricing: super::pricing::PricingArgs,
    /// Draw the chosen plan on the map here (with `--estimator`: the trip driven).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `glad plan`.
pub fn run(a: PlanArgs) -> Result<()> {
    let map = Map::load_or_builtin(a.map.as_deref())?;
    let req = match &a.request {
        Some(p) => ServiceRequest::load(p)?,
        None => ServiceRequest::paper(),
    };
    let request_name = a
        .request
        .as_deref()
        .map_or("the paper's request".into(), |p| p.display().to_string());
    let resolved = req.resolve(&map).with_context(|| request_name.clone())?;
    if let Some(est) = &a.estimator {
        return drive(&a, &map, &resolved, &request_name, est);
    }
    let planner = Planner::new(&map).with_leg_solver(a.solver);
    let start = Instant::now();
    let plan = planner
        .plan(&resolved, a.method, &Default::default())
        .map_err(|e| anyhow::anyhow!("{request_name}: {}", planner.describe(&e)))?;
    let seconds = start.elapsed().as_secs_f64();
    let names: Vec<&str> = plan
        .service
        .order
        .iter()
        .map(|&t| req.tasks[t].name.as_str())
        .collect();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&plan)?);
    } else {
        print!(
            "{}",
            glad::report::plan_report(&map, &req, &resolved, a.method, &plan, &names, seconds)
        );
    }
    if let Some(png) = &a.png {
        let caption = format!(
            "{} on {}: {} → {} → {}\n{:.0} m, {} turns, {} preference(s) violated; colours: legs, rings: merges",
            a.method.label(),
            map.name,
            req.start,
            names.join(" → "),
            req.destination,
            plan.cost.distance,
            plan.cost.turns,
            plan.violations
        );
        glad::picture::draw_plan(&map, &plan, &caption, png, 1600)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}

/// Drives the request once through traffic with the GLAD loop, priced as `glad sim full` prices
/// (`--pricing`: by default through the bundle's world calibration), and prints what happened.
fn drive(
    a: &PlanArgs,
    map: &Map,
    req: &ResolvedRequest,
    request_name: &str,
    estimator: &super::estimates::Estimates,
) -> Result<()> {
    use super::estimates::Estimates;
    use glad::estimator::bundle::EstimatorBundle;
    use glad::sim::full::loaded::{head_for, perception_with};
    use glad::sim::full::{run_trip_from_first_plan, FullConfig, FullPerception, FullSimError};
    a.pricing.check()?;
    let planner =
        Planner::with_risk_price(map, a.pricing.risk_per_percent()).with_leg_solver(a.solver);
    let cfg = FullConfig {
        vehicles: a.vehicles,
        pricing: a.pricing.pricing,
        unseen: a.pricing.unseen,
        merge_unsafe_prior: a.pricing.merge_unsafe_prior,
        ..Default::default()
    };
    let device = glad::estimator::default_device();
    let bundle: EstimatorBundle;
    let calibration;
    let renderer;
    let perception = match estimator {
        Estimates::Oracle => FullPerception::Oracle,
        Estimates::Bundles(dir) => {
            let found = EstimatorBundle::load_all_for(
                dir,
                &device,
                &glad::sim::full::FullConfig::default().label,
            )?;
            bundle = head_for(a.method, found)
                .ok_or_else(|| anyhow::anyhow!("{}: no estimator bundle in it", dir.display()))?;
            renderer = super::sim_full::renderer_at(map, bundle.manifest.image_size)?;
            calibration =
                a.pricing
                    .world_calibration(map, a.vehicles, a.seed, Some(&bundle), a.json)?;
            perception_with(a.method, &bundle, &renderer, calibration.as_ref())
        }
    };
    let (plan, trip) = run_trip_from_first_plan(
        &glad::sim::full::FullRun {
            map,
            planner: &planner,
            req,
            cfg: &cfg,
        },
        a.method,
        &perception,
        a.seed,
    )
    .map_err(|e| match e {
        FullSimError::Solve(e) => {
            anyhow::anyhow!("{request_name}: {}", planner.describe(&e))
        }
        e @ (FullSimError::Motion(_) | FullSimError::Render(_)) => anyhow::Error::new(e),
    })?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "plan": plan, "trip": trip }))?
        );
    } else {
        print!(
            "{}",
            glad::report::trip_report(&glad::report::DrivenTrip {
                map,
                req,
                method: a.method,
                plan: &plan,
                estimator: &estimator.to_string(),
                vehicles: a.vehicles,
                seed: a.seed,
                trip: &trip,
            })
        );
    }
    if let Some(png) = &a.png {
        let head = format!("{} with {estimator}", a.method.label());
        let caption = glad::report::trip_caption(&head, a.seed, a.vehicles, &trip);
        glad::picture::draw_full_trip(map, &trip, &caption, png, 1600)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
