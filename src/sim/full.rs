//! The full simulation (paper Table I): the ego drives its service plan through traffic in the
//! world with the motion layer; before each merge a method that weighs safety perceives it — GLAD by
//! rendering the IM (the ticks at offsets −10, −2, −1, 0, four cameras) and running an exported
//! estimator on it, TMPUD from the target lane's vehicles — remembers μ for that merge and replans
//! the rest of the service; a merge it keeps is driven for real. A collision is a contact of the
//! ego with another vehicle within 10 s of the ego beginning a merge — the window of the dataset's
//! labels, so that the Safe term measures merge decisions. Contacts elsewhere (in the town's
//! signal-free junctions, where crossing traffic goes first-come-first-served) are counted apart,
//! as a property of the traffic model, and are not in the utility.
//!
//! Utility = −metres driven − 300 · violated preferences − 15000 · [collision], as in the abstract
//! simulation. Every method meets the same traffic: the world of trial `t` is seeded from the trial
//! seed alone.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::abstract_sim::{UtilityWeights, MAX_REPLANS_PER_TRIAL};
use crate::map::Map;
use crate::planner::motion::{plan_motion, Drive, MotionError};
use crate::planner::safety::SafetyEstimator;
use crate::planner::{Method, Planner, ResolvedRequest, SafetyTable, SolveError, Step};
use crate::trial::affordance::{self, Affordance, AFFORDANCE_LEN};
use crate::trial::{Frame, VehiclePose, FRAME_OFFSETS};
use crate::world::{Driver, SpawnSpec, World, WorldConfig, CAR_MODELS};

/// How a full trial is set up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FullConfig {
    /// Other vehicles spawned over the map (the paper: 120).
    pub vehicles: usize,
    /// The ego's cruise speed (m/s).
    pub ego_speed_mps: f32,
    /// Range of the traffic's desired speeds (m/s).
    pub traffic_speeds_mps: (f32, f32),
    /// Simulated seconds after which a trip is abandoned.
    pub max_seconds: f64,
    /// TMPUD's rule: a vehicle within this many metres (body to body) ahead or behind in the
    /// target lane makes the merge unsafe.
    pub tmpud_gap_m: f32,
}

impl Default for FullConfig {
    fn default() -> Self {
        Self {
            vehicles: 120,
            ego_speed_mps: 8.0,
            traffic_speeds_mps: (5.0, 8.3),
            max_seconds: 900.0,
            tmpud_gap_m: 5.0,
        }
    }
}

/// How a method perceives a merge in the full simulation.
pub enum FullPerception<'a> {
    /// Renders the IM and runs an estimator on it.
    Vision {
        /// The estimator (an exported bundle).
        estimator: &'a dyn SafetyEstimator,
        /// The renderer, at the estimator's image size.
        renderer: &'a crate::render::Renderer,
    },
    /// TMPUD's non-visual model: μ = 0 when a vehicle is within [`FullConfig::tmpud_gap_m`] in the
    /// target lane, else 1.
    TargetLaneGap,
    /// Never estimates (TPAD).
    None,
    /// Perfect perception: a copy of the world runs the merge 10 s ahead and μ is 0 when the
    /// paper's label calls it unsafe (a contact, or a body gap under 1 m), else 1 — an upper bound.
    Oracle,
}

/// Why a full trial could not run.
#[derive(Debug, thiserror::Error)]
pub enum FullSimError {
    /// The behavior layer failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// The motion layer could not lay out a plan.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// Rendering the IM failed.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
}

/// A merge met on the trip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MergeEvent {
    /// Where the ego was when it decided (m).
    pub at: [f32; 2],
    /// The merge.
    pub step: Step,
    /// μ, when estimated.
    pub mu: Option<f64>,
    /// Whether the ego took it.
    pub taken: bool,
}

