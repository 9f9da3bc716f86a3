//! Golden outputs of the planner and the simulations: the paper's plan on the built-in town, a
//! 200-trial abstract simulation, 100 labelled merge trials and two trips of the oracle's full
//! simulation — their JSON as printed, without the lines of wall-clock fields, hashed and compared with the digests
//! committed in `tests/golden/planner.txt`. A change of the planner, the world or the trial
//! protocol fails here, so that it is made on purpose: regenerate the digests with
//!
//!     GLAD_BLESS=1 cargo test --workspace --test golden
//!
//! and say in CHANGELOG.md why they changed.

use std::path::Path;
use std::process::Command;

use sha2::{Digest, Sha256};

/// The committed digests, one `name sha256` a line.
const GOLDEN: &str = "tests/golden/planner.txt";

/// Fields that measure the machine, not the result.
const TIMING_FIELDS: [&str; 3] = ["seconds", "trials_per_s", "renderer"];

/// The pretty-printed JSON without the lines of its timing fields. The text is hashed as the
/// binary wrote it: parsing it again would round some floats differently depending on the
/// features serde_json was built with.
fn without_timings(json: &str) -> String {
    json.lines()
        .filter(|l| {
            let l = l.trim_start();
            !TIMING_FIELDS
                .iter()
                .any(|f| l.starts_with(&format!("\"{f}\":")))
        })
        .map(|l| l.trim_end_matches(','))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The digest of `glad ARGS --json` without its timings (keys sorted).
fn digest(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_glad"))
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "glad {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json = String::from_utf8(o.stdout).unwrap();
    assert!(
        serde_json::from_str::<serde_json::Value>(&json).is_ok(),
        "glad {args:?}: not JSON"
    );
    format!("{:x}", Sha256::digest(without_timings(&json).as_bytes()))
}

#[test]
fn the_planner_and_simulations_give_their_committed_outputs() {
    let mut runs: Vec<(&str, Vec<&str>)> = vec![
        ("plan", vec!["plan"]),
        ("abstract", vec!["sim", "abstract", "--trials", "200"]),
        ("trials", vec!["trials", "--count", "100"]),
    ];
    if cfg!(all(feature = "render", feature = "estimator")) {
        runs.push((
            "full-oracle",
            vec![
                "sim",
                "full",
                "--estimator",
                "oracle",
                "--trials",
                "2",
                "--vehicles",
                "30",
                "--max-seconds",
                "200",
            ],
        ));
    }
    let got: String = runs
        .iter()
        .map(|(name, args)| format!("{name} {}\n", digest(args)))
        .collect();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("GLAD_BLESS").is_some() {
        // Replace the digests computed here and keep the others: a build without `render` and
        // `estimator` does not run the full simulation, and must not drop its digest.
        let old = std::fs::read_to_string(&golden).unwrap_or_default();
        let name = |l: &str| l.split(' ').next().unwrap_or("").to_owned();
        let mut lines: Vec<String> = old.lines().map(str::to_owned).collect();
        for line in got.lines() {
            match lines.iter_mut().find(|l| name(l) == name(line)) {
                Some(kept) => *kept = line.to_owned(),
                None => lines.push(line.to_owned()),
            }
        }
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, lines.join("\n") + "\n").unwrap();
        eprintln!("wrote {}", golden.display());
        return;
    }
    let want = std::fs::read_to_string(&golden).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with GLAD_BLESS=1 cargo test --workspace --test golden",
            golden.display()
        )
    });
    for line in got.lines() {
        let name = line.split(' ').next().unwrap();
        let expected = want.lines().find(|l| l.split(' ').next() == Some(name));
        assert_eq!(
            Some(line),
            expected,
            "`{name}` changed against {} (a deliberate change? regenerate with \
             GLAD_BLESS=1 cargo test --workspace --test golden and say why in CHANGELOG.md)",
            golden.display()
        );
    }
}
