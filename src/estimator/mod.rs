//! The safety estimators: the [`SafetyEstimator`] trait the planner consumes, the encoder Ψ
//! (ResNet-18 over the four cameras' stacked frames), the heads Θ (SE-ANN, SE-SVM) and the
//! estimator bundles the planner loads.
//!
//! Runs on burn 0.22 through its device API: the pure-Rust `flex` CPU backend by default
//! ([`default_device`]), a wgpu GPU with the `estimator-gpu` feature. The [`manifest`] module (a
//! bundle's `estimator.toml`) needs no network and is always built.

pub mod checksums;
pub mod manifest;
pub mod world_calibration;

use crate::trial::MergeSide;

/// An estimator of merge safety from images: what the planner asks before a merge.
pub trait SafetyEstimator: Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &str;
    /// μ ∈ [0, 1], the probability that the merge to `side` is safe, for an IM:
    /// `[4 frames][4 cameras][size][size][3]` bytes (RGB, `size` px square). The side is the
    /// question: from the middle lane both merges see the same pictures.
    fn estimate(&self, im: &[u8], size: u32, side: MergeSide) -> f64;
    /// The unsafe share of the set the estimator's P(unsafe) is calibrated to (its training
    /// data's prior), when known: [`shift_prior`] moves its estimates to another deployment.
    fn calibration_prior(&self) -> Option<f64> {
        None
    }
}

/// P(unsafe) of an estimator calibrated where a share `from` of merges is unsafe, moved to a
/// deployment where a share `to` is (Bayes' rule on the odds, the likelihood ratio unchanged):
/// `p' = p·(to/from) / (p·(to/from) + (1 − p)·((1 − to)/(1 − from)))`.
pub fn shift_prior(p: f64, from: f64, to: f64) -> f64 {
    let (p, from, to) = (
        p.clamp(0.0, 1.0),
        from.clamp(1e-9, 1.0 - 1e-9),
        to.clamp(0.0, 1.0),
    );
    let a = p * to / from;
    let b = (1.0 - p) * (1.0 - to) / (1.0 - from);
    if a + b <= 0.0 {
        to
    } else {
        a / (a + b)
    }
}

/// Columns the merge direction adds to a head's input when its bundle takes it
/// ([`manifest::EstimatorManifest::direction_input`]).
pub const DIRECTION_COLUMNS: usize = 2;

/// The merge direction as the heads see it: the one-hot `[mergeleft, mergeright]` of a dataset
/// code (0 = mergeleft, 1 = mergeright, [`MergeSide::code`]).
pub fn direction_one_hot(code: u8) -> [f32; DIRECTION_COLUMNS] {
    if code == 0 {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    }
}

#[cfg(feature = "estimator")]
pub mod ann;
#[cfg(feature = "estimator")]
pub mod bundle;
#[cfg(feature = "estimator")]
pub mod encoder;
#[cfg(feature = "estimator")]
pub mod svm;

/// The backend networks run on, chosen when glad is built: burn's wgpu GPU backend with
/// `estimator-gpu`, its LibTorch backend (PyTorch's own CPU kernels) with `estimator-tch`,
/// otherwise its pure-Rust `flex` CPU backend.
#[cfg(feature = "estimator")]
pub const BACKEND: &str = if cfg!(feature = "estimator-gpu") {
    "wgpu"
} else if cfg!(feature = "estimator-tch") {
    "tch"
} else {
    "flex"
};

/// The device of [`BACKEND`].
#[cfg(feature = "estimator")]
pub fn default_device() -> burn::prelude::Device {
    #[cfg(feature = "estimator-gpu")]
    {
        burn::prelude::Device::wgpu(Default::default())
    }
    #[cfg(all(feature = "estimator-tch", not(feature = "estimator-gpu")))]
    {
        #[allow(deprecated)]
        burn::prelude::Device::libtorch()
    }
    #[cfg(not(any(feature = "estimator-gpu", feature = "estimator-tch")))]
    {
        burn::prelude::Device::flex()
    }
}

#[cfg(test)]
mod tests {
    use super::shift_prior;

    /// Odds scale by (to / from) / ((1 − to) / (1 − from)): from a training prior of 0.5 to 0.03,
    /// a P(unsafe) of 0.5 becomes 0.03 and 0.9 becomes 0.27 / (0.27 + 0.097) = 0.2178; the same
    /// prior leaves it unchanged; 0 and 1 stay put.
    #[test]
    fn shifting_the_prior_on_hand_computed_numbers() {
        assert!((shift_prior(0.5, 0.5, 0.03) - 0.03).abs() < 1e-12);
        assert!(
            (shift_prior(0.9, 0.5, 0.03) - 0.9 * 0.03 / (0.9 * 0.03 + 0.1 * 0.97)).abs() < 1e-12
        );
        assert!((shift_prior(0.9, 0.5, 0.03) - 0.2177).abs() < 1e-3);
        assert!((shift_prior(0.37, 0.465, 0.465) - 0.37).abs() < 1e-12);
        assert_eq!(
            (shift_prior(0.0, 0.4, 0.1), shift_prior(1.0, 0.4, 0.1)),
            (0.0, 1.0)
        );
    }
}

/// A store adapter that writes no parameter ids: burn gives every parameter (and BatchNorm's
/// running statistics) a random id and burnpack keeps it, so without this two records of the same
/// weights differ in bytes. For finished artefacts — an encoder, a bundle — not for training
/// checkpoints, whose optimizer state is keyed by the ids in use. Loading one gives fresh ids.
#[cfg(feature = "estimator")]
#[derive(Debug, Clone, Copy, Default)]
pub struct WithoutParamIds;

#[cfg(feature = "estimator")]
impl burn::store::ModuleAdapter for WithoutParamIds {
    fn adapt(
        &self,
        mut tensor: burn::store::burn_pack::Tensor,
        _: burn::store::ModuleContext<'_>,
    ) -> burn::store::burn_pack::Tensor {
        tensor.param_id = None;
        tensor
    }

    fn clone_box(&self) -> Box<dyn burn::store::ModuleAdapter> {
        Box::new(*self)
    }
}