/// A contact of the ego with another vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// Where the ego was (m).
    pub at: [f32; 2],
    /// Simulated time (s).
    pub time_s: f64,
    /// The other vehicle.
    pub other: usize,
    /// Whether it came within 10 s of the ego beginning a merge (the paper's window).
    pub after_merge: bool,
    /// Whether the ego was in a junction.
    pub in_junction: bool,
}

/// The outcome of one full trial of one method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullTrialResult {
    /// Metres driven.
    pub distance: f64,
    /// Preferences violated by the order driven.
    pub violations: u32,
    /// Whether the ego touched another vehicle within 10 s of beginning a merge.
    pub collision: bool,
    /// Contacts of the ego outside those windows (junction traffic).
    pub other_contacts: u32,
    /// Merges taken.
    pub merges: u32,
    /// Times a plan changed after an estimate.
    pub replans: u32,
    /// Simulated seconds.
    pub seconds: f64,
    /// Whether the trip was abandoned at [`FullConfig::max_seconds`]; it is then charged the
    /// metres its plan had left, as if it had driven them.
    pub timed_out: bool,
    /// The merges met, in order.
    pub merge_events: Vec<MergeEvent>,
    /// The ego's contacts, in order.
    pub collisions: Vec<CollisionEvent>,
    /// The ego's positions, one a second (m).
    pub track: Vec<[f32; 2]>,
    /// The first service plan's trajectory, every leg (m), for pictures.
    pub first_trajectory: Vec<[f32; 2]>,
}

impl FullTrialResult {
    /// The utility under `w`.
    pub fn utility(&self, w: &UtilityWeights) -> f64 {
        -w.distance * self.distance
            - w.violation * self.violations as f64
            - if self.collision { w.collision } else { 0.0 }
    }
}

fn poses(world: &World<'_>, ego: usize) -> Vec<VehiclePose> {
    let pose = |v: &crate::world::Vehicle| VehiclePose {
        id: v.id,
        model: v.model,
        colour: v.colour,
        x: v.state.x,
        y: v.state.y,
        yaw: v.state.yaw,
        speed: v.state.speed,
    };
    let mut out = vec![pose(world.vehicle(ego))];
    out.extend(
        world
            .vehicles()
            .iter()
            .filter(|v| v.active && v.id != ego)
            .map(pose),
    );
    out
}

/// μ of the merge `step` as `perception` sees it now; `history` holds the scenes of the last
/// ticks, the newest last.
pub fn perceive(
    perception: &FullPerception<'_>,
    world: &World<'_>,
    ego: usize,
    step: Step,
    history: &VecDeque<Vec<VehiclePose>>,
    cfg: &FullConfig,
) -> Result<Option<f64>, FullSimError> {
    match perception {
        FullPerception::None => Ok(None),
        FullPerception::Oracle => {
            use crate::trial::monitor::MergeMonitor;
            let mut ahead = world.fork();
            let dur = crate::planner::motion::MERGE_LENGTH_M / cfg.ego_speed_mps.max(1.0);
            ahead.start_lane_change(ego, step.to, dur);
            let mut monitor = MergeMonitor::new(ego);
            let dt = ahead.config().tick_s / ahead.config().substeps.max(1) as f32;
            let params = crate::trial::TrialParams::default();
            let steps = (params.window_s / dt).round() as u32;
            for k in 0..steps {
                let contacts = ahead.substep(dt);
                monitor.observe(&ahead, &contacts, (k + 1) as f32 * dt);
            }
            Ok(Some(if monitor.labels(&params).paper {
                0.0
            } else {
                1.0
            }))
        }
        FullPerception::TargetLaneGap => {
            let a = affordance::measure(world, ego, step.to).0;
            Ok(Some(if a[6] < cfg.tmpud_gap_m || a[8] < cfg.tmpud_gap_m {
                0.0
            } else {
                1.0
            }))
        }
        FullPerception::Vision {
            estimator,
            renderer,
        } => {
            let newest = history.len() as i32 - 1;
            let frames: Vec<Frame> = FRAME_OFFSETS
                .iter()
                .map(|&o| Frame {
                    offset: o,
                    // Early in a trip the history is shorter than 10 ticks: use the oldest scene.
                    vehicles: history[(newest + o).max(0) as usize].clone(),
                    affordance: Affordance([0.0; AFFORDANCE_LEN]),
                })
                .collect();
            let im = renderer.render(&[&frames])?;
            Ok(Some(
                estimator.estimate(&im[0].rgb, renderer.config().image_size),
            ))
        }
    }
}

