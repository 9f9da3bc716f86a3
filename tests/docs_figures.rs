//! The documentation's figures cannot drift from the committed files they come from: the F1 of the
//! shipped bundles and their learning curves (`checkpoints/*/f1/curves.csv`, `estimator.toml`),
//! their F1 on fresh data (`benches/fresh-eval-*.json`), the world calibrations
//! (`world-calibration-report.json`) and the ROC AUCs on the calibration merges (recomputed here
//! from `benches/world-calibration-*.csv`), Table I (`benches/table1/*/*.json`) and the perception
//! runs (`benches/perception_run.tsv`, `benches/perception_sweep.tsv`), as README.md, the model
//! cards, docs/training.md and BENCHMARKS.md print them.
//!
//! A figure is found by the table row (the table by its header's columns, the row by its first
//! cells) or the sentence (a short anchor text just before it) that holds it, and compared at the
//! precision it is printed with: `.786` holds for any value in [0.7855, 0.7865]. A rephrased
//! sentence or a renamed row fails with the anchor it looked for, so the check moves with the
//! text; a changed file fails with the document, the figure and the file.

use std::collections::HashMap;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: cannot read: {e}"))
}

// ---------------------------------------------------------------------------------------------
// Numbers as the documents print them

/// A number as printed: its value and its decimals.
#[derive(Clone, Copy, Debug)]
struct Printed {
    value: f64,
    decimals: u32,
}

impl Printed {
    /// Whether `truth` rounds to this figure at its printed precision.
    fn holds(self, truth: f64) -> bool {
        let half = 0.5 * 10f64.powi(-(self.decimals as i32));
        (self.value - truth).abs() <= half + 1e-9 * truth.abs().max(1.0)
    }

    fn text(self) -> String {
        format!("{:.*}", self.decimals as usize, self.value)
    }
}

/// The numbers of a piece of text in order: `−` (U+2212) or `-` before a digit is a sign when it
/// does not follow a letter or digit, `,` between digit groups of three separates thousands,
/// `.786` is 0.786, digits inside a word (`Town05`) are skipped.
fn numbers(text: &str) -> Vec<Printed> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let digit = |k: usize| chars.get(k).is_some_and(|c| c.is_ascii_digit());
    while i < chars.len() {
        let starts_number = digit(i) || (chars[i] == '.' && digit(i + 1));
        if !starts_number {
            i += 1;
            continue;
        }
        // Digits inside a word ("Town05", "f2355e99", "pre.1") are no figure; the first character
        // is skipped either way (a `.` is not alphanumeric).
        if i > 0 && (chars[i - 1].is_alphabetic() || chars[i - 1] == '_') {
            i += 1;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            continue;
        }
        // A sign just before, not part of a word ("x-2", "1/6" stay unsigned).
        let negative = i > 0
            && matches!(chars[i - 1], '−' | '-')
            && (i < 2 || !chars[i - 2].is_alphanumeric());
        let mut int = String::new();
        while digit(i) {
            int.push(chars[i]);
            i += 1;
            // Thousands: ",ddd" not followed by a further digit.
            let group = chars.get(i) == Some(&',')
                && digit(i + 1)
                && digit(i + 2)
                && digit(i + 3)
                && !digit(i + 4);
            if group {
                i += 1;
            }
        }
        let mut frac = String::new();
        if chars.get(i) == Some(&'.') && digit(i + 1) {
            i += 1;
            while digit(i) {
                frac.push(chars[i]);
                i += 1;
            }
        }
        let s = format!("{}.{}", if int.is_empty() { "0" } else { &int }, frac);
        let value: f64 = s.parse().expect("digits");
        out.push(Printed {
            value: if negative { -value } else { value },
            decimals: frac.len() as u32,
        });
    }
    out
}

/// The text with Markdown emphasis and code marks removed and every run of white space one space.
fn plain(text: &str) -> String {
    text.replace("**", "")
        .replace('`', "")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

// ---------------------------------------------------------------------------------------------
// Documents, tables and sentences

/// A Markdown table: its header cells and its rows, with the byte offset where it starts.
struct Table {
    at: usize,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(|c| plain(c.trim())).collect()
}

fn tables(text: &str) -> Vec<Table> {
    let mut out: Vec<Table> = Vec::new();
    let mut offset = 0;
    let mut current: Option<Table> = None;
    let mut previous: Option<(usize, String)> = None;
    for line in text.split_inclusive('\n') {
        let t = line.trim();
        if t.starts_with('|') {
            let is_rule = t.chars().all(|c| matches!(c, '|' | '-' | ':' | ' '));
            if is_rule {
                if let Some((at, head)) = previous.take() {
                    if let Some(done) = current.take() {
                        out.push(done);
                    }
                    current = Some(Table {
                        at,
                        header: cells(&head),
                        rows: Vec::new(),
                    });
                }
            } else if let Some(table) = current.as_mut() {
                table.rows.push(cells(t));
            } else {
                previous = Some((offset, t.to_string()));
            }
        } else {
            if let Some(done) = current.take() {
                out.push(done);
            }
            previous = None;
        }
        offset += line.len();
    }
    out.extend(current);
    out
}

/// One document and the failures found in it.
struct Doc<'a> {
    name: &'static str,
    text: String,
    tables: Vec<Table>,
    plain: String,
    failures: &'a mut Vec<String>,
}

