//! Scene sampling for a merge trial: the ego on its lane and 10–20 other vehicles placed on driving
//! lanes 5–60 m from it (centre to centre) whose travel heading is within 30° of the ego's, none
//! overlapping another or closer than a minimum gap along a lane.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::TrialParams;
use crate::map::geometry::{dist, wrap_angle};
use crate::map::LaneIdx;
use crate::world::random_colour;
use crate::world::{Driver, SpawnSpec, VehicleId, World, CAR_MODELS};

/// Spacing (m) of the candidate spawn points along each lane.
const CANDIDATE_STEP_M: f32 = 1.0;

/// Attempts per vehicle before giving up on placing it.
const ATTEMPTS: usize = 60;

/// Spawns the ego on `ego_lane` and the traffic around it; returns the ego's id (always 0).
pub fn spawn_scene(
    world: &mut World<'_>,
    p: &TrialParams,
    ego_lane: LaneIdx,
    rng: &mut ChaCha8Rng,
) -> VehicleId {
    let map = world.map();
    let lane = &map.graph.lanes[ego_lane];
    let ego_desired = rng.random_range(p.speed_min..p.speed_max);
    // Leave room to drive the pre-merge ticks and the whole lane change on this lane.
    let needed =
        p.speed_max * (p.pre_merge_ticks as f32 * world.config().tick_s + p.merge_duration_s) + 5.0;
    let s_max = (lane.length - needed).max(2.5);
    let ego_s = rng.random_range(2.0..s_max);
    let ego = world.spawn(SpawnSpec {
        model: CAR_MODELS[rng.random_range(0..CAR_MODELS.len())],
        colour: [30, 80, 220],
        lane: ego_lane,
        s: ego_s,
        t: 0.0,
        speed: ego_desired,
        driver: Driver::Idm {
            desired_speed: ego_desired,
            mobil: false,
        },
        seed: rng.random(),
        report_contacts: true,
        leaves_at_dead_end: false,
    });
    let ego_pos = lane.centre.point_at(ego_s);
    let ego_heading = lane.centre.heading_at(ego_s);
    let candidates = spawn_candidates(map, p, ego_pos, ego_heading);
    let count = rng.random_range(p.vehicles_min..=p.vehicles_max);
    for _ in 0..count {
        if candidates.is_empty() {
            break;
        }
        let model = CAR_MODELS[rng.random_range(0..CAR_MODELS.len())];
        let desired = rng.random_range(p.speed_min..p.speed_max);
        let speed = desired * rng.random_range(0.8..1.0);
        let colour = random_colour(rng);
        let seed = rng.random();
        for _ in 0..ATTEMPTS {
            let (cl, cs) = candidates[rng.random_range(0..candidates.len())];
            if fits(world, cl, cs, model.length, p.spawn_min_gap_m) {
                world.spawn(SpawnSpec::traffic_car(
                    model, colour, cl, cs, speed, desired, seed,
                ));
                break;
            }
        }
    }
    ego
}

/// Where the other cars may spawn: points every [`CANDIDATE_STEP_M`] along every driving lane, in
/// lane order then along the lane, between the spawn distances of the ego and heading within the
/// spawn angle of its heading.
fn spawn_candidates(
    map: &crate::map::Map,
    p: &TrialParams,
    ego_pos: [f32; 2],
    ego_heading: f32,
) -> Vec<(LaneIdx, f32)> {
    let max_angle = p.spawn_max_angle_deg.to_radians();
    let mut candidates = Vec::new();
    for l in &map.graph.lanes {
        let mut s = 0.5 * CANDIDATE_STEP_M;
        while s < l.length {
            let q = l.centre.point_at(s);
            let d = dist(q, ego_pos);
            if d >= p.spawn_min_m
                && d <= p.spawn_max_m
                && wrap_angle(l.centre.heading_at(s) - ego_heading).abs() <= max_angle
            {
                candidates.push((l.id, s));
            }
            s += CANDIDATE_STEP_M;
        }
    }
    candidates
}

/// Whether a body `length` metres long fits at `(lane, s)`: no other body overlaps that lane within
/// `min_gap` metres (body to body) along it, and no centre is nearer than 2.5 m.
fn fits(world: &World<'_>, lane: LaneIdx, s: f32, length: f32, min_gap: f32) -> bool {
    let l = &world.map().graph.lanes[lane];
    let p = l.centre.point_at(s);
    world.vehicles().iter().filter(|o| o.active).all(|o| {
        if dist(o.state.position(), p) < 2.5 {
            return false;
        }
        let st = l.centre.project(o.state.position());
        let same_lane = st.t.abs() < (l.width + o.model.width) / 2.0 && st.beyond < o.model.length;
        !(same_lane && (st.s - s).abs() < (length + o.model.length) / 2.0 + min_gap)
    })
}