/// Runs one full trial of `method`; the world is seeded from `seed` alone.
#[allow(clippy::too_many_arguments)]
pub fn run_full_trial(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    method: Method,
    perception: &FullPerception<'_>,
    cfg: &FullConfig,
    seed: u64,
) -> Result<FullTrialResult, FullSimError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut world = World::new(map, WorldConfig::default());
    let start_s = map
        .pois
        .iter()
        .find(|p| p.lane == req.start)
        .map_or(5.0, |p| p.s);
    let ego = world.spawn(SpawnSpec {
        model: CAR_MODELS[2],
        colour: [200, 30, 30],
        lane: req.start,
        s: start_s,
        t: 0.0,
        speed: 0.0,
        driver: Driver::Scripted,
        seed,
        report_contacts: true,
        leaves_at_dead_end: false,
    });
    world.spawn_random_traffic(cfg.vehicles, cfg.traffic_speeds_mps, 10.0, &mut rng);
    let mut plan = planner.plan(req, method, &SafetyTable::new())?;
    let mut r_first = Vec::new();
    for (k, leg) in plan.legs.iter().enumerate() {
        let lane = plan.service.waypoints[k];
        let s = map
            .pois
            .iter()
            .find(|p| p.lane == lane)
            .map_or(0.0, |p| p.s);
        r_first.extend(plan_motion(map, lane, s, leg)?.points);
    }
    let mut memory = SafetyTable::new();
    let mut done: Vec<usize> = Vec::new();
    let mut history: VecDeque<Vec<VehiclePose>> = VecDeque::with_capacity(12);
    history.push_back(poses(&world, ego));
    let mut r = FullTrialResult {
        distance: 0.0,
        violations: 0,
        collision: false,
        other_contacts: 0,
        merges: 0,
        replans: 0,
        seconds: 0.0,
        timed_out: false,
        merge_events: Vec::new(),
        collisions: Vec::new(),
        track: vec![world.vehicle(ego).state.position()],
        first_trajectory: r_first,
    };
    let mut last = world.vehicle(ego).state.position();
    let mut last_merge_s: Option<f64> = None;
    // The behaviors of the current leg still to drive, from the ego's lane.
    let (mut leg, mut steps): (usize, Vec<Step>) = (0, plan.legs[0].clone());
    let mut from_lane = req.start;
    'trip: loop {
        let s = map.graph.lanes[from_lane]
            .centre
            .project(world.vehicle(ego).state.position())
            .s;
        let motion = plan_motion(map, from_lane, s, &steps)?;

        let mut drive = Drive::start(&mut world, ego, &motion, cfg.ego_speed_mps);
        // After a kept merge whose replanned rest differs: re-lay the rest once the merge is done.
        let mut relayout_after: Option<(usize, Vec<Step>)> = None;
        loop {
            if let Some((i, step)) = drive.merge_due(&world) {
                let mut taken = true;
                let mut mu = None;
                if method.uses_safety() && r.replans < MAX_REPLANS_PER_TRIAL {
                    mu = perceive(perception, &world, ego, step, &history, cfg)?;
                }
                if let Some(m) = mu {
                    memory.insert((step.from, step.to), m);
                    let new = planner.replan_service(req, method, step.from, &done, &memory)?;
                    taken = new.legs[0].first() == Some(&step);
                    let rest_same = taken
                        && new.legs[0][1..] == steps[i + 1..]
                        && new.legs[1..] == plan.legs[leg + 1..];
                    if !taken {
                        r.replans += 1;
                        r.merge_events.push(MergeEvent {
                            at: world.vehicle(ego).state.position(),
                            step,
                            mu,
                            taken,
                        });
                        drive.stop(&mut world);
                        plan = new;
                        (leg, steps, from_lane) = (0, plan.legs[0].clone(), step.from);
                        continue 'trip;
                    }
                    if !rest_same {
                        plan = new;
                        leg = 0;
                        relayout_after = Some((i + 1, plan.legs[0][1..].to_vec()));
                    }
                }
                r.merge_events.push(MergeEvent {
                    at: world.vehicle(ego).state.position(),
                    step,
                    mu,
                    taken,
                });
                r.merges += 1;
                last_merge_s = Some(world.time());
                drive.begin_merge(&mut world);
            }
            if let Some((next, rest)) = &relayout_after {
                // The merge is behind once the next behavior is due or the lane change ended.
                let lc_done = world.vehicle(ego).lane_change.is_none();
                let due = motion
                    .behaviors
                    .get(*next)
                    .is_none_or(|b| b.start_m <= drive.progress_m(&world) + 3.0);
                if lc_done || due {
                    let merged_into = motion.behaviors[*next - 1].step.to;
                    steps = rest.clone();
                    from_lane = merged_into;
                    drive.stop(&mut world);
                    continue 'trip;
                }
            }
            if drive.finished(&world) {
                drive.stop(&mut world);
                if let Some(&task) = plan.service.order.get(done.len()) {
                    done.push(task);
                }
                leg += 1;
                if leg >= plan.legs.len() {
                    break 'trip;
                }
                steps = plan.legs[leg].clone();
                from_lane = plan.service.waypoints[leg];
                continue 'trip;
            }
            if world.time() > cfg.max_seconds {
                let lanes = &map.graph.lanes;
                let left: f64 = steps
                    .iter()
                    .filter(|s| {
                        !s.behavior.is_merge() && s.behavior != crate::planner::Behavior::Park
                    })
                    .map(|s| lanes[s.to].length as f64)
                    .sum::<f64>()
                    + plan.legs[leg + 1..]
                        .iter()
                        .map(|l| planner.solver().cost(l, &SafetyTable::new()).distance)
                        .sum::<f64>();
                r.distance += left;
                r.timed_out = true;
                drive.stop(&mut world);
                break 'trip;
            }
            for c in world.step_tick() {
                if c.0 == ego || c.1 == ego {
                    let v = world.vehicle(ego);
                    let e = CollisionEvent {
                        at: v.state.position(),
                        time_s: world.time(),
                        other: if c.0 == ego { c.1 } else { c.0 },
                        after_merge: last_merge_s.is_some_and(|t| world.time() - t <= 10.0),
                        in_junction: map.graph.lanes[v.lane].junction.is_some(),
                    };
                    if e.after_merge {
                        r.collision = true;
                    } else {
                        r.other_contacts += 1;
                    }
                    r.collisions.push(e);
                }
            }
            let p = world.vehicle(ego).state.position();
            r.distance += crate::map::geometry::dist(last, p) as f64;
            last = p;
            if history.len() == 11 {
                history.pop_front();
            }
            history.push_back(poses(&world, ego));
            let ticks = (world.time() / world.config().tick_s as f64).round() as u64;
            if ticks % 10 == 0 {
                r.track.push(p);
            }
        }
    }
    r.seconds = world.time();
    r.violations = req.violations(&done).0;
    Ok(r)
}

