//! What several of the collector's integration tests share: a small collection made by the
//! `glad-collect` binary from a TOML config.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Collects `dir/NAME.h5` with `glad-collect --config dir/NAME.toml --quiet`, the config being
/// `toml`; fails the test with glad-collect's stderr if it does not succeed.
pub fn collect(dir: &Path, name: &str, toml: &str) -> PathBuf {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(&cfg, toml).unwrap();
    let out = dir.join(format!("{name}.h5"));
    let o = Command::new(env!("CARGO_BIN_EXE_glad-collect"))
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "glad-collect failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}
