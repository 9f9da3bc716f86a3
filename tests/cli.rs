//! The `glad` binary end to end: JSON keys, pictures, and clear errors with a non-zero exit for bad
//! maps and configs.

use std::path::Path;
use std::process::{Command, Output};

fn glad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_glad"))
        .args(args)
        .output()
        .expect("run glad")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "glad failed: {}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

#[test]
fn map_json_has_the_summary_keys() {
    let v = json(&glad(&["map", "--json"]));
    for key in ["roads", "lanes", "junctions", "merge_roads", "pois"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert!(v["merge_roads"].as_u64().unwrap() >= 24);
    assert_eq!(v["pois"].as_array().unwrap().len(), 7);
}

#[test]
fn trial_json_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("trial.png");
    let v = json(&glad(&[
        "trial",
        "--seed",
        "10",
        "--behavior",
        "left",
        "--json",
        "--png",
        png.to_str().unwrap(),
    ]));
    for key in [
        "seed",
        "road",
        "behavior",
        "collision",
        "min_gap",
        "label",
        "label_center5m",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["seed"], 10);
    assert_eq!(v["behavior"], "left");
    let img = image::open(&png).expect("a PNG");
    assert!(img.width() >= 500 && img.height() >= 200);
}

#[test]
fn trials_json_has_the_summary_keys() {
    let v = json(&glad(&["trials", "--count", "6", "--seed", "3", "--json"]));
    for key in ["count", "unsafe_share", "per_road", "trials_per_s"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["count"], 6);
    let road = &v["per_road"][0];
    assert!(
        road.get("road").is_some()
            && road.get("count").is_some()
            && road.get("unsafe_share").is_some()
    );
}

#[test]
fn map_png_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("map.png");
    let o = glad(&["map", "--png", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(image::open(&png).unwrap().width() >= 1000);
}

fn expect_error(args: &[&str], needles: &[&str]) {
    let o = glad(args);
    assert!(!o.status.success(), "glad {args:?} should fail");
    let e = stderr(&o);
    for n in needles {
        assert!(e.contains(n), "stderr of {args:?} lacks {n:?}: {e}");
    }
}

#[test]
fn bad_maps_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.xodr");
    expect_error(
        &["map", "--map", missing.to_str().unwrap()],
        &["missing.xodr", "cannot read"],
    );

    let not_xml = dir.path().join("notxml.xodr");
    std::fs::write(&not_xml, "this is { not xml").unwrap();
    expect_error(
        &["trial", "--seed", "1", "--map", not_xml.to_str().unwrap()],
        &["notxml.xodr", "not a usable OpenDRIVE map"],
    );

    // Well-formed OpenDRIVE whose only lanes are sidewalks.
    let no_driving = dir.path().join("sidewalks.xodr");
    std::fs::write(
        &no_driving,
        r#"<?xml version="1.0"?>
<OpenDRIVE><header revMajor="1" revMinor="6"/>
<road id="1" length="50" junction="-1">
  <planView><geometry s="0" x="0" y="0" hdg="0" length="50"><line/></geometry></planView>
  <lanes><laneSection s="0"><center><lane id="0" type="none"/></center>
    <right><lane id="-1" type="sidewalk"><width sOffset="0" a="2" b="0" c="0" d="0"/></lane></right>
  </laneSection></lanes>
</road></OpenDRIVE>"#,
    )
    .unwrap();
    expect_error(
        &[
            "trials",
            "--count",
            "2",
            "--map",
            no_driving.to_str().unwrap(),
        ],
        &["sidewalks.xodr", "no driving lanes"],
    );
}

#[test]
fn bad_configs_and_pois_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[trial]\nvehicles_min = 30\nvehicles_max = 20\n").unwrap();
    expect_error(
        &["trial", "--seed", "1", "--config", cfg.to_str().unwrap()],
        &["bad.toml", "vehicles_min"],
    );
    std::fs::write(&cfg, "[trial]\nno_such_key = 1\n").unwrap();
    expect_error(
        &["trial", "--seed", "1", "--config", cfg.to_str().unwrap()],
        &["bad.toml", "no_such_key"],
    );

    // A POI on a lane the map does not have.
    let map = dir.path().join("town.xodr");
    std::fs::write(&map, glad::map::BUILTIN_TOWN_XODR).unwrap();
    std::fs::write(
        dir.path().join("town.pois.toml"),
        "[[poi]]\nname = \"home\"\nroad = \"999\"\nlane = -1\ns = 3.0\n",
    )
    .unwrap();
    expect_error(
        &["map", "--map", map.to_str().unwrap()],
        &["town.pois.toml", "road 999"],
    );
    assert!(Path::new(&map).exists());
}

