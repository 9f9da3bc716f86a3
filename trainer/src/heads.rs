//! Fitting SE-ANN on features: Adadelta lr 0.05, StepLR(30, 0.1), batch 16, 50 epochs, NLL summed
//! over the batch, as the authors trained it. SE-SVM's fit is [`crate::svm`].

use anyhow::{bail, Result};
use burn::optim::GradientsParams;
use burn::prelude::*;
use glad::estimator::ann::SeAnn;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::adadelta::AdadeltaConfig;
use crate::features::Features;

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
