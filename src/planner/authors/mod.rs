//! The authors' protocol planner: their 156-lane abstract graph of Town05
//! (`maps/Town05.authors.toml`), every leg plan enumerated once per pair ([`library`]), one chosen
//! per replan by cost + risk under their 9,999 cap ([`select`]), and their service layer
//! ([`taskplan`]). Used by `glad sim abstract authors`; the project's own planner
//! ([`super::Planner`]) is untouched by it.
//!
//! Quirks of their code reproduced here on purpose, not fixed: a capped leg counts cost 0 and
//! risk 0; MINI's selector compares in mixed units; first-leg candidates count the cost of a prefix
//! never driven; risk is keyed by the lane a merge starts from (a middle lane's left and right
//! merges share one value); leg plans may revisit lanes; service-plan ties go to the later plan.

pub mod graph;
pub mod library;
pub mod select;
pub mod taskplan;

pub use graph::{Action, AuthorsGraph, AuthorsGraphError, AuthorsLane, AuthorsRequest, LaneNo};
pub use library::{enumerate, request_pairs, LegCache, LegOrder, LegOrderError, LegPlan, Library};
pub use select::{leg_risk, min_cost_risk, Pick, Selector, CAP};
pub use taskplan::{get_taskplan, visited_penalty, TaskPlan, Weights};