#[test]
fn paper_prints_the_authors_numbers_as_json_and_as_a_table() {
    let v = json(&glad(&["paper", "--json"]));
    assert_eq!(v["f1"]["se-ann"]["same-road"].as_f64(), Some(0.845));
    let curves = v["f1_curves"].as_array().unwrap();
    assert_eq!(curves.len(), 4);
    assert!(curves
        .iter()
        .all(|c| c["f1"].as_array().unwrap().len() == 6));
    let fig5 = v["fig5"].as_array().unwrap();
    assert_eq!(fig5.len(), 10, "five methods at two λ");
    for key in ["method", "lambda", "utility", "collision_rate", "authors"] {
        assert!(fig5[0].get(key).is_some(), "fig5: missing {key}");
    }
    let table = v["table_i"].as_array().unwrap();
    assert_eq!(table[0]["method"], "GLAD");
    for key in ["utility", "cost", "pref", "safe"] {
        assert!(table[0][key].is_number(), "table_i: missing {key}");
    }
    let o = glad(&["paper"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("se-ann  same-road") && text.contains("0.845"),
        "{text}"
    );
}

#[test]
fn every_command_has_help() {
    for cmd in [
        vec!["--help"],
        vec!["map", "--help"],
        vec!["trial", "--help"],
        vec!["trials", "--help"],
        vec!["make-town", "--help"],
        vec!["paper", "--help"],
    ] {
        let o = glad(&cmd);
        assert!(o.status.success() && !o.stdout.is_empty(), "glad {cmd:?}");
    }
}

#[test]
fn plan_prints_the_paper_plan_and_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("plan.png");
    let v = json(&glad(&["plan", "--json", "--png", png.to_str().unwrap()]));
    assert_eq!(v["violations"], 0, "GLAD keeps the paper's preferences");
    assert_eq!(
        v["legs"].as_array().unwrap().len(),
        4,
        "start → 3 tasks → home"
    );
    assert!(v["cost"]["distance"].as_f64().unwrap() > 500.0);
    assert!(image::open(&png).unwrap().width() >= 1000);
    // An impossible request: a POI the map does not have.
    let req = dir.path().join("bad.toml");
    std::fs::write(&req, "start = \"start\"\ndestination = \"the moon\"\n").unwrap();
    expect_error(
        &["plan", "--request", req.to_str().unwrap()],
        &["unknown POI", "the moon"],
    );
}

/// A bundle manifest as `glad-train export` writes it (only `estimator.toml` is read by the abstract
/// simulation): a confident estimator with a few errors.
fn write_manifest(dir: &Path, kind: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let extra = if kind == "se-ann" {
        "hidden_units = 1024\n".to_string()
    } else {
        "[svm]\ngamma = 0.0005\nrho = 0.1\nplatt_a = -2.0\nplatt_b = 0.0\nsupport_len = 10\n"
            .to_string()
    };
    let text = format!(
        "schema = 1\nkind = \"{kind}\"\nimage_size = 96\nfeature_len = 2048\ninput_layout = \"IM\"\n\
         feature_cameras = [\"front\", \"back\", \"right\", \"left\"]\nencoder_sha256 = \"00\"\nthreshold = 0.5\n{extra}\n\
         [metrics]\nf1 = 0.9\nprecision = 0.9\nrecall = 0.9\naccuracy = 0.9\n\
         [confusion]\ntp = 90\ntn = 90\nfp = 10\nfn = 10\n\
         [histograms]\nbins = 4\ntp = [0, 0, 10, 80]\ntn = [85, 5, 0, 0]\nfp = [0, 0, 10, 0]\nfn = [0, 10, 0, 0]\n\
         [provenance]\ndataset = \"d.h5\"\nsplit = \"same-road\"\nseed = 42\ntrain_len = 466\ntest_len = 200\n"
    );
    std::fs::write(dir.join("estimator.toml"), text).unwrap();
}

