//! glad-train end to end on a tiny real dataset (rendered by the collector): pretrain with
//! checkpoints and resume, features readable by h5py, learning curves, bundle export and eval — and
//! clear errors for a features file of the wrong width, a bundle whose encoder was swapped, and a
//! truncated record.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Mutex, MutexGuard, OnceLock};

use collector::config::{CollectConfig, Preset};
use collector::run::{run, RunOptions, Shard};

/// Held while this test process has an HDF5 file open, and while it forks a child.
///
/// HDF5 opens its files without `O_CLOEXEC` and locks them with `flock`: a child spawned by one
/// test while another test's collection is writing inherits that descriptor, and with it the
/// lock, for as long as the child runs, so the writing test's own `glad-train` then finds its
/// dataset locked (EAGAIN). Tests run on parallel threads, so fork and in-process HDF5 take turns.
static HDF5_OR_FORK: Mutex<()> = Mutex::new(());

fn hdf5_or_fork() -> MutexGuard<'static, ()> {
    HDF5_OR_FORK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Runs `cmd` to completion; only its spawn waits for in-process HDF5 work to finish.
fn output(cmd: &mut Command) -> Output {
    let child = {
        let _turn = hdf5_or_fork();
        cmd.stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {cmd:?}: {e}"))
    };
    child.wait_with_output().unwrap()
}

fn train(args: &[&str]) -> Output {
    output(Command::new(env!("CARGO_BIN_EXE_glad-train")).args(args))
}

/// `glad-train pretrain --data DATA --out OUT` and `extra`.
fn pretrain(data: &Path, out: &Path, extra: &[&str]) -> Output {
    let (data, out) = (data.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["pretrain", "--data", data, "--out", out];
    args.extend_from_slice(extra);
    train(&args)
}

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "glad-train failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn fails(o: Output) -> String {
    assert!(
        !o.status.success(),
        "expected failure:\n{}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `count` instances at `image_size` px with segmentation, collection seed `seed`, collected for
/// real into `dir/name`.
fn collect(dir: &Path, name: &str, count: u64, seed: u64, image_size: u32) -> PathBuf {
    let mut cfg = CollectConfig::preset(Preset::Quick);
    cfg.collect.count = count;
    cfg.collect.seed = seed;
    cfg.collect.segmentation = true;
    cfg.camera.image_size = image_size;
    let out = dir.join(name);
    let _turn = hdf5_or_fork();
    run(RunOptions {
        map: &glad::map::Map::builtin(),
        config: &cfg,
        out: &out,
        shard: Shard::WHOLE,
        threads: 2,
        resume: false,
        progress: false,
        stop_after_parts: None,
    })
    .unwrap();
    out
}

/// 48 instances at 64 px, collection seed 3.
fn tiny_dataset(dir: &Path) -> PathBuf {
    collect(dir, "tiny.h5", 48, 3, 64)
}

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("GLAD_PYTHON") {
        return p.into();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python")
}

/// The directory of the run the stage tests share (under cargo's scratch directory for
/// integration tests), emptied once per test process.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pipeline-run");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// The tiny dataset every stage starts from.
fn dataset() -> &'static Path {
    static DATA: OnceLock<PathBuf> = OnceLock::new();
    DATA.get_or_init(|| tiny_dataset(run_dir()))
}

/// The pretraining stage: two epochs, then one more on `--resume`; its directory and the resumed
/// run's log.
fn pretrained() -> &'static (PathBuf, String) {
    static PRE: OnceLock<(PathBuf, String)> = OnceLock::new();
    PRE.get_or_init(|| {
        let data_s = dataset().to_str().unwrap();
        let pre = run_dir().join("pretrain");
        let pre_s = pre.to_str().unwrap();
        ok(train(&[
            "pretrain", "--data", data_s, "--out", pre_s, "--epochs", "2", "--batch", "8",
        ]));
        let log = ok(train(&[
            "pretrain", "--data", data_s, "--out", pre_s, "--epochs", "3", "--batch", "8",
            "--resume",
        ]));
        (pre, log)
    })
}

/// The features stage: the dataset through the pretrained encoder.
fn features() -> &'static Path {
    static FEATS: OnceLock<PathBuf> = OnceLock::new();
    FEATS.get_or_init(|| {
        let (d, data_s) = (run_dir(), dataset().to_str().unwrap());
        let pre = &pretrained().0;
        let enc = pre.join("encoder.bpk");
        let feats = d.join("features.h5");
        ok(train(&[
            "features",
            "--data",
            data_s,
            "--encoder",
            enc.to_str().unwrap(),
            "--out",
            feats.to_str().unwrap(),
            "--batch",
            "16",
        ]));
        feats
    })
}

/// The curves stage: both heads and the ceiling at two fractions (the encoder saw the scored
/// instances, so with `--allow-leak`).
fn curves() -> &'static Path {
    static CURVES: OnceLock<PathBuf> = OnceLock::new();
    CURVES.get_or_init(|| {
        let feats = features();
        let curves = run_dir().join("curves");
        ok(train(&[
            "curves",
            "--allow-leak",
            "--features",
            feats.to_str().unwrap(),
            "--out",
            curves.to_str().unwrap(),
            "--sixths",
            "3,6",
            "--epochs",
            "3",
            "--hidden",
            "32",
        ]));
        curves
    })
}

