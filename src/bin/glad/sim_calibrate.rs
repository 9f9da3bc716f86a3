//! `glad sim calibrate`: fits each exported estimator's P(unsafe) to the outcomes of the world's
//! own merges (the paper's label: a contact, or another body within 1.0 m, in the 10 s from the
//! merge's beginning) — trips in which the ego drives a plan made with a random price on every
//! merge (`--route-spread`: the merges driven vary over the map's) and takes every merge while the
//! estimators are run on each merge's IM — and writes `world-calibration.json` into each bundle,
//! which `glad sim full`'s posterior pricing then uses. Prints the fit and how well each forecast
//! does; draws the reliability of both on the world's merges with `--png`.

use std::path::PathBuf;

use anyhow::Result;

/// Options of `glad sim calibrate`.
#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// OpenDRIVE file with POIs (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Exported estimators: `glad-train export --out DIR` (DIR/se-ann, DIR/se-svm) or one bundle.
    /// Each bundle's directory receives its `world-calibration.json`.
    #[arg(long)]
    estimator: PathBuf,
    /// Trips to drive (each meets about four merges on the built-in town).
    #[arg(long, default_value_t = 200)]
    trials: usize,
    /// Other vehicles on the map (the full simulation's must match).
    #[arg(long, default_value_t = 120)]
    vehicles: usize,
    /// Seed of the calibration trips: keep it apart from the evaluation's (`glad sim full`
    /// refuses a calibration fitted on its own seed).
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// The ego's cruise speed (m/s).
    #[arg(long, default_value_t = 8.0)]
    speed: f32,
    /// Before planning, each trip prices every merge of the map at a random risk of up to this
    /// many percent (at the posterior pricing's 150 a percent), so the route driven — and the
    /// merges the estimators are calibrated on — vary over the map's merges; 0 drives the
    /// shortest route every trip (TPAD's few merges, over and over).
    #[arg(long, default_value_t = 4.0)]
    route_spread: f64,
    /// Simulated seconds after which a trip is abandoned.
    #[arg(long, default_value_t = 900.0)]
    max_seconds: f64,
    /// Write the probed merges here as CSV (trip, estimator, the merge's lanes, P(unsafe), unsafe,
    /// what followed — contact time, smallest gap and when — and the ego's affordances as it
    /// began; a first comment line names the run's map, vehicles, speed, seed and trips and the
    /// bundles probed).
    #[arg(long)]
    samples: Option<PathBuf>,
    /// Refit from the probed merges of `--samples CSV` (written by an earlier run with the same
    /// flags, which are checked against its first line) instead of driving the trips again.
    #[arg(long, requires = "samples")]
    refit: bool,
    /// Draw the reliability on the world's merges here (PNG).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `glad sim calibrate`.
pub fn run(a: CalibrateArgs) -> Result<()> {
    use glad::sim::full::calibrate::{probed_merges, ProbedMerge};

    check(&a)?;
    let map = glad::map::Map::load_or_builtin(a.map.as_deref())?;
    let bundles = load_bundles(&a)?;
    let renderer = super::sim_full::renderer_at(&map, bundles[0].manifest.image_size)?;
    let run_line = run_line(&a, &map, &bundles)?;
    let start = std::time::Instant::now();
    let probed: Vec<Vec<ProbedMerge>> = if a.refit {
        let path = a
            .samples
            .as_ref()
            .expect("clap: --refit requires --samples");
        read_samples(path, &run_line, &bundles)?
    } else {
        let trips = drive(&a, &map, &bundles, &renderer)?;
        (0..bundles.len())
            .map(|k| probed_merges(&trips, k))
            .collect()
    };
    let seconds = start.elapsed().as_secs_f64();

    let mut fits = Vec::new();
    let mut csv = format!(
        "{run_line}\n{}\n",
        glad::sim::full::calibrate::samples_header()
    );
    for (b, merges) in bundles.iter().zip(probed) {
        let c = fit_and_save(&a, &map, b, &merges, &mut csv)?;
        fits.push((merges, c));
    }
    if let (false, Some((merges, _))) = (a.json, fits.first()) {
        print_merges(&map, merges);
    }
    if let (Some(p), false) = (&a.samples, a.refit) {
        std::fs::write(p, csv)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(png) = &a.png {
        draw_reliability(&fits, &map.name, a.vehicles, png)?;
        eprintln!("wrote {}", png.display());
    }
    if a.json {
        let out: Vec<_> = fits.iter().map(|(_, c)| c).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "calibrations": out,
                "seconds": seconds,
                "renderer": renderer.adapter(),
            }))?
        );
    } else if a.refit {
        println!(
            "refitted from the merges of {}",
            a.samples.as_ref().expect("refit").display()
        );
    } else {
        println!("{} trips in {seconds:.1} s", a.trials);
    }
    Ok(())
}

