//! The world loop: vehicles follow lane centrelines of the lane graph with pure pursuit on a kinematic
//! bicycle model; IDM sets their speed, MOBIL changes their lanes, and random turns take them through
//! junctions. Each tick (0.1 s by default) runs a few substeps; each substep moves every body, steps
//! rapier, and reports the pairs of bodies that started touching.
//!
//! Junctions have no signals. Right of way: a vehicle about to enter lets pass every vehicle in the
//! junction whose path meets its own ([`crate::map::conflicts`]) and would reach the conflict zone
//! within [`JUNCTION_GAP_S`](super::JUNCTION_GAP_S) or is in it; inside a junction, vehicles follow the vehicle ahead on
//! their path, yield to a crossing vehicle only if it entered first, and of two converging
//! vehicles that each have the other ahead, the one that entered first goes (were both to wait,
//! the town would lock up).
//!
//! Determinism: a world is a pure function of the map, the config and the spawned vehicles (each with
//! its own seeded RNG); hash maps serve lookups only, never iteration, and rapier runs with
//! `enhanced-determinism`.
//!
//! This module holds the world's types and the [`World`] itself with its construction and
//! accessors; the step phases, lane queries, lane changes, routes, spawning and junction right of
//! way are `impl World` blocks in the sibling modules.

use std::collections::HashMap;

use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{ColliderHandle, RigidBodyHandle};
use serde::{Deserialize, Serialize};

use super::grid::VehicleGrid;
use super::idm::IdmParams;
use super::junction_path::JunctionView;
use super::mobil::MobilParams;
use super::physics::Physics;
use super::tracking::Tracker;
use super::vehicle::{CarModel, KinematicState, LaneChange};
use crate::map::geometry::wrap_angle;
use crate::map::{LaneIdx, Map, Station};

index_newtype! {
    /// A vehicle's place in [`World::vehicles`] (and in the world's per-vehicle tables); stable
    /// for the world's life. Serialized as the bare number.
    VehicleId of Vehicle
}

impl super::grid::Slot for VehicleId {
    fn slot(self) -> usize {
        self.index()
    }
}

/// How the world steps and how its traffic drives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Tick length (s): the rate at which frames are kept.
    pub tick_s: f32,
    /// Physics and control substeps per tick.
    pub substeps: u32,
    /// Distance (m) within which a vehicle looks for leaders, followers and gaps.
    pub perception_range_m: f32,
    /// Car-following model.
    pub idm: IdmParams,
    /// Lane-change model.
    pub mobil: MobilParams,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            tick_s: 0.1,
            substeps: 2,
            perception_range_m: 60.0,
            idm: IdmParams::default(),
            mobil: MobilParams::default(),
        }
    }
}

/// Who controls a vehicle's speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Driver {
    /// IDM towards a desired speed (m/s), with MOBIL lane changes when `mobil` is set.
    Idm {
        /// Desired speed (m/s).
        desired_speed: f32,
        /// Whether the vehicle changes lanes by itself.
        mobil: bool,
    },
    /// Holds its current speed whatever is ahead (a forced manoeuvre).
    Scripted,
}