impl<'a> Doc<'a> {
    fn open(name: &'static str, failures: &'a mut Vec<String>) -> Doc<'a> {
        let text = read(name);
        // Sentences are searched in the prose: table lines are read as tables.
        let prose: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with('|'))
            .collect::<Vec<_>>()
            .join("\n");
        Doc {
            name,
            tables: tables(&text),
            plain: plain(&prose),
            text,
            failures,
        }
    }

    fn fail(&mut self, message: String) {
        self.failures.push(format!("{}: {message}", self.name));
    }

    /// The first table after `after` (a text of the document; "" for anywhere) whose header has
    /// a cell containing each of `columns`.
    fn table(&mut self, after: &str, columns: &[&str]) -> Option<usize> {
        let from = if after.is_empty() {
            0
        } else if let Some(at) = self.text.find(after) {
            at
        } else {
            self.fail(format!(
                "no text {after:?} (the place of the table with columns {columns:?})"
            ));
            return None;
        };
        let found = self.tables.iter().position(|t| {
            t.at >= from
                && columns
                    .iter()
                    .all(|c| t.header.iter().any(|h| h.contains(c)))
        });
        if found.is_none() {
            self.fail(format!(
                "no table with the columns {columns:?} after {after:?}"
            ));
        }
        found
    }

    /// The row of table `t` whose first cells contain `keys` (one each, in order; a key
    /// `=TEXT` must be the whole cell).
    fn row(&mut self, t: usize, keys: &[&str]) -> Option<Vec<String>> {
        let table = &self.tables[t];
        let matches = |cell: &String, key: &str| match key.strip_prefix('=') {
            Some(whole) => cell == whole,
            None => cell.contains(key),
        };
        let found = table
            .rows
            .iter()
            .find(|r| {
                keys.iter()
                    .enumerate()
                    .all(|(k, key)| r.get(k).is_some_and(|c| matches(c, key)))
            })
            .cloned();
        if found.is_none() {
            let header = table.header.join(" | ");
            self.fail(format!("no row {keys:?} in the table [{header}]"));
        }
        found
    }

    /// Row `keys` of table `t`, column `column` (the header cell containing it; the first such).
    fn cell(&mut self, t: usize, keys: &[&str], column: &str) -> Option<(String, String)> {
        let row = self.row(t, keys)?;
        let header = &self.tables[t].header;
        let Some(k) = header.iter().position(|h| h.contains(column)) else {
            self.fail(format!(
                "no column {column:?} in the table [{}]",
                header.join(" | ")
            ));
            return None;
        };
        let label = format!("{} / {}", keys.join(", "), header[k]);
        Some((label, row.get(k).cloned().unwrap_or_default()))
    }

    /// Checks the numbers of a table cell, in order, against `truths` (`None`: not checked).
    fn check_cell(
        &mut self,
        t: Option<usize>,
        keys: &[&str],
        column: &str,
        truths: &[Option<f64>],
        source: &str,
    ) {
        let Some(t) = t else { return };
        let Some((label, text)) = self.cell(t, keys, column) else {
            return;
        };
        let shown = numbers(&text);
        self.compare(&format!("row {label} ({text:?})"), &shown, truths, source);
    }

    /// Checks the numbers of table `t`'s header cell containing `column`.
    fn check_header(
        &mut self,
        t: Option<usize>,
        column: &str,
        truths: &[Option<f64>],
        source: &str,
    ) {
        let Some(t) = t else { return };
        let Some(text) = self.tables[t]
            .header
            .iter()
            .find(|h| h.contains(column))
            .cloned()
        else {
            self.fail(format!("no column {column:?}"));
            return;
        };
        self.compare(
            &format!("the header {text:?}"),
            &numbers(&text),
            truths,
            source,
        );
    }

    /// Checks that `text` appears in the document (a checksum, a path).
    fn check_contains(&mut self, text: &str, what: &str, source: &str) {
        if !self.text.contains(text) {
            self.fail(format!("{what} {text} of {source} is not in the text"));
        }
    }

    /// Checks the first numbers after `anchor` in the text (emphasis and line breaks ignored).
    fn check_after(&mut self, anchor: &str, truths: &[Option<f64>], source: &str) {
        let anchor = plain(anchor);
        let Some(at) = self.plain.find(&anchor) else {
            self.fail(format!(
                "no sentence with {anchor:?} (its figures come from {source})"
            ));
            return;
        };
        let rest = &self.plain[at + anchor.len()..];
        let shown = numbers(rest);
        let excerpt: String = rest.chars().take(80).collect();
        self.compare(
            &format!("after {anchor:?} ({excerpt:?}…)"),
            &shown,
            truths,
            source,
        );
    }

    fn compare(&mut self, place: &str, shown: &[Printed], truths: &[Option<f64>], source: &str) {
        if shown.len() < truths.len() {
            self.fail(format!(
                "{place}: {} figures, {} expected from {source}",
                shown.len(),
                truths.len()
            ));
            return;
        }
        for (k, (s, t)) in shown.iter().zip(truths).enumerate() {
            if let Some(t) = t {
                if !s.holds(*t) {
                    self.fail(format!(
                        "{place}: figure {} reads {}, but {source} gives {t} ({:.*} at that precision)",
                        k + 1,
                        s.text(),
                        s.decimals as usize,
                        t
                    ));
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The committed files

/// `f1/curves.csv` of a shipped bundle set: (head, split, sixths) → the row's columns.
struct Curves {
    path: String,
    rows: HashMap<(String, String, u32), HashMap<String, String>>,
}

impl Curves {
    /// The learning curves a bundle directory carries (`DIR/f1/curves.csv`).
    fn open(dir: &str) -> Curves {
        Curves::open_file(&format!("{dir}/f1/curves.csv"))
    }

    fn open_file(path: &str) -> Curves {
        let path = path.to_owned();
        let text = read(&path);
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        let mut rows = HashMap::new();
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let r: HashMap<String, String> = header
                .iter()
                .zip(line.split(','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect();
            let key = (
                r["head"].clone(),
                r["split"].clone(),
                r["sixths"].parse().expect("sixths"),
            );
            rows.insert(key, r);
        }
        Curves { path, rows }
    }

    fn get(&self, head: &str, split: &str, sixths: u32, column: &str) -> f64 {
        let row = self
            .rows
            .get(&(head.into(), split.into(), sixths))
            .unwrap_or_else(|| panic!("{}: no row {head} {split} {sixths}/6", self.path));
        row[column].parse().unwrap_or_else(|_| {
            panic!(
                "{}: {head} {split} {sixths}/6 {column} is not a number",
                self.path
            )
        })
    }

    fn f1(&self, head: &str, split: &str, sixths: u32) -> f64 {
        self.get(head, split, sixths, "f1")
    }
}

/// A tab-separated table of `benches/` (comment lines first): key column → row.
fn tsv(path: &str, key: &str) -> HashMap<String, HashMap<String, f64>> {
    let text = read(path);
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    let mut out = HashMap::new();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let fields: Vec<&str> = line.split('\t').collect();
        let mut row = HashMap::new();
        let mut name = String::new();
        for (h, v) in header.iter().zip(&fields) {
            if *h == key {
                name = v.to_string();
            }
            let number = match *v {
                "true" => Some(1.0),
                "false" => Some(0.0),
                _ => v.parse().ok(),
            };
            if let Some(x) = number {
                row.insert(h.to_string(), x);
            }
        }
        out.insert(name, row);
    }
    out
}

/// A `--samples` CSV of `glad sim calibrate`: each estimator's (P(unsafe), unsafe) per merge, the
/// nearest target-lane gap per merge, and the contacts.
struct Merges {
    p: HashMap<String, Vec<(f64, bool)>>,
    nearest_gap: Vec<(f64, bool)>,
    /// Per merge: when its event came (the contact, else the smallest gap; s), whether it was a
    /// contact, whether it was unsafe.
    events: Vec<(f64, bool, bool)>,
}

fn merges(path: &str) -> Merges {
    let text = read(path);
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{path}: no column {name}"))
    };
    let (est, p, unsafe_, ahead, behind, contact, closest) = (
        col("estimator"),
        col("p_unsafe"),
        col("unsafe"),
        col("target_ahead_gap_m"),
        col("target_behind_gap_m"),
        col("contact_after_s"),
        col("closest_after_s"),
    );
    let mut out = Merges {
        p: HashMap::new(),
        nearest_gap: Vec::new(),
        events: Vec::new(),
    };
    let mut first: Option<String> = None;
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| -> f64 {
            f[k].parse()
                .unwrap_or_else(|_| panic!("{path}: {:?} is not a number", f[k]))
        };
        let y = f[unsafe_] == "1";
        out.p
            .entry(f[est].to_string())
            .or_default()
            .push((num(p), y));
        // The merges are the same for every estimator: the rule and the outcome from the first's.
        if first.get_or_insert_with(|| f[est].to_string()) == f[est] {
            out.nearest_gap.push((-num(ahead).min(num(behind)), y));
            let hit = !f[contact].is_empty();
            out.events
                .push((if hit { num(contact) } else { num(closest) }, hit, y));
        }
    }
    out
}

impl Merges {
    fn auc(&self, estimator: &str) -> f64 {
        auc(&self.p[estimator])
    }
    fn len(&self) -> f64 {
        self.nearest_gap.len() as f64
    }
    fn unsafe_count(&self) -> f64 {
        self.nearest_gap.iter().filter(|(_, y)| *y).count() as f64
    }
    /// Unsafe merges whose event was a contact.
    fn contacts(&self) -> f64 {
        self.events.iter().filter(|(_, hit, y)| *y && *hit).count() as f64
    }
    /// TMPUD's rule (a vehicle within 5 m in the target lane): (flagged, of them unsafe,
    /// cleared, of them unsafe).
    fn rule(&self) -> (f64, f64, f64, f64) {
        let mut c = (0.0, 0.0, 0.0, 0.0);
        for (g, y) in &self.nearest_gap {
            let u = if *y { 1.0 } else { 0.0 };
            if -g < 5.0 {
                c.0 += 1.0;
                c.1 += u;
            } else {
                c.2 += 1.0;
                c.3 += u;
            }
        }
        c
    }
    /// The median time of the unsafe merges' events.
    fn unsafe_median_s(&self) -> f64 {
        let mut t: Vec<f64> = self
            .events
            .iter()
            .filter(|(_, _, y)| *y)
            .map(|(t, _, _)| *t)
            .collect();
        t.sort_by(f64::total_cmp);
        let n = t.len();
        if n % 2 == 1 {
            t[n / 2]
        } else {
            (t[n / 2 - 1] + t[n / 2]) / 2.0
        }
    }
    /// Unsafe merges whose event (the contact, else the smallest gap) came after `s` seconds.
    fn unsafe_after(&self, s: f64) -> f64 {
        self.events.iter().filter(|(t, _, y)| *y && *t > s).count() as f64
    }
}

/// ROC AUC: the Mann–Whitney statistic, ties counted half.
fn auc(scored: &[(f64, bool)]) -> f64 {
    let pos: Vec<f64> = scored.iter().filter(|(_, y)| *y).map(|(s, _)| *s).collect();
    let neg: Vec<f64> = scored
        .iter()
        .filter(|(_, y)| !*y)
        .map(|(s, _)| *s)
        .collect();
    let mut wins = 0.0;
    for p in &pos {
        for n in &neg {
            wins += if p > n {
                1.0
            } else if p == n {
                0.5
            } else {
                0.0
            };
        }
    }
    wins / (pos.len() * neg.len()) as f64
}

fn json(path: &str) -> serde_json::Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{path}: not JSON: {e}"))
}

fn toml_file(path: &str) -> toml::Value {
    toml::from_str(&read(path)).unwrap_or_else(|e| panic!("{path}: not TOML: {e}"))
}

fn num(v: &serde_json::Value, pointer: &str, path: &str) -> f64 {
    v.pointer(pointer)
        .and_then(|x| x.as_f64())
        .unwrap_or_else(|| panic!("{path}: no number at {pointer}"))
}

/// One Table I variant (`benches/table1/MAP/VARIANT.json`): method → its result.
fn table1(map: &str, variant: &str) -> (String, HashMap<String, serde_json::Value>) {
    let path = format!("benches/table1/{map}/{variant}.json");
    let v = json(&path);
    let rows = v["results"]
        .as_array()
        .unwrap_or_else(|| panic!("{path}: no results"))
        .iter()
        .map(|r| (r["method"].as_str().expect("method").to_string(), r.clone()))
        .collect();
    (path, rows)
}

/// The calibration report's entry for one head.
fn calibration<'v>(report: &'v serde_json::Value, kind: &str, path: &str) -> &'v serde_json::Value {
    report["calibrations"]
        .as_array()
        .and_then(|cs| cs.iter().find(|c| c["provenance"]["kind"] == kind))
        .unwrap_or_else(|| panic!("{path}: no calibration of {kind}"))
}

