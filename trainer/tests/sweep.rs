//! The perception sweep (`scripts/perception_sweep.py`) end to end at a toy size, on the real
//! collector and trainer binaries: every arm of both rounds lands in the table with the same
//! instance-epochs, a new machine (no run directory) resumes from the table alone, and a table
//! written with other settings is refused.

mod common;

use std::path::Path;
use std::process::Command;

fn sweep(run: &Path, table: &Path, rows: &str) -> std::process::Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/perception_sweep.py");
    Command::new("python3")
        .arg(script)
        .args(["--run", run.to_str().unwrap()])
        .args(["--table", table.to_str().unwrap()])
        .args(["--bin", common::bin_dir().to_str().unwrap()])
        .args([
            "--sizes", "64,96", "--scored", "48", "--rows", rows, "--epochs", "3",
        ])
        .args([
            "--head-epochs",
            "2",
            "--preset",
            "quick",
            "--usable-share",
            "0.3",
        ])
        .output()
        .unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn the_sweep_fills_its_table_and_resumes_from_it_on_a_new_machine() {
    let dir = tempfile::tempdir().unwrap();
    let (run, table) = (dir.path().join("run"), dir.path().join("sweep.tsv"));
    let o = sweep(&run, &table, "4");
    assert!(o.status.success(), "sweep failed:\n{}", text(&o));
    let written = std::fs::read_to_string(&table).unwrap();
    let mut lines = written.lines();
    assert!(
        lines.next().unwrap().starts_with("# scored=48 "),
        "{written}"
    );
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    let arms: Vec<&str> = rows.iter().map(|r| r[col("arm")]).collect();
    for arm in [
        "base@e1",
        "base@e2",
        "base",
        "aff-direction",
        "aff-x10",
        "aff-only",
        "best-96px",
        "best-3x-set",
    ] {
        assert!(arms.contains(&arm), "{arm} missing from {arms:?}");
    }
    for r in &rows {
        for c in [
            "ann_same",
            "ann_cross",
            "svm_same",
            "svm_cross",
            "ceiling_same",
        ] {
            let v: f64 = r[col(c)].parse().unwrap();
            assert!((0.0..=1.0).contains(&v), "{c} = {v} in {r:?}");
        }
        // Every finished arm has the same budget; the base arm's stages have their own.
        let ie: usize = r[col("instance_epochs")].parse().unwrap();
        let expected = match r[col("arm")] {
            "base@e1" => 4,
            "base@e2" => 8,
            _ => 12,
        };
        assert_eq!(ie, expected, "{r:?}");
    }
    // Round 2's sizes and set use the objective of the best arm at the first size.
    let objective = |r: &Vec<&str>| {
        [
            "segmentation_weight",
            "affordance_weight",
            "affordance_direction",
        ]
        .map(|c| {
            r[col(c)]
                .parse::<f64>()
                .unwrap_or(f64::from(r[col(c)] == "true"))
        })
    };
    let mean = |r: &Vec<&str>| r[col("ann_mean")].parse::<f64>().unwrap();
    let first_size: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|r| r[col("size_px")] == "64" && !r[col("arm")].contains('@'))
        .filter(|r| r[col("pretrain_rows")] == rows[0][col("pretrain_rows")])
        .collect();
    let top = first_size.iter().map(|r| mean(r)).fold(f64::MIN, f64::max);
    let best: Vec<[f64; 3]> = first_size
        .iter()
        .filter(|r| mean(r) == top)
        .map(|r| objective(r))
        .collect();
    for arm in ["best-96px", "best-3x-set"] {
        let r = rows.iter().find(|r| r[col("arm")] == arm).unwrap();
        assert!(
            best.contains(&objective(r)),
            "{arm}: {:?} is not the objective of a best arm ({best:?})",
            objective(r)
        );
    }
    let size_of = |arm: &str| rows.iter().find(|r| r[col("arm")] == arm).unwrap()[col("size_px")];
    assert_eq!(size_of("best-96px"), "96");
    assert_eq!(size_of("aff-only"), "64");
    let only = rows.iter().find(|r| r[col("arm")] == "aff-only").unwrap();
    assert_eq!(only[col("segmentation_weight")], "0");
    assert_eq!(
        only[col("loss_segmentation")],
        "",
        "aff-only has no segmentation loss"
    );

    // A new machine: only the table is left. Nothing is recollected or retrained.
    std::fs::remove_dir_all(&run).unwrap();
    let o = sweep(&run, &table, "4");
    assert!(o.status.success(), "resume failed:\n{}", text(&o));
    assert_eq!(std::fs::read_to_string(&table).unwrap(), written);
    assert!(!text(&o).contains("glad-collect"), "{}", text(&o));
    assert!(
        text(&o).contains("Best arm by mean SE-ANN F1"),
        "{}",
        text(&o)
    );

    // Other settings are refused, naming the table.
    let o = sweep(&run, &table, "5");
    assert!(!o.status.success());
    assert!(
        text(&o).contains("sweep.tsv: written with other settings"),
        "{}",
        text(&o)
    );
}
