//! Export and evaluation of estimator bundles: train a head on the full D_train of a split, score
//! it on D_test (confusion matrix, metrics, P(unsafe) histograms per cell, calibration) and write
//! the bundle; score any bundle on any dataset.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use glad::estimator::bundle::{file_sha256, load_encoder, save_bundle, EstimatorBundle, Head};
use glad::estimator::encoder::FEATURE_CAMERA_ORDER;
use glad::estimator::manifest::{
    Confusion, EstimatorKind, EstimatorManifest, Metrics, Provenance, RiskHistograms, SvmManifest,
    BUNDLE_SCHEMA,
};
use glad::trial::layout::{PAPER_CAMERAS, PAPER_FRAME_OFFSETS};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::calibration::{calibration, draw_reliability, Calibration, CALIBRATION_BINS};
use crate::ceiling::{ceiling_point, CeilingConfig, CeilingModel};
use crate::data::ImData;
use crate::features::Features;
use crate::heads::{ann_probabilities, fit_ann, AnnConfig};
use crate::scoring::{verdicts, THRESHOLD};
use crate::splits::{Split, SplitKind, TRAIN_SHARE};
use crate::svm::{fit_svm, svm_probabilities, SvmConfig};

/// Bins of the μ histograms.
pub const HISTOGRAM_BINS: usize = 20;

/// How an exported head is trained: on which split, drawn with which seed, and each head's
/// settings.
#[derive(Debug, Clone, Copy)]
pub struct HeadTraining<'a> {
    /// The split whose D_train it learns and whose D_test scores it.
    pub split_kind: SplitKind,
    /// The split's seed, also the perception ceiling's.
    pub seed: u64,
    /// SE-ANN's settings.
    pub ann: &'a AnnConfig,
    /// SE-SVM's settings.
    pub svm: &'a SvmConfig,
}

/// Trains `kind` on the split's D_train as `training` says and writes its bundle to `out`, with
/// the perception ceiling of `ceiling` (the affordances' features) where given. Returns the
/// manifest.
pub fn export(
    feats: &Features,
    encoder_path: &Path,
    kind: EstimatorKind,
    training: &HeadTraining<'_>,
    ceiling: Option<&Features>,
    out: &Path,
) -> Result<EstimatorManifest> {
    let HeadTraining {
        split_kind,
        seed,
        ann,
        svm,
    } = *training;
    let sha = file_sha256(encoder_path)
        .with_context(|| format!("{}: cannot read the encoder", encoder_path.display()))?;
    if sha != feats.encoder_sha256 {
        bail!(
            "{}: this encoder ({:.12}…) is not the one the features were extracted with ({:.12}…)",
            encoder_path.display(),
            sha,
            feats.encoder_sha256
        );
    }
    let device = glad::estimator::default_device();
    let encoder = load_encoder(encoder_path, &device)?;
    let split = Split::new(split_kind, &feats.roads, TRAIN_SHARE, seed);
    let labels: Vec<u8> = split.test.iter().map(|&i| feats.labels[i]).collect();
    let fitted = fit_head(feats, &split, kind, ann, svm)?;
    let confusion = Confusion::from_pairs(&labels, &verdicts(&fitted.p, THRESHOLD));
    let ceiling = match ceiling {
        Some(aff) => {
            let cfg = CeilingConfig {
                model: CeilingModel::Gbdt,
                svm: svm.clone(),
                ann: ann.clone(),
                seed,
                train_share: TRAIN_SHARE,
                sixths: vec![6],
                splits: vec![split_kind],
            };
            Some(ceiling_point(aff, &split, 6, &cfg)?.metrics)
        }
        None => None,
    };
    let mut manifest = EstimatorManifest {
        schema: BUNDLE_SCHEMA,
        kind,
        image_size: feats.image_size,
        feature_len: feats.encoder_len(),
        direction_input: feats.direction,
        input_layout: input_layout(feats),
        feature_cameras: FEATURE_CAMERA_ORDER
            .iter()
            .map(|&c| PAPER_CAMERAS[c].name.to_owned())
            .collect(),
        encoder_sha256: String::new(),
        threshold: THRESHOLD as f64,
        hidden_units: fitted.hidden,
        svm: fitted.svm,
        metrics: confusion.metrics(),
        confusion,
        ceiling,
        histograms: RiskHistograms::from_scores(&labels, &fitted.p, THRESHOLD, HISTOGRAM_BINS),
        provenance: Provenance {
            dataset: feats.source.clone(),
            split: split_kind.as_str().into(),
            seed,
            train_len: split.train.len(),
            test_len: split.test.len(),
            label_rule: (!feats.label_rule.is_empty()).then(|| feats.label_rule.clone()),
        },
    };
    save_bundle(out, &mut manifest, &encoder, &fitted.head)?;
    write_calibration(&labels, &fitted.p, kind, split_kind, out)?;
    Ok(manifest)
}

