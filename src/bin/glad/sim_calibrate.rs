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
    let settings = settings(&a);
    let identities = bundles
        .iter()
        .map(|b| b.identity())
        .collect::<Result<Vec<_>, _>>()?;
    let run_line = settings.samples_line(&map.name, &identities);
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
        print!("{}", glad::report::merges_report(&map, merges));
    }
    if let (Some(p), false) = (&a.samples, a.refit) {
        std::fs::write(p, csv)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(png) = &a.png {
        glad::picture::draw_world_reliability(&fits, &map.name, a.vehicles, png)?;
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

/// What the run drives, from the options.
fn settings(a: &CalibrateArgs) -> glad::sim::full::calibration_run::CalibrationRun {
    glad::sim::full::calibration_run::CalibrationRun {
        vehicles: a.vehicles,
        speed: a.speed,
        seed: a.seed,
        trials: a.trials,
        max_seconds: a.max_seconds,
        route_spread: a.route_spread,
    }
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

/// Fits one bundle's world calibration on its probed merges, saves it into the bundle (printing
/// the fit unless `--json`), and appends the merges to the samples `csv`.
fn fit_and_save(
    a: &CalibrateArgs,
    map: &glad::map::Map,
    b: &glad::estimator::bundle::EstimatorBundle,
    merges: &[glad::sim::full::calibrate::ProbedMerge],
    csv: &mut String,
) -> Result<glad::estimator::world_calibration::WorldCalibration> {
    let id = b.identity()?;
    for m in merges {
        *csv += &m.csv_row(&id.kind);
        *csv += "\n";
    }
    let provenance = settings(a).provenance(&map.name, id);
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
        print!("{}", glad::report::fit_report(&c, &path));
    }
    Ok(c)
}

/// Drives the calibration trips ([`glad::sim::full::calibration_run::CalibrationRun::drive`]),
/// every merge probed by every bundle, with progress on stderr unless `--json`.
fn drive(
    a: &CalibrateArgs,
    map: &glad::map::Map,
    bundles: &[glad::estimator::bundle::EstimatorBundle],
    renderer: &glad::render::Renderer,
) -> Result<Vec<glad::sim::full::FullTripResult>> {
    use glad::estimator::SafetyEstimator;
    let req = glad::planner::ServiceRequest::paper().resolve(map)?;
    let estimators: Vec<&dyn SafetyEstimator> =
        bundles.iter().map(|b| b as &dyn SafetyEstimator).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let quiet = a.json;
    Ok(settings(a).drive(
        map,
        &req,
        &estimators,
        renderer,
        glad::parallel::default_threads(),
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
    )?)
}

/// The probed merges of each bundle read back from a `--samples` CSV, whose first line must be
/// this run's (`run_line`).
fn read_samples(
    path: &std::path::Path,
    run_line: &str,
    bundles: &[glad::estimator::bundle::EstimatorBundle],
) -> Result<Vec<Vec<glad::sim::full::calibrate::ProbedMerge>>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    let kinds: Vec<&str> = bundles.iter().map(|b| b.manifest.kind.as_str()).collect();
    glad::sim::full::calibration_run::parse_samples(&text, run_line, &kinds)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
