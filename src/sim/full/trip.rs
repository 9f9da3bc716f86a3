//! One trip of the full simulation: set up ([`super::setup`]), drive layout after layout
//! ([`super::drive`]), finish.

use super::config::{FullConfig, FullPerception, FullSimError};
use super::drive::drive_layout;
use super::result::FullTripResult;
use super::setup::{prior_memory, set_up};
use super::state::{LayoutEnd, TripContext, TripState};
use crate::map::Map;
use crate::planner::{ChosenPlan, Method, Planner, ResolvedRequest};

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

/// The plan a trip of [`run_trip`] with the same arguments starts from: made with what `method`
/// knows of the merges before estimating any ([`super::setup::prior_memory`]), so that what a
/// trip reports as its first plan is the one it drove from, whatever the pricing.
#[allow(clippy::too_many_arguments)]
pub fn first_plan(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    method: Method,
    perception: &FullPerception<'_>,
    cfg: &FullConfig,
    seed: u64,
) -> Result<ChosenPlan, FullSimError> {
    let cx = TripContext {
        map,
        planner,
        req,
        method,
        perception,
        cfg,
    };
    Ok(planner.plan(req, method, &prior_memory(&cx, seed))?)
}

/// Finishes the trip: the outcomes of merges still watched (their windows cut short), its
/// simulated seconds and the preferences the order driven violates.
fn finish(cx: &TripContext<'_>, mut trip: TripState<'_>) -> FullTripResult {
    trip.r.seconds = trip.world.time();
    trip.watches.close_all(trip.r.seconds, &mut trip.r);
    trip.r.violations = cx.req.violations(&trip.done).0;
    trip.r
}