/// `glad::estimator::world_calibration::smoothed_share`, the rule's P(unsafe | verdict).
fn smoothed_share(n: f64, k: f64) -> f64 {
    (k * (k + 1.0) / (k + 2.0) + (n - k) / (n - k + 2.0)) / n
}

const PAPER: &str = "checkpoints/glad-town-96px";
const WORLD: &str = "checkpoints/glad-town-world-96px";
const CAL_WORLD: &str = "benches/world-calibration-11-world-bundles.csv";
const CAL_PAPER: &str = "benches/world-calibration-11-paper-bundles.csv";
const T5_WORLD: &str = "benches/world-calibration-town05-11-world-bundles.csv";
/// New heads over the paper-preset encoder: the one-world recipe comparison's baseline.
const NEW_HEADS_CURVES: &str = "benches/one-world-new-heads-curves.csv";
const CAL_NEW_HEADS: &str = "benches/world-calibration-11-new-heads-bundles.csv";
const T5_NEW_HEADS: &str = "benches/world-calibration-town05-11-new-heads-bundles.csv";
const FRESH_NEW_HEADS: &str = "benches/fresh-eval-new-heads.json";
const T5_PAPER: &str = "benches/world-calibration-town05-11-paper-bundles.csv";
const CAL_300: &str = "benches/world-calibration-300.csv";
const SPLITS: [&str; 2] = ["same-road", "cross-road"];

/// Everything the checks read, loaded once.
struct Files {
    paper: Curves,
    world: Curves,
    new_heads: Curves,
    cal_world: Merges,
    cal_new_heads: Merges,
    t5_new_heads: Merges,
    cal_paper: Merges,
    t5_world: Merges,
    t5_paper: Merges,
    cal_300: Merges,
}

fn files() -> Files {
    Files {
        paper: Curves::open(PAPER),
        world: Curves::open(WORLD),
        new_heads: Curves::open_file(NEW_HEADS_CURVES),
        cal_world: merges(CAL_WORLD),
        cal_new_heads: merges(CAL_NEW_HEADS),
        t5_new_heads: merges(T5_NEW_HEADS),
        cal_paper: merges(CAL_PAPER),
        t5_world: merges(T5_WORLD),
        t5_paper: merges(T5_PAPER),
        cal_300: merges(CAL_300),
    }
}

fn both(c: &Curves, head: &str, sixths: u32) -> [Option<f64>; 2] {
    SPLITS.map(|s| Some(c.f1(head, s, sixths)))
}

fn finish(failures: Vec<String>) {
    assert!(
        failures.is_empty(),
        "{} figure(s) of the documentation disagree with the committed files they come from:\n  {}",
        failures.len(),
        failures.join("\n  ")
    );
}

