//! The world loop: vehicles follow lane centrelines of the lane graph with pure pursuit on a kinematic
//! bicycle model; IDM sets their speed, MOBIL changes their lanes, and random turns take them through
//! junctions. Each tick (0.1 s by default) runs a few substeps; each substep moves every body, steps
//! rapier, and reports the pairs of bodies that started touching.
//!
//! Junctions have no signals. Right of way: a vehicle about to enter lets pass every vehicle in the
//! junction whose path meets its own ([`crate::map::conflicts`]) and would reach the conflict zone
//! within [`JUNCTION_GAP_S`] or is in it; inside a junction, vehicles follow the vehicle ahead on
//! their path, yield to a crossing vehicle only if it entered first, and of two converging
//! vehicles that each have the other ahead, the one that entered first goes (were both to wait,
//! the town would lock up — it did, with 120 vehicles, before this rule).
//!
//! Determinism: a world is a pure function of the map, the config and the spawned vehicles (each with
//! its own seeded RNG); hash maps serve lookups only, never iteration, and rapier runs with
//! `enhanced-determinism`.

use std::collections::HashMap;
use std::f32::consts::FRAC_1_SQRT_2;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{ColliderHandle, RigidBodyHandle};
use serde::{Deserialize, Serialize};

pub use self::junction::JUNCTION_GAP_S;
use self::junction::{goes_first, has_right_of_way};
use super::idm::{IdmParams, Leader};
use super::mobil::{MobilAccelerations, MobilParams};
use super::physics::Physics;
use super::tracking::Tracker;
use super::vehicle::{lookahead, pure_pursuit, quintic, wheelbase, CarModel, KinematicState};
use crate::map::geometry::{dist, wrap_angle};
use crate::map::{LaneIdx, Map};

#[path = "junction.rs"]
mod junction;

/// Index of a vehicle in [`World::vehicles`]; stable for the world's life.
pub type VehicleId = usize;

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

/// A lane change in progress: the vehicle already belongs to the target lane and its lateral offset
/// from that lane's centre decays from `start_offset` to 0 along a quintic profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneChange {
    /// The lane it leaves.
    pub from: LaneIdx,
    /// Lateral offset (m, left positive) from the target lane's centre when the change began.
    pub start_offset: f32,
    /// Seconds since it began.
    pub elapsed: f32,
    /// Total duration (s).
    pub duration: f32,
}

impl LaneChange {
    /// Desired lateral offset (m) from the target lane's centre `dt` seconds from now.
    pub fn offset_in(&self, dt: f32) -> f32 {
        self.start_offset * (1.0 - quintic((self.elapsed + dt) / self.duration))
    }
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
    #[serde(skip)]
    report_contacts: bool,
    #[serde(skip)]
    rng: ChaCha8Rng,
    #[serde(skip)]
    mobil_timer: f32,
    #[serde(skip)]
    body: RigidBodyHandle,
    #[serde(skip)]
    collider: ColliderHandle,
}

/// What to spawn.
#[derive(Debug, Clone, Copy)]
pub struct SpawnSpec {
    /// Car model.
    pub model: CarModel,
    /// Colour.
    pub colour: [u8; 3],
    /// Lane.
    pub lane: LaneIdx,
    /// Arc length (m) along it.
    pub s: f32,
    /// Lateral offset (m, left positive) from its centre that it keeps while it follows the lane
    /// (0 for traffic; hand-built scenes use it for side-by-side passes).
    pub t: f32,
    /// Initial speed (m/s).
    pub speed: f32,
    /// Driver.
    pub driver: Driver,
    /// Seed of its own RNG (turn choices, decision timing).
    pub seed: u64,
    /// Whether its collider reports contacts (the ego's does).
    pub report_contacts: bool,
    /// Whether it leaves the map at a dead end (traffic) or drives on past it along the last
    /// heading (the ego, whose trial must go on).
    pub leaves_at_dead_end: bool,
}

/// A pair of vehicles that started touching, the lower id first.
pub type Contact = (VehicleId, VehicleId);

/// The traffic world on one map.
pub struct World<'m> {
    map: &'m Map,
    config: WorldConfig,
    vehicles: Vec<Vehicle>,
    physics: Physics,
    by_collider: HashMap<ColliderHandle, VehicleId>,
    time: f64,
}

