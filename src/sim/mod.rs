//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and the full simulation in the world (rendered IMs and exported
//! estimators; feature `render`).

pub mod abstract_sim;
#[cfg(feature = "render")]
pub mod full;
pub mod run;
