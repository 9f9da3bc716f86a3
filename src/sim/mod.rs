//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and, in a later step, the full simulation in the world.

pub mod abstract_sim;
pub mod run;
