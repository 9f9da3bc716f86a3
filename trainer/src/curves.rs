//! Learning curves: both heads on 1/6 … 6/6 of D_train in both split settings, scored on D_test —
//! F1 of the unsafe class, precision, recall, accuracy and the confusion matrix — to
//! `curves.csv`, `curves.json` and `f1-curves.png` with the authors' curves drawn beside ours.
//! Each point is journalled as it is scored (`points.jsonl`), so a rerun of a killed run scores
//! only the points it had not finished.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use glad::estimator::manifest::Confusion;
use glad::picture::lines::{draw_lines, LineSeries};
use serde::{Deserialize, Serialize};

use crate::ceiling::{ceiling_point, CeilingConfig, CeilingModel, CEILING_HEAD};
use crate::features::Features;
use crate::heads::{ann_probabilities, fit_ann, AnnConfig};
use crate::provenance::Leak;
use crate::scoring::{verdicts, CurvePoint, THRESHOLD};
use crate::splits::{Split, SplitKind};
use crate::svm::{fit_svm, svm_probabilities, SvmConfig};

/// The authors' F1 at 1/6 … 6/6 (the paper's Fig. 4, [`glad::paper::F1_CURVES`]): (head, split) →
/// values.
pub const AUTHORS_F1: [(&str, SplitKind, [f64; 6]); 4] = [
    authors_curve(glad::paper::F1_CURVES[0]),
    authors_curve(glad::paper::F1_CURVES[1]),
    authors_curve(glad::paper::F1_CURVES[2]),
    authors_curve(glad::paper::F1_CURVES[3]),
];

/// One of the authors' curves as (head label, split, F1 at k/6).
const fn authors_curve(c: glad::paper::F1Curve) -> (&'static str, SplitKind, [f64; 6]) {
    let split = match c.split {
        glad::paper::Split::SameRoad => SplitKind::SameRoad,
        glad::paper::Split::CrossRoad => SplitKind::CrossRoad,
    };
    (c.head.label(), split, c.f1)
}

/// Options of a curves run.
pub struct CurvesConfig {
    /// SE-ANN options.
    pub ann: AnnConfig,
    /// SE-SVM options.
    pub svm: SvmConfig,
    /// Split seed.
    pub seed: u64,
    /// Training share.
    pub train_share: f64,
    /// Which fractions k/6 to run.
    pub sixths: Vec<usize>,
    /// Which splits.
    pub splits: Vec<SplitKind>,
    /// The model of the perception ceiling, when the curves draw it.
    pub ceiling: CeilingModel,
    /// What the encoder's pretraining shares with the scored rows, when the user let it score
    /// anyway (`--allow-leak`): recorded in `curves.json`.
    pub allowed_leak: Option<Leak>,
}

/// Runs the curves and writes the outputs into `out`; with `ceiling` (the affordance inputs of the
/// same instances, [`crate::ceiling::affordance_features`]) the perception ceiling is scored on the
/// same splits and sixths and drawn beside the heads.
pub fn run_curves(
    feats: &Features,
    ceiling: Option<&Features>,
    cfg: &CurvesConfig,
    out: &Path,
) -> Result<Vec<CurvePoint>> {
    std::fs::create_dir_all(out)?;
    let ceiling_cfg = CeilingConfig {
        model: cfg.ceiling,
        svm: cfg.svm.clone(),
        ann: cfg.ann.clone(),
        seed: cfg.seed,
        train_share: cfg.train_share,
        sixths: cfg.sixths.clone(),
        splits: cfg.splits.clone(),
    };
    let mut journal = Journal::open(out, &CurvesRun::new(feats, ceiling.is_some(), cfg))?;
    let mut points = Vec::new();
    for &kind in &cfg.splits {
        let split = Split::new(kind, &feats.roads, cfg.train_share, cfg.seed);
        eprintln!(
            "{}: {} train / {} test instances{}",
            kind.as_str(),
            split.train.len(),
            split.test.len(),
            if split.train_roads.is_empty() {
                String::new()
            } else {
                format!(", {} training roads", split.train_roads.len())
            }
        );
        for &k in &cfg.sixths {
            for head in ["se-ann", "se-svm"] {
                if let Some(point) = journal.done(head, kind, k) {
                    eprintln!(
                        "  {head} {k}/6: F1 {:.3}, scored by an earlier run ({})",
                        point.metrics.f1,
                        journal.path.display()
                    );
                    points.push(point);
                    continue;
                }
                let point = score_head(feats, &split, head, kind, k, cfg)?;
                journal.record(&point)?;
                points.push(point);
            }
            if let Some(aff) = ceiling {
                if let Some(point) = journal.done(CEILING_HEAD, kind, k) {
                    points.push(point);
                    continue;
                }
                let point = ceiling_point(aff, &split, k, &ceiling_cfg)?;
                eprintln!(
                    "  {CEILING_HEAD} {k}/6 ({} rows, ground-truth affordances): F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3}, {:.1} s",
                    point.train_len, point.metrics.f1, point.metrics.precision, point.metrics.recall, point.metrics.accuracy, point.fit_seconds
                );
                journal.record(&point)?;
                points.push(point);
            }
        }
    }
    write_outputs(&points, cfg.allowed_leak.as_ref(), feats, out)?;
    Ok(points)
}