/// A head trained on D_train with its P(unsafe) on D_test and what its manifest records of it.
struct FittedHead {
    head: Head,
    /// P(unsafe) of each D_test row.
    p: Vec<f32>,
    /// SE-ANN's hidden units.
    hidden: Option<usize>,
    /// SE-SVM's kernel, offset and Platt scaling.
    svm: Option<SvmManifest>,
}

/// Trains the head of `kind` on the split's D_train (SE-ANN with a progress bar) and scores
/// D_test.
fn fit_head(
    feats: &Features,
    split: &Split,
    kind: EstimatorKind,
    ann: &AnnConfig,
    svm: &SvmConfig,
) -> Result<FittedHead> {
    Ok(match kind {
        EstimatorKind::SeAnn => {
            let bar = ProgressBar::new(ann.epochs as u64).with_style(
                ProgressStyle::with_template("SE-ANN [{bar:30}] epoch {pos}/{len} {msg} eta {eta}")
                    .expect("template")
                    .progress_chars("=> "),
            );
            let m = fit_ann(feats, &split.train, ann, |_, l| {
                bar.inc(1);
                bar.set_message(format!("NLL {l:.4}"));
            })?;
            bar.finish_and_clear();
            let p = ann_probabilities(&m, feats, &split.test);
            FittedHead {
                head: Head::Ann(m),
                p,
                hidden: Some(ann.hidden),
                svm: None,
            }
        }
        EstimatorKind::SeSvm => {
            let (m, s) = fit_svm(feats, &split.train, svm)?;
            let p = svm_probabilities(&m, &s, feats, &split.test);
            let sm = SvmManifest {
                gamma: s.gamma,
                rho: s.rho,
                platt_a: s.platt_a,
                platt_b: s.platt_b,
                support_len: m.support_len(),
            };
            FittedHead {
                head: Head::Svm(m, s),
                p,
                hidden: None,
                svm: Some(sm),
            }
        }
    })
}

/// The manifest's description of the head's input, from the paper's instance layout.
fn input_layout(feats: &Features) -> String {
    let cameras: Vec<&str> = PAPER_CAMERAS.iter().map(|c| c.name).collect();
    format!(
        "IM u8 [{} frames][{} cameras: {}][S][S][RGB]; per camera the frames stacked as {} channels ÷ 255; head input: {} encoder features{}",
        PAPER_FRAME_OFFSETS.len(),
        cameras.len(),
        cameras.join(", "),
        PAPER_FRAME_OFFSETS.len() * 3,
        feats.encoder_len(),
        if feats.direction { " then the merge direction one-hot [mergeleft, mergeright]" } else { "" }
    )
}

/// Writes the calibration of P(unsafe) on the test split beside the bundle (`calibration.json`,
/// `reliability.png`; the loader ignores them) and reports it.
fn write_calibration(
    labels: &[u8],
    p: &[f32],
    kind: EstimatorKind,
    split_kind: SplitKind,
    out: &Path,
) -> Result<()> {
    let cal = calibration(labels, p, CALIBRATION_BINS);
    std::fs::write(
        out.join("calibration.json"),
        serde_json::to_string_pretty(&cal)?,
    )?;
    draw_reliability(
        &cal,
        &format!(
            "{} reliability on the {} test split ({} rows)",
            kind.as_str().to_uppercase(),
            split_kind.as_str(),
            cal.rows
        ),
        &out.join("reliability.png"),
    )?;
    eprintln!(
        "{}: P(unsafe) on the test split: Brier {:.3}, ECE {:.3} ({} bins) — {}/calibration.json, reliability.png",
        kind.as_str(),
        cal.brier,
        cal.ece,
        CALIBRATION_BINS,
        out.display()
    );
    Ok(())
}

