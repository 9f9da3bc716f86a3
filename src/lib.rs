//! `glad`: regenerate the GLAD merge-safety dataset in a simulated town, train the vision-based safety
//! estimators, and run the GLAD layered planner on them.
//!
//! Layers, one module each, data flowing one way (`ARCHITECTURE.md` draws it; `tests/layers.rs`
//! checks it): [`map`] (OpenDRIVE lane graph) → [`world`] (rapier2d traffic) → [`trial`] (labelled
//! forced merges) → `render` (the four onboard cameras, feature `render`) → `dataset` (HDF5 IM
//! datasets, feature `hdf5`) → [`estimator`] (the encoder and safety heads) → `planner` (service,
//! behavior and motion layers, feature `planner`) → `sim` (the abstract and full simulations). The
//! [`picture`] module draws bird's-eye PNGs of all of them.

#![deny(missing_docs)]

#[cfg(feature = "hdf5")]
pub mod dataset;
pub mod estimator;
pub mod map;
pub mod metrics;
pub mod paper;
pub mod parallel;
pub mod picture;
#[cfg(feature = "planner")]
pub mod planner;
#[cfg(feature = "render")]
pub mod render;
#[cfg(feature = "planner")]
pub mod sim;
pub mod trial;
pub mod world;
