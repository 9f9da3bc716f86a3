//! One trip of the full simulation: what stays fixed over it, what it carries from tick to tick,
//! and the trip itself — set up ([`super::setup`]), drive layout after layout
//! ([`super::drive`]), finish.

use std::collections::VecDeque;

use super::config::{FullConfig, FullPerception, FullSimError};
use super::drive::drive_layout;
use super::result::FullTripResult;
use super::setup::set_up;
use crate::map::{LaneIdx, Map};
use crate::planner::{ChosenPlan, Method, Planner, ResolvedRequest, SafetyTable, Step};
use crate::trial::VehiclePose;
use crate::world::World;

/// What stays fixed over a trip: the map, the planner, the request, the method and how it
/// perceives.
pub(super) struct TripContext<'a> {
    /// The map.
    pub map: &'a Map,
    /// The planner.
    pub planner: &'a Planner<'a>,
    /// The service request.
    pub req: &'a ResolvedRequest,
    /// The method driving.
    pub method: Method,
    /// How it perceives a merge.
    pub perception: &'a FullPerception<'a>,
    /// The trip's settings.
    pub cfg: &'a FullConfig,
}

/// What a trip carries from tick to tick.
pub(super) struct TripState<'m> {
    /// The ego and its traffic.
    pub world: World<'m>,
    /// The ego's id.
    pub ego: usize,
    /// The service plan being driven.
    pub plan: ChosenPlan,
    /// μ remembered per merge.
    pub memory: SafetyTable,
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
}

/// How the drive of one motion layout ended.
pub(super) enum LayoutEnd {
    /// Lay out `TripState::steps` again from `TripState::from_lane` and drive on.
    Relayout,
    /// The trip is over (arrived, or abandoned at the time limit).
    TripOver,
}

/// Runs one full trip of `method`; the world is seeded from `seed` alone.
#[allow(clippy::too_many_arguments)]
pub fn run_trip(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    method: Method,
    perception: &FullPerception<'_>,
    cfg: &FullConfig,
    seed: u64,
) -> Result<FullTripResult, FullSimError> {
    let cx = TripContext {
        map,
        planner,
        req,
        method,
        perception,
        cfg,
    };
    let mut trip = set_up(&cx, seed)?;
    while let LayoutEnd::Relayout = drive_layout(&cx, &mut trip)? {}
    Ok(finish(&cx, trip))
}

/// Finishes the trip: its simulated seconds and the preferences the order driven violates.
fn finish(cx: &TripContext<'_>, mut trip: TripState<'_>) -> FullTripResult {
    trip.r.seconds = trip.world.time();
    trip.r.violations = cx.req.violations(&trip.done).0;
    trip.r
}