/// Scores of a bundle on a dataset (`glad-train eval --json`).
#[derive(Debug, Serialize)]
pub struct EvalReport {
    /// The bundle.
    pub estimator: PathBuf,
    /// The dataset.
    pub data: PathBuf,
    /// Instances scored.
    pub instances: usize,
    /// F1 of the unsafe class.
    pub f1: f64,
    /// Precision.
    pub precision: f64,
    /// Recall.
    pub recall: f64,
    /// Accuracy.
    pub accuracy: f64,
    /// Confusion matrix.
    pub confusion: Confusion,
    /// Calibration of P(unsafe) on the dataset.
    pub calibration: Calibration,
    /// The bundle's own scores on its test split and the perception ceiling on the same rows, from
    /// its manifest (what the encoder recovers of the learnable signal).
    pub test_split: Metrics,
    /// The ceiling on that test split, when it was measured at export.
    pub test_split_ceiling: Option<Metrics>,
    /// Whether the dataset is the one the bundle was trained on: its scores then include the
    /// training rows (only `test_split` is a held-out score).
    pub includes_training_rows: bool,
    /// P(unsafe) of every instance, in the dataset's order (`eval --probabilities` writes them).
    #[serde(skip)]
    pub probabilities: Vec<f32>,
}

/// Runs a bundle over every IM of a dataset.
pub fn eval(bundle_dir: &Path, data_path: &Path, batch: usize) -> Result<EvalReport> {
    let device = glad::estimator::default_device();
    let bundle = EstimatorBundle::load(bundle_dir, &device)?;
    let data = ImData::open(data_path)?;
    if data.image_size() != bundle.manifest.image_size as usize {
        bail!(
            "{}: images are {} px, but the estimator in {} takes {} px",
            data_path.display(),
            data.image_size(),
            bundle_dir.display(),
            bundle.manifest.image_size
        );
    }
    let same_file = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    };
    let includes_training_rows =
        same_file(data_path, Path::new(&bundle.manifest.provenance.dataset));
    if includes_training_rows {
        eprintln!(
            "warning: {} is the dataset {} was trained on: these scores include its {} training rows; its held-out score is the test-split F1 below",
            data_path.display(),
            bundle_dir.display(),
            bundle.manifest.provenance.train_len
        );
    }
    let bar = ProgressBar::new(data.len() as u64).with_style(
        ProgressStyle::with_template("eval [{bar:30}] {pos}/{len} {per_sec} eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    let all: Vec<usize> = (0..data.len()).collect();
    let sides = data
        .file
        .behaviors()
        .with_context(|| format!("{}: /behavior", data_path.display()))?;
    let mut p = Vec::with_capacity(data.len());
    for chunk in all.chunks(batch.max(1)) {
        let ims = data.ims(chunk)?;
        let refs: Vec<&[u8]> = ims.iter().map(|v| v.as_slice()).collect();
        let chunk_sides: Vec<u8> = chunk.iter().map(|&i| sides[i]).collect();
        p.extend(bundle.unsafe_probability(&refs, &chunk_sides));
        bar.inc(chunk.len() as u64);
    }
    bar.finish_and_clear();
    let confusion = Confusion::from_pairs(
        &data.labels,
        &verdicts(&p, bundle.manifest.threshold as f32),
    );
    let Metrics {
        f1,
        precision,
        recall,
        accuracy,
    } = confusion.metrics();
    Ok(EvalReport {
        estimator: bundle_dir.to_owned(),
        data: data_path.to_owned(),
        instances: data.len(),
        f1,
        precision,
        recall,
        accuracy,
        confusion,
        calibration: calibration(&data.labels, &p, CALIBRATION_BINS),
        test_split: bundle.manifest.metrics,
        test_split_ceiling: bundle.manifest.ceiling,
        includes_training_rows,
        probabilities: p,
    })
}
