//! The text tables of the results, as the `glad` binary prints them and as any other front end
//! may: each function returns the lines (ending in a newline) for the caller to print; JSON goes
//! through serde on the results themselves. The map's summary and trials ([`map_trials`]) and the
//! authors' reference numbers ([`paper`]) need no feature; the simulations' tables need the
//! planner (`abstract_tables`, `paired`), the full simulation's the renderer too (`full_tables`,
//! `calibration`).

#[cfg(feature = "planner")]
pub mod abstract_tables;
#[cfg(all(feature = "planner", feature = "render"))]
pub mod calibration;
#[cfg(all(feature = "planner", feature = "render"))]
pub mod full_tables;
pub mod map_trials;
#[cfg(feature = "planner")]
pub mod paired;
pub mod paper;

#[cfg(feature = "planner")]
pub use abstract_tables::{
    abstract_table, authors_table, plan_report, pricing_line, AbstractPerceptions,
};
#[cfg(all(feature = "planner", feature = "render"))]
pub use calibration::{fit_report, merges_report};
#[cfg(all(feature = "planner", feature = "render", feature = "estimator"))]
pub use full_tables::pricing_note;
#[cfg(all(feature = "planner", feature = "render"))]
pub use full_tables::{
    calibrations_json, full_table, trip_caption, trip_report, DrivenTrip, FullHeading,
};
pub use map_trials::{map_summary, trial_line, trials_table};
#[cfg(feature = "planner")]
pub use paired::paired_table;
pub use paper::paper_tables;