/// The export stage: both heads' bundles.
fn bundles() -> &'static Path {
    static BUNDLES: OnceLock<PathBuf> = OnceLock::new();
    BUNDLES.get_or_init(|| {
        let (d, feats) = (run_dir(), features());
        let enc = pretrained().0.join("encoder.bpk");
        let bundles = d.join("bundles");
        ok(train(&[
            "export",
            "--allow-leak",
            "--features",
            feats.to_str().unwrap(),
            "--encoder",
            enc.to_str().unwrap(),
            "--out",
            bundles.to_str().unwrap(),
            "--epochs",
            "3",
            "--hidden",
            "32",
        ]));
        bundles
    })
}

/// Copies the files of directory `from` into a new directory `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// Pretraining keeps a checkpoint per epoch and its outputs, resumes after the last finished
/// epoch, is a function of its seed, and refuses to resume with other options.
#[test]
fn pretraining_checkpoints_resumes_and_repeats_by_seed() {
    let (d, data_s) = (run_dir(), dataset().to_str().unwrap());
    let (pre, log) = pretrained();
    let pre_s = pre.to_str().unwrap();
    for f in [
        "epoch-001/model.bpk",
        "epoch-002/optim.bin",
        "epoch-002/state.toml",
        "loss.png",
        "loss.csv",
        "encoder.bpk",
    ] {
        assert!(pre.join(f).exists(), "{f} missing");
    }
    // Same seed, same bytes: two fresh one-epoch runs write the same encoder record (burn's
    // random parameter ids are replaced by stable ones in finished artefacts).
    let encoder_of_a_run = |name: &str| {
        let out = d.join(name);
        ok(train(&[
            "pretrain",
            "--data",
            data_s,
            "--out",
            out.to_str().unwrap(),
            "--epochs",
            "1",
            "--batch",
            "8",
        ]));
        std::fs::read(out.join("encoder.bpk")).unwrap()
    };
    assert!(
        encoder_of_a_run("again-1") == encoder_of_a_run("again-2"),
        "pretraining is not a function of its seed"
    );
    assert!(log.contains("resuming after epoch 2"), "{log}");
    assert!(
        !log.contains("epoch 1/3") && log.contains("epoch 3/3"),
        "{log}"
    );
    let csv = std::fs::read_to_string(pre.join("loss.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    // Resuming with other options is refused rather than silently mixed.
    let err = fails(train(&[
        "pretrain", "--data", data_s, "--out", pre_s, "--epochs", "4", "--batch", "4", "--resume",
    ]));
    assert!(err.contains("other options"), "{err}");
}

/// A fine-tune (`--init-encoder`) starts from the given encoder and records it, with what that
/// encoder saw: scoring the parent's pretraining set through the fine-tuned encoder is refused as
/// a leak although the fine-tune itself never saw those instances.
#[test]
fn a_fine_tune_keeps_its_parents_record_and_the_leak_check_reads_it() {
    let d = run_dir();
    let parent = pretrained().0.join("encoder.bpk");
    let other = collect(d, "fine-tune-set.h5", 16, 1_003, 64);
    let out = d.join("fine-tune");
    let parent_s = parent.to_str().unwrap();
    let log = ok(pretrain(
        &other,
        &out,
        &["--epochs", "1", "--batch", "8", "--init-encoder", parent_s],
    ));
    assert!(log.contains("fine-tuning the encoder of"), "{log}");
    let record = std::fs::read_to_string(out.join("encoder.toml")).unwrap();
    let sha = glad::estimator::bundle::file_sha256(&parent).unwrap();
    assert!(
        record.contains(&sha) && record.contains("tiny.h5") && record.contains("fine-tune-set.h5"),
        "{record}"
    );
    // Not the parent's weights any more, and not a fresh network's either.
    let fresh = d.join("fine-tune-fresh");
    ok(pretrain(&other, &fresh, &["--epochs", "1", "--batch", "8"]));
    let bytes = |p: &Path| std::fs::read(p.join("encoder.bpk")).unwrap();
    assert!(bytes(&out) != std::fs::read(&parent).unwrap() && bytes(&out) != bytes(&fresh));
    // The parent saw the tiny dataset's 48 instances: scoring them is a leak.
    let feats = d.join("fine-tune-features.h5");
    ok(train(&[
        "features",
        "--data",
        dataset().to_str().unwrap(),
        "--encoder",
        out.join("encoder.bpk").to_str().unwrap(),
        "--out",
        feats.to_str().unwrap(),
    ]));
    let err = fails(train(&[
        "curves",
        "--features",
        feats.to_str().unwrap(),
        "--out",
        d.join("fine-tune-curves").to_str().unwrap(),
    ]));
    assert!(err.contains("48 scored instances"), "{err}");
    // Resuming from another starting point is refused; a file that is no encoder is named.
    let err = fails(pretrain(
        &other,
        &out,
        &["--epochs", "2", "--batch", "8", "--resume"],
    ));
    assert!(err.contains("other options"), "{err}");
    let junk = d.join("not-an-encoder.bpk");
    std::fs::write(&junk, b"junk").unwrap();
    let err = fails(pretrain(
        &other,
        &d.join("fine-tune-junk"),
        &["--epochs", "1", "--init-encoder", junk.to_str().unwrap()],
    ));
    assert!(err.contains("not-an-encoder.bpk"), "{err}");
}

/// The features file is readable by h5py.
#[test]
fn features_are_readable_by_h5py() {
    let feats = features();
    let code = format!(
        "import h5py; f = h5py.File('{}', 'r'); print(f['features'].shape, f['label'].shape, f['behavior'].shape, f.attrs['encoder_sha256'][:8])",
        feats.display()
    );
    let o = output(Command::new(python()).args(["-c", &code]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).starts_with("(48, 2048) (48,) (48,)"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Curves are refused while the encoder saw the scored instances, then scored with the leak
/// flagged: both heads and the perception ceiling on both splits.
#[test]
fn curves_refuse_a_leak_then_score_both_heads_and_the_ceiling() {
    let (d, feats) = (run_dir(), features());
    let refused = d.join("curves-refused");
    // The encoder was pretrained on the very instances it would be scored on: refused, then
    // scored anyway with --allow-leak, flagged.
    let curves = &refused;
    let err = fails(train(&[
        "curves",
        "--features",
        feats.to_str().unwrap(),
        "--out",
        curves.to_str().unwrap(),
    ]));
    assert!(
        err.contains("the encoder saw what it would be scored on")
            && err.contains("48 scored instances"),
        "{err}"
    );
    assert!(!curves.join("curves.json").exists());

    let curves = self::curves();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(curves.join("curves.json")).unwrap())
            .unwrap();
    let points = json["points"].as_array().unwrap();
    // 2 heads × 2 splits × 2 fractions, and the perception ceiling on the same splits and
    // fractions (the features' source dataset is found and its affordances read).
    assert_eq!(points.len(), 12);
    let ceiling: Vec<_> = points.iter().filter(|p| p["head"] == "ceiling").collect();
    assert_eq!(ceiling.len(), 4);
    for p in &ceiling {
        let head_point = points
            .iter()
            .find(|q| {
                q["head"] == "se-svm" && q["split"] == p["split"] && q["sixths"] == p["sixths"]
            })
            .unwrap();
        assert_eq!(
            p["test_len"], head_point["test_len"],
            "one split serves both"
        );
    }
    for p in points {
        let f1 = p["f1"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f1));
        let c = &p["confusion"];
        let total: u64 = ["tp", "tn", "fp", "fn"]
            .iter()
            .map(|k| c[k].as_u64().unwrap())
            .sum();
        assert_eq!(total, p["test_len"].as_u64().unwrap());
    }
    assert!(curves.join("f1-curves.png").exists() && curves.join("curves.csv").exists());
    assert_eq!(
        json["leak"]["shared_instances"], 48,
        "the allowed leak is recorded"
    );
    assert_eq!(
        json["input"]["direction"], true,
        "the heads get the direction"
    );
    assert_eq!(json["input"]["encoder_features"], 2048);
}

/// Exported bundles hold their files with one mode, score on a dataset, report the ceiling and
/// load as the planner's estimator.
#[test]
fn exported_bundles_score_and_load_as_the_planners_estimator() {
    let (data, bundles) = (dataset(), bundles());
    let data_s = data.to_str().unwrap();
    for head in ["se-ann", "se-svm"] {
        let b = bundles.join(head);
        for f in [
            "estimator.toml",
            "encoder.bpk",
            "head.bpk",
            "weights.safetensors",
            "calibration.json",
            "reliability.png",
        ] {
            assert!(b.join(f).exists(), "{head}/{f} missing");
        }
        // Every file of a bundle has the same mode (the umask's), so that a bundle exported on a
        // shared cluster can be read by everyone the others can; a temporary file's 0600 would not.
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = |f: &str| std::fs::metadata(b.join(f)).unwrap().permissions().mode() & 0o777;
            for f in [
                "encoder.bpk",
                "head.bpk",
                "weights.safetensors",
                "calibration.json",
            ] {
                assert_eq!(
                    mode(f),
                    mode("estimator.toml"),
                    "{head}/{f}: mode {:o}",
                    mode(f)
                );
            }
        }
        let cal: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(b.join("calibration.json")).unwrap())
                .unwrap();
        let brier = cal["brier"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&brier), "{cal}");
        assert_eq!(cal["bins"].as_array().unwrap().len(), 10);
        let out = ok(train(&[
            "eval",
            "--estimator",
            b.to_str().unwrap(),
            "--data",
            data_s,
            "--json",
        ]));
        let start = out.find('{').unwrap();
        let end = out.rfind('}').unwrap();
        let v: serde_json::Value = serde_json::from_str(&out[start..=end]).unwrap();
        for k in ["f1", "precision", "recall", "accuracy"] {
            assert!(v[k].as_f64().unwrap() >= 0.0, "{k}");
        }
        assert_eq!(v["instances"].as_u64(), Some(48));
        // eval reports the perception ceiling measured at export on the bundle's test rows.
        assert_eq!(
            v["includes_training_rows"], true,
            "the bundle's own dataset is flagged"
        );
        let c = v["test_split_ceiling"]["f1"].as_f64().expect("a ceiling");
        assert!((0.0..=1.0).contains(&c), "{v}");
        // The core library loads the bundle as the planner's SafetyEstimator: μ = 1 − P(unsafe).
        {
            use glad::estimator::SafetyEstimator;
            let device = glad::estimator::default_device();
            let est = glad::estimator::bundle::EstimatorBundle::load(&b, &device).unwrap();
            let file = glad::dataset::DatasetFile::open(data).unwrap();
            let im = file.read_im(0).unwrap();
            let side = file.behaviors().unwrap()[0];
            let merge_side = if side == 0 {
                glad::trial::MergeSide::Left
            } else {
                glad::trial::MergeSide::Right
            };
            let mu = est.estimate(&im, 64, merge_side);
            let p = est.unsafe_probability(&[&im], &[side])[0] as f64;
            assert!(
                (0.0..=1.0).contains(&mu) && (mu - (1.0 - p)).abs() < 1e-9,
                "{mu} {p}"
            );
            assert_eq!(est.name(), head);
            // The merge direction is an input: the same pictures, asked about the other side,
            // reach the head as another input (the head's first layer sees the one-hot).
            assert!(est.manifest.direction_input);
            assert_eq!(est.manifest.head_input_len(), est.manifest.feature_len + 2);
            let other = est.unsafe_probability(&[&im], &[1 - side])[0] as f64;
            assert!(other.is_finite() && (0.0..=1.0).contains(&other));
        }
        let m = glad::estimator::manifest::EstimatorManifest::load(&b).unwrap();
        let h: u64 = [
            &m.histograms.tp,
            &m.histograms.tn,
            &m.histograms.fp,
            &m.histograms.fn_,
        ]
        .iter()
        .flat_map(|c| c.iter())
        .sum();
        assert_eq!(h as usize, m.provenance.test_len);
    }
}

