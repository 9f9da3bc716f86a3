//! The scripts find the binaries where cargo puts them: `scripts/cargo-target.sh` (shell) and
//! `perception_steps.cargo_bin` (Python) ask `cargo metadata`, so a shared target directory
//! (`CARGO_TARGET_DIR`, common among Rust users) works, and no script assumes `./target`.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_shell_helper_honours_cargo_target_dir() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("bash")
        .arg("scripts/cargo-target.sh")
        .current_dir(root())
        .env("CARGO_TARGET_DIR", dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        dir.path().display().to_string()
    );
    // Sourced, it exports GLAD_TARGET for the script that sources it.
    let out = Command::new("bash")
        .args([
            "-c",
            ". scripts/cargo-target.sh && echo \"$GLAD_TARGET/debug\"",
        ])
        .current_dir(root())
        .env("CARGO_TARGET_DIR", dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        dir.path().join("debug").display().to_string()
    );
}

#[test]
fn the_python_helper_honours_cargo_target_dir() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("python3")
        .args([
            "-c",
            "import sys; sys.path.insert(0, 'scripts'); import perception_steps as p; print(p.cargo_bin('release'))",
        ])
        .current_dir(root())
        .env("CARGO_TARGET_DIR", dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        dir.path().join("release").display().to_string()
    );
}

/// A script line (not a comment) that names `target/debug` or `target/release` must build the
/// path from `$GLAD_TARGET` (or be a docstring's usage line, which is prose).
#[test]
fn no_script_assumes_where_cargo_builds() {
    let mut files: Vec<_> = std::fs::read_dir(root().join("scripts"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sh" || e == "py"))
        .collect();
    files.push(root().join(".ci/run"));
    assert!(files.len() > 10, "found only {} scripts", files.len());
    let mut hits = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let mut in_docstring = false;
        for (i, line) in text.lines().enumerate() {
            let t = line.trim_start();
            if t.matches("\"\"\"").count() == 1 {
                in_docstring = !in_docstring;
                continue;
            }
            if in_docstring || t.starts_with('#') {
                continue;
            }
            let code = t.split(" # ").next().unwrap_or(t);
            if (code.contains("target/debug") || code.contains("target/release"))
                && !code.contains("GLAD_TARGET")
            {
                hits.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "scripts that assume ./target (use scripts/cargo-target.sh or perception_steps.cargo_bin):\n{}",
        hits.join("\n")
    );
}
