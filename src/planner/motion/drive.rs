//! Driving a trajectory in the world: the ego follows it with CARLA's `BasicAgent` PID gains while
//! the world moves its lane membership along, and reports how it went.

use serde::Serialize;

use super::trajectory::MotionPlan;
use super::MERGE_LENGTH_M;
use crate::map::geometry::dist;
use crate::map::LaneIdx;
use crate::planner::vocab::Step;
use crate::world::{Contact, Tracker, VehicleId, World};

/// How driving a motion plan went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriveReport {
    /// Whether the ego reached the end of the trajectory.
    pub reached: bool,
    /// Simulated seconds.
    pub seconds: f64,
    /// Largest distance (m) of the ego's centre from the trajectory.
    pub max_cross_track_m: f32,
    /// Where the ego was then (m).
    pub max_cross_track_at: [f32; 2],
    /// Metres the ego drove.
    pub driven_m: f32,
    /// Contacts of the ego with other vehicles.
    pub contacts: Vec<Contact>,
    /// The lane the ego belongs to at the end.
    pub final_lane: LaneIdx,
}

/// Distance (m) from `p` to the polyline `pts` near index `hint` (searching ±`window` points).
fn cross_track(pts: &[[f32; 2]], p: [f32; 2], hint: usize, window: usize) -> f32 {
    let lo = hint.saturating_sub(window);
    let hi = (hint + window).min(pts.len().saturating_sub(1));
    let mut best = f32::INFINITY;
    for i in lo..hi.max(lo + 1).min(pts.len()) {
        let a = pts[i];
        let b = pts[(i + 1).min(pts.len() - 1)];
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let u = if len2 > 0.0 {
            (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min(dist(p, [a[0] + u * ab[0], a[1] + u * ab[1]]));
    }
    best
}

/// The ego driving a motion plan in the world, one tick at a time: the world's tracker steers, and
/// the ego's lane membership follows the behaviors. A merge waits until [`Drive::begin_merge`]
/// (the GLAD loop decides about it first; [`drive`] begins each at once): the ego then moves into
/// the target lane as the change begins, as the world's own lane changes do.
pub struct Drive {
    plan: MotionPlan,
    ego: VehicleId,
    speed: f32,
    /// Arc length (m) at each point.
    cum: Vec<f32>,
    /// Index of the next behavior not yet begun.
    next: usize,
}

impl Drive {
    /// Hands `ego`'s steering to a tracker along `plan` at `speed` (m/s).
    pub fn start(world: &mut World<'_>, ego: VehicleId, plan: MotionPlan, speed: f32) -> Self {
        let dt = world.config().tick_s / world.config().substeps.max(1) as f32;
        world.set_tracker(
            ego,
            Some(Tracker::new(plan.points.iter().copied(), speed, dt)),
        );
        let mut cum = vec![0.0f32; plan.points.len()];
        for i in 1..plan.points.len() {
            cum[i] = cum[i - 1] + dist(plan.points[i - 1], plan.points[i]);
        }
        let d = Self {
            plan,
            ego,
            speed,
            cum,
            next: 0,
        };
        let mut route = d.lanes_after(0);
        if world.vehicle(ego).lane != d.plan.start_lane {
            // Still on the junction lane before the plan's first lane.
            route.insert(0, d.plan.start_lane);
        }
        world.set_route(ego, route);
        d
    }

    /// The plan being driven.
    pub fn plan(&self) -> &MotionPlan {
        &self.plan
    }

    /// The behaviors of the plan not yet begun.
    pub fn behaviors_left(&self) -> usize {
        self.plan.behaviors.len() - self.next
    }

    /// The next behavior not yet begun, when it is a merge: `(behavior index, its step)`.
    pub fn next_merge(&self) -> Option<(usize, Step)> {
        let b = self.plan.behaviors.get(self.next)?;
        b.step.behavior.is_merge().then_some((self.next, b.step))
    }

    /// Lanes the ego follows from behavior `i` on, up to the next merge.
    fn lanes_after(&self, i: usize) -> Vec<LaneIdx> {
        self.plan.behaviors[i..]
            .iter()
            .take_while(|b| !b.step.behavior.is_merge())
            .flat_map(|b| b.lanes.iter().copied())
            .collect()
    }

    /// Metres of the plan the tracker has passed (its target runs a few metres ahead of the ego).
    pub fn progress_m(&self, world: &World<'_>) -> f32 {
        let t = world.vehicle(self.ego).tracker.as_ref().expect("tracker");
        self.cum[t.passed.min(self.cum.len() - 1)]
    }

    /// The next behavior not yet begun, when the ego has come within 3 m (of tracker progress) of
    /// its start.
    fn due(&self, world: &World<'_>) -> Option<usize> {
        let b = self.plan.behaviors.get(self.next)?;
        (b.start_m <= self.progress_m(world) + 3.0).then_some(self.next)
    }

    /// The merge the ego has reached and not yet begun: `(behavior index, its step)`.
    pub fn merge_due(&mut self, world: &World<'_>) -> Option<(usize, Step)> {
        // Begin every non-merge behavior that is due; stop at a merge.
        while let Some(i) = self.due(world) {
            let step = self.plan.behaviors[i].step;
            if step.behavior.is_merge() {
                return Some((i, step));
            }
            self.next += 1;
        }
        None
    }

    /// Begins the merge that is due: the ego joins the target lane and routes on from it.
    pub fn begin_merge(&mut self, world: &mut World<'_>) {
        let b = &self.plan.behaviors[self.next];
        debug_assert!(b.step.behavior.is_merge());
        world.start_lane_change(self.ego, b.step.to, MERGE_LENGTH_M / self.speed.max(1.0));
        world.set_route(self.ego, self.lanes_after(self.next + 1));
        self.next += 1;
    }

    /// Whether the ego passed the last point and stopped.
    pub fn finished(&self, world: &World<'_>) -> bool {
        let v = world.vehicle(self.ego);
        v.tracker.as_ref().is_some_and(|t| t.finished()) && v.state.speed < 0.2
    }

    /// Distance (m) of the ego's centre from the trajectory.
    pub fn cross_track_m(&self, world: &World<'_>) -> f32 {
        let t = world.vehicle(self.ego).tracker.as_ref().expect("tracker");
        cross_track(
            &self.plan.points,
            world.vehicle(self.ego).state.position(),
            t.passed.min(self.plan.points.len() - 1),
            12,
        )
    }

    /// Hands steering back to the world.
    pub fn stop(self, world: &mut World<'_>) {
        world.set_tracker(self.ego, None);
    }
}

/// Drives `ego` along `plan` at `speed` (m/s), taking every merge as it comes, until it passes the
/// last point and stops or `timeout_s` of simulated time pass; hands steering back at the end.
pub fn drive(
    world: &mut World<'_>,
    ego: VehicleId,
    plan: &MotionPlan,
    speed: f32,
    timeout_s: f64,
) -> DriveReport {
    let mut d = Drive::start(world, ego, plan.clone(), speed);
    let (mut contacts, mut max_ct, mut max_at) = (Vec::new(), 0.0f32, [0.0f32; 2]);
    let t0 = world.time();
    let mut last = world.vehicle(ego).state.position();
    let mut driven = 0.0;
    loop {
        while d.merge_due(world).is_some() {
            d.begin_merge(world);
        }
        if d.finished(world) || world.time() - t0 > timeout_s {
            break;
        }
        let tracking = world
            .vehicle(ego)
            .tracker
            .as_ref()
            .is_some_and(|t| !t.finished());
        let ct = if tracking {
            d.cross_track_m(world)
        } else {
            0.0
        };
        if ct > max_ct {
            max_ct = ct;
            max_at = world.vehicle(ego).state.position();
        }
        for c in world.step_tick() {
            if c.0 == ego || c.1 == ego {
                contacts.push(c);
            }
        }
        let p = world.vehicle(ego).state.position();
        driven += dist(last, p);
        last = p;
    }
    let reached = world
        .vehicle(ego)
        .tracker
        .as_ref()
        .is_some_and(|t| t.finished());
    d.stop(world);
    DriveReport {
        reached,
        seconds: world.time() - t0,
        max_cross_track_m: max_ct,
        max_cross_track_at: max_at,
        driven_m: driven,
        contacts,
        final_lane: world.vehicle(ego).lane,
    }
}