/// Refuses options that cannot make a calibration, before anything is loaded.
fn check(a: &CalibrateArgs) -> Result<()> {
    anyhow::ensure!(
        a.trials >= 2,
        "--trials must be at least 2 (the fit is scored on two folds)"
    );
    super::sim_full::check_trip(a.speed, a.max_seconds)?;
    anyhow::ensure!(
        (0.0..=100.0).contains(&a.route_spread),
        "--route-spread {}: a risk in percent, 0 to 100",
        a.route_spread
    );
    Ok(())
}

/// The bundles found under `--estimator`, all of one image size (one renderer probes them all).
fn load_bundles(a: &CalibrateArgs) -> Result<Vec<glad::estimator::bundle::EstimatorBundle>> {
    let device = glad::estimator::default_device();
    let found = glad::estimator::bundle::EstimatorBundle::load_all_for(
        &a.estimator,
        &device,
        &glad::sim::full::FullConfig::default().label,
    )?;
    let bundles: Vec<_> = [found.se_ann, found.se_svm].into_iter().flatten().collect();
    let size = bundles[0].manifest.image_size;
    for b in &bundles[1..] {
        anyhow::ensure!(
            b.manifest.image_size == size,
            "{}: {} px IMs, but {} takes {size} px; calibrate them apart",
            b.dir.display(),
            b.manifest.image_size,
            bundles[0].dir.display()
        );
    }
    Ok(bundles)
}

/// The samples file's first line: the run and the bundles probed (kind and head SHA-256), so
/// that a refit is of these.
fn run_line(
    a: &CalibrateArgs,
    map: &glad::map::Map,
    bundles: &[glad::estimator::bundle::EstimatorBundle],
) -> Result<String> {
    let mut line = format!(
        "# map={} vehicles={} speed={} seed={} trials={} max_seconds={} route_spread={}",
        map.name, a.vehicles, a.speed, a.seed, a.trials, a.max_seconds, a.route_spread
    );
    for b in bundles {
        let id = b.identity()?;
        line += &format!(" {}={:.16}", id.kind, id.head_sha256);
    }
    Ok(line)
}

