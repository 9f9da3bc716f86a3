//! What the binary-level tests of the trainer share: the workspace's binaries, running them, and
//! a small dataset collected for real by `glad-collect`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A binary of the workspace: glad-train of this package, glad-collect and glad beside it (all
/// built by `cargo test --workspace`).
pub fn binary(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_BIN_EXE_glad-train")).with_file_name(name);
    assert!(
        path.exists(),
        "{} is missing: run `cargo test --workspace` (it builds every binary)",
        path.display()
    );
    path
}

/// The directory of the workspace's binaries (glad-train, glad-collect and glad).
pub fn bin_dir() -> PathBuf {
    binary("glad-collect").parent().unwrap().to_path_buf()
}

/// Starts `command()` again and again and kills it (SIGKILL) at the given shares of `took`, the
/// time an uninterrupted run took; a run that finishes before its kill halves the time scale of
/// the next (the uninterrupted run may have shared the cores with other tests). Returns how many
/// kills landed on a running process.
pub fn kill_at_moments(
    took: std::time::Duration,
    shares: &[f64],
    mut command: impl FnMut() -> Command,
) -> usize {
    let (mut landed, mut scale) = (0, 1.0);
    for share in shares {
        let mut child = command().spawn().unwrap();
        std::thread::sleep(took.mul_f64(share * scale));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            child.wait().unwrap();
            landed += 1;
        } else {
            scale *= 0.5;
        }
    }
    landed
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// stdout and stderr of a finished command.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `name args` to completion.
pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(binary(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {name}: {e}"))
}

/// Runs `name args`, which must succeed; returns its output.
pub fn ok(name: &str, args: &[&str]) -> String {
    let o = run(name, args);
    assert!(o.status.success(), "{name} {args:?} failed:\n{}", text(&o));
    text(&o)
}

/// The error of a command that must fail: exit 1, one line, no panic.
pub fn fails(o: Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(o.status.code(), Some(1), "not refused: {}", text(&o));
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.lines().count(), 1, "not one line:\n{err}");
    err
}

/// `count` instances of `size` px with segmentation (collection seed `seed`, parts of 4), collected
/// by glad-collect into `dir/name`.
pub fn collect(dir: &Path, name: &str, count: u32, size: u32, seed: u64) -> PathBuf {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(
        &cfg,
        format!("[collect]\ncount = {count}\npart_size = 4\nbatch = 2\nseed = {seed}\nsegmentation = true\n[camera]\nimage_size = {size}\n"),
    )
    .unwrap();
    let out = dir.join(name);
    ok(
        "glad-collect",
        &["--config", s(&cfg), "--out", s(&out), "--quiet"],
    );
    out
}

/// A one-epoch encoder pretrained on `data` into `dir/pretrain`; returns its `encoder.bpk`.
pub fn quick_encoder(dir: &Path, data: &Path) -> PathBuf {
    let out = dir.join("pretrain");
    ok(
        "glad-train",
        &[
            "pretrain",
            "--data",
            s(data),
            "--out",
            s(&out),
            "--epochs",
            "1",
            "--batch",
            "4",
        ],
    );
    out.join("encoder.bpk")
}

/// The features of `data` through `encoder`, written to `out`.
pub fn features(data: &Path, encoder: &Path, out: &Path) {
    ok(
        "glad-train",
        &[
            "features",
            "--data",
            s(data),
            "--encoder",
            s(encoder),
            "--out",
            s(out),
        ],
    );
}
