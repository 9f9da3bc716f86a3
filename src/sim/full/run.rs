//! Running full trips of several methods on several threads, every method on the same traffic.

use super::config::{FullConfig, FullPerception, FullSimError};
use super::result::FullTripResult;
use super::trip::run_trip;
use crate::map::Map;
use crate::planner::{Method, Planner, ResolvedRequest};

/// Runs `trials` full trips of each `(method, perception)` on `threads` threads. Trip `t` of every
/// method uses seed `instance_seed(seed, t)`, so all methods meet the same traffic; results are
/// placed by trip index, whatever the thread count. `progress` is called after each trip.
#[allow(clippy::too_many_arguments)]
pub fn run_full(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    methods: &[(Method, FullPerception<'_>)],
    trials: usize,
    seed: u64,
    cfg: &FullConfig,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<FullTripResult>>, FullSimError> {
    run_full_trips(
        map,
        planner,
        req,
        methods,
        0..trials,
        seed,
        cfg,
        threads,
        progress,
    )
}

/// [`run_full`] for the trips `trips` only (a shard, [`super::shard::Shard::trips`]): trip `t`
/// runs on seed `instance_seed(seed, t)` as in the whole run, so the shards of a run give the
/// same trips as the run itself.
#[allow(clippy::too_many_arguments)]
pub fn run_full_trips(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    methods: &[(Method, FullPerception<'_>)],
    trips: std::ops::Range<usize>,
    seed: u64,
    cfg: &FullConfig,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<FullTripResult>>, FullSimError> {
    let (first, trials) = (trips.start, trips.len());
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let jobs = methods.len() * trials;
    let slots: Mutex<Vec<Option<FullTripResult>>> = Mutex::new(vec![None; jobs]);
    let failure: Mutex<Option<FullSimError>> = Mutex::new(None);
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs || failure.lock().expect("lock").is_some() {
                    return;
                }
                let (m, t) = (j / trials, j % trials);
                let (method, perception) = &methods[m];
                let trip_seed = crate::trial::instance_seed(seed, (first + t) as u64);
                match run_trip(map, planner, req, *method, perception, cfg, trip_seed) {
                    Ok(r) => slots.lock().expect("lock")[j] = Some(r),
                    Err(e) => {
                        *failure.lock().expect("lock") = Some(e);
                        return;
                    }
                }
                progress();
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    let flat: Vec<FullTripResult> = slots
        .into_inner()
        .expect("lock")
        .into_iter()
        .map(|r| r.expect("every trial ran"))
        .collect();
    Ok(flat.chunks(trials.max(1)).map(|c| c.to_vec()).collect())
}