/// Fits `head` on k/6 of the split's D_train and scores it on D_test, printing the point.
fn score_head(
    feats: &Features,
    split: &Split,
    head: &str,
    kind: SplitKind,
    k: usize,
    cfg: &CurvesConfig,
) -> Result<CurvePoint> {
    let train = split.fraction(k);
    let test_labels: Vec<u8> = split.test.iter().map(|&i| feats.labels[i]).collect();
    let t = Instant::now();
    let p = if head == "se-ann" {
        let m = fit_ann(feats, train, &cfg.ann, |_, _| {})?;
        ann_probabilities(&m, feats, &split.test)
    } else {
        let (m, s) = fit_svm(feats, train, &cfg.svm)?;
        svm_probabilities(&m, &s, feats, &split.test)
    };
    let confusion = Confusion::from_pairs(&test_labels, &verdicts(&p, THRESHOLD));
    let authors = AUTHORS_F1
        .iter()
        .find(|(h, s, _)| *h == head && *s == kind)
        .map(|a| a.2[k - 1])
        .unwrap_or(f64::NAN);
    let point = CurvePoint {
        head: head.into(),
        split: kind.as_str().into(),
        sixths: k,
        train_len: train.len(),
        test_len: split.test.len(),
        metrics: confusion.metrics(),
        confusion,
        authors_f1: authors,
        fit_seconds: t.elapsed().as_secs_f64(),
    };
    eprintln!(
        "  {head} {k}/6 ({} rows): F1 {:.3} (authors {:.3}), precision {:.3}, recall {:.3}, accuracy {:.3}, {:.1} s",
        train.len(), point.metrics.f1, authors, point.metrics.precision, point.metrics.recall, point.metrics.accuracy, point.fit_seconds
    );
    Ok(point)
}

/// What a curves run's points depend on: the features (by their encoder, source and rows), the
/// heads' and the split's settings, and whether the ceiling is scored. A journal of another run
/// is not reused.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct CurvesRun {
    generator: String,
    encoder_sha256: String,
    source: String,
    rows: usize,
    direction: bool,
    ann: AnnConfig,
    svm: SvmConfig,
    seed: u64,
    train_share: f64,
    ceiling: Option<CeilingModel>,
}

impl CurvesRun {
    fn new(feats: &Features, ceiling: bool, cfg: &CurvesConfig) -> Self {
        Self {
            generator: format!("glad-train {}", env!("CARGO_PKG_VERSION")),
            encoder_sha256: feats.encoder_sha256.clone(),
            source: feats.source.clone(),
            rows: feats.n,
            direction: feats.direction,
            ann: cfg.ann.clone(),
            svm: cfg.svm.clone(),
            seed: cfg.seed,
            train_share: cfg.train_share,
            ceiling: ceiling.then_some(cfg.ceiling),
        }
    }
}

/// The points a curves run has scored, `OUT/points.jsonl`: the run on its first line, then one
/// point a line, appended as each is scored. A point is a pure function of the run, so a rerun
/// of the same run takes the points the journal holds instead of fitting them again; a torn last
/// line (a run killed while writing it) is dropped.
struct Journal {
    path: PathBuf,
    file: std::fs::File,
    done: HashMap<(String, String, usize), CurvePoint>,
}

