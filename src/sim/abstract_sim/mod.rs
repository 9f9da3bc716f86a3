//! The abstract simulation of the paper (Fig. 5, `fig:utility`): the ego executes its service plan behavior by
//! behavior on the lane graph; every merge is jammed with probability λ; before a merge the
//! method's perception gives a verdict and μ, which is remembered for that merge, and the rest of
//! the service is replanned with all remembered risks; if the new plan still takes the merge and it
//! is jammed, the ego collides.
//!
//! Utility = −distance (m) − 300 · violated preferences − 15000 · \[collision\]. Every method
//! sees the same jams in the same trip: whether a merge is jammed is a hash of (trip seed, merge,
//! visit), and so is the stream its perception draws from there, so methods that perceive alike
//! also get the same verdicts (common random numbers for the paired comparison).
//!
//! [`trip`] runs one trip, [`summary`] sums trips up per method and λ, [`run`] runs them all on
//! every core, and [`perception`] holds what each method perceives with. [`authors`] is the
//! authors' own protocol on their lane graph (`glad sim abstract authors`), with numpy's random stream
//! ([`np_random`]).

pub mod authors;
pub mod np_random;
pub mod perception;
pub mod run;
pub mod summary;
pub mod trip;

pub use perception::{bundle_confusions, tmpud_confusion, Perceptions};
pub use run::{run_abstract, AbstractRun};
pub use summary::{authors_result, summarise, MeanStd, MethodResult};
pub use trip::{run_trip, TripResult, TripSetup, UtilityWeights, MAX_REPLANS_PER_TRIP};
