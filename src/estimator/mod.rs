//! The safety estimators: the [`SafetyEstimator`] trait the planner consumes, the encoder Ψ
//! (ResNet-18 over the four cameras' stacked frames), the heads Θ (SE-ANN, SE-SVM) and the
//! estimator bundles the planner loads.
//!
//! Runs on burn 0.22 through its device API: the pure-Rust `flex` CPU backend by default
//! ([`default_device`]), a wgpu GPU with the `estimator-gpu` feature. The [`manifest`] module (a
//! bundle's `estimator.toml`) needs no network and is always built.

pub mod manifest;

/// An estimator of merge safety from images: what the planner asks before a merge.
pub trait SafetyEstimator: Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &str;
    /// μ ∈ [0, 1], the probability that the merge is safe, for an IM:
    /// `[4 frames][4 cameras][size][size][3]` bytes (RGB, `size` px square).
    fn estimate(&self, im: &[u8], size: u32) -> f64;
}

#[cfg(feature = "estimator")]
pub mod ann;
#[cfg(feature = "estimator")]
pub mod bundle;
#[cfg(feature = "estimator")]
pub mod encoder;
#[cfg(feature = "estimator")]
pub mod svm;

/// The device networks run on: a wgpu GPU when built with `estimator-gpu` and `GLAD_DEVICE=gpu`,
/// burn's ndarray CPU backend when built with `estimator-ndarray` and `GLAD_DEVICE=ndarray` (for
/// measurements only: 4.3× slower than flex on the encoder here), otherwise burn's `flex` CPU
/// backend.
#[cfg(feature = "estimator")]
pub fn default_device() -> burn::prelude::Device {
    #[cfg(feature = "estimator-gpu")]
    if std::env::var("GLAD_DEVICE").as_deref() == Ok("gpu") {
        return burn::prelude::Device::wgpu(Default::default());
    }
    #[cfg(feature = "estimator-ndarray")]
    if std::env::var("GLAD_DEVICE").as_deref() == Ok("ndarray") {
        #[allow(deprecated)]
        return burn::prelude::Device::ndarray();
    }
    burn::prelude::Device::flex()
}