#[test]
fn sim_abstract_reads_exported_estimators() {
    let dir = tempfile::tempdir().unwrap();
    write_manifest(&dir.path().join("se-ann"), "se-ann");
    write_manifest(&dir.path().join("se-svm"), "se-svm");
    let d = dir.path().to_str().unwrap();
    let v = json(&glad(&[
        "sim",
        "abstract",
        "--trials",
        "40",
        "--tmpud-trials",
        "20",
        "--estimator",
        d,
        "--json",
    ]));
    let glad_p = &v["perception"]["glad"];
    assert_eq!(glad_p["tp"], 90);
    assert_eq!(glad_p["histograms"]["bins"], 4);
    assert!(glad_p["name"].as_str().unwrap().starts_with("SE-ANN"));
    assert!(v["perception"]["glad_svm"]["name"]
        .as_str()
        .unwrap()
        .starts_with("SE-SVM"));
    assert_eq!(v["results"].as_array().unwrap().len(), 10);
    // The same seed gives the same results.
    let again = json(&glad(&[
        "sim",
        "abstract",
        "--trials",
        "40",
        "--tmpud-trials",
        "20",
        "--estimator",
        d,
        "--json",
    ]));
    assert_eq!(v["results"], again["results"]);

    // No bundle there, or a broken manifest: the path is named.
    let empty = tempfile::tempdir().unwrap();
    expect_error(
        &[
            "sim",
            "abstract",
            "--trials",
            "4",
            "--estimator",
            empty.path().to_str().unwrap(),
        ],
        &["no estimator bundle"],
    );
    std::fs::write(
        dir.path().join("se-ann/estimator.toml"),
        "schema = 1\nkind = \"se-ann\"\n",
    )
    .unwrap();
    expect_error(
        &["sim", "abstract", "--trials", "4", "--estimator", d],
        &["estimator.toml", "not an estimator manifest"],
    );
}

