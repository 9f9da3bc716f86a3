//! Faults injected through `glad-collect`: a shard of another run in a merge, `--resume` after the
//! settings changed or with a damaged `run.toml`, a read-only output directory and a full disk.
//! Each must end in exit status 1 and one line on stderr naming the file and the problem, with no
//! panic, nothing already written lost, and no partial file at the output's name — and after a
//! full disk, `--resume` (with room again) must finish the same file as an uninterrupted run.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glad-collect"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A run of 16 instances of 32 px in parts of 4, collection seed `seed`.
fn config(dir: &Path, name: &str, seed: u64) -> PathBuf {
    let cfg = dir.join(name);
    std::fs::write(
        &cfg,
        format!("[collect]\ncount = 16\npart_size = 4\nbatch = 2\nseed = {seed}\n[camera]\nimage_size = 32\n"),
    )
    .unwrap();
    cfg
}

fn collect(cfg: &Path, out: &Path, extra: &[&str]) -> Output {
    bin()
        .args(["--config", s(cfg), "--out", s(out), "--quiet"])
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: Output) {
    assert!(
        o.status.success(),
        "glad-collect failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A refusal: exit status 1, one line on stderr naming `file` and saying `problem`, no panic.
fn refused(o: &Output, file: &Path, problem: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(o.status.code(), Some(1), "not refused: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert_eq!(err.lines().count(), 1, "not one line:\n{err}");
    assert!(
        err.contains(&file.display().to_string()),
        "{} not named: {err}",
        file.display()
    );
    assert!(err.contains(problem), "{problem:?} not said: {err}");
    err
}

/// Every file under `dir` with its bytes, to show that a refused run changed nothing.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let b = bytes(&p);
            (p, b)
        })
        .collect();
    files.sort();
    files
}

/// Runs `glad-collect --config CFG --out OUT --quiet` under a file-size limit of `kb` KB: writes
/// past it fail with EFBIG, as on a full disk (the SIGXFSZ the kernel adds is ignored, as a full
/// disk sends none).
fn collect_on_a_full_disk(cfg: &Path, out: &Path, kb: u32) -> Output {
    Command::new("bash")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {kb}; exec \"$0\" --config \"$1\" --out \"$2\" --quiet"
        ))
        .arg(env!("CARGO_BIN_EXE_glad-collect"))
        .arg(cfg)
        .arg(out)
        .output()
        .unwrap()
}

/// The finished parts of `out`'s interrupted run.
fn finished_parts(out: &Path) -> usize {
    let parts = PathBuf::from(format!("{}.parts", out.display()));
    std::fs::read_dir(&parts)
        .map(|d| {
            d.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "h5")
            })
            .count()
        })
        .unwrap_or(0)
}

/// File-size limits for the run of [`config`]: its parts are about 45 KB and the finished file
/// 170 KB, so 40 KB fills the disk while the first part is written and 100 KB while the parts
/// are assembled into the output.
const DISK_FULL_IN_A_PART_KB: u32 = 40;
const DISK_FULL_IN_THE_ASSEMBLY_KB: u32 = 100;

#[test]
fn a_shard_of_another_run_is_refused_by_merge() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ours = config(d, "ours.toml", 5);
    let theirs = config(d, "theirs.toml", 6);
    let s0 = d.join("s0.h5");
    let s1 = d.join("s1.h5");
    ok(collect(&ours, &s0, &["--shard", "0/2"]));
    ok(collect(&theirs, &s1, &["--shard", "1/2"]));
    let out = d.join("merged.h5");
    let o = bin()
        .args(["merge", "--out", s(&out), s(&s0), s(&s1)])
        .output()
        .unwrap();
    refused(&o, &s1, "comes from another run");
    assert!(!out.exists(), "a refused merge left {}", out.display());
}

#[test]
fn resume_refuses_changed_settings_and_a_damaged_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d, "run.toml", 5);
    let out = d.join("d.h5");
    let parts = d.join("d.h5.parts");
    // An interrupted run: stopped by a full disk after its first parts.
    collect_on_a_full_disk(&cfg, &out, DISK_FULL_IN_THE_ASSEMBLY_KB);
    assert!(!out.exists() && parts.join("run.toml").exists() && finished_parts(&out) >= 1);
    let before = snapshot(&parts);

    let changed = config(d, "changed.toml", 6);
    let o = collect(&changed, &out, &["--resume"]);
    refused(&o, &parts, "was started with other settings");
    assert_eq!(
        before,
        snapshot(&parts),
        "the interrupted run's parts changed"
    );

    let manifest = parts.join("run.toml");
    let good = bytes(&manifest);
    std::fs::write(&manifest, &good[..good.len() / 2]).unwrap();
    let o = collect(&cfg, &out, &["--resume"]);
    refused(&o, &manifest, "is damaged");
    assert!(!out.exists());

    // With the manifest back, the run finishes as an uninterrupted one.
    std::fs::write(&manifest, &good).unwrap();
    ok(collect(&cfg, &out, &["--resume"]));
    let whole = d.join("whole.h5");
    ok(collect(&cfg, &whole, &[]));
    assert_eq!(bytes(&out), bytes(&whole));
}

#[test]
fn a_read_only_output_directory_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d, "run.toml", 5);
    let locked = d.join("read-only");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Root ignores permission bits: for root the directory becomes a read-only tmpfs instead.
    let mut mounted = false;
    if std::fs::write(locked.join("probe"), b"").is_ok() {
        std::fs::remove_file(locked.join("probe")).unwrap();
        mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", s(&locked)])
            .status()
            .is_ok_and(|st| st.success());
        if !mounted {
            eprintln!("skipped: root, and no read-only tmpfs can be mounted here");
            return;
        }
    }
    let out = locked.join("d.h5");
    let o = collect(&cfg, &out, &[]);
    let left = std::fs::read_dir(&locked).unwrap().count();
    if mounted {
        let _ = Command::new("umount").arg(&locked).status();
    }
    eprintln!(
        "FAULT read-only: {}",
        String::from_utf8_lossy(&o.stderr).trim()
    );
    let problem = if mounted {
        "Read-only file system"
    } else {
        "Permission denied"
    };
    refused(&o, &locked, problem);
    assert_eq!(left, 0);
}

#[test]
fn a_full_disk_leaves_no_partial_file_and_resume_completes() {
    for (kb, parts_left) in [
        (DISK_FULL_IN_A_PART_KB, 0),
        (DISK_FULL_IN_THE_ASSEMBLY_KB, 4),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let cfg = config(d, "run.toml", 5);
        let out = d.join("d.h5");
        let o = collect_on_a_full_disk(&cfg, &out, kb);
        let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
        assert_eq!(o.status.code(), Some(1), "{kb} KB: not refused: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.lines().count(), 1, "not one line:\n{err}");
        assert!(err.contains("d.h5"), "the output is not named: {err}");
        assert!(!out.exists(), "{kb} KB: a partial file at the final name");
        assert_eq!(finished_parts(&out), parts_left, "{kb} KB: {err}");

        // Room again: the run resumes and ends in the uninterrupted run's bytes.
        ok(collect(&cfg, &out, &["--resume"]));
        let whole = d.join("whole.h5");
        ok(collect(&cfg, &whole, &[]));
        assert_eq!(bytes(&out), bytes(&whole));
    }
}