/// Bundles shipped beside one shared encoder (`DIR/encoder.bpk`, `DIR/se-ann/`, `DIR/se-svm/`)
/// with a `SHA256SUMS` over every file load and estimate as the exported ones do; a changed byte
/// in the shared encoder is refused by name before any weight is read.
#[test]
fn bundles_sharing_one_encoder_load_and_are_checked_by_their_checksums() {
    use glad::estimator::checksums::write_checksums;
    let (d, data, bundles) = (run_dir(), dataset(), bundles());
    let shipped = d.join("shipped");
    let mut files = vec![PathBuf::from("encoder.bpk")];
    for head in ["se-ann", "se-svm"] {
        copy_dir(&bundles.join(head), &shipped.join(head));
        std::fs::remove_file(shipped.join(head).join("encoder.bpk")).unwrap();
        for f in std::fs::read_dir(shipped.join(head)).unwrap() {
            files.push(Path::new(head).join(f.unwrap().file_name()));
        }
    }
    std::fs::copy(
        bundles.join("se-ann/encoder.bpk"),
        shipped.join("encoder.bpk"),
    )
    .unwrap();
    write_checksums(&shipped, &files).unwrap();
    let device = glad::estimator::default_device();
    let file = glad::dataset::DatasetFile::open(data).unwrap();
    let im = file.read_im(0).unwrap();
    for head in ["se-ann", "se-svm"] {
        let exported =
            glad::estimator::bundle::EstimatorBundle::load(&bundles.join(head), &device).unwrap();
        let shared =
            glad::estimator::bundle::EstimatorBundle::load(&shipped.join(head), &device).unwrap();
        assert_eq!(
            exported.unsafe_probability(&[&im], &[0]),
            shared.unsafe_probability(&[&im], &[0]),
            "{head}"
        );
    }
    let mut enc = std::fs::read(shipped.join("encoder.bpk")).unwrap();
    let k = enc.len() / 2;
    enc[k] ^= 1;
    std::fs::write(shipped.join("encoder.bpk"), &enc).unwrap();
    let Err(err) = glad::estimator::bundle::EstimatorBundle::load(&shipped.join("se-ann"), &device)
    else {
        panic!("a changed encoder is refused");
    };
    let err = err.to_string();
    assert!(
        err.contains("encoder.bpk") && err.contains("SHA256SUMS"),
        "{err}"
    );
}