/// `glad plan --estimator oracle`: the plan driven through traffic, each merge looked ahead in a copy
/// of the world; JSON with the plan and the trip, and the trip's picture.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn plan_drives_the_trip_with_the_oracle() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("trip.png");
    let v = json(&glad(&[
        "plan",
        "--estimator",
        "oracle",
        "--vehicles",
        "30",
        "--json",
        "--png",
        png.to_str().unwrap(),
    ]));
    assert!(v["plan"]["legs"].as_array().unwrap().len() == 4);
    let trip = &v["trip"];
    assert!(trip["distance"].as_f64().unwrap() > 500.0);
    let merges = trip["merge_events"].as_array().unwrap();
    assert!(!merges.is_empty());
    assert!(merges
        .iter()
        .all(|m| matches!(m["mu"].as_f64(), Some(x) if x == 0.0 || x == 1.0)));
    // Every merge taken was watched and labelled; the oracle's look ahead is the world's own
    // future, so a merge it calls safe (μ = 1) and takes turns out safe.
    for m in merges {
        let taken = m["taken"].as_bool().unwrap();
        assert_eq!(m["outcome"].is_object(), taken, "{m}");
        if taken && m["mu"].as_f64() == Some(1.0) {
            assert_eq!(m["outcome"]["unsafe_behavior"], false, "{m}");
        }
    }
    assert!(png.exists());
    // A bundle directory that is not one.
    let o = glad(&["plan", "--estimator", dir.path().to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no estimator bundle"), "{}", stderr(&o));
}

/// `glad plan --estimator` on the shipped bundles prices as `glad sim full` does: through their
/// world calibration (said on stderr), and the trip reaches its destination; on the
/// calibration's own traffic, or traffic of another density, it is refused.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn plan_prices_the_shipped_bundles_through_their_world_calibration() {
    let shipped = concat!(env!("CARGO_MANIFEST_DIR"), "/checkpoints/glad-town-96px");
    let o = glad(&["plan", "--estimator", shipped]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("se-ann: priced by its world calibration"),
        "{}",
        stderr(&o)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("GLAD plan before any estimate:") && out.contains("merged:"),
        "{out}"
    );
    assert!(!out.contains("abandoned at the time limit"), "{out}");
    let o = glad(&["plan", "--estimator", shipped, "--seed", "11"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("world-calibration.json: fitted on trips of seed 11"),
        "{}",
        stderr(&o)
    );
    let o = glad(&["plan", "--estimator", shipped, "--vehicles", "60"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("fitted on glad-town with 120 vehicles, not glad-town with 60"),
        "{}",
        stderr(&o)
    );
}

/// A bundle trained on merges labelled by another rule than the simulations' is refused by every
/// command that plans with it, in one line naming its manifest, exit 1.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn a_bundle_of_another_label_rule_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("checkpoints/glad-town-96px");
    let copy = dir.path().join("bundles");
    for d in ["", "se-ann", "se-svm"] {
        std::fs::create_dir_all(copy.join(d)).unwrap();
    }
    for f in std::fs::read_dir(&shipped).unwrap() {
        let f = f.unwrap().path();
        if f.is_file() {
            std::fs::copy(&f, copy.join(f.file_name().unwrap())).unwrap();
        }
    }
    for head in ["se-ann", "se-svm"] {
        for f in std::fs::read_dir(shipped.join(head)).unwrap() {
            let f = f.unwrap().path();
            std::fs::copy(&f, copy.join(head).join(f.file_name().unwrap())).unwrap();
        }
    }
    let manifest = copy.join("se-ann/estimator.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(
        &manifest,
        text.replace(
            "[provenance]\n",
            "[provenance]\nlabel_rule = \"centre: collision or a centre within 5 m within 10 s\"\n",
        ),
    )
    .unwrap();
    let dir_arg = copy.to_str().unwrap();
    for args in [
        vec!["plan", "--estimator", dir_arg],
        vec!["sim", "full", "--estimator", dir_arg, "--trials", "1"],
        vec!["sim", "calibrate", "--estimator", dir_arg, "--trials", "2"],
    ] {
        let o = glad(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains("se-ann/estimator.toml") && err.contains("labelled \"centre"),
            "{args:?}: {err}"
        );
    }
}

/// `glad sim full` refuses a missing estimator directory with its name.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn sim_full_names_a_missing_estimator() {
    let o = glad(&[
        "sim",
        "full",
        "--estimator",
        "/nonexistent/bundles",
        "--trials",
        "1",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("/nonexistent/bundles"),
        "{}",
        stderr(&o)
    );
    // Impossible settings are refused before anything is loaded.
    for (flag, value) in [("--trials", "0"), ("--speed", "0")] {
        let o = glad(&["sim", "full", "--estimator", "/nonexistent", flag, value]);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
}

/// `glad sim full --estimator oracle`: GLAD and MINI look every merge up in a copy of the world
/// 10 s ahead, GLAD-SVM does not run, nothing is rendered; the table carries the unsafe share and
/// the contacts among it, and a merge the oracle called safe and took turned out safe.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn sim_full_runs_glad_with_the_oracle() {
    let o = glad(&[
        "sim",
        "full",
        "--estimator",
        "oracle",
        "--trials",
        "1",
        "--vehicles",
        "30",
        "--methods",
        "glad,glad-svm,tpad",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&o);
    assert!(v["image_size"].is_null(), "{v}");
    let methods: Vec<&str> = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods, ["GLAD", "TPAD"]);
    for r in v["results"].as_array().unwrap() {
        let (u, c) = (
            r["unsafe_rate"].as_f64().unwrap(),
            r["collision_rate"].as_f64().unwrap(),
        );
        assert!(c <= u, "{r}");
        assert_eq!(r["safe"].as_f64().unwrap(), -15_000.0 * u, "{r}");
    }
    // TMPUD's rule is priced by a world calibration, which the oracle has not: a run of it alone
    // is refused, saying why.
    let o = glad(&[
        "sim",
        "full",
        "--estimator",
        "oracle",
        "--methods",
        "tmpud",
        "--trials",
        "1",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("TMPUD: its rule has no world calibration") && e.contains("none of the methods"),
        "{e}"
    );
}

/// A shard without its output file, an unreadable shard file and a bad `--shard` are refused
/// before anything runs, naming the problem.
#[test]
fn sharded_full_simulation_options_are_checked() {
    let o = glad(&["sim", "full", "--estimator", "none", "--shard", "0/2"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--shard needs --shard-out"), "{e}");
    let o = glad(&["sim", "full", "--estimator", "none", "--shard", "2/2"]);
    assert!(
        !o.status.success() && stderr(&o).contains("0 ≤ I < N"),
        "{}",
        stderr(&o)
    );
    let o = glad(&["sim", "merge-full", "/nonexistent/full.shard-0.json"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("/nonexistent/full.shard-0.json") && e.contains("cannot read"),
        "{e}"
    );
}

/// `glad sim calibrate` refuses a run too short to score on two folds, and names a missing bundle.
#[test]
fn calibration_options_are_checked() {
    let o = glad(&["sim", "calibrate", "--estimator", "none", "--trials", "1"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--trials must be at least 2"), "{e}");
    let o = glad(&[
        "sim",
        "calibrate",
        "--estimator",
        "/nonexistent/bundles",
        "--trials",
        "2",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("/nonexistent/bundles"), "{e}");
    let o = glad(&[
        "sim",
        "calibrate",
        "--estimator",
        "/nonexistent/bundles",
        "--route-spread",
        "150",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--route-spread 150"), "{e}");
}

/// Whether two JSON values are equal but for numbers within `tol` (relative) of each other.
fn nearly_equal(a: &serde_json::Value, b: &serde_json::Value, tol: f64) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= tol * x.abs().max(y.abs()).max(1e-3)
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| nearly_equal(x, y, tol))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| nearly_equal(v, w, tol)))
        }
        _ => a == b,
    }
}

/// Copies the directory tree `from` to `to`.
fn copy_tree(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// `glad sim calibrate --samples` on a copy of the shipped bundles writes every probed merge with
/// what followed it and the ego's affordances; `--refit` reads the file back to the same fit, and
/// a damaged row is refused naming the file and the line.
#[test]
fn calibration_samples_carry_outcomes_and_affordances_and_refit_to_the_same_fit() {
    let shipped = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/checkpoints/glad-town-96px"
    ));
    let dir = tempfile::tempdir().unwrap();
    let bundles = dir.path().join("bundles");
    copy_tree(shipped, &bundles);
    let samples = dir.path().join("samples.csv");
    let (b, s) = (bundles.to_str().unwrap(), samples.to_str().unwrap());
    let args = [
        "sim",
        "calibrate",
        "--estimator",
        b,
        "--trials",
        "2",
        "--samples",
        s,
        "--json",
    ];
    let first = json(&glad(&args));
    let text = std::fs::read_to_string(&samples).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("# map=glad-town vehicles=120"));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 21, "{header:?}");
    assert_eq!(header[..3], ["trip", "estimator", "from"]);
    assert_eq!(header[20], "target_behind_rel_speed_mps");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(!rows.is_empty() && rows.len().is_multiple_of(2), "{text}");
    for r in &rows {
        assert_eq!(r.len(), 21, "{r:?}");
        assert!(r[4] == "0" || r[4] == "1", "{r:?}");
        let gap: f32 = r[8].parse().unwrap();
        // The label is the paper's: a contact, or another body within 1.0 m.
        assert_eq!(r[6] == "1", !r[7].is_empty() || gap < 1.0, "{r:?}");
        let target_ahead: f32 = r[17].parse().unwrap();
        assert!((0.0..=60.0).contains(&target_ahead), "{r:?}");
    }
    // The same fit, up to the rows' six decimals of P(unsafe).
    let refit = json(&glad(&[&args[..], &["--refit"]].concat()));
    assert!(
        nearly_equal(&first["calibrations"], &refit["calibrations"], 1e-3),
        "{first}\n{refit}"
    );

    let damaged = text.replacen(",se-ann,", ",se-ann,x", 1);
    std::fs::write(&samples, damaged).unwrap();
    let o = glad(&[&args[..], &["--refit"]].concat());
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("samples.csv: line 3: not a probed merge"), "{e}");
}

