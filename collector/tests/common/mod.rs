//! What several of the collector's integration tests share: the `glad-collect` binary, a run of it
//! from a config file that must succeed, a small collection from a TOML text, and a file's bytes.
// Each test crate that includes this module uses some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `glad-collect` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glad-collect"))
}

/// `glad-collect --config CFG --out OUT --quiet EXTRA…`; fails the test with glad-collect's
/// stderr if it does not succeed.
pub fn run(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = bin()
        .arg("--config")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "glad-collect failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Collects `dir/NAME.h5` from the config `toml` (written to `dir/NAME.toml`).
pub fn collect(dir: &Path, name: &str, toml: &str) -> PathBuf {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(&cfg, toml).unwrap();
    let out = dir.join(format!("{name}.h5"));
    run(&cfg, &out, &[]);
    out
}

/// The bytes of `p`.
pub fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}