/// One vehicle.
#[derive(Debug, Clone, Serialize)]
pub struct Vehicle {
    /// Its id.
    pub id: VehicleId,
    /// Its model.
    pub model: CarModel,
    /// Body colour, sRGB.
    pub colour: [u8; 3],
    /// Where it is and how fast it goes.
    pub state: KinematicState,
    /// The lane it belongs to.
    pub lane: LaneIdx,
    /// Arc length (m) of its centre along `lane`.
    pub s: f32,
    /// Lateral offset (m, left positive) of its centre from `lane`'s centreline.
    pub t: f32,
    /// The lanes it will drive after `lane`, chosen ahead of time.
    pub route: Vec<LaneIdx>,
    /// A lane change in progress.
    pub lane_change: Option<LaneChange>,
    /// Who controls its speed.
    pub driver: Driver,
    /// False once it has left the map (a dead end).
    pub active: bool,
    /// Whether it leaves the map at a dead end.
    pub leaves_at_dead_end: bool,
    /// Lateral offset (m, left positive) it keeps from its lane's centre when not changing lanes.
    pub keep_offset: f32,
    /// A trajectory tracker that steers it instead of pure pursuit along its lanes (the ego under
    /// the planner's motion layer); its speed is then the lower of the tracker's and IDM's towards
    /// the tracker's target speed, so it still brakes for a leader.
    #[serde(skip)]
    pub tracker: Option<Tracker>,
    /// World time (s) at which it entered the junction it is crossing; `None` outside junctions.
    pub in_junction_since: Option<f64>,
    /// World time (s) at which its front came within [`APPROACH_M`](super::junction::APPROACH_M)
    /// of the line of the junction it is about to enter: its place in that junction's order;
    /// `None` when no junction is that close ahead, and inside one.
    pub approach_since: Option<f64>,
    /// Whether its collider reports contacts.
    #[serde(skip)]
    pub(super) report_contacts: bool,
    /// Its own RNG: turn choices, decision timing.
    #[serde(skip)]
    pub(super) rng: ChaCha8Rng,
    /// Seconds until its next MOBIL decision.
    #[serde(skip)]
    pub(super) mobil_timer: f32,
    /// Its rapier body.
    #[serde(skip)]
    pub(super) body: RigidBodyHandle,
    /// Its rapier collider.
    #[serde(skip)]
    pub(super) collider: ColliderHandle,
}

/// A pair of vehicles that started touching, the lower id first.
pub type Contact = (VehicleId, VehicleId);

/// The traffic world on one map.
pub struct World<'m> {
    pub(super) map: &'m Map,
    pub(super) config: WorldConfig,
    pub(super) vehicles: Vec<Vehicle>,
    pub(super) physics: Physics,
    pub(super) by_collider: HashMap<ColliderHandle, VehicleId>,
    pub(super) time: f64,
    /// Where the active vehicles are now: refiled after every move (a substep's act phase, a spawn).
    pub(super) grid: VehicleGrid<VehicleId>,
    /// Per vehicle, the lanes its body overlaps where it is now (empty for inactive vehicles),
    /// ascending by lane: refiled with the grid.
    pub(super) overlaps: Vec<Vec<Overlap>>,
    /// Per vehicle, the vehicles within its perception range ([`World::near`]): refiled with the
    /// grid.
    pub(super) near_lists: Vec<Vec<VehicleId>>,
    /// Per vehicle, the pose `[x, y, yaw]` its [`World::overlaps`] were computed at (`None` when
    /// inactive): a vehicle that has not moved keeps them.
    pub(super) overlap_poses: Vec<Option<[f32; 3]>>,
    /// Per vehicle, the lanes last found out of its reach ([`World::overlaps_skipping`]).
    far_lanes: Vec<Vec<FarLane>>,
    /// Per vehicle, its last projection on its own lane ([`World::update_station`]), which the
    /// refiling after the same move looks up instead of projecting again.
    pub(super) own_feet: Vec<Option<OwnFoot>>,
    /// Every vehicle's junction yield ([`World::junction_yield`]), computed once at the start of a
    /// substep's decide phase, while nothing moves, and dropped at its end: each vehicle's own
    /// leader search needs it, and so do the searches of the vehicles that meet it (through
    /// `waits_for`). `None` outside the decide phase, where it is computed afresh.
    pub(super) yield_cache: Option<Vec<Option<(VehicleId, crate::world::idm::Leader)>>>,
    /// Every active vehicle's junction as right of way sees it ([`World::junction_view_now`]),
    /// computed before the yields at the start of the decide phase and dropped with them: the
    /// yield and leader rules ask for each vehicle's junction and path once per neighbour pair.
    /// `None` outside the decide phase, where they are computed afresh.
    pub(super) junction_views: Option<Vec<Option<JunctionView>>>,
}

/// A lane found out of a vehicle's reach, or beyond its ends: where the vehicle was, and how far
/// it must move before the lane can overlap it ([`World::overlaps_skipping`]), as `bound` less the
/// reach.
#[derive(Clone, Copy, Debug)]
pub(super) struct FarLane {
    /// The lane.
    pub(super) lane: LaneIdx,
    /// The vehicle's centre (m) when the bound was computed.
    pub(super) at: [f32; 2],
    /// The lane's lateral lower bound (m) from there, or for a lane the centre projected beyond
    /// an end of, the reach plus [`crate::map::geometry::Centreline::beyond_margin`].
    pub(super) bound: f32,
}

