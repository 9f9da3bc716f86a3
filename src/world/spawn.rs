//! Spawning: one vehicle from a [`SpawnSpec`], random IDM/MOBIL traffic, and random car colours.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::traffic::{Driver, Vehicle, VehicleId, World};
use super::vehicle::{CarModel, KinematicState};
use crate::map::geometry::dist;
use crate::map::LaneIdx;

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

impl SpawnSpec {
    /// A traffic car: `model` in `colour` on `lane`, `s` metres along it, at `speed` (m/s),
    /// driven by IDM with MOBIL lane changes towards `desired_speed` (m/s) and seeded by `seed`,
    /// its contacts not reported (only the ego's are) and leaving the map at a dead end. The one
    /// definition of the other vehicles that random traffic and merge trials place.
    pub fn traffic_car(
        model: CarModel,
        colour: [u8; 3],
        lane: LaneIdx,
        s: f32,
        speed: f32,
        desired_speed: f32,
        seed: u64,
    ) -> Self {
        Self {
            model,
            colour,
            lane,
            s,
            t: 0.0,
            speed,
            driver: Driver::Idm {
                desired_speed,
                mobil: true,
            },
            seed,
            report_contacts: false,
            leaves_at_dead_end: true,
        }
    }

    /// A grey car of the first model on `lane`, `s` metres along it, at `speed` (m/s), driven by
    /// IDM towards `desired_speed` (m/s) (with MOBIL lane changes when `mobil`), reporting its
    /// contacts and staying on the map at a dead end: the car hand-built scenes and tests place.
    pub fn idm_car(
        lane: LaneIdx,
        s: f32,
        speed: f32,
        desired_speed: f32,
        mobil: bool,
        seed: u64,
    ) -> Self {
        Self {
            model: super::CAR_MODELS[0],
            colour: [200, 200, 200],
            lane,
            s,
            t: 0.0,
            speed,
            driver: Driver::Idm {
                desired_speed,
                mobil,
            },
            seed,
            report_contacts: true,
            leaves_at_dead_end: false,
        }
    }
}

impl World<'_> {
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
        let id = VehicleId::new(self.vehicles.len());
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
            approach_since: None,
            report_contacts: spec.report_contacts,
            rng,
            mobil_timer,
            body,
            collider,
        });
        self.extend_route(id);
        self.file_new(id);
        id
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
            let speed = desired * rng.random_range(0.6..1.0);
            self.spawn(SpawnSpec::traffic_car(
                model, colour, lane, s, speed, desired, seed,
            ));
            placed += 1;
        }
        placed
    }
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