/// The principled pricing is the default and the JSON says so, with GLAD's paired margins.
#[test]
fn abstract_simulation_reports_pricing_and_paired_margins() {
    let v = json(&glad(&[
        "sim",
        "abstract",
        "--trials",
        "40",
        "--tmpud-trials",
        "20",
        "--json",
    ]));
    assert_eq!(v["pricing"], "posterior");
    assert_eq!(v["risk_per_percent"], 150);
    let results = v["results"].as_array().unwrap();
    let tpad = results.iter().find(|r| r["method"] == "TPAD").unwrap();
    let d = &tpad["glad_minus_this"];
    assert!(d["ci95_low"].as_f64().unwrap() <= d["mean"].as_f64().unwrap());
    assert_eq!(d["trips"], 40);
    let glad_row = results.iter().find(|r| r["method"] == "GLAD").unwrap();
    assert!(glad_row.get("glad_minus_this").is_none());
    let v = json(&glad(&[
        "sim",
        "abstract",
        "--trials",
        "10",
        "--tmpud-trials",
        "20",
        "--pricing",
        "authors",
        "--json",
    ]));
    assert_eq!(v["risk_per_percent"], 500);
}

/// `glad sim abstract authors`: every method at both λ beside the authors' points, and the
/// project's options refused with it (and its own refused without it) — by clap.
#[test]
fn sim_abstract_authors_protocol() {
    let v = json(&glad(&[
        "sim",
        "abstract",
        "authors",
        "--batches",
        "1",
        "--epochs",
        "5",
        "--json",
    ]));
    assert_eq!(v["protocol"], "authors");
    assert_eq!(v["trials"], 5);
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 10);
    let methods: std::collections::BTreeSet<&str> = results
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods.len(), 5);
    for r in results {
        for key in [
            "utility_mean",
            "utility_err_fig",
            "utility_se",
            "cost",
            "pref",
            "collision_rate",
            "first_batch",
            "paper_utility",
            "approximation",
        ] {
            assert!(r.get(key).is_some(), "missing {key}");
        }
        assert!(r["cost"].as_f64().unwrap() > 1000.0);
    }
    let o = glad(&["sim", "abstract", "authors", "--map", "x.xodr"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--map"), "{}", stderr(&o));
    let o = glad(&["sim", "abstract", "--trials", "5", "authors"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("authors"), "{}", stderr(&o));
    let o = glad(&["sim", "abstract", "--batches", "2"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--batches"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("legs.txt");
    std::fs::write(&bad, "37 17: 37 21 17\n").unwrap();
    let o = glad(&[
        "sim",
        "abstract",
        "authors",
        "--leg-order",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("legs.txt"), "{}", stderr(&o));
}

/// Both protocols draw their bar chart (one shared drawing routine).
#[test]
fn sim_abstract_draws_its_bars_in_both_protocols() {
    let dir = tempfile::tempdir().unwrap();
    for (name, args) in [
        ("project.png", vec!["--trials", "5", "--tmpud-trials", "20"]),
        (
            "authors.png",
            vec!["authors", "--batches", "1", "--epochs", "5"],
        ),
    ] {
        let png = dir.path().join(name);
        let mut all = vec!["sim", "abstract"];
        all.extend(args);
        all.extend(["--png", png.to_str().unwrap()]);
        let o = glad(&all);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(&png).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{name} is not a PNG");
    }
}

/// `glad sim merge-full` through the binary: its JSON holds the single run's, key for key; a shard
/// given twice, a shard of another run and a damaged file are each refused with one line naming
/// the file, and nothing is printed as a table.
#[cfg(all(feature = "render", feature = "estimator"))]
#[test]
fn merge_full_equals_the_single_run_and_refuses_bad_shards() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, extra: &[&str]| {
        let mut args = vec![
            "sim",
            "full",
            "--estimator",
            "oracle",
            "--trials",
            "2",
            "--vehicles",
            "20",
            "--max-seconds",
            "100",
            "--methods",
            "glad,tpad",
            "--seed",
            seed,
        ];
        args.extend(extra);
        glad(&args)
    };
    let shard = |i: usize, seed: &str| {
        let out = dir.path().join(format!("s{i}-seed{seed}.json"));
        let o = run(
            seed,
            &[
                "--shard",
                &format!("{i}/2"),
                "--shard-out",
                out.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let (a, b, foreign) = (shard(0, "7"), shard(1, "7"), shard(1, "8"));
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let ok = glad(&["sim", "merge-full", &s(&a), &s(&b)]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    // The merged JSON has every key of the single run's, each equal, timings aside.
    let untimed = |o: &std::process::Output| {
        fn drop_timings(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    for k in ["seconds", "trials_per_s", "renderer"] {
                        m.remove(k);
                    }
                    m.values_mut().for_each(drop_timings);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(drop_timings),
                _ => {}
            }
        }
        assert!(o.status.success(), "{}", stderr(o));
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        drop_timings(&mut v);
        v
    };
    let merged = untimed(&glad(&["sim", "merge-full", &s(&a), &s(&b), "--json"]));
    let single = untimed(&run("7", &["--json"]));
    for (key, value) in single.as_object().unwrap() {
        assert_eq!(merged.get(key), Some(value), "merge-full's `{key}`");
    }
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{ \"not\": ").unwrap();
    for (files, named, says) in [
        (vec![s(&a), s(&a), s(&b)], &a, "given twice"),
        (
            vec![s(&a), s(&foreign)],
            &foreign,
            "other methods or settings",
        ),
        (
            vec![s(&a), s(&broken)],
            &broken,
            "not a glad sim full shard file",
        ),
    ] {
        let mut args = vec!["sim".to_owned(), "merge-full".to_owned()];
        args.extend(files);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = glad(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?} accepted: {err}");
        assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
        assert!(!err.contains("panicked"), "{err}");
        let file = named.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(file) && err.contains(says), "{args:?}: {err}");
        assert!(
            o.stdout.is_empty(),
            "a table was printed: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}
