//! The library's import graph, read from its sources: the layers depend one way (each module only on
//! the modules below it in [`LAYERS`], the picture in `ARCHITECTURE.md`), and no two sibling modules
//! inside a layer import each other, directly or round a longer circle. The collector's and the
//! trainer's libraries have no layer list, but no two of their modules import each other either,
//! directly or round a longer circle.
//!
//! A reference is any `crate::a::b…` or `super::…` path outside comments and outside the
//! `#[cfg(test)]` module at the end of a file. It joins the two modules below their closest common
//! ancestor: at the root that is a layer arrow, deeper it is an arrow between siblings. A module's
//! use of its own parent or children (a `mod.rs` re-exporting its files, a file using the items of
//! its `mod.rs`) is the facade of one module, not an arrow.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules from the bottom up: a module may use only those before it.
const LAYERS: &[&str] = &[
    "files",
    "parallel",
    "metrics",
    "method",
    "paper",
    "map",
    "world",
    "trial",
    "render",
    "dataset",
    "estimator",
    "planner",
    "sim",
    "picture",
    "report",
];

type ModPath = Vec<String>;

/// Every `.rs` file of the library (not the binaries) with its module path.
fn library_files(src: &Path) -> Vec<(PathBuf, ModPath)> {
    fn walk(dir: &Path, prefix: &ModPath, out: &mut Vec<(PathBuf, ModPath)>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                if prefix.is_empty() && name == "bin" {
                    continue;
                }
                let mut m = prefix.clone();
                m.push(name);
                walk(&p, &m, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let m = match name.as_str() {
                    "mod" | "lib" => prefix.clone(),
                    "main" if prefix.is_empty() => continue,
                    _ => {
                        let mut m = prefix.clone();
                        m.push(name);
                        m
                    }
                };
                out.push((p, m));
            }
        }
    }
    let mut out = Vec::new();
    walk(src, &Vec::new(), &mut out);
    // A binary's helper file beside lib.rs (not declared by it) is not part of the library.
    out.retain(|(p, _)| {
        p.parent() != Some(src) || p.file_name().unwrap() == "lib.rs" || {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            std::fs::read_to_string(src.join("lib.rs"))
                .unwrap()
                .contains(&format!("mod {name};"))
        }
    });
    out
}

/// The code of a file without comments and without its trailing `#[cfg(test)] mod tests`.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The path segments after each occurrence of `prefix` (`crate::`, `super::`), e.g. `["map", "graph",
/// "Lane"]` for `crate::map::graph::Lane`; brace groups end the path.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let mut segs = Vec::new();
        let mut s = rest;
        loop {
            let end = s
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(s.len());
            if end == 0 {
                break;
            }
            segs.push(s[..end].to_owned());
            if s[end..].starts_with("::") {
                s = &s[end + 2..];
            } else {
                break;
            }
        }
        out.push(segs);
    }
    out
}

/// The longest prefix of `path` that names a module of the library.
fn resolve(path: &[String], modules: &BTreeSet<ModPath>) -> ModPath {
    let mut best = Vec::new();
    for n in 1..=path.len() {
        if modules.contains(&path[..n].to_vec()) {
            best = path[..n].to_vec();
        }
    }
    best
}

/// Arrows `(from, to)` between modules, as full module paths.
fn arrows(src: &Path) -> BTreeSet<(ModPath, ModPath)> {
    let files = library_files(src);
    let modules: BTreeSet<ModPath> = files.iter().map(|(_, m)| m.clone()).collect();
    let mut out = BTreeSet::new();
    for (file, module) in &files {
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let mut targets = Vec::new();
        for p in paths_after(&code, "crate::") {
            targets.push(resolve(&p, &modules));
        }
        for p in paths_after(&code, "super::") {
            // `super` of module a::b (file `a/b.rs` or `a/b/mod.rs`) is `a`.
            let mut parent = module.clone();
            parent.pop();
            let mut supers = p.as_slice();
            while supers.first().is_some_and(|s| s == "super") {
                parent.pop();
                supers = &supers[1..];
            }
            let mut full = parent.clone();
            full.extend(supers.iter().cloned());
            targets.push(resolve(&full, &modules));
        }
        for t in targets {
            let common = module.iter().zip(&t).take_while(|(a, b)| a == b).count();
            if common == module.len() || common == t.len() {
                continue; // one module's facade: a parent and its children
            }
            out.insert((module[..=common].to_vec(), t[..=common].to_vec()));
        }
    }
    out
}