/// The full simulation runs with an exported SE-ANN, reproducibly, and its world calibration is
/// fitted, checked and priced.
#[test]
fn the_full_simulation_runs_and_calibrates_an_exported_se_ann() {
    let (d, bundles) = (run_dir(), bundles());
    // The full simulation with the exported SE-ANN: the IM rendered before each merge at the
    // bundle's 64 px, the estimate remembered and the service replanned; reproducible by seed.
    {
        use glad::planner::{LegSolver, Method, Planner, ServiceRequest};
        use glad::sim::full::{run_full, FullConfig, FullPerception, FullRun};
        let map = glad::map::Map::builtin();
        let req = ServiceRequest::paper().resolve(&map).unwrap();
        let planner = Planner::with_risk_price(&map, 20).with_leg_solver(LegSolver::Search);
        let device = glad::estimator::default_device();
        // A copy of the bundle: the world calibration is written into its directory.
        let own = d.join("sim-se-ann");
        copy_dir(&bundles.join("se-ann"), &own);
        let est = glad::estimator::bundle::EstimatorBundle::load(&own, &device).unwrap();
        let renderer = glad::render::Renderer::new(
            &map,
            glad::render::CameraConfig {
                image_size: 64,
                ..Default::default()
            },
        )
        .unwrap();
        let cfg = FullConfig {
            vehicles: 20,
            max_seconds: 400.0,
            ..Default::default()
        };
        let run = |threads| {
            run_full(
                &FullRun {
                    map: &map,
                    planner: &planner,
                    req: &req,
                    cfg: &cfg,
                },
                &[
                    (
                        Method::Glad,
                        FullPerception::Vision {
                            estimator: &est,
                            renderer: &renderer,
                            calibration: None,
                        },
                    ),
                    (Method::Tpad, FullPerception::None),
                ],
                1,
                5,
                threads,
                &|| {},
            )
            .unwrap()
        };
        let a = run(2);
        let (glad_trip, tpad_trip) = (&a[0][0], &a[1][0]);
        assert!(!glad_trip.merge_events.is_empty(), "{glad_trip:?}");
        for e in &glad_trip.merge_events {
            let mu = e.mu.expect("GLAD estimates every merge");
            assert!((0.0..=1.0).contains(&mu));
        }
        assert!(tpad_trip
            .merge_events
            .iter()
            .all(|e| e.mu.is_none() && e.taken));
        assert!(glad_trip.totals.distance > 300.0 && tpad_trip.totals.distance > 300.0);
        assert_eq!(a, run(1), "the full simulation is not reproducible");

        // The world calibration: TPAD's trips with every merge probed by the bundle (the merges
        // are TPAD's own, taken whatever the estimate), the fit written beside the bundle and
        // read back through its checks, then used by the posterior pricing.
        use glad::estimator::world_calibration::CalibrationProvenance;
        use glad::sim::full::calibrate::{fit_world_calibration, probed_merges};
        let probed: [&dyn glad::estimator::SafetyEstimator; 1] = [&est];
        let probe = FullPerception::Probe {
            estimators: &probed,
            renderer: &renderer,
            route_spread_percent: 0.0,
        };
        let cal_trips = run_full(
            &FullRun {
                map: &map,
                planner: &planner,
                req: &req,
                cfg: &cfg,
            },
            &[(Method::Tpad, probe)],
            2,
            11,
            2,
            &|| {},
        )
        .unwrap()
        .swap_remove(0);
        let plain = run_full(
            &FullRun {
                map: &map,
                planner: &planner,
                req: &req,
                cfg: &cfg,
            },
            &[(Method::Tpad, FullPerception::None)],
            2,
            11,
            2,
            &|| {},
        )
        .unwrap()
        .swap_remove(0);
        for (probed_trip, plain_trip) in cal_trips.iter().zip(&plain) {
            assert_eq!(probed_trip.probes.len(), probed_trip.merge_events.len());
            assert!(probed_trip.merge_events.iter().all(|e| e.taken));
            // Probing changes nothing the ego does.
            assert_eq!(
                (
                    probed_trip.totals.distance,
                    &probed_trip.collisions,
                    probed_trip.totals.merges
                ),
                (
                    plain_trip.totals.distance,
                    &plain_trip.collisions,
                    plain_trip.totals.merges
                )
            );
        }
        let merges = probed_merges(&cal_trips, 0);
        assert_eq!(
            merges.len(),
            cal_trips
                .iter()
                .map(|t| t.totals.merges as usize)
                .sum::<usize>()
        );
        assert!(!merges.is_empty());
        let glad::estimator::bundle::BundleIdentity {
            kind,
            encoder_sha256,
            head_sha256,
        } = est.identity().unwrap();
        let cal = fit_world_calibration(
            &merges,
            CalibrationProvenance {
                kind,
                encoder_sha256,
                head_sha256,
                map: map.name.clone(),
                vehicles: cfg.vehicles,
                ego_speed_mps: cfg.ego_speed_mps,
                seed: 11,
                trips: 2,
                route_spread_percent: 0.0,
            },
            cfg.tmpud_gap_m,
        )
        .unwrap();
        cal.save(&est.dir).unwrap();
        assert_eq!(
            est.world_calibration((&map.name, 20), 5).unwrap(),
            Some(cal.clone())
        );
        let err = est
            .world_calibration((&map.name, 20), 11)
            .unwrap_err()
            .to_string();
        assert!(err.contains("seed 11"), "{err}");
        let err = est
            .world_calibration((&map.name, 120), 5)
            .unwrap_err()
            .to_string();
        assert!(err.contains("with 120"), "{err}");
        // GLAD priced by a calibration: each μ is 1 − P(unsafe in the world | the raw estimate);
        // the raw estimate of the same first merge is μ as estimated (the authors' pricing). A
        // steep hand-made scaling over a world with almost no unsafe merges: unseen ones are priced at
        // ≈ 0.1 %, which rounds to no risk, so the first plan and its first merge are the same.
        use glad::estimator::world_calibration::{CalibrationModel, PlattScaling};
        let glad_trip =
            |cfg: &FullConfig, c: &glad::estimator::world_calibration::WorldCalibration| {
                let perception = FullPerception::Vision {
                    estimator: &est,
                    renderer: &renderer,
                    calibration: Some(c),
                };
                run_full(
                    &FullRun {
                        map: &map,
                        planner: &planner,
                        req: &req,
                        cfg,
                    },
                    &[(Method::Glad, perception)],
                    1,
                    5,
                    1,
                    &|| {},
                )
                .unwrap()
                .swap_remove(0)
            };
        let scaling = PlattScaling {
            a: 0.5,
            b: -1.0,
            a_se: 0.1,
        };
        let steep = glad::estimator::world_calibration::WorldCalibration {
            platt: scaling,
            model: CalibrationModel::Platt,
            platt_fit: scaling,
            merges: 1000,
            unsafe_merges: 0,
            ..cal.clone()
        };
        let calibrated = glad_trip(&cfg, &steep);
        let raw = glad_trip(
            &FullConfig {
                pricing: glad::planner::safety::RiskPricing::Authors,
                ..cfg
            },
            &steep,
        );
        let first = calibrated[0].merge_events[0];
        let first_raw = raw[0].merge_events[0].mu.unwrap();
        assert_eq!(
            first.at, raw[0].merge_events[0].at,
            "the first merge is met as before"
        );
        let expected = 1.0 - steep.unsafe_probability(1.0 - first_raw);
        assert!(
            (first.mu.unwrap() - expected).abs() < 1e-9,
            "{first:?} vs {expected}"
        );
        // Merges not yet estimated carry the world's share: where 30 % of merges are unsafe,
        // GLAD's first plan takes fewer merges than TPAD's shortest one (under the authors'
        // Algorithm 1 an unseen merge is free).
        let risky_world = glad::estimator::world_calibration::WorldCalibration {
            merges: 1000,
            unsafe_merges: 300,
            ..steep.clone()
        };
        assert!((risky_world.unseen_merge_probability() - 0.3).abs() < 0.01);
        let wary = glad_trip(&cfg, &risky_world);
        assert!(
            wary[0].totals.merges < tpad_trip.totals.merges,
            "GLAD {} merges, TPAD {}",
            wary[0].totals.merges,
            tpad_trip.totals.merges
        );
        std::fs::remove_file(
            est.dir
                .join(glad::estimator::world_calibration::WORLD_CALIBRATION_FILE),
        )
        .unwrap();
    }
}