impl Journal {
    /// Opens the journal in `out` for `run`: the points of an earlier run of the same settings,
    /// or a new journal (replacing one of other settings).
    fn open(out: &Path, run: &CurvesRun) -> Result<Self> {
        let path = out.join("points.jsonl");
        let mut done = HashMap::new();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        let mut lines = text.lines();
        let same = lines
            .next()
            .and_then(|l| serde_json::from_str::<CurvesRun>(l).ok())
            .is_some_and(|r| &r == run);
        if same {
            for p in lines.map_while(|l| serde_json::from_str::<CurvePoint>(l).ok()) {
                done.insert((p.head.clone(), p.split.clone(), p.sixths), p);
            }
        }
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .with_context(|| format!("{}: cannot open", path.display()))?;
        if !same {
            file.set_len(0)?;
            writeln!(file, "{}", serde_json::to_string(run)?)
                .with_context(|| format!("{}: cannot write", path.display()))?;
        } else if !done.is_empty() {
            // Drop a torn last line, so that new points start on a line of their own.
            let mut kept = text
                .lines()
                .take(done.len() + 1)
                .collect::<Vec<_>>()
                .join("\n");
            kept.push('\n');
            file.set_len(0)?;
            file.write_all(kept.as_bytes())?;
            eprintln!(
                "{}: {} points scored by an earlier run of these settings are reused",
                path.display(),
                done.len()
            );
        }
        Ok(Self { path, file, done })
    }

    /// The point `(head, split, k)` when the journal holds it.
    fn done(&self, head: &str, split: SplitKind, k: usize) -> Option<CurvePoint> {
        self.done
            .get(&(head.to_owned(), split.as_str().to_owned(), k))
            .cloned()
    }

    /// Appends a scored point, in one write.
    fn record(&mut self, point: &CurvePoint) -> Result<()> {
        let line = format!("{}\n", serde_json::to_string(point)?);
        self.file
            .write_all(line.as_bytes())
            .with_context(|| format!("{}: cannot write", self.path.display()))
    }
}

fn write_outputs(
    points: &[CurvePoint],
    leak: Option<&Leak>,
    feats: &Features,
    out: &Path,
) -> Result<()> {
    let mut csv = String::from("head,split,sixths,train_len,test_len,f1,precision,recall,accuracy,tp,tn,fp,fn,authors_f1,fit_seconds\n");
    for p in points {
        csv += &format!(
            "{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{:.3},{:.2}\n",
            p.head,
            p.split,
            p.sixths,
            p.train_len,
            p.test_len,
            p.metrics.f1,
            p.metrics.precision,
            p.metrics.recall,
            p.metrics.accuracy,
            p.confusion.tp,
            p.confusion.tn,
            p.confusion.fp,
            p.confusion.fn_,
            p.authors_f1,
            p.fit_seconds
        );
    }
    std::fs::write(out.join("curves.csv"), csv)?;
    std::fs::write(
        out.join("curves.json"),
        serde_json::to_string_pretty(&serde_json::json!({
            "points": points,
            "leak": leak,
            "input": {
                "encoder_features": feats.encoder_len(),
                "direction": feats.direction,
                "rows": feats.n,
                "image_size": feats.image_size,
                "source": feats.source,
            },
        }))?,
    )?;
    let series = f1_series(points);
    draw_lines(
        "F1 of the unsafe class vs share of D_train",
        "share of D_train",
        "F1 (unsafe)",
        &series,
        None,
        (900, 600),
        &out.join("f1-curves.png"),
    )?;
    Ok(())
}

/// The lines of the F1 picture: ours and the authors' (dashed) per head and split, and the
/// ceiling per split where it was scored.
fn f1_series(points: &[CurvePoint]) -> Vec<LineSeries> {
    let mut series = Vec::new();
    for (c, (head, kind, authors)) in AUTHORS_F1.iter().enumerate() {
        let ours: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.head == *head && p.split == kind.as_str())
            .map(|p| (p.sixths as f64 / 6.0, p.metrics.f1))
            .collect();
        let label = format!("{} {}", head.to_uppercase(), kind.as_str());
        if !ours.is_empty() {
            series.push(LineSeries {
                name: format!("{label} (ours)"),
                points: ours,
                colour: c,
                dashed: false,
            });
        }
        series.push(LineSeries {
            name: format!("{label} (authors)"),
            points: authors
                .iter()
                .enumerate()
                .map(|(k, &v)| ((k + 1) as f64 / 6.0, v))
                .collect(),
            colour: c,
            dashed: true,
        });
    }
    for (c, kind) in [SplitKind::SameRoad, SplitKind::CrossRoad]
        .iter()
        .enumerate()
    {
        let ceiling: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.head == CEILING_HEAD && p.split == kind.as_str())
            .map(|p| (p.sixths as f64 / 6.0, p.metrics.f1))
            .collect();
        if !ceiling.is_empty() {
            series.push(LineSeries {
                name: format!("ceiling {} (ground-truth affordances)", kind.as_str()),
                points: ceiling,
                colour: AUTHORS_F1.len() + c,
                dashed: false,
            });
        }
    }
    series
}
