//! SE-SVM's training: standard scaling, an RBF SVC with γ = 1/n_features and C = 1, and Platt
//! probabilities from 5-fold CV — scikit-learn's `SVC(gamma='auto', probability=True)` — solved
//! by [`smo`] on a Gram matrix from one matrix product.
//!
//! Inference is apart, in the library (`glad::estimator::svm`): the scaler, support vectors and
//! scalars fitted here are what a bundle loads there, and its RBF kernel is the one the Gram
//! matrix is built with.

pub mod smo;

use anyhow::{bail, Result};
use burn::module::Param;
use burn::prelude::*;
use glad::estimator::svm::{rbf_kernel, SvmModel, SvmScalars};
use serde::{Deserialize, Serialize};

use crate::features::Features;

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