/// Route length (m) kept planned ahead of each vehicle.
const ROUTE_HORIZON_M: f32 = 90.0;

impl<'m> World<'m> {
    /// An empty world on `map`.
    pub fn new(map: &'m Map, config: WorldConfig) -> Self {
        let physics = Physics::new(config.tick_s / config.substeps.max(1) as f32);
        Self {
            map,
            config,
            vehicles: Vec::new(),
            physics,
            by_collider: HashMap::new(),
            time: 0.0,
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

    /// Spawns a vehicle on a lane, heading along it.
    pub fn spawn(&mut self, spec: SpawnSpec) -> VehicleId {
        let lane = &self.map.graph.lanes[spec.lane];
        let p = lane.centre.offset_point(spec.s, spec.t);
        let yaw = lane.centre.heading_at(spec.s);
        let (body, collider) = self.physics.add_vehicle(
            p[0],
            p[1],
            yaw,
            spec.model.length,
            spec.model.width,
            spec.report_contacts,
        );
        let id = self.vehicles.len();
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let mobil_timer = rng.random_range(0.0..self.config.mobil.decision_period_s);
        self.by_collider.insert(collider, id);
        self.vehicles.push(Vehicle {
            id,
            model: spec.model,
            colour: spec.colour,
            state: KinematicState {
                x: p[0],
                y: p[1],
                yaw,
                speed: spec.speed,
            },
            lane: spec.lane,
            s: spec.s,
            t: spec.t,
            route: Vec::new(),
            lane_change: None,
            driver: spec.driver,
            active: true,
            leaves_at_dead_end: spec.leaves_at_dead_end,
            keep_offset: spec.t,
            tracker: None,
            in_junction_since: None,
            report_contacts: spec.report_contacts,
            rng,
            mobil_timer,
            body,
            collider,
        });
        self.extend_route(id);
        id
    }

    /// Sets who controls a vehicle's speed.
    pub fn set_driver(&mut self, id: VehicleId, driver: Driver) {
        self.vehicles[id].driver = driver;
    }

    /// Hands a vehicle's steering to a trajectory tracker (or back to its lanes with `None`).
    pub fn set_tracker(&mut self, id: VehicleId, tracker: Option<Tracker>) {
        self.vehicles[id].tracker = tracker;
    }

    /// Replaces a vehicle's planned lanes after its current one (e.g. a planner's route); random
    /// choices continue past their end.
    pub fn set_route(&mut self, id: VehicleId, route: Vec<LaneIdx>) {
        self.vehicles[id].route = route;
        self.extend_route(id);
    }

    /// Starts a lane change of `id` into `target` (a neighbour of its lane) over `duration` seconds.
    pub fn start_lane_change(&mut self, id: VehicleId, target: LaneIdx, duration: f32) {
        let v = &self.vehicles[id];
        let from = v.lane;
        let st = self.map.graph.lanes[target]
            .centre
            .project(v.state.position());
        let v = &mut self.vehicles[id];
        v.lane = target;
        v.s = st.s;
        v.t = st.t;
        v.route.clear();
        v.keep_offset = 0.0;
        v.lane_change = Some(LaneChange {
            from,
            start_offset: st.t,
            elapsed: 0.0,
            duration: duration.max(0.1),
        });
        self.extend_route(id);
    }

    /// Body-to-body distance (m) between two vehicles at their current poses, from rapier's
    /// distance query; 0 when they touch.
    pub fn body_gap(&self, a: VehicleId, b: VehicleId) -> f32 {
        self.physics
            .gap(self.vehicles[a].collider, self.vehicles[b].collider)
    }

    /// Advances one tick; returns the contacts that started during it, in order.
    pub fn step_tick(&mut self) -> Vec<Contact> {
        let mut contacts = Vec::new();
        let n = self.config.substeps.max(1);
        let dt = self.config.tick_s / n as f32;
        for _ in 0..n {
            contacts.extend(self.substep(dt));
        }
        contacts
    }

    /// Advances one substep of `dt` seconds and reports contacts that started.
    pub fn substep(&mut self, dt: f32) -> Vec<Contact> {
        let ids: Vec<VehicleId> = self
            .vehicles
            .iter()
            .filter(|v| v.active)
            .map(|v| v.id)
            .collect();
        // 0. Trackers: their controls from the current state.
        let tracked: Vec<Option<(f32, f32)>> = ids
            .iter()
            .map(|&id| {
                let v = &mut self.vehicles[id];
                let state = v.state;
                v.tracker.as_mut().map(|t| t.control(&state))
            })
            .collect();
        // 1. Decide: accelerations and lane changes from the current state of everyone.
        let mut accs = Vec::with_capacity(ids.len());
        let mut changes = Vec::new();
        let mut decided = Vec::new();
        for (k, &id) in ids.iter().enumerate() {
            let v = &self.vehicles[id];
            if let (Some((acc, _)), Some(t)) = (tracked[k], &v.tracker) {
                let idm = self.config.idm.acceleration(
                    v.model.length,
                    v.state.speed,
                    t.target_speed,
                    self.leader_of(id),
                );
                accs.push(acc.min(idm));
                continue;
            }
            let acc = match v.driver {
                Driver::Scripted => 0.0,
                Driver::Idm { desired_speed, .. } => {
                    let leader = self.leader_of(id);
                    self.config.idm.acceleration(
                        v.model.length,
                        v.state.speed,
                        desired_speed,
                        leader,
                    )
                }
            };
            accs.push(acc);
            if let Driver::Idm {
                desired_speed,
                mobil: true,
            } = v.driver
            {
                if v.lane_change.is_none() && v.mobil_timer <= 0.0 {
                    decided.push(id);
                    if let Some(target) = self.mobil_choice(id, desired_speed, acc) {
                        changes.push((id, target));
                    }
                }
            }
        }
        // Each vehicle decides once per decision period.
        for id in decided {
            self.vehicles[id].mobil_timer += self.config.mobil.decision_period_s;
        }
        for (id, target) in changes {
            self.start_lane_change(id, target, self.config.mobil.change_duration_s);
        }
        // 2. Act: steer along the path and integrate the bicycle model.
        for (k, &id) in ids.iter().enumerate() {
            let v = &self.vehicles[id];
            let ahead = lookahead(v.state.speed);
            let offset = v.lane_change.map_or(v.keep_offset, |lc| {
                lc.offset_in(ahead / v.state.speed.max(1.0))
            });
            let wb = wheelbase(v.model.length);
            let steer = match tracked[k] {
                Some((_, steer)) => steer,
                None => pure_pursuit(&v.state, wb, self.path_point(id, ahead, offset)),
            };
            let v = &mut self.vehicles[id];
            v.state.advance(wb, accs[k], steer, dt);
            v.mobil_timer -= dt;
            if let Some(lc) = &mut v.lane_change {
                lc.elapsed += dt;
                if lc.elapsed >= lc.duration {
                    v.lane_change = None;
                }
            }
            self.update_station(id);
        }
        // 3. Physics: move the bodies, collect contacts.
        for &id in &ids {
            let v = &self.vehicles[id];
            if v.active {
                self.physics
                    .set_next_pose(v.body, v.state.x, v.state.y, v.state.yaw);
            } else {
                let body = v.body;
                self.physics.remove_vehicle(body);
            }
        }
        self.time += dt as f64;
        let mut contacts: Vec<Contact> = self
            .physics
            .step()
            .into_iter()
            .filter_map(|(a, b)| {
                let (a, b) = (*self.by_collider.get(&a)?, *self.by_collider.get(&b)?);
                Some((a.min(b), a.max(b)))
            })
            .collect();
        contacts.sort_unstable();
        contacts.dedup();
        contacts
    }

    /// The point `ahead` metres further along `id`'s planned path, shifted `offset` to the left.
    fn path_point(&self, id: VehicleId, ahead: f32, offset: f32) -> [f32; 2] {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        let mut lane = v.lane;
        let mut s = v.s + ahead;
        let mut next = v.route.iter();
        while s > lanes[lane].length {
            match next.next() {
                Some(&l) => {
                    s -= lanes[lane].length;
                    lane = l;
                }
                None => break,
            }
        }
        let c = &lanes[lane].centre;
        if s > c.length() {
            // Past a dead end: extend along the last heading.
            let (p, h) = (c.point_at(c.length()), c.heading_at(c.length()));
            let extra = s - c.length();
            return [
                p[0] + h.cos() * extra - h.sin() * offset,
                p[1] + h.sin() * extra + h.cos() * offset,
            ];
        }
        c.offset_point(s, offset)
    }

    /// Re-projects `id` on its lane, moving on to the next planned lane past the end.
    fn update_station(&mut self, id: VehicleId) {
        let lanes = &self.map.graph.lanes;
        loop {
            let v = &self.vehicles[id];
            let st = lanes[v.lane].centre.project(v.state.position());
            let at_end = st.s >= lanes[v.lane].length - 1e-3 && st.beyond > 0.0;
            if !at_end {
                let v = &mut self.vehicles[id];
                v.s = st.s;
                v.t = st.t;
                // Keep the planned route a horizon ahead (a long lane may have needed none so far).
                self.extend_route(id);
                return;
            }
            if v.route.is_empty() {
                // A dead end: traffic leaves the map; a vehicle that stays drives on past the end,
                // keeping its station clamped to the lane's end.
                let v = &mut self.vehicles[id];
                if v.leaves_at_dead_end {
                    v.active = false;
                } else {
                    v.s = st.s;
                    v.t = st.t;
                }
                return;
            }
            let v = &mut self.vehicles[id];
            // A lane change in progress carries over: its offset is relative to whichever lane the
            // vehicle follows, and successor lanes continue each other.
            v.lane = v.route.remove(0);
            v.in_junction_since = match (lanes[v.lane].junction.is_some(), v.in_junction_since) {
                (true, Some(t)) => Some(t),
                (true, None) => Some(self.time),
                (false, _) => None,
            };
            self.extend_route(id);
        }
    }

    /// Extends `id`'s planned route with random successors until it reaches the route horizon.
    fn extend_route(&mut self, id: VehicleId) {
        let lanes = &self.map.graph.lanes;
        let v = &mut self.vehicles[id];
        let mut ahead =
            lanes[v.lane].length - v.s + v.route.iter().map(|&l| lanes[l].length).sum::<f32>();
        let mut last = *v.route.last().unwrap_or(&v.lane);
        while ahead < ROUTE_HORIZON_M {
            let succ = &lanes[last].successors;
            if succ.is_empty() {
                break;
            }
            let next = succ[v.rng.random_range(0..succ.len())];
            v.route.push(next);
            ahead += lanes[next].length;
            last = next;
        }
    }

    /// The nearest vehicle ahead of `id` whose body overlaps one of the lanes it drives (its lane,
    /// the next planned lanes, and while changing lanes the lane it leaves), as IDM sees it.
    pub fn leader_of(&self, id: VehicleId) -> Option<Leader> {
        self.leader_with_id(id).map(|(_, leader)| leader)
    }

    /// [`World::leader_of`] together with the leading vehicle's id: who `id` waits for.
    pub fn leader_with_id(&self, id: VehicleId) -> Option<(VehicleId, Leader)> {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        // (lane, arc length at which the lane starts relative to the vehicle's own s)
        let mut corridor: Vec<(LaneIdx, f32)> = vec![(v.lane, 0.0)];
        let mut start = lanes[v.lane].length;
        for &l in v.route.iter().take(2) {
            corridor.push((l, start));
            start += lanes[l].length;
        }
        if let Some(lc) = v.lane_change {
            let st = lanes[lc.from].centre.project(v.state.position());
            corridor.push((lc.from, v.s - st.s));
        }
        let mut best: Option<(VehicleId, Leader)> = None;
        for o in self.vehicles.iter().filter(|o| o.active && o.id != id) {
            if dist(o.state.position(), v.state.position()) > self.config.perception_range_m {
                continue;
            }
            for &(lane, offset) in &corridor {
                let l = &lanes[lane];
                let st = l.centre.project(o.state.position());
                if st.beyond > 0.0 || !overlaps_lane(o, l.width, st.t, l.centre.heading_at(st.s)) {
                    continue;
                }
                // A vehicle crossing the corridor (its heading 45° or more off the lane's) is
                // yielded to only when it is in a junction and entered its junction first: without
                // signals, crossing vehicles that each wait for the other lock the junction.
                let crossing =
                    wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos() < FRAC_1_SQRT_2;
                if crossing && !has_right_of_way(o, v) {
                    continue;
                }
                let d = st.s + offset - v.s;
                if d <= 0.0 {
                    continue;
                }
                // Two vehicles on converging lanes may each have the other ahead on its path; if
                // both waited, neither would move. The one that goes first ignores the other.
                if o.lane != lane
                    && ((self.is_ahead_on_path(v, o) && goes_first(v, o)) || self.waits_for(o, v))
                {
                    continue;
                }
                let speed =
                    o.state.speed * wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos();
                if best.is_none_or(|b| d < b.1.distance) {
                    best = Some((o.id, Leader { distance: d, speed }));
                }
                break;
            }
        }
        match (best, self.junction_yield(v)) {
            (Some(b), Some(y)) if y.1.distance < b.1.distance => Some(y),
            (None, y) => y,
            (b, _) => b,
        }
    }

    /// The nearest vehicles ahead and behind `id` whose bodies overlap `lane`: `(ahead, behind)`,
    /// each `(vehicle, centre distance along the lane (m), speed along the lane (m/s))`.
    pub fn neighbours_in_lane(
        &self,
        id: VehicleId,
        lane: LaneIdx,
    ) -> (Option<(VehicleId, f32, f32)>, Option<(VehicleId, f32, f32)>) {
        let v = &self.vehicles[id];
        let l = &self.map.graph.lanes[lane];
        let s_me = l.centre.project(v.state.position()).s;
        let (mut ahead, mut behind): (
            Option<(VehicleId, f32, f32)>,
            Option<(VehicleId, f32, f32)>,
        ) = (None, None);
        for o in self.vehicles.iter().filter(|o| o.active && o.id != id) {
            if dist(o.state.position(), v.state.position()) > self.config.perception_range_m {
                continue;
            }
            let st = l.centre.project(o.state.position());
            if st.beyond > 0.0 || !overlaps_lane(o, l.width, st.t, l.centre.heading_at(st.s)) {
                continue;
            }
            let d = st.s - s_me;
            let speed = o.state.speed * wrap_angle(o.state.yaw - l.centre.heading_at(st.s)).cos();
            if d >= 0.0 {
                if ahead.is_none_or(|a| d < a.1) {
                    ahead = Some((o.id, d, speed));
                }
            } else if behind.is_none_or(|b| -d < b.1) {
                behind = Some((o.id, -d, speed));
            }
        }
        (ahead, behind)
    }

    /// MOBIL: the neighbour lane `id` should change into now, if any.
    fn mobil_choice(&self, id: VehicleId, desired_speed: f32, own_now: f32) -> Option<LaneIdx> {
        let v = &self.vehicles[id];
        let lane = &self.map.graph.lanes[v.lane];
        if lane.junction.is_some() {
            return None;
        }
        let p = &self.config.mobil;
        let needed = v.state.speed * p.change_duration_s + 10.0;
        if lane.length - v.s < needed {
            return None;
        }
        let idm = &self.config.idm;
        let follower_acc = |f: Option<(VehicleId, f32, f32)>, leader: Option<(f32, f32)>| -> f32 {
            // `leader`: (centre distance from the follower, speed)
            f.map_or(0.0, |(fid, _, _)| {
                let fv = &self.vehicles[fid];
                let desired = match fv.driver {
                    Driver::Idm { desired_speed, .. } => desired_speed,
                    Driver::Scripted => fv.state.speed,
                };
                idm.acceleration(
                    fv.model.length,
                    fv.state.speed,
                    desired,
                    leader.map(|(d, s)| Leader {
                        distance: d,
                        speed: s,
                    }),
                )
            })
        };
        let (old_ahead, old_behind) = self.neighbours_in_lane(id, v.lane);
        let mut best: Option<(f32, LaneIdx)> = None;
        for target in [lane.left, lane.right].into_iter().flatten() {
            let (new_ahead, new_behind) = self.neighbours_in_lane(id, target);
            let own_after = idm.acceleration(
                v.model.length,
                v.state.speed,
                desired_speed,
                new_ahead.map(|(_, d, s)| Leader {
                    distance: d,
                    speed: s,
                }),
            );
            let a = MobilAccelerations {
                own_now,
                own_after,
                new_follower_now: follower_acc(
                    new_behind,
                    new_ahead.zip(new_behind).map(|(a, b)| (a.1 + b.1, a.2)),
                ),
                new_follower_after: follower_acc(
                    new_behind,
                    new_behind.map(|b| (b.1, v.state.speed)),
                ),
                old_follower_now: follower_acc(
                    old_behind,
                    old_behind.map(|b| (b.1, v.state.speed)),
                ),
                old_follower_after: follower_acc(
                    old_behind,
                    old_ahead.zip(old_behind).map(|(a, b)| (a.1 + b.1, a.2)),
                ),
            };
            // A body already alongside in the target lane rules the change out.
            let blocked = new_ahead.is_some_and(|(_, d, _)| d < v.model.length + 1.0)
                || new_behind.is_some_and(|(_, d, _)| d < v.model.length + 1.0);
            if !blocked && p.should_change(&a) {
                let gain = p.incentive(&a);
                if best.is_none_or(|b| gain > b.0) {
                    best = Some((gain, target));
                }
            }
        }
        best.map(|b| b.1)
    }

    /// Spawns `count` IDM/MOBIL vehicles at random places on lanes outside junctions, at least
    /// `min_spacing` metres (centre to centre) from every other vehicle. Returns how many fitted.
    pub fn spawn_random_traffic(
        &mut self,
        count: usize,
        speeds: (f32, f32),
        min_spacing: f32,
        rng: &mut ChaCha8Rng,
    ) -> usize {
        let candidates: Vec<LaneIdx> = self
            .map
            .graph
            .lanes
            .iter()
            .filter(|l| l.junction.is_none() && l.length > 10.0)
            .map(|l| l.id)
            .collect();
        let mut placed = 0;
        for _ in 0..count * 20 {
            if placed == count || candidates.is_empty() {
                break;
            }
            let lane = candidates[rng.random_range(0..candidates.len())];
            let len = self.map.graph.lanes[lane].length;
            let s = rng.random_range(3.0..(len - 3.0).max(3.1));
            let p = self.map.graph.lanes[lane].centre.point_at(s);
            if self
                .vehicles
                .iter()
                .any(|o| o.active && dist(o.state.position(), p) < min_spacing)
            {
                continue;
            }
            let model =
                super::vehicle::CAR_MODELS[rng.random_range(0..super::vehicle::CAR_MODELS.len())];
            let desired = rng.random_range(speeds.0..speeds.1);
            let colour = random_colour(rng);
            let seed = rng.random();
            self.spawn(SpawnSpec {
                model,
                colour,
                lane,
                s,
                t: 0.0,
                speed: desired * rng.random_range(0.6..1.0),
                driver: Driver::Idm {
                    desired_speed: desired,
                    mobil: true,
                },
                seed,
                report_contacts: false,
                leaves_at_dead_end: true,
            });
            placed += 1;
        }
        placed
    }
}

/// Whether a vehicle's body, centred `t` metres off a lane's centre with the lane heading `heading`,
/// overlaps a lane `width` metres wide.
pub(super) fn overlaps_lane(o: &Vehicle, width: f32, t: f32, heading: f32) -> bool {
    let rel = wrap_angle(o.state.yaw - heading);
    let half_extent = 0.5 * (o.model.width * rel.cos().abs() + o.model.length * rel.sin().abs());
    t.abs() - half_extent < width / 2.0
}

/// A random car colour: mostly greys, whites and blacks, some saturated.
pub fn random_colour(rng: &mut ChaCha8Rng) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 10] = [
        [230, 230, 230],
        [30, 30, 35],
        [140, 140, 145],
        [180, 30, 30],
        [30, 60, 160],
        [200, 170, 40],
        [40, 120, 60],
        [100, 20, 90],
        [200, 100, 30],
        [90, 160, 200],
    ];
    PALETTE[rng.random_range(0..PALETTE.len())]
}
