//! What a trip of the full simulation holds: what stays fixed over it ([`TripContext`]) and what it
//! carries from tick to tick ([`TripState`]). The trip's phases — setup, drive, merge — all work on
//! these.

use std::collections::VecDeque;

use super::config::{FullPerception, FullRun};
use super::result::FullTripResult;
use super::watch::MergeWatches;
use crate::map::LaneIdx;
use crate::planner::{ChosenPlan, Method, SafetyTable, Step};
use crate::trial::VehiclePose;
use crate::world::World;

/// What stays fixed over a trip: what its run shares (the map, the planner, the request, the
/// settings), the method and how it perceives.
pub(super) struct TripContext<'a> {
    /// What every trip of the run shares.
    pub run: FullRun<'a>,
    /// The method driving.
    pub method: Method,
    /// How it perceives a merge.
    pub perception: &'a FullPerception<'a>,
}

/// What a trip carries from tick to tick.
pub(super) struct TripState<'m> {
    /// The ego and its traffic.
    pub world: World<'m>,
    /// The ego's id.
    pub ego: crate::world::VehicleId,
    /// The service plan being driven.
    pub plan: ChosenPlan,
    /// μ remembered per merge looked at.
    pub memory: SafetyTable,
    /// The price of each merge not looked at yet, per leg goal.
    pub unseen: crate::planner::UnseenPrices,
    /// Tasks done so far, in order.
    pub done: Vec<usize>,
    /// The scenes of the last ticks (at most 11), the newest last.
    pub history: VecDeque<Vec<VehiclePose>>,
    /// The outcome so far.
    pub r: FullTripResult,
    /// The ego's position at the last tick (m).
    pub last: [f32; 2],
    /// Simulated time (s) at which the ego last began a merge.
    pub last_merge_s: Option<f64>,
    /// The leg of `plan` being driven.
    pub leg: usize,
    /// The behaviors of the current leg still to drive, from `from_lane`.
    pub steps: Vec<Step>,
    /// The lane `steps` start from.
    pub from_lane: LaneIdx,
    /// The merges taken whose window is still open.
    pub watches: MergeWatches,
}

/// How the drive of one motion layout ended.
pub(super) enum LayoutEnd {
    /// Lay out `TripState::steps` again from `TripState::from_lane` and drive on.
    Relayout,
    /// The trip is over (arrived, or abandoned at the time limit).
    TripOver,
}