/// A vehicle's projection on its own lane, and where from.
#[derive(Clone, Copy, Debug)]
pub(super) struct OwnFoot {
    /// The lane.
    pub(super) lane: LaneIdx,
    /// The vehicle's centre (m).
    pub(super) at: [f32; 2],
    /// The projection there.
    pub(super) foot: crate::map::geometry::Foot,
}

/// A lane a vehicle's body overlaps, with the vehicle's station on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Overlap {
    /// The lane.
    pub(super) lane: LaneIdx,
    /// The vehicle's centre projected on the lane's centreline (`beyond` is 0).
    pub(super) station: Station,
    /// The lane's heading (rad) at the station.
    pub(super) heading: f32,
}

/// How a search finds the vehicles near the one asking and the lanes their bodies overlap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Search {
    /// From the world's grid, and each vehicle's lanes as refiled after its last move.
    Indexed,
    /// A walk of every vehicle, projecting each on every lane asked about: the reference the
    /// indexed search is tested against.
    #[cfg_attr(not(test), allow(dead_code))]
    Walk,
}

impl<'m> World<'m> {
    /// An empty world on `map`.
    pub fn new(map: &'m Map, config: WorldConfig) -> Self {
        let physics = Physics::new(config.tick_s / config.substeps.max(1) as f32);
        let (lo, hi) = map.bounds();
        Self {
            map,
            config,
            vehicles: Vec::new(),
            physics,
            by_collider: HashMap::new(),
            time: 0.0,
            grid: VehicleGrid::new([lo[0], lo[1], hi[0], hi[1]], config.perception_range_m),
            overlaps: Vec::new(),
            near_lists: Vec::new(),
            overlap_poses: Vec::new(),
            far_lanes: Vec::new(),
            own_feet: Vec::new(),
            yield_cache: None,
            junction_views: None,
        }
    }

