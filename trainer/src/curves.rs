//! Learning curves: both heads on 1/6 … 6/6 of D_train in both split settings, scored on D_test —
//! F1 of the unsafe class, precision, recall, accuracy and the confusion matrix — to
//! `curves.csv`, `curves.json` and `f1-curves.png` with the authors' curves drawn beside ours.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use glad::estimator::manifest::{Confusion, Metrics};
use glad::picture::lines::{draw_lines, LineSeries};
use serde::Serialize;

use crate::ceiling::{ceiling_point, CeilingConfig, CeilingModel, CEILING_HEAD};
use crate::features::Features;
use crate::heads::{ann_probabilities, fit_ann, fit_svm, svm_probabilities, AnnConfig, SvmConfig};
use crate::provenance::Leak;
use crate::splits::{Split, SplitKind};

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

/// One point of a learning curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    /// `se-ann` or `se-svm`.
    pub head: String,
    /// `same-road` or `cross-road`.
    pub split: String,
    /// k of k/6.
    pub sixths: usize,
    /// Training rows used.
    pub train_len: usize,
    /// Test rows.
    pub test_len: usize,
    /// Scores.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Confusion matrix.
    pub confusion: Confusion,
    /// The authors' F1 at this point.
    pub authors_f1: f64,
    /// Fit time (s).
    pub fit_seconds: f64,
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

/// Verdict threshold on P(unsafe) of the curves and of exported bundles.
pub const THRESHOLD: f32 = 0.5;

/// Verdicts (1 = unsafe) at P(unsafe) ≥ `threshold`.
pub fn verdicts(p: &[f32], threshold: f32) -> Vec<u8> {
    p.iter().map(|&v| (v >= threshold) as u8).collect()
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
    let mut points = Vec::new();
    for &kind in &cfg.splits {
        let split = Split::new(kind, &feats.roads, cfg.train_share, cfg.seed);
        let test_labels: Vec<u8> = split.test.iter().map(|&i| feats.labels[i]).collect();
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
            let train = split.fraction(k);
            for head in ["se-ann", "se-svm"] {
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
                points.push(point);
            }
            if let Some(aff) = ceiling {
                let point = ceiling_point(aff, &split, k, &ceiling_cfg)?;
                eprintln!(
                    "  {CEILING_HEAD} {k}/6 ({} rows, ground-truth affordances): F1 {:.3}, precision {:.3}, recall {:.3}, accuracy {:.3}, {:.1} s",
                    point.train_len, point.metrics.f1, point.metrics.precision, point.metrics.recall, point.metrics.accuracy, point.fit_seconds
                );
                points.push(point);
            }
        }
    }
    write_outputs(&points, cfg.allowed_leak.as_ref(), feats, out)?;
    Ok(points)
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
