//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and the full simulation in the world (rendered IMs and exported
//! estimators; feature `render`). One simulated service run of a method is a *trip*.

pub mod abstract_sim;
#[cfg(feature = "render")]
pub mod full;
pub mod paired;
pub mod stats;

/// Share of unsafe merges in the full simulation at 120 vehicles on the built-in town, by the
/// paper's label (a contact, or another body within 1.0 m, in the 10 s from the merge's
/// beginning), over the map's merges, as `glad sim calibrate` measures it (BENCHMARKS.md *Full
/// simulation* has the run). `--merge-unsafe-prior` takes a new measurement. Only the fallback for
/// a bundle without a world calibration uses it.
pub const MERGE_UNSAFE_SHARE_120: f64 = 0.033;
