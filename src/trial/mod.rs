//! Labelled merge trials, the authors' protocol: put the ego on a merge road, spawn 10–20 vehicles
//! 5–60 m around it within 30° of its heading, drive 10 ticks (keeping the frames at ticks −10, −2,
//! −1, 0), force a lane change left or right along a quintic lateral profile at the current speed,
//! and watch 10 s. A collision (rapier contact event) or another body within 1.0 m (rapier distance
//! query) makes the instance unsafe under the paper's rule; the authors' code rule (collision or a
//! centre within 5 m) is recorded beside it.
//!
//! A trial is a pure function of (map, config, seed).

pub mod affordance;
pub mod batch;
pub mod config;
pub mod label;
pub mod layout;
pub mod monitor;
pub mod spawn;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

pub use affordance::{Affordance, AFFORDANCE_LEN, AFFORDANCE_NAMES};
pub use config::{ConfigError, TrialConfig, TrialParams};
pub use label::{LabelRule, Labels, MergeRule};

use crate::map::{LaneIdx, Map};
use crate::world::{CarModel, Driver, VehicleId, World};
use monitor::MergeMonitor;

/// Which way the ego is forced to merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum MergeSide {
    /// Into the neighbour lane on the left (dataset code 0).
    Left,
    /// Into the neighbour lane on the right (dataset code 1).
    Right,
}

impl MergeSide {
    /// The dataset code: 0 = mergeleft, 1 = mergeright.
    pub fn code(self) -> u8 {
        match self {
            MergeSide::Left => 0,
            MergeSide::Right => 1,
        }
    }

    /// The name of the planner's behavior for this merge, `mergeleft` or `mergeright`.
    pub fn name(self) -> &'static str {
        match self {
            MergeSide::Left => "mergeleft",
            MergeSide::Right => "mergeright",
        }
    }
}

/// Tick offsets, relative to the merge start, of the frames an instance keeps: the instance
/// layout's ([`layout::PAPER_FRAME_OFFSETS`]).
pub const FRAME_OFFSETS: [i32; 4] = layout::PAPER_FRAME_OFFSETS;

/// What defines one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialSpec {
    /// The seed every random draw of the trial derives from.
    pub seed: u64,
    /// Merge road index; drawn from the seed when `None`.
    pub road: Option<usize>,
    /// Merge direction; drawn from the seed when `None`.
    pub behavior: Option<MergeSide>,
}

/// One vehicle's pose at a kept frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehiclePose {
    /// Vehicle id within the trial (the ego is 0).
    pub id: VehicleId,
    /// Car model.
    pub model: CarModel,
    /// Colour, sRGB.
    pub colour: [u8; 3],
    /// Centre x (m).
    pub x: f32,
    /// Centre y (m).
    pub y: f32,
    /// Heading (rad).
    pub yaw: f32,
    /// Speed (m/s).
    pub speed: f32,
}

impl VehiclePose {
    /// The pose of a world vehicle now.
    pub fn of(v: &crate::world::Vehicle) -> Self {
        Self {
            id: v.id,
            model: v.model,
            colour: v.colour,
            x: v.state.x,
            y: v.state.y,
            yaw: v.state.yaw,
            speed: v.state.speed,
        }
    }
}

/// The scene at one kept frame: every active vehicle, the ego first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Frame {
    /// Tick offset from the merge start.
    pub offset: i32,
    /// The vehicles.
    pub vehicles: Vec<VehiclePose>,
    /// The ego's affordances.
    pub affordance: Affordance,
}

/// A vehicle's track over the whole trial, one pose a tick (for pictures).
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Vehicle id (the ego is 0).
    pub id: VehicleId,
    /// Model.
    pub model: CarModel,
    /// Colour.
    pub colour: [u8; 3],
    /// `(tick, x, y, yaw)`; ticks count from the spawn.
    pub poses: Vec<(u32, f32, f32, f32)>,
}