fn src_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn layers_depend_only_downwards() {
    let top: BTreeSet<ModPath> = library_files(&src_dir())
        .into_iter()
        .filter(|(_, m)| m.len() == 1)
        .map(|(_, m)| m)
        .collect();
    for m in &top {
        assert!(
            LAYERS.contains(&m[0].as_str()),
            "src/{}: a top-level module missing from LAYERS (and from ARCHITECTURE.md's picture)",
            m[0]
        );
    }
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m).unwrap();
    let mut upward = Vec::new();
    for (from, to) in arrows(&src_dir()) {
        if from.len() == 1 && rank(&from[0]) <= rank(&to[0]) {
            upward.push(format!("{} → {}", from[0], to[0]));
        }
    }
    assert!(upward.is_empty(), "arrows up the layers: {upward:?}");
}

/// A circle of arrows (its first module repeated at its end), if there is one: a depth-first
/// search for a back edge.
fn first_circle(arrows: impl IntoIterator<Item = (ModPath, ModPath)>) -> Option<Vec<ModPath>> {
    let mut next: BTreeMap<ModPath, BTreeSet<ModPath>> = BTreeMap::new();
    for (from, to) in arrows {
        next.entry(from).or_default().insert(to);
    }
    fn visit(
        m: &ModPath,
        next: &BTreeMap<ModPath, BTreeSet<ModPath>>,
        state: &mut BTreeMap<ModPath, u8>,
        stack: &mut Vec<ModPath>,
    ) -> Option<Vec<ModPath>> {
        match state.get(m) {
            Some(2) => return None,
            Some(1) => {
                let i = stack.iter().position(|s| s == m).unwrap();
                let mut circle = stack[i..].to_vec();
                circle.push(m.clone());
                return Some(circle);
            }
            _ => {}
        }
        state.insert(m.clone(), 1);
        stack.push(m.clone());
        for n in next.get(m).into_iter().flatten() {
            if let Some(c) = visit(n, next, state, stack) {
                return Some(c);
            }
        }
        stack.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    next.keys()
        .find_map(|m| visit(m, &next, &mut state, &mut Vec::new()))
}

/// `a → b → a` for a circle.
fn circle_text(circle: &[ModPath]) -> String {
    let names: Vec<String> = circle.iter().map(|m| m.join("::")).collect();
    names.join(" → ")
}

#[test]
fn sibling_modules_form_no_circle() {
    let siblings = arrows(&src_dir())
        .into_iter()
        .filter(|(from, _)| from.len() > 1);
    if let Some(circle) = first_circle(siblings) {
        panic!("modules import each other: {}", circle_text(&circle));
    }
}

#[test]
fn the_collector_and_the_trainer_form_no_circle() {
    for krate in ["collector", "trainer"] {
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(krate)
            .join("src");
        let got = arrows(&src);
        // The reader found the crate's modules (an empty graph would pass for the wrong reason).
        assert!(
            got.len() > 3,
            "{krate}/src: only {} arrows between modules",
            got.len()
        );
        if let Some(circle) = first_circle(got) {
            panic!(
                "{krate}: modules import each other: {}",
                circle_text(&circle)
            );
        }
    }
}

#[test]
fn the_reader_sees_the_arrows_it_should() {
    // The reader itself: a hand-made tree with one upward arrow and one circle is caught.
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("map")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod map;\npub mod world;\n").unwrap();
    std::fs::write(src.join("map/mod.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(
        src.join("map/a.rs"),
        "use super::b::X; // a comment: crate::world\n",
    )
    .unwrap();
    std::fs::write(
        src.join("map/b.rs"),
        "use crate::map::a::Y;\nuse crate::world::Z;\n",
    )
    .unwrap();
    std::fs::write(src.join("world.rs"), "use crate::map::Lane;\n").unwrap();
    let got = arrows(src);
    let p = |s: &str| s.split("::").map(str::to_owned).collect::<ModPath>();
    let want: BTreeSet<(ModPath, ModPath)> = [
        (p("map::a"), p("map::b")),
        (p("map::b"), p("map::a")),
        (p("map"), p("world")),
        (p("world"), p("map")),
    ]
    .into_iter()
    .collect();
    assert_eq!(got, want);
    // The circle finder: each of the two circles alone, and none in a chain.
    let circle = |top: bool| {
        let some = got.iter().filter(|(from, _)| (from.len() == 1) == top);
        first_circle(some.cloned()).map(|c| circle_text(&c))
    };
    assert_eq!(circle(true).as_deref(), Some("map → world → map"));
    assert_eq!(circle(false).as_deref(), Some("map::a → map::b → map::a"));
    assert_eq!(first_circle([(p("a"), p("b")), (p("b"), p("c"))]), None);
}