/// The training notebook reads the run's curves, bundles and loss.
#[test]
fn the_training_notebook_reads_the_run() {
    let d = run_dir();
    let _ = (curves(), bundles(), pretrained());
    let nb = Path::new(env!("CARGO_MANIFEST_DIR")).join("../notebooks/02_training.ipynb");
    let executed = d.join("executed.ipynb");
    let o = output(
        Command::new(python().with_file_name("jupyter"))
            .args([
                "nbconvert",
                "--to",
                "notebook",
                "--execute",
                "--ExecutePreprocessor.timeout=300",
                "--output",
            ])
            .arg(&executed)
            .arg(&nb)
            .env("GLAD_RUN", d),
    );
    assert!(
        o.status.success(),
        "notebook failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        std::fs::read_to_string(&executed)
            .unwrap()
            .matches("image/png")
            .count()
            >= 3,
        "the notebook drew too few figures"
    );
}

/// A swapped encoder, a truncated head, a features file of the wrong width and features of
/// another encoder are refused with the file named.
#[test]
fn damaged_bundles_and_features_are_refused() {
    let (d, data_s) = (run_dir(), dataset().to_str().unwrap());
    let (pre, bundles, feats) = (&pretrained().0, bundles(), features());
    // A bundle whose encoder is not the one its head was trained on.
    let swapped = d.join("swapped");
    std::fs::create_dir_all(&swapped).unwrap();
    for f in ["estimator.toml", "head.bpk", "weights.safetensors"] {
        std::fs::copy(bundles.join("se-ann").join(f), swapped.join(f)).unwrap();
    }
    std::fs::copy(pre.join("epoch-001/model.bpk"), swapped.join("encoder.bpk")).unwrap();
    let err = fails(train(&[
        "eval",
        "--estimator",
        swapped.to_str().unwrap(),
        "--data",
        data_s,
    ]));
    assert!(
        err.contains("encoder.bpk") && err.contains("not the encoder"),
        "{err}"
    );

    // A truncated head record.
    let cut = d.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    for f in ["estimator.toml", "encoder.bpk", "head.bpk"] {
        std::fs::copy(bundles.join("se-svm").join(f), cut.join(f)).unwrap();
    }
    let head = std::fs::read(cut.join("head.bpk")).unwrap();
    std::fs::write(cut.join("head.bpk"), &head[..head.len() / 2]).unwrap();
    let err = fails(train(&[
        "eval",
        "--estimator",
        cut.to_str().unwrap(),
        "--data",
        data_s,
    ]));
    assert!(err.contains("head.bpk"), "{err}");

    // A features file of the wrong width.
    let bad = d.join("bad.h5");
    {
        let _turn = hdf5_or_fork();
        let f = hdf5::File::create(&bad).unwrap();
        f.new_dataset_builder()
            .with_data(&ndarray::Array2::<f32>::zeros((4, 100)))
            .create("features")
            .unwrap();
        let kind: hdf5::types::VarLenUnicode = "glad-features".parse().unwrap();
        f.new_attr::<hdf5::types::VarLenUnicode>()
            .create("kind")
            .unwrap()
            .write_scalar(&kind)
            .unwrap();
        f.new_attr::<u32>()
            .create("image_size")
            .unwrap()
            .write_scalar(&64u32)
            .unwrap();
    }
    let err = fails(train(&[
        "curves",
        "--features",
        bad.to_str().unwrap(),
        "--out",
        d.join("c2").to_str().unwrap(),
    ]));
    assert!(err.contains("bad.h5") && err.contains("100 wide"), "{err}");

    // Features from a dataset whose encoder differs from the one given to export.
    let err = fails(train(&[
        "export",
        "--allow-leak",
        "--features",
        feats.to_str().unwrap(),
        "--encoder",
        pre.join("epoch-001/model.bpk").to_str().unwrap(),
        "--out",
        d.join("b2").to_str().unwrap(),
    ]));
    assert!(
        err.contains("not the one the features were extracted with"),
        "{err}"
    );
}