    /// A copy of the world as it is now, to try something out (the oracle looks ahead with one):
    /// the same vehicles, states, routes, drivers, trackers and RNG states, in fresh physics with
    /// the bodies at their current poses. Stepping the copy gives what stepping this world would,
    /// except that pairs touching at the moment of the copy report their contact again.
    pub fn fork(&self) -> World<'m> {
        let mut w = World::new(self.map, self.config);
        w.time = self.time;
        for v in &self.vehicles {
            let (body, collider) = w.physics.add_vehicle(
                v.state.x,
                v.state.y,
                v.state.yaw,
                v.model.length,
                v.model.width,
                v.report_contacts,
            );
            if !v.active {
                w.physics.remove_vehicle(body);
            }
            let mut copy = v.clone();
            copy.body = body;
            copy.collider = collider;
            w.by_collider.insert(collider, copy.id);
            w.vehicles.push(copy);
        }
        w.refile();
        w
    }

    /// The map.
    pub fn map(&self) -> &'m Map {
        self.map
    }

    /// The config.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Simulated time (s) since the world began.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Every vehicle ever spawned, active or not.
    pub fn vehicles(&self) -> &[Vehicle] {
        &self.vehicles
    }

    /// One vehicle.
    pub fn vehicle(&self, id: VehicleId) -> &Vehicle {
        &self.vehicles[id]
    }

    /// Sets who controls a vehicle's speed.
    pub fn set_driver(&mut self, id: VehicleId, driver: Driver) {
        self.vehicles[id].driver = driver;
    }

    /// Hands a vehicle's steering to a trajectory tracker (or back to its lanes with `None`).
    pub fn set_tracker(&mut self, id: VehicleId, tracker: Option<Tracker>) {
        self.vehicles[id].tracker = tracker;
    }

    /// Files every active vehicle in the grid where it is now, with the lanes its body overlaps.
    pub(super) fn refile(&mut self) {
        self.grid.rebuild(
            self.vehicles
                .iter()
                .filter(|v| v.active)
                .map(|v| (v.id, v.state.position())),
        );
        self.refile_near_lists();
        // A vehicle standing where it stood (queued, waiting) overlaps what it overlapped.
        let mut overlaps = std::mem::take(&mut self.overlaps);
        let mut far_lanes = std::mem::take(&mut self.far_lanes);
        overlaps.resize_with(self.vehicles.len(), Vec::new);
        far_lanes.resize_with(self.vehicles.len(), Vec::new);
        self.overlap_poses.resize(self.vehicles.len(), None);
        let mut old = Vec::new();
        for v in &self.vehicles {
            let pose = v.active.then_some([v.state.x, v.state.y, v.state.yaw]);
            let i = v.id.index();
            if pose.is_none() || pose != self.overlap_poses[i] {
                std::mem::swap(&mut old, &mut far_lanes[i]);
                self.overlaps_skipping(v, &old, &mut far_lanes[i], &mut overlaps[i]);
                self.overlap_poses[i] = pose;
            }
        }
        self.overlaps = overlaps;
        self.far_lanes = far_lanes;
        for id in (0..self.vehicles.len()).map(VehicleId::new) {
            self.update_approach(id);
        }
    }

    /// `id`'s last projection on its own lane ([`World::update_station`]), if it has one.
    pub(super) fn own_foot(&self, id: VehicleId) -> Option<OwnFoot> {
        self.own_feet.get(id.index()).copied().flatten()
    }

    /// Files a vehicle that was just spawned.
    pub(super) fn file_new(&mut self, id: VehicleId) {
        self.grid.insert(id, self.vehicles[id].state.position());
        self.refile_near_lists();
        let overlaps = self.overlaps_of(&self.vehicles[id]);
        self.overlaps.push(overlaps);
        let v = &self.vehicles[id];
        self.overlap_poses
            .push(v.active.then_some([v.state.x, v.state.y, v.state.yaw]));
        self.update_approach(id);
    }

    /// The active vehicles other than `id` whose centres lie within the perception range of its
    /// centre, ascending by id: as refiled after the last move (empty for an inactive vehicle).
    pub(super) fn near(&self, id: VehicleId) -> &[VehicleId] {
        self.near_lists.get(id.index()).map_or(&[], Vec::as_slice)
    }

    /// Recomputes every vehicle's [`World::near`] list from the grid.
    fn refile_near_lists(&mut self) {
        let mut lists = std::mem::take(&mut self.near_lists);
        lists.resize_with(self.vehicles.len(), Vec::new);
        self.grid.neighbour_lists(
            |o| self.vehicles[o].state.position(),
            self.config.perception_range_m,
            &mut lists,
        );
        for (list, v) in lists.iter_mut().zip(&self.vehicles) {
            if !v.active {
                list.clear();
            }
        }
        self.near_lists = lists;
    }

    /// Body-to-body distance (m) between two vehicles at their current poses, from rapier's
    /// distance query; 0 when they touch, infinite when they are on different levels (a bridge
    /// and the street under it, [`World::levels_apart`]).
    pub fn body_gap(&self, a: VehicleId, b: VehicleId) -> f32 {
        if self.levels_apart(a, b) {
            return f32::INFINITY;
        }
        self.physics
            .gap(self.vehicles[a].collider, self.vehicles[b].collider)
    }

    /// Height (m) of the road surface under a vehicle: its lane's elevation at its station.
    pub fn height_of(&self, v: &Vehicle) -> f32 {
        self.map.graph.lanes[v.lane].elevation.at(v.s)
    }

    /// Whether two vehicles drive on surfaces more than
    /// [`LEVEL_SEPARATION_M`](crate::map::LEVEL_SEPARATION_M) apart in height: their bodies share
    /// the world's plane but cannot touch.
    pub fn levels_apart(&self, a: VehicleId, b: VehicleId) -> bool {
        let (a, b) = (&self.vehicles[a], &self.vehicles[b]);
        (self.height_of(a) - self.height_of(b)).abs() > crate::map::LEVEL_SEPARATION_M
    }
}

/// Whether a vehicle's body, centred `t` metres off a lane's centre with the lane heading `heading`,
/// overlaps a lane `width` metres wide: its half extent across the lane is never negative, so a
/// centre inside the lane answers without the angle.
pub(super) fn overlaps_lane(o: &Vehicle, width: f32, t: f32, heading: f32) -> bool {
    if t.abs() < width / 2.0 {
        return true;
    }
    let rel = wrap_angle(o.state.yaw - heading);
    let half_extent = 0.5 * (o.model.width * rel.cos().abs() + o.model.length * rel.sin().abs());
    t.abs() - half_extent < width / 2.0
}
