//! The motion layer: turns a behavior plan into a trajectory and drives it in the world.
//!
//! Each turn or straight crosses its junction along the connecting lanes that an A* search over the
//! lane graph finds (cost: metres of lane, heuristic: straight-line distance, so the search is exact);
//! each merge is a lateral quintic blend from the centre of the lane it leaves to the centre of the
//! lane it enters over [`MERGE_LENGTH_M`]; park stops at the goal's POI. The metres of trajectory
//! each behavior drives are reported up to the behavior and service layers. The ego follows the
//! trajectory with CARLA's `BasicAgent` PID gains ([`crate::world::Tracker`]) while the world
//! moves its lane membership along (a merge moves it into the target lane as the change begins,
//! as the world's own lane changes do).

//!
//! [`astar`] finds the connecting lanes, [`trajectory`] lays a behavior plan out as points,
//! [`drive`] follows them in the world.

pub mod astar;
pub mod drive;
pub mod trajectory;

pub use astar::junction_path;
pub use drive::{drive, Drive, DriveReport};
pub use trajectory::{plan_motion, BehaviorMotion, MotionPlan};

use crate::map::LaneIdx;

/// Length (m) along the road over which a merge moves from one lane centre to the next.
pub const MERGE_LENGTH_M: f32 = 25.0;

// The behavior layer plans merges only on lanes that hold a whole lane change.
const _: () = assert!(MERGE_LENGTH_M + 1.0 <= crate::map::graph::MIN_MERGE_LANE_M);
/// The shortest stretch (m) a merge may take (a slow start from a POI near a lane's end).
pub const MIN_MERGE_M: f32 = 3.0;
/// Distance (m) driven on a lane after entering it before a merge starts.
pub const MERGE_LEAD_M: f32 = 12.0;
/// Spacing (m) of the trajectory's points.
pub const POINT_SPACING_M: f32 = 1.0;

/// A plan the motion layer cannot lay out.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MotionError {
    /// No connecting lanes join the two lanes of a turn or straight.
    #[error("motion layer: no lanes lead from lane {from} to lane {to} for {behavior}")]
    NoPath {
        /// Lane left.
        from: LaneIdx,
        /// Lane wanted.
        to: LaneIdx,
        /// The behavior.
        behavior: &'static str,
    },
    /// A merge into a lane that is not the neighbour it names.
    #[error("motion layer: lane {to} is not the {behavior} neighbour of lane {from}")]
    NotNeighbour {
        /// Lane left.
        from: LaneIdx,
        /// Lane wanted.
        to: LaneIdx,
        /// The behavior.
        behavior: &'static str,
    },
    /// A merge with too little lane left to change lanes on.
    #[error("motion layer: only {left_m:.1} m of lane {lane} left for a merge")]
    NoRoomToMerge {
        /// The lane.
        lane: LaneIdx,
        /// Metres left.
        left_m: f32,
    },
}
