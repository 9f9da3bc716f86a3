//! One trip of the full simulation: set up ([`super::setup`]), drive layout after layout
//! ([`super::drive`]), finish.

use super::config::{FullPerception, FullRun, FullSimError};
use super::drive::drive_layout;
use super::result::FullTripResult;
use super::setup::set_up;
use super::state::{LayoutEnd, TripContext, TripState};
use crate::planner::{ChosenPlan, Method};

/// Runs one full trip of `run` by `method`; the world is seeded from `seed` alone.
pub fn run_trip(
    run: &FullRun<'_>,
    method: Method,
    perception: &FullPerception<'_>,
    seed: u64,
) -> Result<FullTripResult, FullSimError> {
    Ok(run_trip_from_first_plan(run, method, perception, seed)?.1)
}

/// [`run_trip`], returning with the trip the plan it started from: made with what `method` knows
/// of the merges before estimating any ([`super::setup::prior_knowledge`]), so that what a trip
/// reports as its first plan is the one it drove from, whatever the pricing.
pub fn run_trip_from_first_plan(
    run: &FullRun<'_>,
    method: Method,
    perception: &FullPerception<'_>,
    seed: u64,
) -> Result<(ChosenPlan, FullTripResult), FullSimError> {
    let cx = TripContext {
        run: *run,
        method,
        perception,
    };
    let mut trip = set_up(&cx, seed)?;
    let first = trip.plan.clone();
    while let LayoutEnd::Relayout = drive_layout(&cx, &mut trip)? {}
    Ok((first, finish(&cx, trip)))
}

/// Finishes the trip: the outcomes of merges still watched (their windows cut short), its
/// simulated seconds and the preferences the order driven violates.
fn finish(cx: &TripContext<'_>, mut trip: TripState<'_>) -> FullTripResult {
    trip.r.totals.seconds = trip.world.time();
    trip.watches.close_all(trip.r.totals.seconds, &mut trip.r);
    trip.r.totals.violations = cx.run.req.violations(&trip.done).0;
    trip.r
}
