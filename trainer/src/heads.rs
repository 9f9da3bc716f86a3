//! Fitting the safety heads on features: SE-ANN (Adadelta lr 0.05, StepLR(30, 0.1), batch 16,
//! 50 epochs, NLL summed over the batch, as the authors trained it) and SE-SVM (standard scaling,
//! RBF with γ = 1/n_features, C = 1, Platt probabilities from 5-fold CV — scikit-learn's
//! `SVC(gamma='auto', probability=True)` — solved on a Gram matrix from one matrix product).

use anyhow::{bail, Result};
use burn::module::Param;
use burn::optim::GradientsParams;
use burn::prelude::*;
use glad::estimator::ann::SeAnn;
use glad::estimator::svm::{rbf_kernel, SvmModel, SvmScalars};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::adadelta::AdadeltaConfig;
use crate::features::Features;
use crate::smo;

/// SE-ANN training options (defaults: the authors').
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct AnnConfig {
    /// Hidden units.
    pub hidden: usize,
    /// Epochs.
    pub epochs: usize,
    /// Batch size.
    pub batch: usize,
    /// Adadelta learning rate.
    pub lr: f64,
    /// StepLR period (epochs).
    pub lr_step: usize,
    /// StepLR factor.
    pub lr_gamma: f64,
    /// Initialisation, dropout and shuffling seed.
    pub seed: u64,
}

impl Default for AnnConfig {
    fn default() -> Self {
        Self {
            hidden: 1024,
            epochs: 50,
            batch: 16,
            lr: 0.05,
            lr_step: 30,
            lr_gamma: 0.1,
            seed: 42,
        }
    }
}

/// Trains SE-ANN on rows `train` of `feats`. `on_epoch(epoch, mean_loss)` reports progress.
pub fn fit_ann(
    feats: &Features,
    train: &[usize],
    cfg: &AnnConfig,
    mut on_epoch: impl FnMut(usize, f64),
) -> Result<SeAnn> {
    if train.is_empty() {
        bail!("SE-ANN: no training rows");
    }
    let device = glad::estimator::default_device().autodiff();
    device.seed(cfg.seed);
    let mut model = SeAnn::new(feats.f, cfg.hidden, &device);
    let mut optim = AdadeltaConfig::new().init();
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut order = train.to_vec();
    for epoch in 0..cfg.epochs {
        let lr = cfg.lr * cfg.lr_gamma.powi((epoch / cfg.lr_step.max(1)) as i32);
        order.shuffle(&mut rng);
        let mut total = 0.0f64;
        for chunk in order.chunks(cfg.batch) {
            let x = feats.batch(chunk, &device);
            let y: Vec<i64> = chunk.iter().map(|&i| feats.labels[i] as i64).collect();
            let y = Tensor::<1, Int>::from_data(TensorData::new(y, [chunk.len()]), &device);
            let logp = model.forward(x);
            // NLL, summed over the batch (PyTorch's reduction='sum').
            let loss = logp.gather(1, y.unsqueeze_dim(1)).sum().neg();
            total += loss.clone().into_scalar::<f32>() as f64;
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optim.step(lr, model, grads);
        }
        if !total.is_finite() {
            bail!("SE-ANN: the loss diverged in epoch {}", epoch + 1);
        }
        on_epoch(epoch + 1, total / train.len() as f64);
    }
    Ok(model.valid())
}

/// P(unsafe) of rows `idx` under an SE-ANN, in batches.
pub fn ann_probabilities(model: &SeAnn, feats: &Features, idx: &[usize]) -> Vec<f32> {
    let device = glad::estimator::default_device();
    let model = model.valid();
    idx.chunks(256)
        .flat_map(|c| model.unsafe_probability(feats.batch(c, &device)))
        .collect()
}

/// SE-SVM options.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SvmConfig {
    /// Box constraint C.
    pub c: f64,
    /// Solver tolerance.
    pub tol: f64,
    /// Seed of the Platt cross-validation folds.
    pub seed: u64,
}