/// The leak-free protocol end to end: pretraining on another collection seed with `--held-out`
/// leaves out the scored dataset's instances and its cross-road test roads, records it, and the
/// curves then score without a flag.
#[test]
fn pretraining_held_out_from_the_scored_dataset_scores_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scored = tiny_dataset(d);
    let own = collect(d, "pretrain-set.h5", 48, 1003, 64);
    let pre = d.join("pretrain");
    let log = ok(pretrain(
        &own,
        &pre,
        &[
            "--held-out",
            scored.to_str().unwrap(),
            "--epochs",
            "1",
            "--batch",
            "8",
        ],
    ));
    assert!(log.contains("held out"), "{log}");
    let record = std::fs::read_to_string(pre.join("encoder.toml")).unwrap();
    assert!(
        record.contains("held_out") && record.contains("tiny.h5"),
        "{record}"
    );
    let feats = d.join("features.h5");
    let enc = pre.join("encoder.bpk");
    ok(train(&[
        "features",
        "--data",
        scored.to_str().unwrap(),
        "--encoder",
        enc.to_str().unwrap(),
        "--out",
        feats.to_str().unwrap(),
    ]));
    let curves = d.join("curves");
    let out = ok(train(&[
        "curves",
        "--features",
        feats.to_str().unwrap(),
        "--out",
        curves.to_str().unwrap(),
        "--sixths",
        "6",
        "--epochs",
        "1",
        "--hidden",
        "8",
        "--no-ceiling",
    ]));
    assert!(
        !out.contains("WARNING") && !out.contains("warning"),
        "{out}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(curves.join("curves.json")).unwrap())
            .unwrap();
    assert!(json["leak"].is_null());
    assert_eq!(json["points"].as_array().unwrap().len(), 4);
}

