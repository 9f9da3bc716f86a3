//! The long perception run (`scripts/perception_run.py`) at a toy size, on the real collector and
//! trainer binaries: a finished stage lands in the table and its half-precision checkpoint in the
//! checkpoint directory; a new machine (no run directory) continues from that checkpoint alone —
//! the earlier stage untouched, pretraining resumed after its epoch — and a table written with
//! other settings is refused.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn perception_run(dir: &Path, stop_after: usize, head_epochs: &str) -> Output {
    let stop_after = stop_after.to_string();
    run_with(
        dir,
        &[
            "--head-epochs",
            head_epochs,
            "--stop-after-stage",
            &stop_after,
        ],
    )
}

/// The script at the toy size, with `extra` options.
fn run_with(dir: &Path, extra: &[&str]) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/perception_run.py");
    Command::new("python3")
        .arg(script)
        .args(["--run", dir.join("run").to_str().unwrap()])
        .args(["--table", dir.join("run.tsv").to_str().unwrap()])
        .args(["--checkpoint", dir.join("carried").to_str().unwrap()])
        .args(["--bin", common::bin_dir().to_str().unwrap()])
        .args(["--size", "64", "--scored", "48", "--pretrain", "60"])
        .args(["--preset", "quick", "--epochs", "1", "--max-stages", "4"])
        .args(extra)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn epochs_done(carried: &Path) -> i64 {
    let state: toml::Value =
        toml::from_str(&std::fs::read_to_string(carried.join("state.toml")).unwrap()).unwrap();
    state["epochs_done"].as_integer().unwrap()
}

#[test]
fn a_run_continues_on_a_new_machine_from_its_carried_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let (table, carried) = (dir.path().join("run.tsv"), dir.path().join("carried"));

    let o = perception_run(dir.path(), 1, "2");
    assert!(o.status.success(), "stage 1 failed:\n{}", text(&o));
    let first = std::fs::read_to_string(&table).unwrap();
    assert_eq!(first.lines().count(), 3, "{first}");
    assert!(first.lines().next().unwrap().starts_with("# scored=48 "));
    for f in ["model-f16.bpk", "state.toml", "loss.csv"] {
        assert!(carried.join(f).exists(), "{f} is not carried");
    }
    assert_eq!(epochs_done(&carried), 1);

    // A new machine: the table and the carried checkpoint are all that is left.
    std::fs::remove_dir_all(dir.path().join("run")).unwrap();
    let o = perception_run(dir.path(), 2, "2");
    let log = text(&o);
    assert!(o.status.success(), "stage 2 failed:\n{log}");
    assert!(
        log.contains("resuming from the carried checkpoint of epoch 1")
            && log.contains("Adam's moments start afresh")
            && log.contains("resuming after epoch 1")
            && !log.contains("epoch 1/2"),
        "{log}"
    );
    let second = std::fs::read_to_string(&table).unwrap();
    assert!(
        second.starts_with(&first),
        "stage 1's row changed:\n{first}\n{second}"
    );
    assert_eq!(second.lines().count(), 4, "{second}");
    let row: Vec<&str> = second.lines().last().unwrap().split('\t').collect();
    assert_eq!((row[0], row[1]), ("2", "2"), "stage 2 at 2 epochs: {row:?}");
    assert_eq!(epochs_done(&carried), 2);

    // Other settings are refused, naming the table.
    let o = perception_run(dir.path(), 3, "3");
    assert!(!o.status.success());
    assert!(
        text(&o).contains("run.tsv: written with other settings"),
        "{}",
        text(&o)
    );
}

/// Stages after `--double-after` double the epochs so far, and a stage stopped after one of its
/// epochs (`--stop-after-epoch`) continues from that epoch's carried checkpoint on a new machine.
#[test]
fn a_long_stage_continues_on_a_new_machine_from_its_last_epoch() {
    let dir = tempfile::tempdir().unwrap();
    let (table, carried) = (dir.path().join("run.tsv"), dir.path().join("carried"));
    // Stage 1 ends at epoch 1, stage 2 at 2, stage 3 at 4.
    let settings = ["--double-after", "1", "--head-epochs", "2"];

    let o = run_with(
        dir.path(),
        &[&settings[..], &["--stop-after-epoch", "3"]].concat(),
    );
    let log = text(&o);
    assert!(o.status.success(), "the first part failed:\n{log}");
    assert!(
        log.contains(
            "stopped after epoch 3 (--stop-after-epoch), in stage 3, which ends at epoch 4"
        ),
        "{log}"
    );
    let first = std::fs::read_to_string(&table).unwrap();
    let epochs: Vec<&str> = first
        .lines()
        .skip(2)
        .map(|l| l.split('\t').nth(1).unwrap())
        .collect();
    assert_eq!(epochs, ["1", "2"], "{first}");
    assert_eq!(epochs_done(&carried), 3, "epoch 3 is carried mid-stage");

    // A new machine: the table and the carried checkpoint of epoch 3 are all that is left.
    std::fs::remove_dir_all(dir.path().join("run")).unwrap();
    let o = run_with(
        dir.path(),
        &[&settings[..], &["--stop-after-stage", "3"]].concat(),
    );
    let log = text(&o);
    assert!(o.status.success(), "the second part failed:\n{log}");
    assert!(
        log.contains("resuming from the carried checkpoint of epoch 3")
            && log.contains("resuming after epoch 3")
            && !log.contains("epoch 3/4"),
        "{log}"
    );
    let second = std::fs::read_to_string(&table).unwrap();
    assert!(second.starts_with(&first), "{first}\n{second}");
    let row: Vec<&str> = second.lines().last().unwrap().split('\t').collect();
    assert_eq!((row[0], row[1]), ("3", "4"), "stage 3 at 4 epochs: {row:?}");
    assert_eq!(epochs_done(&carried), 4);
}
