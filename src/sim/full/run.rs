//! Running full trips of several methods on several threads, every method on the same traffic.

use super::config::{FullPerception, FullRun, FullSimError};
use super::result::FullTripResult;
use super::trip::run_trip;
use crate::planner::Method;

/// Runs `trials` full trips of `run` for each `(method, perception)` on `threads` threads. Trip
/// `t` of every method uses seed `instance_seed(seed, t)`, so all methods meet the same traffic;
/// results are placed by trip index, whatever the thread count. `progress` is called after each
/// trip.
pub fn run_full(
    run: &FullRun<'_>,
    methods: &[(Method, FullPerception<'_>)],
    trials: usize,
    seed: u64,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<FullTripResult>>, FullSimError> {
    run_full_trips(run, methods, 0..trials, seed, threads, progress)
}

/// [`run_full`] for the trips `trips` only (a shard, [`super::shard::Shard::trips`]): trip `t`
/// runs on seed `instance_seed(seed, t)` as in the whole run, so the shards of a run give the
/// same trips as the run itself.
pub fn run_full_trips(
    run: &FullRun<'_>,
    methods: &[(Method, FullPerception<'_>)],
    trips: std::ops::Range<usize>,
    seed: u64,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<FullTripResult>>, FullSimError> {
    let (first, trials) = (trips.start, trips.len());
    let flat = crate::parallel::map_indexed(methods.len() * trials, threads, |j| {
        let (m, t) = (j / trials, j % trials);
        let (method, perception) = &methods[m];
        let trip_seed = crate::trial::instance_seed(seed, (first + t) as u64);
        let r = run_trip(run, *method, perception, trip_seed)?;
        progress();
        Ok::<_, FullSimError>(r)
    })?;
    Ok(flat.chunks(trials.max(1)).map(|c| c.to_vec()).collect())
}