/// The perception ceiling alone: every split and sixth, JSON with F1 in range, from the affordances
/// of a dataset whose images are too small for the encoder — which `pretrain` and `features` refuse
/// up front, naming the smallest size.
#[test]
fn the_ceiling_reads_affordances_and_small_images_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), "small.h5", 60, 5, 32);
    let data_s = data.to_str().unwrap();
    let out = ok(train(&["ceiling", "--data", data_s, "--json"]));
    let json: serde_json::Value =
        serde_json::from_str(&out[out.find('{').unwrap()..=out.rfind('}').unwrap()]).unwrap();
    assert_eq!(json["inputs"], 41, "40 affordances and the direction");
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 12);
    for p in points {
        let f1 = p["f1"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f1), "{p}");
        assert_eq!(p["head"], "ceiling");
    }
    for model in ["ann", "svm"] {
        ok(train(&[
            "ceiling", "--data", data_s, "--model", model, "--sixths", "6", "--epochs", "2",
            "--hidden", "16",
        ]));
    }

    let err = fails(train(&[
        "pretrain",
        "--data",
        data_s,
        "--out",
        dir.path().join("p").to_str().unwrap(),
        "--epochs",
        "1",
    ]));
    assert!(
        err.contains("small.h5") && err.contains("32 px") && err.contains("at least 33 px"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let err = fails(train(&[
        "features",
        "--data",
        data_s,
        "--encoder",
        "x.bpk",
        "--out",
        dir.path().join("f.h5").to_str().unwrap(),
    ]));
    assert!(err.contains("at least 33 px"), "{err}");
}

#[test]
fn missing_and_broken_datasets_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.h5");
    let err = fails(pretrain(&missing, &dir.path().join("o"), &[]));
    assert!(err.contains("nope.h5"), "{err}");
    let junk = dir.path().join("junk.h5");
    std::fs::write(&junk, b"not hdf5").unwrap();
    let err = fails(train(&[
        "features",
        "--data",
        junk.to_str().unwrap(),
        "--encoder",
        "x.bpk",
        "--out",
        dir.path().join("f.h5").to_str().unwrap(),
    ]));
    assert!(err.contains("junk.h5"), "{err}");
}

