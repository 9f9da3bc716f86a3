//! Collection settings: presets and a TOML config holding every knob (collection, trial sampling,
//! world, cameras).

use std::path::Path;

use anyhow::Context;
use glad::dataset::InstanceSource;
use glad::render::CameraConfig;
use glad::sim::drawn::DrawConfig;
use glad::trial::{TrialConfig, TrialParams};
use glad::world::WorldConfig;
use serde::{Deserialize, Serialize};

/// What to collect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollectParams {
    /// Instances in the whole run.
    pub count: u64,
    /// Run seed; instance `i` has seed `instance_seed(seed, i)`.
    pub seed: u64,
    /// Also store per-pixel semantic classes (`/segmentation`) for encoder pretraining.
    pub segmentation: bool,
    /// Instances per part file (the unit of resumption).
    pub part_size: u64,
    /// Instances rendered per GPU submission.
    pub batch: usize,
    /// Where the instances come from: the authors' forced-merge trials (`trials`, the paper
    /// preset's) or the full simulation's world (`world`, with the `[draw]` settings).
    #[serde(skip_serializing_if = "is_trials")]
    pub source: InstanceSource,
}

/// Whether `s` is the trial source (left out of a config's TOML, so that trial runs keep the
/// config text they had before there was a second source).
fn is_trials(s: &InstanceSource) -> bool {
    *s == InstanceSource::Trials
}

impl Default for CollectParams {
    fn default() -> Self {
        Self {
            count: 240,
            seed: 42,
            segmentation: true,
            part_size: 16,
            batch: 4,
            source: InstanceSource::Trials,
        }
    }
}

/// The whole configuration of a collection run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollectConfig {
    /// Collection.
    pub collect: CollectParams,
    /// Cameras (image size included).
    pub camera: CameraConfig,
    /// Trial sampling and labels.
    pub trial: TrialParams,
    /// World and traffic.
    pub world: WorldConfig,
    /// The world-drawn collection (`collect.source = "world"` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub draw: Option<DrawConfig>,
}

impl Default for CollectConfig {
    fn default() -> Self {
        Self::preset(Preset::Quick)
    }
}

/// Named starting points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// 240 instances at 96 × 96: a few minutes on a laptop CPU.
    Quick,
    /// The paper's dataset: 13,800 instances at 288 × 288 over every merge road.
    Paper,
    /// 240 world-drawn instances at 96 × 96.
    WorldQuick,
    /// The paper's size drawn from the full simulation's world: 13,800 instances at 288 × 288.
    World,
}

impl Preset {
    /// Its name on the command line (and in default output names).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Quick => "quick",
            Preset::Paper => "paper",
            Preset::WorldQuick => "world-quick",
            Preset::World => "world",
        }
    }
}

impl CollectConfig {
    /// A preset.
    pub fn preset(p: Preset) -> Self {
        let base = Self {
            collect: CollectParams::default(),
            camera: CameraConfig::default(),
            trial: TrialParams::default(),
            world: WorldConfig::default(),
            draw: None,
        };
        let world = |c: Self| Self {
            collect: CollectParams {
                source: InstanceSource::World,
                ..c.collect
            },
            draw: Some(DrawConfig::default()),
            ..c
        };
        match p {
            Preset::Quick => Self {
                collect: CollectParams {
                    count: 240,
                    ..base.collect.clone()
                },
                camera: CameraConfig {
                    image_size: 96,
                    ..base.camera
                },
                ..base
            },
            Preset::Paper => Self {
                collect: CollectParams {
                    count: 13_800,
                    part_size: 32,
                    batch: 4,
                    ..base.collect.clone()
                },
                camera: CameraConfig {
                    image_size: 288,
                    ..base.camera
                },
                ..base
            },
            Preset::WorldQuick => world(Self::preset(Preset::Quick)),
            Preset::World => world(Self::preset(Preset::Paper)),
        }
    }

    /// The world-drawn settings (their defaults when the config names none).
    pub fn draw_config(&self) -> DrawConfig {
        self.draw.unwrap_or_default()
    }

    /// Reads a TOML file over a preset's defaults.
    pub fn load(path: &Path, preset: Preset) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        let mut value: toml::Value = toml::Value::try_from(Self::preset(preset))?;
        let over: toml::Value =
            toml::from_str(&text).with_context(|| format!("config {}", path.display()))?;
        merge(&mut value, over);
        let cfg: Self = value
            .try_into()
            .with_context(|| format!("config {}", path.display()))?;
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("config {}: {e}", path.display()))?;
        Ok(cfg)
    }

    /// Checks ranges.
    pub fn validate(&self) -> Result<(), String> {
        self.trial_config().validate()?;
        let c = &self.collect;
        if c.count == 0 {
            return Err("collect.count must be at least 1".into());
        }
        if c.part_size == 0 || c.batch == 0 {
            return Err("collect.part_size and collect.batch must be at least 1".into());
        }
        match (self.collect.source, &self.draw) {
            (InstanceSource::Trials, Some(_)) => {
                return Err("a [draw] section applies only to collect.source = \"world\"".into())
            }
            (InstanceSource::World, _) => self.draw_config().validate()?,
            (InstanceSource::Trials, None) => {}
        }
        if !(8..=1024).contains(&self.camera.image_size) {
            return Err(format!(
                "camera.image_size {} is outside 8–1024",
                self.camera.image_size
            ));
        }
        Ok(())
    }

    /// The trial part of the config.
    pub fn trial_config(&self) -> TrialConfig {
        TrialConfig {
            trial: self.trial.clone(),
            world: self.world,
        }
    }

    /// The config as TOML (stored in the dataset's `config` attribute).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }
}

/// Overlays `over` onto `base`, table by table.
fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}