// ---------------------------------------------------------------------------------------------
// The checks

#[test]
fn numbers_are_read_as_printed() {
    let n = numbers("**.786 / .794** −2,749.2 ± 4,820 5,143.9 [3,133.5, 7,154.3] σ(0.292 · logit p -2.916) Town05 1/6 x-2");
    let v: Vec<f64> = n.iter().map(|p| p.value).collect();
    assert_eq!(
        v,
        [0.786, 0.794, -2749.2, 4820.0, 5143.9, 3133.5, 7154.3, 0.292, -2.916, 1.0, 6.0, 2.0]
    );
    assert_eq!(n[0].decimals, 3);
    assert!(n[0].holds(0.78555) && !n[0].holds(0.7866));
    assert_eq!(
        numbers("1,800 / 1,766, 0.804, 0.814")
            .iter()
            .map(|p| p.value)
            .collect::<Vec<_>>(),
        [1800.0, 1766.0, 0.804, 0.814]
    );
    // A `.` and digits right after a letter belong to the word, and the reading ends.
    assert_eq!(
        numbers("burn 0.23.0-pre.1 x.5 2")
            .iter()
            .map(|p| p.value)
            .collect::<Vec<_>>(),
        [0.23, 0.0, 2.0]
    );
}

const EVIDENCE: &str = "benches/one-world-evidence.json";

