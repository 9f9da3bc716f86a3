//! The perception ceiling: how well the merge label can be told from what a perfect encoder would
//! hand the heads — the simulator's ground-truth affordances of the four kept frames (lateral
//! offset, relative yaw, gaps and relative speeds of the nearest vehicles ahead and behind in the
//! own and the target lane) and the merge direction. Scored on the same splits and sixths as the
//! heads' learning curves, it says how much of the learnable signal an encoder recovers.
//!
//! The model is gradient-boosted trees (forust-ml, XGBoost's algorithm) by default; SE-ANN's MLP and
//! an RBF SVM (our SE-SVM solver) are the alternatives. `BENCHMARKS.md` has the measurement that
//! chose between them.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Result};
use glad::estimator::manifest::Confusion;
use serde::{Deserialize, Serialize};

use crate::data::ImData;
use crate::features::Features;
use crate::heads::{ann_probabilities, fit_ann, AnnConfig};
use crate::scoring::{verdicts, CurvePoint, THRESHOLD};
use crate::splits::{Split, SplitKind};
use crate::svm::{fit_svm, svm_probabilities, SvmConfig};

/// The ceiling's name in curves, tables and pictures.
pub const CEILING_HEAD: &str = "ceiling";

/// Which model the ceiling fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum CeilingModel {
    /// Gradient-boosted trees: [`GBDT_TREES`] trees of depth ≤ [`GBDT_DEPTH`], learning rate
    /// [`GBDT_LEARNING_RATE`], log loss, one thread (the same bits whatever the machine).
    #[default]
    Gbdt,
    /// RBF SVM on the standardised numbers (γ = 1 / inputs), Platt probabilities.
    Svm,
    /// SE-ANN's MLP (1024 hidden units, Adadelta) on the raw numbers.
    Ann,
}

/// Trees of the gradient-boosting ceiling.
pub const GBDT_TREES: usize = 200;
/// Their largest depth.
pub const GBDT_DEPTH: usize = 6;
/// Their learning rate.
pub const GBDT_LEARNING_RATE: f32 = 0.1;

/// Fits gradient-boosted trees on rows `train` and returns P(unsafe) of rows `test`.
fn gbdt_probabilities(
    aff: &Features,
    train: &[usize],
    test: &[usize],
    seed: u64,
) -> Result<Vec<f32>> {
    use forust_ml::{GradientBooster, Matrix};
    // forust reads column-major f64 matrices.
    let columns = |rows: &[usize]| -> Vec<f64> {
        (0..aff.f)
            .flat_map(|c| rows.iter().map(move |&i| aff.row(i)[c] as f64))
            .collect()
    };
    let x_train = columns(train);
    let y: Vec<f64> = train.iter().map(|&i| aff.labels[i] as f64).collect();
    let mut model = GradientBooster::default()
        .set_iterations(GBDT_TREES)
        .set_max_depth(GBDT_DEPTH)
        .set_learning_rate(GBDT_LEARNING_RATE)
        .set_parallel(false)
        .set_seed(seed);
    model
        .fit_unweighted(&Matrix::new(&x_train, train.len(), aff.f), &y, None)
        .map_err(|e| anyhow::anyhow!("gradient boosting: {e}"))?;
    let x_test = columns(test);
    Ok(model
        .predict(&Matrix::new(&x_test, test.len(), aff.f), false)
        .into_iter()
        .map(|log_odds| (1.0 / (1.0 + (-log_odds).exp())) as f32)
        .collect())
}

/// Options of a ceiling run.
#[derive(Debug, Clone)]
pub struct CeilingConfig {
    /// The model.
    pub model: CeilingModel,
    /// SVM options (C, tolerance, Platt folds' seed).
    pub svm: SvmConfig,
    /// MLP options.
    pub ann: AnnConfig,
    /// Split seed.
    pub seed: u64,
    /// Training share.
    pub train_share: f64,
    /// Which fractions k/6 to run.
    pub sixths: Vec<usize>,
    /// Which splits.
    pub splits: Vec<SplitKind>,
}

