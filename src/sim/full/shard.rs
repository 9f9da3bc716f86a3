//! The full simulation in shards: `glad sim full --shard I/N` runs a contiguous block of the
//! trips (trip `t` keeps its seed `instance_seed(seed, t)` whatever the shard), writes what the
//! summaries need of each trip to a shard file, and [`merge_shards`] puts the shard files of one
//! run back together into the table a single run gives — for a SLURM array or a Kubernetes indexed
//! Job, one shard a task.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::result::{FullTripResult, TripTotals};

/// Value of a shard file's `kind`.
pub const SHARD_KIND: &str = "glad-sim-full-shard";

pub use crate::parallel::Shard;

/// The settings every shard of one run must share, as `glad sim full --shard-out` writes them
/// (fields in name order, as the files have always had them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// The estimators: their directory, or `oracle`.
    pub estimator: String,
    /// The IMs' side (px); `None` for the oracle, which renders nothing.
    pub image_size: Option<u32>,
    /// The map's name.
    pub map: String,
    /// A trip's time limit (simulated s).
    pub max_seconds: f64,
    /// The world's share of unsafe merges the pricing assumes.
    pub merge_unsafe_prior: f64,
    /// How estimates are priced.
    pub pricing: crate::planner::safety::RiskPricing,
    /// The graphics adapter that rendered; `None` without rendering.
    pub renderer: Option<String>,
    /// The price of one percent of merge risk.
    pub risk_per_percent: u32,
    /// The run's seed (trip `t` runs on `instance_seed(seed, t)`).
    pub seed: u64,
    /// Who solves the legs when replanning.
    pub solver: crate::planner::LegSolver,
    /// The ego's cruise speed (m/s).
    pub speed: f32,
    /// How a merge not yet looked at is priced.
    pub unseen: crate::planner::UnseenPricing,
    /// Other vehicles on the map.
    pub vehicles: usize,
    /// The SE-ANN and SE-SVM bundles' world calibrations, where they have one.
    pub world_calibration: [Option<crate::estimator::world_calibration::CalibrationSummary>; 2],
}

/// One shard's file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardFile {
    /// [`SHARD_KIND`].
    pub kind: String,
    /// Which shard.
    pub shard: Shard,
    /// Trips per method of the whole run.
    pub trials: usize,
    /// The first trip of this shard.
    pub first_trip: usize,
    /// Settings of the run (equal in every shard).
    pub settings: RunSettings,
    /// The methods, in run order (written by their labels).
    pub methods: Vec<crate::planner::Method>,
    /// Per method (in `methods` order), the totals of its trips of this shard in trip order (the
    /// events, track and trajectory stay behind).
    pub trips: Vec<Vec<TripTotals>>,
    /// Wall seconds this shard took.
    pub seconds: f64,
}

/// A shard file that cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// Unreadable.
    #[error("{path}: cannot read")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not a shard file.
    #[error("{path}: not a glad sim full shard file")]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        source: serde_json::Error,
    },
    /// Inconsistent with the others or incomplete.
    #[error("{path}: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What.
        reason: String,
    },
    /// The shards do not cover the run.
    #[error("the shards cover {covered} of {trials} trips: {missing}")]
    Incomplete {
        /// Trips covered.
        covered: usize,
        /// Trips in the run.
        trials: usize,
        /// Which shards are missing.
        missing: String,
    },
}

impl ShardFile {
    /// The shard file of trips `results` (per method, in trip order) of `shard`.
    pub fn new(
        shard: Shard,
        trials: usize,
        settings: RunSettings,
        methods: Vec<crate::planner::Method>,
        results: &[Vec<FullTripResult>],
        seconds: f64,
    ) -> Self {
        Self {
            kind: SHARD_KIND.into(),
            shard,
            trials,
            first_trip: shard.block(trials).start,
            settings,
            methods,
            trips: results
                .iter()
                .map(|r| r.iter().map(|t| t.totals).collect())
                .collect(),
            seconds,
        }
    }