fn fresh_eval(dir: &str) -> (String, serde_json::Value) {
    let path = format!(
        "benches/fresh-eval-{}.json",
        dir.trim_start_matches("checkpoints/")
    );
    let v = json(&path);
    (path, v)
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

#[test]
fn readme_results_match_the_committed_files() {
    let f = files();
    let mut failures = Vec::new();
    let mut d = Doc::open("README.md", &mut failures);

    // F1 at 6/6: the shipped estimators' row and the authors'.
    let src = format!("{PAPER}/f1/curves.csv");
    let t = d.table("", &["encoder", "SE-ANN", "SE-SVM", "ceiling"]);
    for (col, head) in [
        ("SE-ANN", "se-ann"),
        ("SE-SVM", "se-svm"),
        ("ceiling", "ceiling"),
    ] {
        d.check_cell(
            t,
            &["the shipped estimators"],
            col,
            &both(&f.paper, head, 6),
            &src,
        );
    }
    for (col, head) in [("SE-ANN", "se-ann"), ("SE-SVM", "se-svm")] {
        let authors = SPLITS.map(|s| Some(f.paper.get(head, s, 6, "authors_f1")));
        d.check_cell(t, &["the authors ("], col, &authors, &src);
    }
    let test_rows = SPLITS.map(|s| Some(f.paper.get("se-ann", s, 6, "test_len")));
    d.check_after("of the paper preset at 96 px (", &test_rows, &src);

    // Where the estimators are used: F1 and the ROC AUC on the calibration merges.
    d.check_after("of glad-town (", &[Some(f.cal_world.len())], CAL_WORLD);
    d.check_after("and of Town05 (", &[Some(f.t5_world.len())], T5_WORLD);
    let t = d.table("", &["bundles", "F1 SE-ANN", "AUC glad-town", "AUC Town05"]);
    for (key, curves, cal, t5, cal_src, t5_src) in [
        (
            "glad-town-world-96px",
            &f.world,
            &f.cal_world,
            &f.t5_world,
            CAL_WORLD,
            T5_WORLD,
        ),
        (
            "new heads over",
            &f.new_heads,
            &f.cal_new_heads,
            &f.t5_new_heads,
            CAL_NEW_HEADS,
            T5_NEW_HEADS,
        ),
        (
            "glad-town-96px",
            &f.paper,
            &f.cal_paper,
            &f.t5_paper,
            CAL_PAPER,
            T5_PAPER,
        ),
    ] {
        let src = curves.path.clone();
        d.check_cell(t, &[key], "F1 SE-ANN", &both(curves, "se-ann", 6), &src);
        d.check_cell(t, &[key], "F1 SE-SVM", &both(curves, "se-svm", 6), &src);
        let glad_town = [Some(cal.auc("se-ann")), Some(cal.auc("se-svm"))];
        let town05 = [Some(t5.auc("se-ann")), Some(t5.auc("se-svm"))];
        d.check_cell(t, &[key], "AUC glad-town", &glad_town, cal_src);
        d.check_cell(t, &[key], "AUC Town05", &town05, t5_src);
    }
    d.check_cell(
        t,
        &["TMPUD"],
        "AUC glad-town",
        &[Some(auc(&f.cal_world.nearest_gap))],
        CAL_WORLD,
    );
    d.check_cell(
        t,
        &["TMPUD"],
        "AUC Town05",
        &[Some(auc(&f.t5_world.nearest_gap))],
        T5_WORLD,
    );

    // The abstract simulation's row with the shipped bundles names their F1.
    let manifests = format!("{PAPER}/se-*/estimator.toml");
    let ann = toml_file(&format!("{PAPER}/se-ann/estimator.toml"))["metrics"]["f1"].as_float();
    let svm = toml_file(&format!("{PAPER}/se-svm/estimator.toml"))["metrics"]["f1"].as_float();
    let t = d.table("", &["setting", "GLAD", "GLAD-SVM", "MINI", "command"]);
    d.check_cell(
        t,
        &["shipped bundles' confusion counts"],
        "setting",
        &[ann, svm],
        &manifests,
    );

    // Table I.
    let t = d.table(
        "",
        &[
            "map, estimators",
            "GLAD",
            "GLAD-SVM",
            "TPAD",
            "TMPUD",
            "MINI",
        ],
    );
    for (label, map, variant) in [
        ("glad-town, world-trained", "glad-town", "world"),
        ("glad-town, paper-preset", "glad-town", "paper"),
        ("glad-town, perfect", "glad-town", "oracle"),
        ("Town05, world-trained", "town05", "world"),
        ("Town05, paper-preset", "town05", "paper"),
        ("Town05, perfect", "town05", "oracle"),
    ] {
        let (path, rows) = table1(map, variant);
        let Some(t) = t else { break };
        let Some(row) = d.row(t, &[label]) else {
            continue;
        };
        let header = d.tables[t].header.clone();
        for (k, method) in header.iter().enumerate().skip(1) {
            let text = row.get(k).cloned().unwrap_or_default();
            if text.is_empty() {
                continue;
            }
            let Some(r) = rows.get(method) else {
                d.fail(format!(
                    "Table I row {label:?}, {method}: {text}, but {path} has no {method}"
                ));
                continue;
            };
            let truth = num(r, "/utility_mean", &path);
            d.compare(
                &format!("Table I row {label:?}, {method}"),
                &numbers(&text),
                &[Some(truth)],
                &path,
            );
        }
    }
    let (path, rows) = table1("glad-town", "world");
    let glad = &rows["GLAD"];
    let trials = json(&path)["trials"].as_f64().expect("trials");
    let unsafe_merges = (num(glad, "/safety_events_mean", &path)
        - num(glad, "/other_contacts_mean", &path))
        * trials;
    let merges_taken = num(glad, "/merges_mean", &path) * trials;
    d.check_after(
        "SE-ANN's GLAD met",
        &[Some(unsafe_merges), Some(merges_taken)],
        &path,
    );
    let (path, rows) = table1("town05", "world-share");
    d.check_after(
        "no merge on Town05 (",
        &[Some(num(&rows["GLAD"], "/utility_mean", &path))],
        &path,
    );
    drop(d);
    finish(failures);
}

#[test]
fn model_cards_match_their_bundles() {
    let f = files();
    let mut failures = Vec::new();

    // The paper-preset bundles.
    let mut d = Doc::open("checkpoints/glad-town-96px/README.md", &mut failures);
    let src = format!("{PAPER}/f1/curves.csv");
    let t = d.table("", &["head", "same-road", "cross-road", "the authors"]);
    for (row, head) in [
        ("SE-ANN", "se-ann"),
        ("SE-SVM", "se-svm"),
        ("ceiling", "ceiling"),
    ] {
        d.check_cell(
            t,
            &[row],
            "same-road",
            &[Some(f.paper.f1(head, "same-road", 6))],
            &src,
        );
        d.check_cell(
            t,
            &[row],
            "cross-road",
            &[Some(f.paper.f1(head, "cross-road", 6))],
            &src,
        );
    }
    for (row, head) in [("SE-ANN", "se-ann"), ("SE-SVM", "se-svm")] {
        let manifest = format!("{PAPER}/{head}/estimator.toml");
        let f1 = toml_file(&manifest)["metrics"]["f1"].as_float();
        d.check_cell(t, &[row], "same-road", &[f1], &manifest);
        let authors = SPLITS.map(|s| Some(f.paper.get(head, s, 6, "authors_f1")));
        d.check_cell(t, &[row], "the authors", &authors, &src);
    }
    learning_curves(&mut d, &f.paper, &src, false);
    let test_rows = SPLITS.map(|s| Some(f.paper.get("se-ann", s, 6, "test_len")));
    d.check_after("6/6 of D_train, test rows", &test_rows, &src);
    let (path, eval) = fresh_eval(PAPER);
    d.check_after(
        "F1 on the fresh set (",
        &[Some(num(&eval, "/se-ann/instances", &path))],
        &path,
    );
    let fresh = [
        Some(num(&eval, "/se-ann/f1", &path)),
        Some(num(&eval, "/se-svm/f1", &path)),
    ];
    d.check_after("fresh-eval-glad-town-96px.json): SE-ANN", &fresh, &path);
    d.check_after(
        "ROC AUC on the",
        &[
            Some(f.cal_paper.len()),
            Some(f.cal_paper.unsafe_count()),
            None,
            None,
            None,
            Some(f.cal_paper.auc("se-ann")),
            Some(f.cal_paper.auc("se-svm")),
            None,
            Some(auc(&f.cal_paper.nearest_gap)),
        ],
        CAL_PAPER,
    );
    d.check_after(
        "On CARLA's Town05, which no head saw, the",
        &[
            Some(f.t5_paper.len()),
            Some(f.t5_paper.unsafe_count()),
            None,
            None,
            Some(f.t5_paper.auc("se-ann")),
            Some(f.t5_paper.auc("se-svm")),
            Some(auc(&f.t5_paper.nearest_gap)),
        ],
        T5_PAPER,
    );
    calibration_lines(&mut d, PAPER);
    tmpud_counts(&mut d, PAPER);
    checksums(&mut d, PAPER);
    drop(d);

    // The world-trained bundles.
    let mut d = Doc::open("checkpoints/glad-town-world-96px/README.md", &mut failures);
    let src = format!("{WORLD}/f1/curves.csv");
    let (eval_path, eval) = fresh_eval(WORLD);
    let evidence = json(EVIDENCE);
    let t = d.table(
        "",
        &[
            "head",
            "F1 same-road",
            "F1 cross-road",
            "F1 fresh",
            "ROC AUC",
        ],
    );
    for (row, head) in [
        ("SE-ANN", "se-ann"),
        ("SE-SVM", "se-svm"),
        ("ceiling", "ceiling"),
    ] {
        d.check_cell(
            t,
            &[row],
            "F1 same-road",
            &[Some(f.world.f1(head, "same-road", 6))],
            &src,
        );
        d.check_cell(
            t,
            &[row],
            "F1 cross-road",
            &[Some(f.world.f1(head, "cross-road", 6))],
            &src,
        );
        if head != "ceiling" {
            d.check_cell(
                t,
                &[row],
                "F1 fresh",
                &[Some(num(&eval, &format!("/{head}/f1"), &eval_path))],
                &eval_path,
            );
            let aucs = [
                Some(f.cal_world.auc(head)),
                Some(f.cal_new_heads.auc(head)),
                Some(f.cal_paper.auc(head)),
            ];
            d.check_cell(
                t,
                &[row],
                "ROC AUC",
                &aucs,
                &format!("{CAL_WORLD}, {CAL_NEW_HEADS} and {CAL_PAPER}"),
            );
        }
    }
    let trees = evidence
        .pointer("/world/auc_on_world_merges/affordances, trained on the dataset")
        .and_then(|v| v.as_f64());
    d.check_cell(t, &["ceiling"], "ROC AUC", &[trees], EVIDENCE);
    learning_curves(&mut d, &f.world, &src, false);
    let test_rows = SPLITS.map(|s| Some(f.world.get("se-ann", s, 6, "test_len")));
    d.check_after("on the world-drawn set, test rows", &test_rows, &src);
    d.check_after(
        "ROC AUC on the",
        &[Some(f.cal_world.len()), Some(f.cal_world.unsafe_count())],
        CAL_WORLD,
    );
    d.check_after(
        "rule ranks the same merges at",
        &[Some(auc(&f.cal_world.nearest_gap))],
        CAL_WORLD,
    );
    let share = |p: &str| evidence.pointer(p).and_then(|v| v.as_f64());
    d.check_after(
        "the full simulation's;",
        &[
            share("/world/dataset/unsafe_share"),
            share("/world/dataset/weighted_unsafe_share"),
        ],
        EVIDENCE,
    );
    d.check_after(
        "on their affordances (each instance weighted by its sampling weight) scores ROC AUC",
        &[
            share("/world/dataset/domain_auc_vs_world_merges"),
            share("/paper/dataset/domain_auc_vs_world_merges"),
        ],
        EVIDENCE,
    );
    d.check_after(
        "they rank the",
        &[
            Some(f.t5_world.len()),
            None,
            None,
            Some(f.t5_world.unsafe_count()),
            Some(f.t5_world.auc("se-ann")),
            Some(f.t5_world.auc("se-svm")),
            Some(f.t5_paper.auc("se-ann")),
            Some(f.t5_paper.auc("se-svm")),
            Some(auc(&f.t5_world.nearest_gap)),
        ],
        &format!("{T5_WORLD} and {T5_PAPER}"),
    );
    calibration_lines(&mut d, WORLD);
    checksums(&mut d, WORLD);
    drop(d);
    finish(failures);
}

/// The card's line per head on its world calibration: the Platt fit where the slope is confirmed,
/// else the fit's slope and the smoothed share every merge is priced at.
fn calibration_lines(d: &mut Doc, dir: &str) {
    let path = format!("{dir}/world-calibration-report.json");
    let report = json(&path);
    for head in ["se-ann", "se-svm"] {
        let c = calibration(&report, head, &path);
        let n = |p: &str| Some(num(c, p, &path));
        if c["model"] == "platt" {
            d.check_after(
                &format!("{head}: P = σ("),
                &[
                    n("/platt/a"),
                    n("/platt/b"),
                    n("/platt/a"),
                    n("/platt/a_se"),
                    n("/platt_out_of_fold/brier"),
                    n("/constant_out_of_fold/brier"),
                ],
                &path,
            );
        } else {
            let share = sigmoid(num(c, "/platt/b", &path));
            d.check_after(
                &format!("{head}: slope"),
                &[n("/platt_fit/a"), n("/platt_fit/a_se"), Some(share)],
                &format!("{path} (platt_fit; the share σ(platt.b))"),
            );
        }
    }
}

/// TMPUD's 5 m rule on the calibration merges, as the report counts it.
fn tmpud_counts(d: &mut Doc, dir: &str) {
    let path = format!("{dir}/world-calibration-report.json");
    let report = json(&path);
    let g = &calibration(&report, "se-ann", &path)["target_lane_gap"];
    let c = |k: &str| g[k].as_f64();
    d.check_after(
        "TMPUD's rule on the same merges (",
        &[
            c("flagged"),
            c("flagged_unsafe"),
            c("cleared"),
            c("cleared_unsafe"),
        ],
        &format!("{path} (target_lane_gap)"),
    );
}

/// The weights' SHA-256 the card prints, as SHA256SUMS lists them.
fn checksums(d: &mut Doc, dir: &str) {
    let path = format!("{dir}/SHA256SUMS");
    let sums = read(&path);
    for file in ["encoder.bpk", "se-ann/head.bpk", "se-svm/head.bpk"] {
        let Some(line) = sums.lines().find(|l| l.ends_with(&format!("  {file}"))) else {
            d.fail(format!("{path} lists no {file}"));
            continue;
        };
        let hash = line.split_whitespace().next().unwrap_or_default();
        d.check_contains(
            &format!("{hash}  {file}"),
            &format!("the SHA-256 line of {file}"),
            &path,
        );
    }
}

/// A learning-curve table (`head, split | 1/6 … 6/6`): each cell against `curves.csv`, and
/// with `authors` the authors' figure after ours (`.760 / .800`).
fn learning_curves(d: &mut Doc, c: &Curves, src: &str, authors: bool) {
    let t = d.table("", &["head, split", "1/6", "6/6"]);
    for head in ["se-ann", "se-svm", "ceiling"] {
        for split in SPLITS {
            let name = match (authors, head) {
                (true, "se-ann") => "SE-ANN",
                (true, "se-svm") => "SE-SVM",
                _ => head,
            };
            let label = format!("={name}, {split}");
            for sixths in 1..=6 {
                let mut truth = vec![Some(c.f1(head, split, sixths))];
                if authors && head != "ceiling" {
                    truth.push(Some(c.get(head, split, sixths, "authors_f1")));
                }
                d.check_cell(t, &[&label], &format!("{sixths}/6"), &truth, src);
            }
        }
    }
}

#[test]
fn training_doc_matches_the_shipped_files() {
    let f = files();
    let mut failures = Vec::new();
    let mut d = Doc::open("docs/training.md", &mut failures);
    let src = format!("{PAPER}/f1/curves.csv");
    learning_curves(&mut d, &f.paper, &src, true);
    let run = tsv("benches/perception_run.tsv", "stage");
    let means: Vec<Option<f64>> = (1..=run.len())
        .map(|k| Some(run[&k.to_string()]["ann_mean"]))
        .collect();
    d.check_after(
        "F1 rose with the pretraining budget and then stopped: mean SE-ANN",
        &means,
        "benches/perception_run.tsv",
    );
    let (path, eval) = fresh_eval(PAPER);
    d.check_after(
        "The shipped bundles give F1",
        &[
            Some(num(&eval, "/se-ann/f1", &path)),
            Some(num(&eval, "/se-svm/f1", &path)),
            Some(num(&eval, "/se-ann/instances", &path)),
        ],
        &path,
    );
    d.check_after(
        "rank risk only weakly, at ROC AUC",
        &[
            Some(f.cal_paper.auc("se-ann")),
            Some(f.cal_paper.auc("se-svm")),
        ],
        CAL_PAPER,
    );
    drop(d);
    finish(failures);
}

#[test]
fn benchmarks_match_the_committed_files() {
    let f = files();
    let mut failures = Vec::new();
    let mut d = Doc::open("BENCHMARKS.md", &mut failures);

    // Table I, both maps, every column.
    for (anchor, map) in [("*glad-town* (", "glad-town"), ("*Town05* (", "town05")] {
        let t = d.table(
            anchor,
            &["variant", "method", "utility (mean ± std)", "GLAD − method"],
        );
        for (label, variant) in [
            ("the oracle", "oracle"),
            ("world-trained bundles", "world"),
            ("paper-preset bundles", "paper"),
            (
                "world-trained bundles, unseen merges at the share",
                "world-share",
            ),
        ] {
            let (path, rows) = table1(map, variant);
            for (method, r) in &rows {
                let Some(t) = t else { break };
                let Some(row) = d.row(t, &[&format!("={label}"), &format!("={method}")]) else {
                    continue;
                };
                let n = |p: &str| Some(num(r, p, &path));
                let paired = if r.get("glad_minus_this").is_some_and(|x| !x.is_null()) {
                    vec![
                        n("/glad_minus_this/mean"),
                        n("/glad_minus_this/ci95_low"),
                        n("/glad_minus_this/ci95_high"),
                    ]
                } else {
                    vec![]
                };
                let expect: [(usize, Vec<Option<f64>>); 8] = [
                    (2, vec![n("/utility_mean"), n("/utility_std")]),
                    (3, vec![n("/cost")]),
                    (4, vec![n("/pref")]),
                    (5, vec![n("/safe")]),
                    (6, vec![n("/safety_events_mean")]),
                    (7, vec![n("/merges_mean")]),
                    (8, vec![n("/replans_mean")]),
                    (9, paired),
                ];
                let header = d.tables[t].header.clone();
                for (k, truths) in expect {
                    let text = row.get(k).cloned().unwrap_or_default();
                    let column = header.get(k).cloned().unwrap_or_default();
                    d.compare(
                        &format!("Table I ({map}), {label}, {method}, {column}"),
                        &numbers(&text),
                        &truths,
                        &path,
                    );
                }
            }
        }
    }
    // Table I's wall time per variant (oracle, world, paper, world-share), glad-town then Town05.
    let walls: Vec<Option<f64>> = ["glad-town", "town05"]
        .iter()
        .flat_map(|map| {
            ["oracle", "world", "paper", "world-share"]
                .map(|v| json(&format!("benches/table1/{map}/{v}.json"))["seconds"].as_f64())
        })
        .collect();
    d.check_after(
        "Wall: glad-town",
        &walls,
        "benches/table1/*/*.json (seconds)",
    );

    // TMPUD's rule as calibrated (flagged / cleared), on each map's calibration merges.
    let (gfl, gfu, gcl, gcu) = f.cal_world.rule();
    let (tfl, tfu, tcl, tcu) = f.t5_world.rule();
    d.check_after(
        "flagged or cleared (",
        &[
            Some(100.0 * smoothed_share(gfl, gfu)),
            Some(100.0 * smoothed_share(gcl, gcu)),
            Some(100.0 * smoothed_share(tfl, tfu)),
            Some(100.0 * smoothed_share(tcl, tcu)),
        ],
        &format!("{CAL_WORLD} and {T5_WORLD} (the smoothed unsafe share of the merges the 5 m rule flags / clears)"),
    );

    // Why the world's merges are hard to rank: the 300 trips of seed 7.
    let t = d.table("", &["ranks the world's", "ROC AUC"]);
    d.check_header(
        t,
        "ranks the world's",
        &[Some(f.cal_300.len()), Some(f.cal_300.unsafe_count())],
        CAL_300,
    );
    for (row, truth) in [
        ("SE-ANN's raw", f.cal_300.auc("se-ann")),
        ("SE-SVM's raw", f.cal_300.auc("se-svm")),
        ("TMPUD's rule", auc(&f.cal_300.nearest_gap)),
    ] {
        d.check_cell(t, &[row], "ROC AUC", &[Some(truth)], CAL_300);
    }
    d.check_after(
        "turn unsafe after the lane change.",
        &[
            Some(f.cal_300.unsafe_after(3.0)),
            Some(f.cal_300.unsafe_count()),
            None,
            Some(f.cal_300.unsafe_median_s()),
            Some(f.cal_300.contacts()),
        ],
        &format!("{CAL_300} (the unsafe merges' contact_after_s, else closest_after_s)"),
    );

    // One world: F1, the ROC AUCs on the 941 merges, the domain gap.
    let t = d.table("", &["F1 (unsafe)", "SE-ANN", "SE-SVM", "ceiling"]);
    for (col, head) in [
        ("SE-ANN", "se-ann"),
        ("SE-SVM", "se-svm"),
        ("ceiling", "ceiling"),
    ] {
        d.check_cell(
            t,
            &["world-drawn set, same-road"],
            col,
            &both(&f.new_heads, head, 6),
            NEW_HEADS_CURVES,
        );
        d.check_cell(
            t,
            &["the paper-preset bundles"],
            col,
            &both(&f.paper, head, 6),
            &format!("{PAPER}/f1/curves.csv"),
        );
    }
    let (eval_path, eval) = (FRESH_NEW_HEADS.to_owned(), json(FRESH_NEW_HEADS));
    for (col, head) in [("SE-ANN", "se-ann"), ("SE-SVM", "se-svm")] {
        d.check_cell(
            t,
            &["fresh world-drawn set"],
            col,
            &[Some(num(&eval, &format!("/{head}/f1"), &eval_path))],
            &eval_path,
        );
    }
    let evidence = json(EVIDENCE);
    let ev = |p: &str| evidence.pointer(p).and_then(|v| v.as_f64());
    let t = d.table("", &["ranks the 941 merges", "ROC AUC"]);
    d.check_header(
        t,
        "ranks the 941 merges",
        &[
            Some(f.cal_new_heads.len()),
            Some(300.0),
            Some(11.0),
            Some(f.cal_new_heads.unsafe_count()),
        ],
        CAL_NEW_HEADS,
    );
    for (row, truth, src) in [
        (
            "new heads' SE-SVM",
            Some(f.cal_new_heads.auc("se-svm")),
            CAL_NEW_HEADS,
        ),
        (
            "new heads' SE-ANN",
            Some(f.cal_new_heads.auc("se-ann")),
            CAL_NEW_HEADS,
        ),
        (
            "paper-preset SE-SVM",
            Some(f.cal_paper.auc("se-svm")),
            CAL_PAPER,
        ),
        (
            "paper-preset SE-ANN",
            Some(f.cal_paper.auc("se-ann")),
            CAL_PAPER,
        ),
        (
            "TMPUD's rule",
            Some(auc(&f.cal_new_heads.nearest_gap)),
            CAL_NEW_HEADS,
        ),
        (
            "trained on the world-drawn set",
            ev("/world/auc_on_world_merges/affordances, trained on the dataset"),
            EVIDENCE,
        ),
        (
            "trained on the paper preset",
            ev("/paper/auc_on_world_merges/affordances, trained on the dataset"),
            EVIDENCE,
        ),
        (
            "fitted on the world's merges",
            ev("/world/auc_on_world_merges/affordances, fitted on the world (out of fold)"),
            EVIDENCE,
        ),
        (
            "the merge's identity",
            ev("/world/auc_on_world_merges/merge identity (out-of-fold unsafe share)"),
            EVIDENCE,
        ),
    ] {
        d.check_cell(t, &[row], "ROC AUC", &[truth], src);
    }
    d.check_after(
        "turn unsafe after the lane change (",
        &[
            Some(f.cal_new_heads.unsafe_after(3.0)),
            Some(f.cal_new_heads.unsafe_count()),
        ],
        &format!("{CAL_NEW_HEADS} (the unsafe merges' contact_after_s, else closest_after_s)"),
    );
    d.check_after(
        "from these calibration merges on their affordances scores ROC AUC",
        &[
            ev("/world/dataset/domain_auc_vs_world_merges"),
            None,
            ev("/paper/dataset/domain_auc_vs_world_merges"),
        ],
        EVIDENCE,
    );
    d.check_after(
        "(without lateral offset and relative yaw the AUC falls to",
        &[ev("/world/dataset/domain_auc_without_pose")],
        EVIDENCE,
    );

    // The long run, stage by stage.
    let run = tsv("benches/perception_run.tsv", "stage");
    let src = "benches/perception_run.tsv";
    let t = d.table(
        "",
        &[
            "stage",
            "instance-epochs",
            "SE-ANN same / cross (mean)",
            "pretrain s",
        ],
    );
    for (stage, r) in &run {
        let g = |c: &str| Some(r[c]);
        for (col, truths) in [
            ("instance-epochs", vec![g("instance_epochs")]),
            ("SE-ANN", vec![g("ann_same"), g("ann_cross"), g("ann_mean")]),
            ("SE-SVM", vec![g("svm_same"), g("svm_cross"), g("svm_mean")]),
            ("ceiling", vec![g("ceiling_same"), g("ceiling_cross")]),
            ("test rows", vec![g("test_same"), g("test_cross")]),
            (
                "loss",
                vec![g("loss"), g("loss_segmentation"), g("loss_affordance")],
            ),
            ("pretrain s", vec![g("pretrain_s")]),
        ] {
            d.check_cell(t, &[&format!("={stage}")], col, &truths, src);
        }
    }
    let means: Vec<Option<f64>> = (1..=run.len())
        .map(|k| Some(run[&k.to_string()]["ann_mean"]))
        .collect();
    d.check_after("Mean SE-ANN F1", &means, src);

    // The shipped estimators' fresh F1 and world calibration, as the long run's section gives them.
    let (path, eval) = fresh_eval(PAPER);
    d.check_after(
        "eval` gives SE-ANN F1",
        &[
            Some(num(&eval, "/se-ann/f1", &path)),
            Some(num(&eval, "/se-svm/f1", &path)),
        ],
        &path,
    );
    let report_path = format!("{PAPER}/world-calibration-report.json");
    let report = json(&report_path);
    let fit = |h: &str, p: &str| Some(num(calibration(&report, h, &report_path), p, &report_path));
    d.check_after(
        "confirms neither slope (SE-ANN",
        &[
            fit("se-ann", "/platt_fit/a"),
            fit("se-ann", "/platt_fit/a_se"),
            fit("se-svm", "/platt_fit/a"),
            fit("se-svm", "/platt_fit/a_se"),
        ],
        &report_path,
    );

    // The recipe sweep, arm by arm.
    let sweep = tsv("benches/perception_sweep.tsv", "arm");
    let src = "benches/perception_sweep.tsv";
    let t = d.table(
        "",
        &[
            "arm",
            "rows × epochs",
            "SE-ANN same / cross (mean)",
            "pretrain s",
        ],
    );
    for (arm, r) in &sweep {
        let g = |c: &str| Some(r[c]);
        for (col, truths) in [
            ("rows × epochs", vec![g("pretrain_rows"), g("epochs")]),
            ("SE-ANN", vec![g("ann_same"), g("ann_cross"), g("ann_mean")]),
            ("SE-SVM", vec![g("svm_same"), g("svm_cross")]),
            ("ceiling", vec![g("ceiling_same"), g("ceiling_cross")]),
            ("test rows", vec![g("test_same"), g("test_cross")]),
            ("pretrain s", vec![g("pretrain_s")]),
        ] {
            d.check_cell(t, &[&format!("={arm}")], col, &truths, src);
        }
    }
    let best = sweep.values().map(|r| r["ann_mean"]).max_by(f64::total_cmp);
    d.check_after("Best arm by mean SE-ANN F1:", &[None, best], src);

    // The one-world recipe comparison: the fine-tuned column against its JSON, its AUCs
    // recomputed from the committed merges.
    let src = "benches/one-world-fine-tune.json";
    let ft = json(src);
    let merges_src = "benches/world-calibration-11-fine-tune-bundles.csv";
    let m = merges(merges_src);
    let t = d.table(
        "### One world: which recipe",
        &["new heads over the shipped encoder", "fine-tuned encoder"],
    );
    let n = |p: &str| Some(num(&ft, p, src));
    let col = "fine-tuned encoder";
    for (row, truths) in [
        (
            "F1 same-road / cross-road, SE-ANN",
            vec![
                n("/f1_6_of_6/se-ann same-road"),
                n("/f1_6_of_6/se-ann cross-road"),
            ],
        ),
        (
            "F1 same-road / cross-road, SE-SVM",
            vec![
                n("/f1_6_of_6/se-svm same-road"),
                n("/f1_6_of_6/se-svm cross-road"),
            ],
        ),
        (
            "F1 on the fresh 2,000",
            vec![n("/f1_fresh/se-ann"), n("/f1_fresh/se-svm")],
        ),
        (
            "ROC AUC on the 941 merges, SE-ANN",
            vec![Some(m.auc("se-ann"))],
        ),
        (
            "ROC AUC on the 941 merges, SE-SVM",
            vec![Some(m.auc("se-svm"))],
        ),
        (
            "Platt slope",
            vec![
                n("/calibration/se-ann/platt_slope"),
                n("/calibration/se-ann/platt_slope_se"),
                n("/calibration/se-svm/platt_slope"),
                n("/calibration/se-svm/platt_slope_se"),
            ],
        ),
        (
            "out-of-fold Brier",
            vec![
                n("/calibration/se-ann/brier_out_of_fold"),
                n("/calibration/se-svm/brier_out_of_fold"),
            ],
        ),
    ] {
        d.check_cell(t, &[row], col, &truths, src);
    }
    // The second fresh seed: both columns' AUCs from the two committed calibrations.
    for (column, path) in [
        (col, "benches/world-calibration-13-fine-tune-bundles.csv"),
        (
            "new heads over the shipped encoder",
            "benches/world-calibration-13-new-heads-bundles.csv",
        ),
    ] {
        let m13 = merges(path);
        for (row, head) in [
            ("second fresh seed (13; 35 unsafe), SE-ANN", "se-ann"),
            ("the same, SE-SVM", "se-svm"),
        ] {
            d.check_cell(t, &[row], column, &[Some(m13.auc(head))], path);
        }
    }
    drop(d);
    finish(failures);
}

#[test]
fn reproducing_times_match_table1() {
    let mut failures = Vec::new();
    let mut d = Doc::open("docs/reproducing.md", &mut failures);
    let minutes = |map: &str| {
        let s: f64 = ["oracle", "world", "paper", "world-share"]
            .iter()
            .map(|v| {
                json(&format!("benches/table1/{map}/{v}.json"))["seconds"]
                    .as_f64()
                    .unwrap_or(f64::NAN)
            })
            .sum();
        Some(s / 60.0)
    };
    let t = d.table("", &["the paper", "command", "time on 2 cores"]);
    d.check_cell(
        t,
        &["Table I"],
        "time on 2 cores",
        &[minutes("glad-town"), minutes("town05")],
        "benches/table1/*/*.json (seconds, the four variants summed)",
    );
    drop(d);
    finish(failures);
}

#[test]
fn the_shipped_bundles_notebook_runs() {
    // As collector/tests/python.rs runs notebooks/01_dataset.ipynb: the project's .venv (made by
    // scripts/setup.sh), else `jupyter` on the PATH. The notebook reads only committed files.
    let venv = root().join(".venv/bin/jupyter");
    let jupyter = if venv.exists() {
        venv
    } else {
        PathBuf::from("jupyter")
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("executed.ipynb");
    let o = std::process::Command::new(&jupyter)
        .args([
            "nbconvert",
            "--to",
            "notebook",
            "--execute",
            "--ExecutePreprocessor.timeout=300",
            "--output",
        ])
        .arg(&out)
        .arg(root().join("notebooks/03_shipped.ipynb"))
        .env("GLAD_ROOT", root())
        .output()
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/setup.sh)", jupyter.display()));
    assert!(
        o.status.success(),
        "notebooks/03_shipped.ipynb failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("image/png"),
        "notebooks/03_shipped.ipynb drew no figure"
    );
}