/// `--label-weight`: the merge label of the pretraining set's own instances as a third target —
/// its loss is logged per epoch, it reaches the encoder (other weights than at 0), the record
/// says it was used, and a weight that is not a number ≥ 0 is refused before any training.
#[test]
fn pretraining_with_the_label_target_records_and_trains_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = tiny_dataset(d);
    let run = |name: &str, weight: &str| {
        let out = d.join(name);
        let log = ok(pretrain(
            &data,
            &out,
            &["--epochs", "1", "--batch", "8", "--label-weight", weight],
        ));
        (out, log)
    };
    let (with, log) = run("with-label", "0.5");
    // The label's loss is logged with its weight, whatever its value: one epoch of six batches can
    // end on either side of 1.
    assert!(log.contains(", label ") && log.contains("× 0.5)"), "{log}");
    let csv = std::fs::read_to_string(with.join("loss.csv")).unwrap();
    assert!(
        csv.starts_with("epoch,loss,segmentation,affordance,label\n"),
        "{csv}"
    );
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let label: f64 = row[4].parse().unwrap();
    assert!(label.is_finite() && label > 0.0, "{csv}");
    // The total is the weighted sum of the three.
    let parts: Vec<f64> = row[1..4].iter().map(|v| v.parse().unwrap()).collect();
    assert!(
        (parts[0] - (parts[1] + parts[2] + 0.5 * label)).abs() < 1e-3,
        "{csv}"
    );
    let record = std::fs::read_to_string(with.join("encoder.toml")).unwrap();
    assert!(record.contains("label_weight = 0.5"), "{record}");

    let (without, _) = run("without-label", "0");
    let csv0 = std::fs::read_to_string(without.join("loss.csv")).unwrap();
    assert!(csv0.lines().nth(1).unwrap().ends_with(','), "{csv0}");
    assert!(
        std::fs::read(with.join("encoder.bpk")).unwrap()
            != std::fs::read(without.join("encoder.bpk")).unwrap(),
        "the label target did not reach the encoder"
    );
    let err = fails(pretrain(
        &data,
        &d.join("bad"),
        &["--epochs", "1", "--label-weight=-1"],
    ));
    assert!(err.contains("--label-weight"), "{err}");
}

/// `glad sim calibrate` and a `glad sim full` shard, each killed at moments spread over its run
/// and rerun, end in the uninterrupted run's world calibration and shard file (run times aside):
/// both write their output whole (a temporary renamed into place), so a killed run leaves the
/// old file or none, and a rerun recomputes the same.
#[test]
fn calibrate_and_full_shards_killed_and_rerun_give_the_same_outputs() {
    const MOMENTS: [f64; 6] = [0.2, 0.45, 0.7, 0.9, 0.35, 0.6];
    let bundles = bundles();
    let glad = common::binary("glad");
    let d = run_dir().join("killed-sims");
    let _ = std::fs::remove_dir_all(&d);
    let copy = |name: &str| {
        let dir = d.join(name);
        for head in ["se-ann", "se-svm"] {
            copy_dir(&bundles.join(head), &dir.join(head));
        }
        dir
    };
    let calibrate = |dir: &Path| {
        let mut c = Command::new(&glad);
        c.args(["sim", "calibrate", "--estimator"])
            .arg(dir)
            .args(["--trials", "2", "--vehicles", "20", "--max-seconds", "200"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let full = |dir: &Path, out: &Path| {
        let mut c = Command::new(&glad);
        c.args(["sim", "full", "--estimator"])
            .arg(dir)
            .args([
                "--trials",
                "2",
                "--vehicles",
                "20",
                "--max-seconds",
                "200",
                "--methods",
                "glad,tpad",
                "--shard",
                "0/1",
                "--shard-out",
            ])
            .arg(out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let untimed = |path: &Path| -> serde_json::Value {
        fn drop_seconds(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    m.remove("seconds");
                    m.values_mut().for_each(drop_seconds);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(drop_seconds),
                _ => {}
            }
        }
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        drop_seconds(&mut v);
        v
    };
    let cal = |dir: &Path| {
        ["se-ann", "se-svm"].map(|h| std::fs::read(dir.join(h).join("world-calibration.json")).ok())
    };

    let whole = copy("whole");
    let started = std::time::Instant::now();
    assert!(calibrate(&whole).status().unwrap().success());
    let took = started.elapsed();
    let reference = cal(&whole);
    assert!(
        reference.iter().all(Option::is_some),
        "no world calibration written"
    );
    let cut = copy("cut");
    let landed = common::kill_at_moments(took, &MOMENTS, || calibrate(&cut));
    assert!(
        landed >= 2,
        "only {landed} kills landed before calibrate finished"
    );
    for (head, c) in ["se-ann", "se-svm"].iter().zip(cal(&cut)) {
        if let Some(bytes) = c {
            // A killed run leaves no file or a whole one: it reads as a calibration.
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{head}'s calibration after a kill: {e}"));
        }
    }
    assert!(calibrate(&cut).status().unwrap().success());
    assert_eq!(cal(&cut), reference, "calibrate after kills differs");

    let shard = d.join("whole.shard.json");
    let started = std::time::Instant::now();
    assert!(full(&whole, &shard).status().unwrap().success());
    let took = started.elapsed();
    let reference = untimed(&shard);
    let cut_shard = d.join("cut.shard.json");
    let landed = common::kill_at_moments(took, &MOMENTS, || full(&whole, &cut_shard));
    assert!(
        landed >= 2,
        "only {landed} kills landed before the shard finished"
    );
    if cut_shard.exists() {
        assert_eq!(
            untimed(&cut_shard),
            reference,
            "a killed shard left a partial file"
        );
    }
    assert!(full(&whole, &cut_shard).status().unwrap().success());
    assert_eq!(
        untimed(&cut_shard),
        reference,
        "the shard after kills differs"
    );
}
