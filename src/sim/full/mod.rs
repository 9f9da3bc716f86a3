//! The full simulation (paper Table I): the ego drives its service plan through traffic in the
//! world with the motion layer; before each merge a method that weighs safety perceives it — GLAD by
//! rendering the IM (the ticks at offsets −10, −2, −1, 0, four cameras) and running an exported
//! estimator on it, TMPUD from the target lane's vehicles — remembers μ for that merge and replans
//! the rest of the service; a merge it keeps is driven for real and watched for 10 s from its
//! beginning, as the dataset's trials are (`watch`). A merge is unsafe by the paper's label — a
//! contact, or another vehicle's body within 1.0 m of the ego's, in those 10 s — and the paper
//! charges "each collision or unsafe behavior": every unsafe merge and every contact of the ego
//! outside a merge window (in the town's signal-free junctions) is one event, charged apart.
//!
//! Utility = −metres driven − 300 · violated preferences − 15000 · unsafe events. Every method meets
//! the same traffic: the world of trip `t` is seeded from the trip seed alone. A merge a method has
//! not looked at yet is priced by [`crate::planner::unseen`] ([`FullConfig::unseen`]).
//!
//! [`config`] holds the settings and perceptions; [`loaded`] the estimators a run loads. [`trip`] runs one trip on its state (`state`):
//! [`setup`], then
//! [`drive`], deciding each merge with [`merge`] (perceive, decide, replan); [`result`] is its
//! outcome. [`summary`] sums trips up per method and [`run`] runs them on several threads;
//! [`shard`] cuts a run into blocks of trips and merges their files; [`calibrate`] fits the
//! estimators' P(unsafe) to the outcomes of the world's own merges, on the trips of a
//! [`calibration_run`].

pub mod calibrate;
pub mod calibration_run;
pub mod config;
pub mod drive;
#[cfg(feature = "estimator")]
pub mod loaded;
pub mod merge;
pub mod result;
pub mod run;
pub mod setup;
pub mod shard;
mod state;
pub mod summary;
pub mod trip;
mod watch;

pub use config::{
    Estimators, FullConfig, FullPerception, FullRun, FullSimError, Unavailable, VisionHead,
    MERGE_UNSAFE_SHARE_120,
};
pub use merge::perceive;
pub use result::{
    CollisionEvent, FullTripResult, MergeEvent, MergeOutcome, MergeProbe, TripTotals,
};
pub use run::{run_full, run_full_trips};
pub use shard::{merge_shards, MergedRun, RunSettings, Shard, ShardFile};
pub use summary::{authors_table_i, summarise_full, summarise_full_all, FullMethodResult};
pub use trip::{run_trip, run_trip_from_first_plan};