/// The ceiling's inputs of every instance of `data`, `[N, 4 K + 1]` (41 at K = 10): the
/// affordances of the four kept frames, oldest first, then the merge direction (0 = mergeleft,
/// 1 = mergeright), with `/label` and `/road`.
pub fn affordance_features(data: &ImData) -> Result<Features> {
    let n = data.len();
    let k = 4 * data.affordance_len;
    if data.affordances.len() != n * k {
        bail!(
            "{}: /affordance holds {} values for {n} instances of 4 × {}",
            data.file.path().display(),
            data.affordances.len(),
            data.affordance_len
        );
    }
    let behaviors = data.file.behaviors()?;
    let f = k + 1;
    let mut values = Vec::with_capacity(n * f);
    for (i, &b) in behaviors.iter().enumerate() {
        values.extend_from_slice(&data.affordances[i * k..(i + 1) * k]);
        values.push(b as f32);
    }
    Ok(Features {
        n,
        f,
        data: values,
        labels: data.labels.clone(),
        roads: data.roads.clone(),
        // The direction is already the last column (one 0/1 value, not the heads' one-hot).
        behaviors: behaviors.clone(),
        direction: false,
        road_names: data.file.meta().roads.clone(),
        encoder_sha256: String::new(),
        image_size: data.image_size() as u32,
        source: data.file.path().display().to_string(),
        map_sha256: data.file.meta().map_sha256.clone(),
        seeds: data.file.seeds()?,
        encoder_provenance: None,
        label_rule: data.file.meta().label_rule.clone(),
    })
}

/// Checks that `aff` describes the same instances as `feats`, row by row (the same labels and
/// roads), so that one split serves both.
pub fn check_rows_match(aff: &Features, feats: &Features, data: &Path) -> Result<()> {
    if aff.n != feats.n || aff.labels != feats.labels || aff.roads != feats.roads {
        bail!(
            "{}: not the dataset the features came from ({} instances against {}; labels or roads differ)",
            data.display(),
            aff.n,
            feats.n
        );
    }
    Ok(())
}

/// The ceiling on rows `train`, scored on `test`: P(unsafe) of the test rows.
fn fit_and_score(
    aff: &Features,
    train: &[usize],
    test: &[usize],
    cfg: &CeilingConfig,
) -> Result<Vec<f32>> {
    Ok(match cfg.model {
        CeilingModel::Gbdt => gbdt_probabilities(aff, train, test, cfg.seed)?,
        CeilingModel::Svm => {
            let (m, s) = fit_svm(aff, train, &cfg.svm)?;
            svm_probabilities(&m, &s, aff, test)
        }
        CeilingModel::Ann => {
            let m = fit_ann(aff, train, &cfg.ann, |_, _| {})?;
            ann_probabilities(&m, aff, test)
        }
    })
}

/// The ceiling's point at `k`/6 of `split`'s training rows.
pub fn ceiling_point(
    aff: &Features,
    split: &Split,
    k: usize,
    cfg: &CeilingConfig,
) -> Result<CurvePoint> {
    let t = Instant::now();
    let train = split.fraction(k);
    let p = fit_and_score(aff, train, &split.test, cfg)?;
    let test_labels: Vec<u8> = split.test.iter().map(|&i| aff.labels[i]).collect();
    let confusion = Confusion::from_pairs(&test_labels, &verdicts(&p, THRESHOLD));
    Ok(CurvePoint {
        head: CEILING_HEAD.into(),
        split: split.kind.as_str().into(),
        sixths: k,
        train_len: train.len(),
        test_len: split.test.len(),
        metrics: confusion.metrics(),
        confusion,
        authors_f1: f64::NAN,
        fit_seconds: t.elapsed().as_secs_f64(),
    })
}

/// The ceiling on every split and sixth of `cfg`.
pub fn run_ceiling(aff: &Features, cfg: &CeilingConfig) -> Result<Vec<CurvePoint>> {
    let mut points = Vec::new();
    for &kind in &cfg.splits {
        let split = Split::new(kind, &aff.roads, cfg.train_share, cfg.seed);
        for &k in &cfg.sixths {
            points.push(ceiling_point(aff, &split, k, cfg)?);
        }
    }
    Ok(points)
}
