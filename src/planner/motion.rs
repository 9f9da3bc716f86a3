//! The motion layer: turns a behavior plan into a trajectory and drives it in the world.
//!
//! Each turn or straight crosses its junction along the connecting lanes that an A* search over the
//! lane graph finds (cost: metres of lane, heuristic: straight-line distance, so the search is exact);
//! each merge is a lateral quintic blend from the centre of the lane it leaves to the centre of the
//! lane it enters over [`MERGE_LENGTH_M`]; park stops at the goal's POI. The metres of trajectory
//! each behavior drives are reported up to the behavior and service layers. The ego follows the
//! trajectory with CARLA's `BasicAgent` PID gains ([`crate::world::Tracker`]) while the world
//! moves its lane membership along (a merge moves it into the target lane as the change begins,
//! as the world's own lane changes do).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use serde::Serialize;

use super::vocab::{Behavior, Step};
use crate::map::geometry::dist;
use crate::map::{LaneGraph, LaneIdx, Map};
use crate::world::{Contact, Tracker, VehicleId, World};

/// Length (m) along the road over which a merge moves from one lane centre to the next.
pub const MERGE_LENGTH_M: f32 = 25.0;
/// The shortest stretch (m) a merge may take (a slow start from a POI near a lane's end).
pub const MIN_MERGE_M: f32 = 3.0;
/// Distance (m) driven on a lane after entering it before a merge starts.
pub const MERGE_LEAD_M: f32 = 12.0;
/// Spacing (m) of the trajectory's points.
pub const POINT_SPACING_M: f32 = 1.0;

/// A plan the motion layer cannot lay out.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MotionError {
    /// No connecting lanes join the two lanes of a turn or straight.
    #[error("motion layer: no lanes lead from lane {from} to lane {to} for {behavior}")]
    NoPath {
        /// Lane left.
        from: LaneIdx,
        /// Lane wanted.
        to: LaneIdx,
        /// The behavior.
        behavior: &'static str,
    },
    /// A merge into a lane that is not the neighbour it names.
    #[error("motion layer: lane {to} is not the {behavior} neighbour of lane {from}")]
    NotNeighbour {
        /// Lane left.
        from: LaneIdx,
        /// Lane wanted.
        to: LaneIdx,
        /// The behavior.
        behavior: &'static str,
    },
    /// A merge with too little lane left to change lanes on.
    #[error("motion layer: only {left_m:.1} m of lane {lane} left for a merge")]
    NoRoomToMerge {
        /// The lane.
        lane: LaneIdx,
        /// Metres left.
        left_m: f32,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f32,
    g: f32,
    lane: LaneIdx,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f, ties on lane index for a stable order.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.lane.cmp(&self.lane))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A* from the exit of lane `from` to lane `to` through junction lanes only: the lanes entered after
/// `from` (ending with `to`) and their length (m). `None` when no junction path joins them.
pub fn junction_path(graph: &LaneGraph, from: LaneIdx, to: LaneIdx) -> Option<(Vec<LaneIdx>, f32)> {
    let lanes = &graph.lanes;
    let goal_start = lanes[to].centre.point_at(0.0);
    let h = |l: LaneIdx| {
        let c = &lanes[l].centre;
        dist(c.point_at(c.length()), goal_start) + lanes[to].length
    };
    let mut best: HashMap<LaneIdx, (f32, LaneIdx)> = HashMap::new();
    let mut open = BinaryHeap::new();
    for &s in &lanes[from].successors {
        let g = lanes[s].length;
        if best.get(&s).is_none_or(|b| g < b.0) {
            best.insert(s, (g, from));
            open.push(Open {
                f: if s == to { g } else { g + h(s) },
                g,
                lane: s,
            });
        }
    }
    while let Some(Open { g, lane, .. }) = open.pop() {
        if best.get(&lane).is_some_and(|b| g > b.0) {
            continue;
        }
        if lane == to {
            let mut path = vec![to];
            let mut at = to;
            while let Some(&(_, prev)) = best.get(&at) {
                if prev == from {
                    break;
                }
                path.push(prev);
                at = prev;
            }
            path.reverse();
            return Some((path, g));
        }
        if lanes[lane].junction.is_none() {
            // Only junction lanes lie between the two lanes of one behavior.
            continue;
        }
        for &s in &lanes[lane].successors {
            let gs = g + lanes[s].length;
            if best.get(&s).is_none_or(|b| gs < b.0) {
                best.insert(s, (gs, lane));
                open.push(Open {
                    f: if s == to { gs } else { gs + h(s) },
                    g: gs,
                    lane: s,
                });
            }
        }
    }
    None
}

/// What one behavior drives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BehaviorMotion {
    /// The behavior.
    pub step: Step,
    /// The lanes it enters, in order (junction lanes, then its target lane; empty for park).
    pub lanes: Vec<LaneIdx>,
    /// Where it starts along the trajectory (m).
    pub start_m: f32,
    /// Metres of trajectory from its start to the next behavior's (its motion cost).
    pub length_m: f32,
}

/// A trajectory for a behavior plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionPlan {
    /// The lane it starts on.
    pub start_lane: LaneIdx,
    /// Points (m) every ~[`POINT_SPACING_M`], in driving order.
    pub points: Vec<[f32; 2]>,
    /// The behaviors along it.
    pub behaviors: Vec<BehaviorMotion>,
    /// Total length (m).
    pub length_m: f32,
}

/// Where a park behavior stops on `lane`: the first POI on it, else 5 m before its end.
fn park_s(map: &Map, lane: LaneIdx) -> f32 {
    let len = map.graph.lanes[lane].length;
    map.pois
        .iter()
        .find(|p| p.lane == lane)
        .map_or(len - 5.0, |p| p.s)
        .clamp(0.0, len)
}

