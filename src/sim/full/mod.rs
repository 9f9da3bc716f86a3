//! The full simulation (paper Table I): the ego drives its service plan through traffic in the
//! world with the motion layer; before each merge a method that weighs safety perceives it — GLAD by
//! rendering the IM (the ticks at offsets −10, −2, −1, 0, four cameras) and running an exported
//! estimator on it, TMPUD from the target lane's vehicles — remembers μ for that merge and replans
//! the rest of the service; a merge it keeps is driven for real. A collision is a contact of the
//! ego with another vehicle within 10 s of the ego beginning a merge — the window of the dataset's
//! labels, so that the Safe term measures merge decisions. Contacts elsewhere (in the town's
//! signal-free junctions, where crossing traffic goes first-come-first-served) are counted apart,
//! as a property of the traffic model, and are not in the utility.
//!
//! Utility = −metres driven − 300 · violated preferences − 15000 · \[collision\], as in the
//! abstract simulation. Every method meets the same traffic: the world of trip `t` is seeded from
//! the trip seed alone.
//!
//! [`config`] holds the settings and perceptions. [`trip`] runs one trip on its state (`state`):
//! [`setup`], then
//! [`drive`], deciding each merge with [`merge`] (perceive, decide, replan); [`result`] is its
//! outcome. [`summary`] sums trips up per method and [`run`] runs them on several threads;
//! [`shard`] cuts a run into blocks of trips and merges their files; [`calibrate`] fits the
//! estimators' P(unsafe) to the contacts that follow the world's own merges.

pub mod calibrate;
pub mod config;
pub mod drive;
pub mod merge;
pub mod result;
pub mod run;
pub mod setup;
pub mod shard;
mod state;
pub mod summary;
pub mod trip;

pub use config::{FullConfig, FullPerception, FullSimError, MERGE_CONTACT_SHARE_120};
pub use merge::perceive;
pub use result::{CollisionEvent, FullTripResult, MergeEvent};
pub use run::{run_full, run_full_trips};
pub use shard::{merge_shards, Shard, ShardFile};
pub use summary::{authors_table_i, summarise_full, summarise_full_all, FullMethodResult};
pub use trip::run_trip;
