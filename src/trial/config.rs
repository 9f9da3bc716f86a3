//! Configuration of merge trials, read from TOML. Every field has the default the issue and the
//! authors' protocol give; a file only needs the fields it changes.
//!
//! ```toml
//! [trial]
//! vehicles_min = 10
//! vehicles_max = 20
//! [world.idm]
//! time_wanted = 1.5
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::label::{LabelRule, MergeRule};
use crate::world::WorldConfig;

/// How trials are sampled and judged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialParams {
    /// Fewest other vehicles spawned around the ego.
    pub vehicles_min: usize,
    /// Most other vehicles spawned around the ego.
    pub vehicles_max: usize,
    /// Nearest spawn distance (m, centre to centre) from the ego.
    pub spawn_min_m: f32,
    /// Farthest spawn distance (m) from the ego.
    pub spawn_max_m: f32,
    /// Largest difference (deg) between a spawned vehicle's heading and the ego's.
    pub spawn_max_angle_deg: f32,
    /// Smallest body gap (m) along a lane between two spawned vehicles.
    pub spawn_min_gap_m: f32,
    /// Slowest desired speed (m/s) of traffic and ego.
    pub speed_min: f32,
    /// Fastest desired speed (m/s); below 30 km/h.
    pub speed_max: f32,
    /// Ticks driven before the merge starts; frames are kept at ticks −10, −2, −1 and 0 from its start.
    pub pre_merge_ticks: u32,
    /// Seconds watched after the merge starts.
    pub window_s: f32,
    /// Duration (s) of the forced lane change.
    pub merge_duration_s: f32,
    /// Body gap (m) under which the paper labels the merge unsafe.
    pub near_miss_m: f32,
    /// Centre distance (m) under which the authors' code labels it unsafe.
    pub centre_rule_m: f32,
    /// The rule used for `label`.
    pub label_rule: LabelRule,
}

impl Default for TrialParams {
    fn default() -> Self {
        Self {
            vehicles_min: 10,
            vehicles_max: 20,
            spawn_min_m: 5.0,
            spawn_max_m: 60.0,
            spawn_max_angle_deg: 30.0,
            spawn_min_gap_m: 4.0,
            speed_min: 4.0,
            speed_max: 8.0,
            pre_merge_ticks: 10,
            window_s: MergeRule::PAPER.window_s,
            merge_duration_s: 3.0,
            near_miss_m: MergeRule::PAPER.near_miss_m,
            centre_rule_m: MergeRule::PAPER.centre_rule_m,
            label_rule: MergeRule::PAPER.rule,
        }
    }
}

impl TrialParams {
    /// The rule these parameters label merges with.
    pub fn merge_rule(&self) -> MergeRule {
        MergeRule {
            rule: self.label_rule,
            near_miss_m: self.near_miss_m,
            centre_rule_m: self.centre_rule_m,
            window_s: self.window_s,
        }
    }
}

/// Everything a trial depends on besides the map and the seed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialConfig {
    /// Sampling and labelling.
    pub trial: TrialParams,
    /// World stepping and traffic models.
    pub world: WorldConfig,
}

/// A config file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Unreadable.
    #[error("cannot read config {path}")]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML, unknown keys or wrong types.
    #[error("config {path} is not a trial configuration")]
    Syntax {
        /// The file.
        path: std::path::PathBuf,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// Values out of range.
    #[error("config {path}: {reason}")]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl TrialConfig {
    /// Reads a TOML config file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses TOML text; `path` only names it in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let cfg: Self = toml::from_str(text).map_err(|source| ConfigError::Syntax {
            path: path.to_owned(),
            source,
        })?;
        cfg.validate().map_err(|reason| ConfigError::Invalid {
            path: path.to_owned(),
            reason,
        })?;
        Ok(cfg)
    }

    /// Checks ranges that would make a trial meaningless.
    pub fn validate(&self) -> Result<(), String> {
        let t = &self.trial;
        if t.vehicles_min > t.vehicles_max {
            return Err(format!(
                "trial.vehicles_min ({}) exceeds trial.vehicles_max ({})",
                t.vehicles_min, t.vehicles_max
            ));
        }
        if !(t.spawn_min_m >= 0.0 && t.spawn_min_m < t.spawn_max_m) {
            return Err("trial.spawn_min_m must be ≥ 0 and below trial.spawn_max_m".into());
        }
        if !(t.speed_min > 0.0 && t.speed_min < t.speed_max) {
            return Err("trial.speed_min must be > 0 and below trial.speed_max".into());
        }
        if t.pre_merge_ticks < 10 {
            return Err("trial.pre_merge_ticks must be at least 10 (frames are kept at ticks −10, −2, −1, 0)".into());
        }
        if !(t.window_s > 0.0 && t.merge_duration_s > 0.0 && t.merge_duration_s <= t.window_s) {
            return Err("trial.window_s and trial.merge_duration_s must be > 0, the merge within the window".into());
        }
        let w = &self.world;
        if !(w.tick_s > 0.0 && w.substeps >= 1) {
            return Err("world.tick_s must be > 0 and world.substeps ≥ 1".into());
        }
        Ok(())
    }

    /// The TOML text of this config (what a dataset stores as its `config` attribute).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }
}
