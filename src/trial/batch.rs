//! Many trials at once, spread over the merge roads and over threads. Instance `i` of a run seeded
//! `S` has seed [`instance_seed`]`(S, i)` and road `i mod R`; results come back in index order, so the
//! output does not depend on the number of threads.

use std::sync::atomic::{AtomicUsize, Ordering};

use serde::Serialize;

use super::{instance_seed, run_trial, TrialConfig, TrialError, TrialOutcome, TrialSpec};
use crate::map::Map;

/// The spec of instance `index` of a run seeded `run_seed` on a map with `roads` merge roads.
pub fn instance_spec(run_seed: u64, index: u64, roads: usize) -> TrialSpec {
    TrialSpec {
        seed: instance_seed(run_seed, index),
        road: Some(index as usize % roads.max(1)),
        behavior: None,
    }
}

/// Runs instances `0..count` on `threads` threads. `on_done` is called after each finished trial
/// (from any thread) with the number finished so far.
pub fn run_trials(
    map: &Map,
    config: &TrialConfig,
    run_seed: u64,
    count: usize,
    threads: usize,
    on_done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<TrialOutcome>, TrialError> {
    if map.merge_roads.is_empty() {
        return Err(TrialError::NoMergeRoads(map.name.clone()));
    }
    let done = AtomicUsize::new(0);
    crate::parallel::map_indexed(count, threads, |i| {
        let mut out = run_trial(
            map,
            config,
            instance_spec(run_seed, i as u64, map.merge_roads.len()),
        )?;
        out.tracks.clear(); // keep memory flat over long runs
        on_done(done.fetch_add(1, Ordering::Relaxed) + 1);
        Ok(out)
    })
}

/// Unsafe share of one merge road.
#[derive(Debug, Clone, Serialize)]
pub struct RoadShare {
    /// Merge road name.
    pub road: String,
    /// Trials on it.
    pub count: usize,
    /// Share labelled unsafe.
    pub unsafe_share: f64,
}

/// Summary of a batch, as `glad trials --json` prints it.
#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    /// Trials run.
    pub count: usize,
    /// Share labelled unsafe (the configured rule).
    pub unsafe_share: f64,
    /// Share unsafe under the authors' centre-within-5-m rule.
    pub unsafe_share_center5m: f64,
    /// Share with a collision.
    pub collision_share: f64,
    /// Per merge road, in road order.
    pub per_road: Vec<RoadShare>,
    /// Trials per second of wall time.
    pub trials_per_s: f64,
}

/// Summarises outcomes; `seconds` is the wall time they took.
pub fn summarise(map: &Map, outcomes: &[TrialOutcome], seconds: f64) -> BatchSummary {
    let share = |f: &dyn Fn(&TrialOutcome) -> bool| {
        if outcomes.is_empty() {
            0.0
        } else {
            outcomes.iter().filter(|o| f(o)).count() as f64 / outcomes.len() as f64
        }
    };
    let per_road = map
        .merge_roads
        .iter()
        .filter_map(|r| {
            let on: Vec<&TrialOutcome> = outcomes
                .iter()
                .filter(|o| o.road_index == r.index)
                .collect();
            (!on.is_empty()).then(|| RoadShare {
                road: r.name.clone(),
                count: on.len(),
                unsafe_share: on.iter().filter(|o| o.label).count() as f64 / on.len() as f64,
            })
        })
        .collect();
    BatchSummary {
        count: outcomes.len(),
        unsafe_share: share(&|o| o.label),
        unsafe_share_center5m: share(&|o| o.label_center5m),
        collision_share: share(&|o| o.collision),
        per_road,
        trials_per_s: outcomes.len() as f64 / seconds.max(1e-9),
    }
}
