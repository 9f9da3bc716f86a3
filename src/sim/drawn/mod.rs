//! World-drawn merge instances: the IM dataset drawn from the world the full simulation drives,
//! rather than from the authors' forced-merge trials ([`crate::trial`]).
//!
//! An *episode* is a run of worlds, each the map with the full simulation's traffic (σ vehicles at
//! its speeds, IDM/MOBIL with its junction rules), warmed up and driven for about as long as a trip
//! of the full simulation lasts ([`DrawConfig::world_life_s`]), so that the merges come from
//! worlds of a trip's age. Into it go a few egos, each a sedan like the trip's ego (red in its own
//! cameras, a traffic colour in the others'), driven by the planner's motion layer at the trip's
//! cruise speed along random routes over the map's merge roads ([`ego`]): on every merge-road lane
//! it enters, the ego plans a merge left or right 12 m in, as the behavior layer lays merges out.
//! When a merge comes due the IM is taken from the last ticks' scenes (frames −10, −2, −1 and 0,
//! the ego first, in its own look) as the full simulation renders it for an estimator, and the ego
//! merges with the motion layer's lane change.
//! The merge is watched for the rule's window by [`crate::sim::watch::MergeWatches`] — the same
//! labelling function as the full simulation's merges, its oracle and `glad sim calibrate`.
//!
//! Unsafe merges are rare in this world (a few in a hundred), so the episode keeps every unsafe
//! merge with probability [`DrawConfig::keep_unsafe`] and every safe one with
//! [`DrawConfig::keep_safe`], deciding by a draw made when the merge begins; each kept instance
//! stores its sampling weight, 1 / P(kept | its label), so that weighted sums over the dataset
//! estimate sums over the world's merges (its base rate included).
//!
//! An episode keeps [`DrawConfig::per_episode`] instances: instance `i` of a run is slot
//! `i mod K` of episode `i / K`, whose seed derives from the run seed ([`episode_seed`]), so any
//! instance can be regenerated from its episode and the run's bytes do not depend on threads or
//! shards.

mod config;
mod ego;
mod episode;

pub use config::DrawConfig;
pub use episode::draw_episode;

use crate::map::Map;
use crate::planner::Step;
use crate::sim::watch::MergeOutcome;
use crate::trial::{Frame, MergeSide};

/// One kept world-drawn merge.
#[derive(Debug, Clone)]
pub struct DrawnMerge {
    /// The episode's seed.
    pub episode_seed: u64,
    /// Its place among the episode's kept merges.
    pub slot: usize,
    /// The merge road it merged on ([`Map::merge_roads`] index).
    pub road_index: usize,
    /// The merge.
    pub step: Step,
    /// Its side.
    pub side: MergeSide,
    /// Simulated seconds into its world at which it began.
    pub time_s: f64,
    /// What followed it, labelled by the rule.
    pub outcome: MergeOutcome,
    /// Whether the ego touched another vehicle in the window.
    pub collision: bool,
    /// The kept frames, in [`crate::trial::FRAME_OFFSETS`] order: every vehicle's pose, the ego
    /// first in its own look, and the ego's affordances towards the merge's target lane.
    pub frames: Vec<Frame>,
    /// 1 / P(kept | its label): its weight in sums over the world's merges.
    pub weight: f32,
}

impl DrawnMerge {
    /// Its label: true = unsafe.
    pub fn label(&self) -> bool {
        self.outcome.unsafe_behavior
    }
}

/// Why an episode could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// The map has no merge road to merge on.
    #[error("map {0} has no merge road: no merge can be drawn from its world")]
    NoMergeRoads(String),
    /// No lane leads anywhere an ego could drive.
    #[error("map {0}: no lane outside junctions leads on to another, so no ego can drive a route")]
    NoRoutes(String),
    /// The settings are out of range.
    #[error("world-drawn collection: {0}")]
    Config(String),
    /// The episode ran out of time before it kept enough merges.
    #[error("episode seed {seed}: {kept} of {want} merges kept after {seconds:.0} simulated seconds (draw.max_episode_s); raise draw.keep_safe or draw.max_episode_s")]
    Starved {
        /// The episode's seed.
        seed: u64,
        /// Merges kept.
        kept: usize,
        /// Merges wanted.
        want: usize,
        /// Simulated seconds.
        seconds: f64,
    },
    /// The motion layer could not lay out an ego's route.
    #[error(transparent)]
    Motion(#[from] crate::planner::motion::MotionError),
}

/// The seed of episode `episode` of a run seeded `run_seed`.
pub fn episode_seed(run_seed: u64, episode: u64) -> u64 {
    crate::trial::instance_seed(run_seed ^ EPISODE_STREAM, episode)
}

/// XORed into the run seed for the episodes' seeds: a world-drawn run and a trial run with the same
/// seed share no seed.
const EPISODE_STREAM: u64 = 0x776f_726c_6464_7261;

/// The merge road of each lane of `map` (`None` outside merge roads).
pub(crate) fn merge_road_of_lanes(map: &Map) -> Vec<Option<usize>> {
    let mut of = vec![None; map.graph.lanes.len()];
    for road in &map.merge_roads {
        for &l in &road.lanes {
            of[l.index()] = Some(road.index);
        }
    }
    of
}