    /// Reads and checks a shard file.
    pub fn load(path: &Path) -> Result<Self, ShardError> {
        let text = std::fs::read_to_string(path).map_err(|source| ShardError::Io {
            path: path.to_owned(),
            source,
        })?;
        let f: ShardFile = serde_json::from_str(&text).map_err(|source| ShardError::Format {
            path: path.to_owned(),
            source,
        })?;
        let mismatch = |reason: String| ShardError::Mismatch {
            path: path.to_owned(),
            reason,
        };
        if f.kind != SHARD_KIND {
            return Err(mismatch(format!(
                "kind `{}`, expected `{SHARD_KIND}`",
                f.kind
            )));
        }
        let range = f.shard.block(f.trials);
        if f.first_trip != range.start || f.trips.len() != f.methods.len() {
            return Err(mismatch("its header and trips disagree".into()));
        }
        if let Some(t) = f.trips.iter().find(|t| t.len() != range.len()) {
            return Err(mismatch(format!(
                "shard {}/{} of {} trials should hold {} trips a method, it holds {}",
                f.shard.index,
                f.shard.count,
                f.trials,
                range.len(),
                t.len()
            )));
        }
        Ok(f)
    }
}

/// The merged run: method names and, per method, every trip in trip order.
pub struct MergedRun {
    /// Settings shared by the shards.
    pub settings: RunSettings,
    /// Trips per method.
    pub trials: usize,
    /// The methods, in run order.
    pub methods: Vec<crate::planner::Method>,
    /// Per method, all trips in trip order.
    pub trips: Vec<Vec<FullTripResult>>,
    /// Wall seconds summed over the shards.
    pub seconds: f64,
}

/// Puts the shards of one run together (any order): they must share settings, trials and
/// methods and cover every shard of `0/N … N−1/N` exactly once.
pub fn merge_shards(files: &[(PathBuf, ShardFile)]) -> Result<MergedRun, ShardError> {
    let Some((first_path, first)) = files.first() else {
        return Err(ShardError::Incomplete {
            covered: 0,
            trials: 0,
            missing: "no shard files given".into(),
        });
    };
    let mut by_index: Vec<Option<&ShardFile>> = vec![None; first.shard.count];
    for (path, f) in files {
        let mismatch = |reason: String| ShardError::Mismatch {
            path: path.clone(),
            reason: format!("{reason} (against {})", first_path.display()),
        };
        if f.shard.count != first.shard.count || f.trials != first.trials {
            return Err(mismatch(format!(
                "shard {}/{} of {} trials belongs to another run",
                f.shard.index, f.shard.count, f.trials
            )));
        }
        if f.methods != first.methods || f.settings != first.settings {
            return Err(mismatch("other methods or settings".into()));
        }
        if by_index[f.shard.index].replace(f).is_some() {
            return Err(mismatch(format!(
                "shard {}/{} given twice",
                f.shard.index, f.shard.count
            )));
        }
    }
    let missing: Vec<String> = by_index
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("{i}/{}", first.shard.count))
        .collect();
    if !missing.is_empty() {
        let covered = by_index
            .iter()
            .flatten()
            .map(|s| s.shard.block(s.trials).len())
            .sum();
        return Err(ShardError::Incomplete {
            covered,
            trials: first.trials,
            missing: format!("missing shards {}", missing.join(", ")),
        });
    }
    let mut trips = vec![Vec::with_capacity(first.trials); first.methods.len()];
    let mut seconds = 0.0;
    for s in by_index.into_iter().flatten() {
        seconds += s.seconds;
        for (m, t) in s.trips.iter().enumerate() {
            trips[m].extend(t.iter().map(|&totals| FullTripResult {
                totals,
                ..Default::default()
            }));
        }
    }
    Ok(MergedRun {
        settings: first.settings.clone(),
        trials: first.trials,
        methods: first.methods.clone(),
        trips,
        seconds,
    })
}
