//! The safety estimators: the encoder Ψ (ResNet-18 over the four cameras' stacked frames), the heads
//! Θ (SE-ANN, SE-SVM) and the estimator bundles the planner loads.
//!
//! Runs on burn 0.22 through its device API: the pure-Rust `flex` CPU backend by default
//! ([`default_device`]), a wgpu GPU with the `estimator-gpu` feature. The [`manifest`] module (a
//! bundle's `estimator.toml`) needs no network and is always built.

pub mod manifest;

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