/// Mean results of one method.
#[derive(Debug, Clone, Serialize)]
pub struct FullMethodResult {
    /// Method name.
    pub method: String,
    /// Mean utility.
    pub utility_mean: f64,
    /// Its standard deviation.
    pub utility_std: f64,
    /// Mean cost term (−metres).
    pub cost: f64,
    /// Mean preference term.
    pub pref: f64,
    /// Mean safety term.
    pub safe: f64,
    /// Share of trials with a collision.
    pub collision_rate: f64,
    /// Mean merges taken.
    pub merges_mean: f64,
    /// Mean replans.
    pub replans_mean: f64,
    /// Share of trips abandoned at the time limit.
    pub timed_out_rate: f64,
    /// Mean contacts a trip outside merge windows (junction traffic; not in the utility).
    pub other_contacts_mean: f64,
    /// Mean simulated seconds a trip.
    pub seconds_mean: f64,
}

/// Summarises the trials of one method.
pub fn summarise_full(
    method: Method,
    results: &[FullTrialResult],
    w: &UtilityWeights,
) -> FullMethodResult {
    let n = results.len().max(1) as f64;
    let u: Vec<f64> = results.iter().map(|r| r.utility(w)).collect();
    let mean = u.iter().sum::<f64>() / n;
    let std = (u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let avg = |f: &dyn Fn(&FullTrialResult) -> f64| results.iter().map(f).sum::<f64>() / n;
    FullMethodResult {
        method: method.label().to_owned(),
        utility_mean: mean,
        utility_std: std,
        cost: avg(&|r| -w.distance * r.distance),
        pref: avg(&|r| -w.violation * r.violations as f64),
        safe: avg(&|r| if r.collision { -w.collision } else { 0.0 }),
        collision_rate: avg(&|r| r.collision as u8 as f64),
        merges_mean: avg(&|r| r.merges as f64),
        replans_mean: avg(&|r| r.replans as f64),
        timed_out_rate: avg(&|r| r.timed_out as u8 as f64),
        other_contacts_mean: avg(&|r| r.other_contacts as f64),
        seconds_mean: avg(&|r| r.seconds),
    }
}

/// The paper's Table I utilities (GLAD, TMPUD, TPAD, MINI); `None` for GLAD-SVM (not in the table).
pub fn authors_table_i(method: Method) -> Option<(f64, f64, f64, f64)> {
    match method {
        Method::Glad => Some((-2415.7, -2265.7, 0.0, -150.0)),
        Method::Tmpud => Some((-2569.2, -1936.2, -333.0, -300.0)),
        Method::Tpad => Some((-2834.0, -1334.0, 0.0, -1500.0)),
        Method::Mini => Some((-2993.0, -2543.0, -300.0, -150.0)),
        Method::GladSvm => None,
    }
}

/// Runs `trials` full trials of each `(method, perception)` on `threads` threads. Trial `t` of every
/// method uses seed `instance_seed(seed, t)`, so all methods meet the same traffic; results are
/// placed by trial index, whatever the thread count. `progress` is called after each trial.
#[allow(clippy::too_many_arguments)]
pub fn run_full(
    map: &Map,
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    methods: &[(Method, FullPerception<'_>)],
    trials: usize,
    seed: u64,
    cfg: &FullConfig,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<FullTrialResult>>, FullSimError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let jobs = methods.len() * trials;
    let slots: Mutex<Vec<Option<FullTrialResult>>> = Mutex::new(vec![None; jobs]);
    let failure: Mutex<Option<FullSimError>> = Mutex::new(None);
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                if j >= jobs || failure.lock().expect("lock").is_some() {
                    return;
                }
                let (m, t) = (j / trials, j % trials);
                let (method, perception) = &methods[m];
                let trial_seed = crate::trial::instance_seed(seed, t as u64);
                match run_full_trial(map, planner, req, *method, perception, cfg, trial_seed) {
                    Ok(r) => slots.lock().expect("lock")[j] = Some(r),
                    Err(e) => {
                        *failure.lock().expect("lock") = Some(e);
                        return;
                    }
                }
                progress();
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    let flat: Vec<FullTrialResult> = slots
        .into_inner()
        .expect("lock")
        .into_iter()
        .map(|r| r.expect("every trial ran"))
        .collect();
    Ok(flat.chunks(trials.max(1)).map(|c| c.to_vec()).collect())
}
