//! `glad`: regenerate the GLAD merge-safety dataset in a simulated town, train the vision-based safety
//! estimators, and run the GLAD layered planner on them.
//!
//! Layers, one module each, data flowing one way (`ARCHITECTURE.md` draws it; `tests/layers.rs`
//! checks it): [`method`] (the planning methods, what each one is) → [`paper`] (the authors'
//! reference numbers) → [`map`] (OpenDRIVE lane graph) → [`world`] (rapier2d traffic) → [`trial`]
//! (labelled forced merges) → `render` (the four onboard cameras, feature `render`) → `dataset`
//! (HDF5 IM datasets, feature `hdf5`) → [`estimator`] (the encoder and safety heads) → `planner`
//! (service, behavior and motion layers, feature `planner`) → `sim` (the abstract and full
//! simulations). The [`picture`] module draws bird's-eye PNGs of all of them, and [`report`] writes
//! their text tables.

#![deny(missing_docs)]

/// Defines `$name`, a newtype place in a table of `$item`s (`Vec<$item>` and the per-item tables
/// built beside it): `new`, `index`, `Display` and serialization as the bare number, and indexing
/// of `[$item]` and `Vec<$item>` by it, so that one kind of place cannot index another's table.
macro_rules! index_newtype {
    ($(#[$doc:meta])* $name:ident of $item:ty) => {
        $(#[$doc])*
        #[derive(
            Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize,
            serde::Deserialize,
        )]
        #[serde(transparent)]
        pub struct $name(usize);

        impl $name {
            /// The place `index` of the table.
            pub const fn new(index: usize) -> Self {
                Self(index)
            }

            /// Its position in the table, and in the tables built beside it.
            pub const fn index(self) -> usize {
                self.0
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                self.0.fmt(f)
            }
        }

        impl std::ops::Index<$name> for [$item] {
            type Output = $item;
            fn index(&self, at: $name) -> &$item {
                &self[at.0]
            }
        }

        impl std::ops::IndexMut<$name> for [$item] {
            fn index_mut(&mut self, at: $name) -> &mut $item {
                &mut self[at.0]
            }
        }

        impl std::ops::Index<$name> for Vec<$item> {
            type Output = $item;
            fn index(&self, at: $name) -> &$item {
                &self[at.0]
            }
        }

        impl std::ops::IndexMut<$name> for Vec<$item> {
            fn index_mut(&mut self, at: $name) -> &mut $item {
                &mut self[at.0]
            }
        }
    };
}

#[cfg(feature = "hdf5")]
pub mod dataset;
pub mod estimator;
pub mod files;
pub mod map;
pub mod method;
pub mod metrics;
pub mod paper;
pub mod parallel;
pub mod picture;
#[cfg(feature = "planner")]
pub mod planner;
#[cfg(feature = "render")]
pub mod render;
pub mod report;
#[cfg(feature = "planner")]
pub mod sim;
pub mod trial;
pub mod world;