impl Default for SvmConfig {
    fn default() -> Self {
        Self {
            c: 1.0,
            tol: 1e-3,
            seed: 42,
        }
    }
}

/// Means and reciprocal standard deviations (population, 1 where constant) of rows `idx`.
fn scaler(feats: &Features, idx: &[usize]) -> (Vec<f32>, Vec<f32>) {
    let f = feats.f;
    let mut mean = vec![0.0f64; f];
    let mut sq = vec![0.0f64; f];
    for &i in idx {
        for (k, &v) in feats.row(i).iter().enumerate() {
            mean[k] += v as f64;
            sq[k] += v as f64 * v as f64;
        }
    }
    let n = idx.len() as f64;
    let mut inv = vec![1.0f32; f];
    let mut m32 = vec![0.0f32; f];
    for k in 0..f {
        let m = mean[k] / n;
        let var = (sq[k] / n - m * m).max(0.0);
        m32[k] = m as f32;
        if var.sqrt() > 1e-12 {
            inv[k] = (1.0 / var.sqrt()) as f32;
        }
    }
    (m32, inv)
}

/// Fits SE-SVM on rows `train`.
pub fn fit_svm(
    feats: &Features,
    train: &[usize],
    cfg: &SvmConfig,
) -> Result<(SvmModel, SvmScalars)> {
    let y: Vec<bool> = train.iter().map(|&i| feats.labels[i] != 0).collect();
    if y.iter().all(|&b| b) || y.iter().all(|&b| !b) {
        bail!("SE-SVM: the training rows hold one class only");
    }
    let device = glad::estimator::default_device();
    let (mean, inv) = scaler(feats, train);
    let f = feats.f;
    let mean_t = Tensor::<1>::from_data(TensorData::new(mean.clone(), [f]), &device);
    let inv_t = Tensor::<1>::from_data(TensorData::new(inv.clone(), [f]), &device);
    let z = (feats.batch(train, &device) - mean_t.clone().unsqueeze::<2>())
        * inv_t.clone().unsqueeze::<2>();
    let gamma = 1.0 / f as f64;
    let gram = rbf_kernel(z.clone(), z.clone(), gamma)
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 kernel");
    let n = train.len();
    let local: Vec<usize> = (0..n).collect();
    let sol = smo::solve_csvc(
        &smo::GramView {
            data: &gram,
            n,
            idx: &local,
        },
        &y,
        cfg.c,
        cfg.tol,
    );
    let (platt_a, platt_b) = smo::platt_cv(&gram, n, &local, &y, cfg.c, cfg.tol, cfg.seed);
    let sv: Vec<usize> = (0..n).filter(|&k| sol.coef[k] != 0.0).collect();
    let sv_t = Tensor::<1, Int>::from_data(
        TensorData::new(sv.iter().map(|&k| k as i64).collect::<Vec<_>>(), [sv.len()]),
        &device,
    );
    let support = z.select(0, sv_t);
    let coef: Vec<f32> = sv.iter().map(|&k| sol.coef[k] as f32).collect();
    let model = SvmModel {
        mean: Param::from_tensor(mean_t),
        inv_std: Param::from_tensor(inv_t),
        support: Param::from_tensor(support),
        coef: Param::from_tensor(Tensor::from_data(
            TensorData::new(coef, [sv.len()]),
            &device,
        )),
    };
    Ok((
        model,
        SvmScalars {
            gamma,
            rho: sol.rho,
            platt_a,
            platt_b,
        },
    ))
}

/// P(unsafe) of rows `idx` under an SE-SVM, in batches.
pub fn svm_probabilities(
    model: &SvmModel,
    s: &SvmScalars,
    feats: &Features,
    idx: &[usize],
) -> Vec<f32> {
    let device = glad::estimator::default_device();
    idx.chunks(256)
        .flat_map(|c| model.unsafe_probability(feats.batch(c, &device), s))
        .collect()
}