/// The outcome of one trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialOutcome {
    /// The trial's seed.
    pub seed: u64,
    /// Merge road index.
    pub road_index: usize,
    /// Merge road name.
    pub road: String,
    /// Merge direction.
    pub behavior: MergeSide,
    /// The ego's lane before the merge.
    pub ego_lane: String,
    /// The merge's target lane.
    pub target_lane: String,
    /// Other vehicles spawned.
    pub vehicles: usize,
    /// Whether the ego touched another body within the window.
    pub collision: bool,
    /// Seconds after the merge start of the first contact.
    pub collision_time_s: Option<f32>,
    /// Smallest body-to-body distance (m) from the ego to another vehicle within the window
    /// (capped at 60 m when nobody came near).
    pub min_gap: f32,
    /// Seconds after the merge start at which the smallest gap occurred.
    pub min_gap_time_s: f32,
    /// The vehicle at the smallest gap.
    pub min_gap_vehicle: Option<VehicleId>,
    /// Smallest centre distance (m) to another vehicle within the window.
    pub min_centre_distance: f32,
    /// Label under the configured rule (the paper's by default): true = unsafe.
    pub label: bool,
    /// Label under the paper's rule: collision or gap < 1.0 m.
    pub label_paper: bool,
    /// Label under the authors' code rule: collision or a centre within 5 m.
    pub label_center5m: bool,
    /// The ego's ground-truth affordances at the kept frames ([`AFFORDANCE_NAMES`] order).
    pub affordance: Vec<Affordance>,
    /// The kept frames, in [`FRAME_OFFSETS`] order.
    #[serde(skip)]
    pub frames: Vec<Frame>,
    /// Every vehicle's track.
    #[serde(skip)]
    pub tracks: Vec<Track>,
    /// Tick (from spawn) at which the merge started.
    #[serde(skip)]
    pub merge_tick: u32,
}

/// A trial that cannot run on this map.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// The map has no merge road.
    #[error("map {0} has no merge road (two same-direction lanes over at least 40 m)")]
    NoMergeRoads(String),
    /// A road index past the end.
    #[error("merge road {index} does not exist: map {map} has {count}")]
    NoSuchRoad {
        /// Requested index.
        index: usize,
        /// Map name.
        map: String,
        /// How many there are.
        count: usize,
    },
}

