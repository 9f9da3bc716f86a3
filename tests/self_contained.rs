//! The repository stands alone: no code, test, script or document refers to a file outside it
//! (a notes folder beside the checkout, a design guide that is not shipped). A fresh clone with
//! nothing beside it builds, tests and runs.

use std::path::{Path, PathBuf};

/// Text files of the repository, without build outputs, virtual environments and git's own.
fn text_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            if !matches!(name.as_str(), "target" | ".git" | ".venv") {
                text_files(&p, out);
            }
        } else if [
            "rs", "md", "sh", "toml", "py", "ipynb", "lp", "wgsl", "yml", "yaml", "txt",
        ]
        .iter()
        .any(|x| p.extension().is_some_and(|e| e == *x))
            || name == "run"
        {
            out.push(p);
        }
    }
}

#[test]
fn nothing_refers_outside_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    text_files(root, &mut files);
    assert!(files.len() > 50, "found only {} files", files.len());
    // Spelled in pieces so that this file does not match itself.
    let outside = [format!("..{}shared", '/'), format!("DESIGN{}md", '.')];
    let mut hits = Vec::new();
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (n, line) in text.lines().enumerate() {
            for o in &outside {
                if line.contains(o.as_str()) {
                    hits.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        hits.is_empty(),
        "references outside the repository:\n{}",
        hits.join("\n")
    );
}

#[test]
fn the_maps_the_tests_use_are_shipped() {
    let maps = Path::new(env!("CARGO_MANIFEST_DIR")).join("maps");
    for f in [
        "glad-town.xodr",
        "glad-town.pois.toml",
        "Town05.xodr",
        "Town05.pois.toml",
        "README.md",
    ] {
        assert!(maps.join(f).is_file(), "maps/{f} is missing");
    }
    let readme = std::fs::read_to_string(maps.join("README.md")).unwrap();
    assert!(
        readme.contains("Town05") && readme.contains("CC-BY"),
        "maps/README.md names Town05's source and licence"
    );
}