/// Fits one bundle's world calibration on its probed merges, saves it into the bundle (printing
/// the fit unless `--json`), and appends the merges to the samples `csv`.
fn fit_and_save(
    a: &CalibrateArgs,
    map: &glad::map::Map,
    b: &glad::estimator::bundle::EstimatorBundle,
    merges: &[glad::sim::full::calibrate::ProbedMerge],
    csv: &mut String,
) -> Result<glad::estimator::world_calibration::WorldCalibration> {
    let glad::estimator::bundle::BundleIdentity {
        kind,
        encoder_sha256,
        head_sha256,
    } = b.identity()?;
    for m in merges {
        *csv += &m.csv_row(&kind);
        *csv += "\n";
    }
    let provenance = glad::estimator::world_calibration::CalibrationProvenance {
        kind,
        encoder_sha256,
        head_sha256,
        map: map.name.clone(),
        vehicles: a.vehicles,
        ego_speed_mps: a.speed,
        seed: a.seed,
        trips: a.trials,
        route_spread_percent: a.route_spread,
    };
    let gap_m = glad::sim::full::FullConfig::default().tmpud_gap_m;
    let Some(c) = glad::sim::full::calibrate::fit_world_calibration(merges, provenance, gap_m)
    else {
        anyhow::bail!(
            "{}: the {} trips met no merge to calibrate on",
            b.dir.display(),
            a.trials
        );
    };
    let path = c
        .save(&b.dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", b.dir.display()))?;
    // A shipped directory's checksum file lists the calibration: keep it true, or the bundle
    // would no longer load.
    if let Some(sums) = glad::estimator::checksums::refresh_for_bundle(&b.dir, &path)? {
        eprintln!("updated {}", sums.display());
    }
    if !a.json {
        print_fit(&c, &path);
    }
    Ok(c)
}

/// Drives the calibration trips: TPAD's plans, every merge probed by every bundle.
fn drive(
    a: &CalibrateArgs,
    map: &glad::map::Map,
    bundles: &[glad::estimator::bundle::EstimatorBundle],
    renderer: &glad::render::Renderer,
) -> Result<Vec<glad::sim::full::FullTripResult>> {
    use glad::estimator::SafetyEstimator;
    use glad::planner::Method;
    use glad::sim::full::{run_full, FullConfig, FullPerception};
    let req = glad::planner::ServiceRequest::paper().resolve(map)?;
    // The planner of `glad sim full`'s defaults: the posterior pricing's price of risk, legs by
    // the exact search (clingo may list another of equally short plans: other merges).
    let planner = glad::planner::Planner::with_risk_price(
        map,
        glad::planner::safety::RiskPricing::Posterior.default_risk_per_percent(),
    )
    .with_leg_solver(glad::planner::LegSolver::Search);
    let estimators: Vec<&dyn SafetyEstimator> =
        bundles.iter().map(|b| b as &dyn SafetyEstimator).collect();
    let cfg = FullConfig {
        vehicles: a.vehicles,
        ego_speed_mps: a.speed,
        max_seconds: a.max_seconds,
        ..Default::default()
    };
    let threads = glad::parallel::default_threads();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let quiet = a.json;
    Ok(run_full(
        &glad::sim::full::FullRun {
            map,
            planner: &planner,
            req: &req,
            cfg: &cfg,
        },
        &[(
            Method::Glad,
            FullPerception::Probe {
                estimators: &estimators,
                renderer,
                route_spread_percent: a.route_spread,
            },
        )],
        a.trials,
        a.seed,
        threads,
        &|| {
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if !quiet && (k * 10 / a.trials != (k - 1) * 10 / a.trials || k == a.trials) {
                eprintln!(
                    "calibration: {k}/{} trips, {:.0} s",
                    a.trials,
                    start.elapsed().as_secs_f64()
                );
            }
        },
    )?
    .swap_remove(0))
}

/// The probed merges of each bundle read back from a `--samples` CSV, whose first line must be
/// this run's (`run_line`).
fn read_samples(
    path: &std::path::Path,
    run_line: &str,
    bundles: &[glad::estimator::bundle::EstimatorBundle],
) -> Result<Vec<Vec<glad::sim::full::calibrate::ProbedMerge>>> {
    use glad::sim::full::calibrate::ProbedMerge;
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    let mut lines = text.lines();
    let first = lines.next().unwrap_or_default();
    anyhow::ensure!(
        first == run_line,
        "{}: written by another run (its first line is {first:?}, this run's {run_line:?})",
        path.display()
    );
    let header = lines.next().unwrap_or_default();
    let expected = glad::sim::full::calibrate::samples_header();
    anyhow::ensure!(
        header == expected,
        "{}: line 2 is {header:?}, not the header {expected:?} (truncated, written by an older \
         version, or not a --samples file)",
        path.display()
    );
    let mut out = vec![Vec::new(); bundles.len()];
    for (n, line) in lines.enumerate() {
        let Some((kind, m)) = ProbedMerge::parse_csv_row(line) else {
            anyhow::bail!(
                "{}: line {}: not a probed merge ({expected}): {line:?}",
                path.display(),
                n + 3
            );
        };
        if let Some(k) = bundles
            .iter()
            .position(|b| b.manifest.kind.as_str() == kind)
        {
            out[k].push(m);
        }
    }
    Ok(out)
}

/// Prints where the world's risk is: how many distinct merges the trips took, and the merges taken
/// at least 10 times by their unsafe share, the riskiest first (at most eight).
fn print_merges(map: &glad::map::Map, merges: &[glad::sim::full::calibrate::ProbedMerge]) {
    let mut per: std::collections::BTreeMap<
        (glad::map::LaneIdx, glad::map::LaneIdx),
        (usize, usize),
    > = Default::default();
    for m in merges {
        let e = per.entry(m.lanes).or_default();
        e.0 += 1;
        e.1 += m.unsafe_behavior() as usize;
    }
    let name = |i: glad::map::LaneIdx| {
        map.graph
            .lanes
            .get(i.index())
            .map_or(format!("lane {i}"), |l| l.name())
    };
    println!(
        "merges taken: {} of {} distinct merges; those taken at least 10 times, the riskiest first:",
        merges.len(),
        per.len()
    );
    let mut common: Vec<_> = per.iter().filter(|(_, &(n, _))| n >= 10).collect();
    common.sort_by(|x, y| {
        let share = |&(n, u): &(usize, usize)| u as f64 / n as f64;
        share(y.1).total_cmp(&share(x.1)).then(y.1 .0.cmp(&x.1 .0))
    });
    if common.is_empty() {
        println!("  (none: a calibration takes a few hundred trips)");
    }
    for ((from, to), (n, u)) in common.into_iter().take(8) {
        println!(
            "  {} → {}: {u} unsafe of {n} ({:.1} %)",
            name(*from),
            name(*to),
            100.0 * *u as f64 / *n as f64
        );
    }
}

/// Prints one estimator's fit and its forecast scores.
fn print_fit(c: &glad::estimator::world_calibration::WorldCalibration, path: &std::path::Path) {
    println!(
        "{}: {} merges, {} unsafe by the paper's label ({:.1} %)",
        c.provenance.kind,
        c.merges,
        c.unsafe_merges,
        100.0 * c.unsafe_share()
    );
    let f = &c.platt_fit;
    println!(
        "  Platt: P(unsafe in the world | p) = σ({:.3} (± {:.3}) · logit p {:+.3})",
        f.a, f.a_se, f.b
    );
    println!(
        "  used ({}): p = 0.1 → {:.4}, 0.5 → {:.4}, 0.9 → {:.4}",
        match c.model {
            glad::estimator::world_calibration::CalibrationModel::Platt => "Platt's scaling",
            glad::estimator::world_calibration::CalibrationModel::Constant =>
                "the unsafe share: the slope is under two standard errors or forecasts no better out of fold",
        },
        c.unsafe_probability(0.1),
        c.unsafe_probability(0.5),
        c.unsafe_probability(0.9)
    );
    println!("  forecast of the outcome        Brier   log loss  mean");
    for (name, s) in [
        ("raw P(unsafe)", &c.raw),
        ("Platt (out of fold)", &c.platt_out_of_fold),
        ("share (out of fold)", &c.constant_out_of_fold),
        ("share (in sample)", &c.constant),
    ] {
        println!(
            "  {name:<30} {:.4}  {:.4}    {:.3}",
            s.brier, s.log_loss, s.mean
        );
    }
    let r = &c.target_lane_gap;
    println!(
        "  TMPUD's rule (a vehicle within {} m in the target lane): flags {} merges, {} unsafe \
         (P = {:.4}); clears {}, {} unsafe (P = {:.4})",
        r.gap_m,
        r.flagged,
        r.flagged_unsafe,
        r.unsafe_probability(true),
        r.cleared,
        r.cleared_unsafe,
        r.unsafe_probability(false)
    );
    println!("  → {}", path.display());
}

/// The reliability on the world's merges: per estimator, the observed unsafe share in five bins
/// of equal count against the bin's mean P(unsafe), and the fitted map beside it.
fn draw_reliability(
    fits: &[(
        Vec<glad::sim::full::calibrate::ProbedMerge>,
        glad::estimator::world_calibration::WorldCalibration,
    )],
    map: &str,
    vehicles: usize,
    out: &std::path::Path,
) -> Result<()> {
    use glad::picture::lines::{draw_lines, LineSeries};
    const BINS: usize = 5;
    let mut series = Vec::new();
    for (k, (merges, c)) in fits.iter().enumerate() {
        let rows: Vec<(f64, bool)> = merges
            .iter()
            .map(|m| (m.p_unsafe, m.unsafe_behavior()))
            .collect();
        let observed: Vec<(f64, f64)> = glad::metrics::equal_count_bins(&rows, BINS)
            .iter()
            .map(|t| (t.mean_p(), t.unsafe_share()))
            .collect();
        series.push(LineSeries {
            name: format!(
                "{}: observed unsafe share (5 bins of equal count)",
                c.provenance.kind
            ),
            points: observed,
            colour: k,
            dashed: false,
        });
        series.push(LineSeries {
            name: format!("{}: fitted P(unsafe in the world | p)", c.provenance.kind),
            points: (0..=50)
                .map(|i| {
                    let p = i as f64 / 50.0;
                    (p, c.unsafe_probability(p))
                })
                .collect(),
            colour: k,
            dashed: true,
        });
    }
    draw_lines(
        &format!("Estimators on the world's merges ({map}, {vehicles} vehicles)"),
        "estimator's P(unsafe)",
        "P(unsafe within 10 s: contact or < 1.0 m)",
        &series,
        None,
        (900, 600),
        out,
    )?;
    Ok(())
}