/// Appends points of `lane`'s centre from `s0` to `s1` (m).
fn push_lane(map: &Map, lane: LaneIdx, s0: f32, s1: f32, pts: &mut Vec<[f32; 2]>) {
    let c = &map.graph.lanes[lane].centre;
    let n = ((s1 - s0) / POINT_SPACING_M).ceil().max(0.0) as usize;
    for i in 1..=n {
        let s = s0 + (s1 - s0) * i as f32 / n as f32;
        pts.push(c.point_at(s));
    }
}

fn arc_length(pts: &[[f32; 2]]) -> f32 {
    pts.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Lays out `steps` from arc length `start_s` on lane `start`.
pub fn plan_motion(
    map: &Map,
    start: LaneIdx,
    start_s: f32,
    steps: &[Step],
) -> Result<MotionPlan, MotionError> {
    let lanes = &map.graph.lanes;
    let mut pts = vec![lanes[start].centre.point_at(start_s)];
    let (mut lane, mut s) = (start, start_s);
    let mut behaviors: Vec<BehaviorMotion> = Vec::with_capacity(steps.len());
    for step in steps {
        match step.behavior {
            Behavior::MergeLeft | Behavior::MergeRight => {
                let neighbour = if step.behavior == Behavior::MergeLeft {
                    lanes[lane].left
                } else {
                    lanes[lane].right
                };
                if neighbour != Some(step.to) {
                    return Err(MotionError::NotNeighbour {
                        from: lane,
                        to: step.to,
                        behavior: step.behavior.name(),
                    });
                }
                // On a short stretch (leaving a POI near a lane's end) the lead and then the change
                // itself shorten, down to MIN_MERGE_M.
                let left = lanes[lane].length - s;
                let lead = (left - MERGE_LENGTH_M - 1.0).clamp(0.0, MERGE_LEAD_M);
                let lead_end = s + lead;
                push_lane(map, lane, s, lead_end, &mut pts);
                let start_m = arc_length(&pts);
                let d = MERGE_LENGTH_M.min(left - lead - 1.0);
                if d < MIN_MERGE_M {
                    return Err(MotionError::NoRoomToMerge { lane, left_m: left });
                }
                let (from_c, to_c) = (&lanes[lane].centre, &lanes[step.to].centre);
                let n = (d / POINT_SPACING_M).ceil() as usize;
                for i in 1..=n {
                    let u = i as f32 / n as f32;
                    let a = from_c.point_at(lead_end + u * d);
                    let b = to_c.point_at(to_c.project(a).s);
                    let w = crate::world::vehicle::quintic(u);
                    pts.push([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]);
                }
                s = to_c.project(*pts.last().expect("points")).s;
                lane = step.to;
                behaviors.push(BehaviorMotion {
                    step: *step,
                    lanes: vec![step.to],
                    start_m,
                    length_m: 0.0,
                });
            }
            Behavior::Park | Behavior::Stop => {
                let start_m = arc_length(&pts);
                let end = park_s(map, lane).max(s);
                push_lane(map, lane, s, end, &mut pts);
                s = end;
                behaviors.push(BehaviorMotion {
                    step: *step,
                    lanes: Vec::new(),
                    start_m,
                    length_m: 0.0,
                });
            }
            b => {
                push_lane(map, lane, s, lanes[lane].length, &mut pts);
                let start_m = arc_length(&pts);
                let path = if lanes[lane].successors.contains(&step.to) {
                    vec![step.to]
                } else {
                    junction_path(&map.graph, lane, step.to)
                        .ok_or(MotionError::NoPath {
                            from: lane,
                            to: step.to,
                            behavior: b.name(),
                        })?
                        .0
                };
                for (i, &l) in path.iter().enumerate() {
                    if i + 1 < path.len() {
                        push_lane(map, l, 0.0, lanes[l].length, &mut pts);
                    }
                }
                lane = step.to;
                s = 0.0;
                pts.push(lanes[lane].centre.point_at(0.0));
                behaviors.push(BehaviorMotion {
                    step: *step,
                    lanes: path,
                    start_m,
                    length_m: 0.0,
                });
            }
        }
    }
    if !matches!(
        steps.last().map(|s| s.behavior),
        Some(Behavior::Park | Behavior::Stop)
    ) {
        push_lane(map, lane, s, lanes[lane].length, &mut pts);
    }
    pts.dedup_by(|a, b| dist(*a, *b) < 1e-3);
    let length_m = arc_length(&pts);
    for i in 0..behaviors.len() {
        let end = behaviors.get(i + 1).map_or(length_m, |b| b.start_m);
        behaviors[i].length_m = end - behaviors[i].start_m;
    }
    Ok(MotionPlan {
        start_lane: start,
        points: pts,
        behaviors,
        length_m,
    })
}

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
pub struct Drive<'p> {
    plan: &'p MotionPlan,
    ego: VehicleId,
    speed: f32,
    /// Arc length (m) at each point.
    cum: Vec<f32>,
    /// Index of the next behavior not yet begun.
    next: usize,
}

impl<'p> Drive<'p> {
    /// Hands `ego`'s steering to a tracker along `plan` at `speed` (m/s).
    pub fn start(world: &mut World<'_>, ego: VehicleId, plan: &'p MotionPlan, speed: f32) -> Self {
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
        if world.vehicle(ego).lane != plan.start_lane {
            // Still on the junction lane before the plan's first lane.
            route.insert(0, plan.start_lane);
        }
        world.set_route(ego, route);
        d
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
    let mut d = Drive::start(world, ego, plan, speed);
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
