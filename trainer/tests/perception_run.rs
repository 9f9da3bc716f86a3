//! The long perception run (`scripts/perception_run.py`) at a toy size, on the real collector and
//! trainer binaries: a finished stage lands in the table and its half-precision checkpoint in the
//! checkpoint directory; a new machine (no run directory) continues from that checkpoint alone —
//! the earlier stage untouched, pretraining resumed after its epoch — and a table written with
//! other settings is refused.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn perception_run(dir: &Path, stop_after: usize, head_epochs: &str) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/perception_run.py");
    Command::new("python3")
        .arg(script)
        .args(["--run", dir.join("run").to_str().unwrap()])
        .args(["--table", dir.join("run.tsv").to_str().unwrap()])
        .args(["--checkpoint", dir.join("carried").to_str().unwrap()])
        .args(["--bin", common::bin_dir().to_str().unwrap()])
        .args(["--size", "64", "--scored", "48", "--pretrain", "60"])
        .args(["--preset", "quick", "--epochs", "1", "--max-stages", "4"])
        .args(["--head-epochs", head_epochs])
        .args(["--stop-after-stage", &stop_after.to_string()])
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