/// The seed of instance `index` of a run seeded `run_seed` (SplitMix64 of both), so that any
/// instance can be regenerated alone.
pub fn instance_seed(run_seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(run_seed) ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Where a trial merges: the merge road, the side, the ego's lane and the lane it merges into.
struct MergeChoice {
    road_index: usize,
    behavior: MergeSide,
    ego_lane: LaneIdx,
    target: LaneIdx,
}

/// Draws the trial's merge from `rng` where `spec` leaves it open: the road, the side (the draw
/// is made even when the side is given, so a given side does not shift the rest of the trial's
/// randomness) and an ego lane with a neighbour on that side (lanes are ordered left to right).
fn choose_merge(
    map: &Map,
    spec: &TrialSpec,
    rng: &mut ChaCha8Rng,
) -> Result<MergeChoice, TrialError> {
    if map.merge_roads.is_empty() {
        return Err(TrialError::NoMergeRoads(map.name.clone()));
    }
    let road_index = match spec.road {
        Some(i) if i >= map.merge_roads.len() => {
            return Err(TrialError::NoSuchRoad {
                index: i,
                map: map.name.clone(),
                count: map.merge_roads.len(),
            })
        }
        Some(i) => i,
        None => rng.random_range(0..map.merge_roads.len()),
    };
    let drawn = if rng.random_bool(0.5) {
        MergeSide::Left
    } else {
        MergeSide::Right
    };
    let behavior = spec.behavior.unwrap_or(drawn);
    let road = &map.merge_roads[road_index];
    let choices: &[LaneIdx] = match behavior {
        MergeSide::Left => &road.lanes[1..],
        MergeSide::Right => &road.lanes[..road.lanes.len() - 1],
    };
    let ego_lane = choices[rng.random_range(0..choices.len())];
    let target = match behavior {
        MergeSide::Left => map.graph.lanes[ego_lane].left,
        MergeSide::Right => map.graph.lanes[ego_lane].right,
    }
    .expect("merge-road lanes have neighbours on the inner sides");
    Ok(MergeChoice {
        road_index,
        behavior,
        ego_lane,
        target,
    })
}

/// What driving a trial through its window leaves: the kept frames, every vehicle's track and
/// the merge monitor's observations.
struct Drive {
    frames: Vec<Frame>,
    tracks: Vec<Track>,
    monitor: MergeMonitor,
}

/// An empty track for every vehicle of `world`.
fn new_tracks(world: &World<'_>) -> Vec<Track> {
    world
        .vehicles()
        .iter()
        .map(|v| Track {
            id: v.id,
            model: v.model,
            colour: v.colour,
            poses: Vec::new(),
        })
        .collect()
}

/// Appends every active vehicle's pose at `tick` to its track.
fn record(world: &World<'_>, tracks: &mut [Track], tick: u32) {
    for v in world.vehicles().iter().filter(|v| v.active) {
        tracks[v.id.index()]
            .poses
            .push((tick, v.state.x, v.state.y, v.state.yaw));
    }
}

/// The ego's frame at `tick`: every active vehicle's pose and the ego's affordances towards
/// `target`.
fn frame(world: &World<'_>, ego: VehicleId, target: LaneIdx, tick: u32, pre: u32) -> Frame {
    let vehicles = world
        .vehicles()
        .iter()
        .filter(|v| v.active)
        .map(VehiclePose::of)
        .collect();
    Frame {
        offset: tick as i32 - pre as i32,
        vehicles,
        affordance: affordance::measure(world, ego, target),
    }
}

/// Drives the spawned scene: IDM until the merge tick, then the ego's scripted lane change into
/// `target` over the merge duration, then IDM in its new lane until the window ends — keeping the
/// frames at [`FRAME_OFFSETS`] and watching every substep after the merge started.
fn drive(world: &mut World<'_>, config: &TrialConfig, ego: VehicleId, target: LaneIdx) -> Drive {
    let p = &config.trial;
    let pre = p.pre_merge_ticks;
    let window_ticks = (p.window_s / config.world.tick_s).round() as u32;
    let merge_ticks = (p.merge_duration_s / config.world.tick_s).round() as u32;
    let keep: Vec<u32> = FRAME_OFFSETS
        .iter()
        .map(|o| (pre as i32 + o) as u32)
        .collect();
    let mut frames = Vec::new();
    let mut tracks = new_tracks(world);
    record(world, &mut tracks, 0);
    let dt = config.world.tick_s / config.world.substeps as f32;
    let mut monitor = MergeMonitor::new(ego);
    let ego_desired = match world.vehicle(ego).driver {
        Driver::Idm { desired_speed, .. } => desired_speed,
        Driver::Scripted => world.vehicle(ego).state.speed,
    };
    for tick in 0..=pre + window_ticks {
        if keep.contains(&tick) {
            frames.push(frame(world, ego, target, tick, pre));
        }
        if tick == pre {
            world.set_driver(ego, Driver::Scripted);
            world.start_lane_change(ego, target, p.merge_duration_s);
        }
        if tick == pre + merge_ticks {
            world.set_driver(
                ego,
                Driver::Idm {
                    desired_speed: ego_desired,
                    mobil: false,
                },
            );
        }
        if tick == pre + window_ticks {
            break;
        }
        for sub in 0..config.world.substeps {
            let contacts = world.substep(dt);
            if tick < pre {
                continue;
            }
            let t_since = (tick - pre) as f32 * config.world.tick_s + (sub + 1) as f32 * dt;
            monitor.observe(world, &contacts, t_since);
        }
        record(world, &mut tracks, tick + 1);
    }
    Drive {
        frames,
        tracks,
        monitor,
    }
}

/// Runs one trial: chooses the merge, spawns the scene around the ego, drives it and labels the
/// outcome.
pub fn run_trial(
    map: &Map,
    config: &TrialConfig,
    spec: TrialSpec,
) -> Result<TrialOutcome, TrialError> {
    let p = &config.trial;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let merge = choose_merge(map, &spec, &mut rng)?;
    let road = &map.merge_roads[merge.road_index];
    let mut world = World::new(map, config.world);
    let ego = spawn::spawn_scene(&mut world, p, merge.ego_lane, &mut rng);
    let others = world.vehicles().len() - 1;
    let Drive {
        frames,
        tracks,
        monitor,
    } = drive(&mut world, config, ego, merge.target);
    let labels = p.merge_rule().labels(&monitor);
    Ok(TrialOutcome {
        seed: spec.seed,
        road_index: merge.road_index,
        road: road.name.clone(),
        behavior: merge.behavior,
        ego_lane: map.graph.lanes[merge.ego_lane].name(),
        target_lane: map.graph.lanes[merge.target].name(),
        vehicles: others,
        collision: labels.collision,
        collision_time_s: monitor.collision_time,
        min_gap: monitor.min_gap,
        min_gap_time_s: monitor.min_gap_time,
        min_gap_vehicle: monitor.min_gap_vehicle,
        min_centre_distance: monitor.min_centre,
        label: labels.label,
        label_paper: labels.paper,
        label_center5m: labels.center5m,
        affordance: frames.iter().map(|f| f.affordance).collect(),
        frames,
        tracks,
        merge_tick: config.trial.pre_merge_ticks,
    })
}
