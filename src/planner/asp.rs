//! The behavior layer's solver: the ASP rules (`actions.lp` with the plan as time steps,
//! `behaviors.lp`), the map's lane facts and a problem, solved by clingo. The objective is added per
//! method (`#minimize` over cost facts), so the optimum comes out of clingo's branch-and-bound;
//! [`Solver::enumerate`] lists every plan instead, for the authors' enumerate-and-score approach and
//! for checking optimality. A leg is first solved on its relaxation without time steps
//! (`paths.lp`, grounded once per solver: [`super::paths`]), whose optimum is the model's whenever
//! it fits the horizon.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::atomic::{AtomicU64, Ordering};

use clingo::{control, ClingoError, Part, ShowType, SolveMode, Symbol};

use super::paths::{self, PathControl, PathLeg};
use super::search::BehaviorGraph;
use super::vocab::{
    deepen, risk_percent, Behavior, FirstStep, Objective, PlanCost, SolveError, Step, TURN_COST,
};
use crate::map::facts::{lane_atom, lane_of_atom};
use crate::map::{facts, LaneGraph, LaneIdx};

/// The behaviors and their preconditions, kept in the project as ASP source.
pub const ACTION_RULES: &str = include_str!("actions.lp");
/// The plan as time steps, one behavior a step up to the horizon (the model; joined with
/// [`ACTION_RULES`]).
pub const BEHAVIOR_RULES: &str = include_str!("behaviors.lp");
/// The plan as a simple path without time steps or horizon (the model's relaxation; joined with
/// [`ACTION_RULES`] and grounded once per solver).
pub use super::paths::PATH_RULES;

/// Numbers solvers, whose grounded path programs are kept per thread under that number.
static NEXT_SOLVER: AtomicU64 = AtomicU64::new(0);

/// The solver, holding the map's facts.
///
/// A leg's program holds only the facts of its *corridor* at the horizon tried: the lanes whose
/// fewest behaviors from the start plus fewest behaviors to the goal fit the horizon. Every lane
/// of a plan within the horizon is such a lane, so the plans — and the optimum — are the same as
/// with the whole town's facts; grounding shrinks from the town to the corridor. Each corridor
/// lane also gets a *window*, the steps at which a plan can be in it (see [`Windows`]), so the
/// time-stepped rules are grounded only there.
pub struct Solver {
    map_facts: String,
    /// The facts line by line with the lanes each names.
    fact_lines: Vec<(Vec<LaneIdx>, String)>,
    /// Whether legs are grounded on their corridor (the default) or on the whole town.
    corridor: bool,
    /// Whether a leg is first solved on the path relaxation (the default).
    relaxation: bool,
    lengths: Vec<f64>,
    /// Largest horizon tried (behaviors).
    pub max_horizon: u32,
    behaviors: BehaviorGraph,
    /// This solver's number (its path programs' key, see [`paths::with_control`]).
    id: u64,
}

/// One leg of the time-step program at one horizon: what [`Solver`]'s program of it is made of
/// (the path relaxation's is [`PathLeg`]).
#[derive(Clone, Copy)]
struct StepLeg<'a> {
    /// Start lane.
    from: LaneIdx,
    /// Goal lane.
    to: LaneIdx,
    /// μ per merge (from lane, to lane).
    safety: &'a BTreeMap<(LaneIdx, LaneIdx), f64>,
    /// The first behavior must enter, or must not enter, this lane.
    first: Option<FirstStep>,
    /// Where the program lets the ego be, step by step.
    windows: &'a Windows,
    /// The most behaviors a plan may have.
    horizon: u32,
}

/// Where a leg's program lets the ego be, step by step.
enum Windows {
    /// Every lane at every step 0..=horizon (no pruning: the reference the corridor is tested
    /// against).
    WholeTown,
    /// Per lane, the steps `(lo, hi)` at which a plan of at most `horizon` behaviors can be in it:
    /// `lo` = the fewest behaviors from the start to the lane, `hi` = the horizon minus the fewest
    /// from the lane to the goal; `None` where `lo > hi` (the lane is off the corridor).
    Corridor(Vec<Option<(u32, u32)>>),
}

impl Windows {
    /// The windows from the fewest behaviors from the start (`steps_from`) and to the goal
    /// (`steps_to`) of each lane (`u32::MAX` where there is no way).
    fn corridor(steps_from: &[u32], steps_to: &[u32], horizon: u32) -> Self {
        Windows::Corridor(
            steps_from
                .iter()
                .zip(steps_to)
                .map(|(&x, &y)| {
                    (x != u32::MAX && y != u32::MAX && x + y <= horizon).then(|| (x, horizon - y))
                })
                .collect(),
        )
    }
}

/// The behaviors of a plan (its final park not counted).
fn behaviors_of(plan: &[Step]) -> usize {
    plan.iter().filter(|s| s.behavior != Behavior::Park).count()
}

/// clingo's failures as the solvers' shared [`SolveError`].
impl From<ClingoError> for SolveError {
    fn from(e: ClingoError) -> Self {
        SolveError::Clingo(e.to_string())
    }
}

/// The lane of an `l<index>` constant in a model, or the error of an answer that is not a plan.
fn answer_lane(sym: &Symbol) -> Result<LaneIdx, SolveError> {
    lane_of_atom(sym.name()?).ok_or_else(|| SolveError::Answer(format!("{sym} is not a lane")))
}

/// The behavior a model's symbol names, or the error of an answer that is not a plan.
fn answer_behavior(sym: &Symbol) -> Result<Behavior, SolveError> {
    let name = sym.name()?;
    Behavior::parse(name).ok_or_else(|| SolveError::Answer(format!("{name} is not a behavior")))
}

impl Solver {
    /// A solver for the lane graph's facts.
    pub fn new(graph: &LaneGraph) -> Self {
        let fact_lines = facts::asp_fact_lines(graph);
        Self {
            map_facts: fact_lines.iter().map(|(_, l)| l.as_str()).collect(),
            fact_lines,
            corridor: true,
            relaxation: true,
            lengths: graph.lanes.iter().map(|l| l.length as f64).collect(),
            max_horizon: 40,
            behaviors: BehaviorGraph::new(graph),
            id: NEXT_SOLVER.fetch_add(1, Ordering::Relaxed),
        }
    }

    /// A plan's value as clingo minimises it: `(priority 1, priority 0)` (metres rounded as the
    /// `length/2` facts).
    pub fn asp_value(
        &self,
        plan: &[Step],
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
    ) -> (u64, u64) {
        self.behaviors.value(plan, safety, objective)
    }

    /// The same optimum as [`Solver::solve_constrained`], by the exact search of
    /// [`super::search`] instead of clingo (for the simulations' thousands of replans).
    pub fn search_constrained(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
        first: Option<FirstStep>,
    ) -> Result<Vec<Step>, SolveError> {
        self.behaviors
            .search(from, to, safety, objective, first, self.max_horizon)
    }

    /// Sets whether a leg's program holds only its corridor's facts (on by default; the plans
    /// are the same either way) or the whole town's.
    pub fn set_corridor(&mut self, on: bool) {
        self.corridor = on;
    }

    /// Sets whether a leg is first solved on the path relaxation (`paths.lp`, grounded once and
    /// kept; on by default; the optimum is the same either way) or only on the time steps
    /// (`behaviors.lp`, a program grounded per leg).
    pub fn set_relaxation(&mut self, on: bool) {
        self.relaxation = on;
    }

    /// The map's facts for a leg: the corridor's (the lanes with a window), or all of them.
    fn facts_for(&self, windows: &Windows) -> std::borrow::Cow<'_, str> {
        match windows {
            Windows::WholeTown => std::borrow::Cow::Borrowed(&self.map_facts),
            Windows::Corridor(w) => std::borrow::Cow::Owned(
                self.fact_lines
                    .iter()
                    .filter(|(lanes, _)| lanes.iter().all(|&l| w[l.index()].is_some()))
                    .map(|(_, line)| line.as_str())
                    .collect(),
            ),
        }
    }

    /// The fewest behaviors from `from` to each lane and from each lane to `to` (once per leg),
    /// or `None` when legs are grounded on the whole town.
    fn leg_steps(&self, from: LaneIdx, to: LaneIdx) -> Option<(Vec<u32>, Vec<u32>)> {
        self.corridor
            .then(|| (self.behaviors.steps_from(from), self.behaviors.steps_to(to)))
    }

    /// The windows of a leg at `horizon` from its [`Solver::leg_steps`]: per lane, the steps at
    /// which a plan of at most `horizon` behaviors can be in it (see [`Windows`]).
    fn windows(steps: &Option<(Vec<u32>, Vec<u32>)>, horizon: u32) -> Windows {
        match steps {
            None => Windows::WholeTown,
            Some((from, to)) => Windows::corridor(from, to, horizon),
        }
    }

    /// The time-step program (`behaviors.lp`) of `leg`, minimising `objective` (none: every plan,
    /// unscored).
    fn program(&self, leg: &StepLeg<'_>, objective: Option<Objective>) -> String {
        let StepLeg {
            from,
            to,
            safety,
            first,
            windows,
            horizon,
        } = *leg;
        let facts = self.facts_for(windows);
        let mut p = String::with_capacity(2 * facts.len() + BEHAVIOR_RULES.len() + 4096);
        p.push_str(ACTION_RULES);
        p.push_str(BEHAVIOR_RULES);
        p.push_str(&facts);
        match windows {
            Windows::WholeTown => {
                for l in 0..self.lengths.len() {
                    let _ = writeln!(p, "window({}, 0, {horizon}).", lane_atom(LaneIdx::new(l)));
                }
            }
            Windows::Corridor(w) => {
                for (l, window) in w.iter().enumerate() {
                    if let Some((lo, hi)) = window {
                        let _ = writeln!(p, "window({}, {lo}, {hi}).", lane_atom(LaneIdx::new(l)));
                    }
                }
            }
        }
        let _ = writeln!(p, "start({}). goal({}).", lane_atom(from), lane_atom(to));
        match first {
            Some(FirstStep::Enter(l)) => {
                let _ = writeln!(p, "first({}).", lane_atom(l));
            }
            Some(FirstStep::Avoid(l)) => {
                let _ = writeln!(p, "notfirst({}).", lane_atom(l));
            }
            None => {}
        }
        for (&(a, b), &mu) in safety {
            let pct = (mu.clamp(0.0, 1.0) * 100.0).round() as i64;
            let _ = writeln!(p, "safety({}, {}, {pct}).", lane_atom(a), lane_atom(b));
        }
        // The cost atoms are keyed by the step; a behavior is `do(_, _, I)`.
        let (k, behavior) = ("I", "do(_, _, I)");
        match objective {
            Some(Objective::Distance { risk_per_percent }) => {
                let _ = writeln!(p, "#minimize {{ M@1, {k}, d : drive({k}, M) ; {TURN_COST}@1, {k}, t : turned({k}) ; {risk_per_percent} * R@1, {k}, r : risk({k}, R) }}.");
                // Among equally cheap plans, the one with the fewest behaviors (no needless merges).
                let _ = writeln!(p, "#minimize {{ 1@0, {k}, b : {behavior} }}.");
            }
            Some(Objective::Behaviors {
                per_behavior,
                risk_per_percent,
            }) => {
                let _ = writeln!(p, "#minimize {{ {per_behavior}@1, {k}, b : {behavior} ; {risk_per_percent} * R@1, {k}, r : risk({k}, R) }}.");
                let _ = writeln!(p, "#minimize {{ M@0, {k}, d : drive({k}, M) }}.");
            }
            None => {}
        }
        p
    }

    /// The plan of a model: `do(A, L2, I)` and `park(I)` (time steps), or `move(A, L1, L2)` (a
    /// path from `from`, parked at its end).
    fn steps_of(symbols: &[Symbol], from: LaneIdx) -> Result<Vec<Step>, SolveError> {
        let mut dos: Vec<(i32, Behavior, LaneIdx)> = Vec::new();
        let mut moves: BTreeMap<LaneIdx, (Behavior, LaneIdx)> = BTreeMap::new();
        let mut park = None;
        for s in symbols {
            match s.name()? {
                "do" => {
                    let a = s.arguments()?;
                    dos.push((a[2].number()?, answer_behavior(&a[0])?, answer_lane(&a[1])?));
                }
                "move" => {
                    let a = s.arguments()?;
                    let behavior = answer_behavior(&a[0])?;
                    moves.insert(answer_lane(&a[1])?, (behavior, answer_lane(&a[2])?));
                }
                "park" => park = Some(s.arguments()?[0].number()?),
                _ => {}
            }
        }
        if !moves.is_empty() {
            // A simple path: follow it from the start (each lane has one move out).
            let mut at = from;
            let mut i = 0;
            while let Some(&(behavior, to)) = moves.get(&at) {
                dos.push((i, behavior, to));
                at = to;
                i += 1;
                if i as usize > moves.len() {
                    break;
                }
            }
            park = Some(i);
        }
        dos.sort_by_key(|d| d.0);
        let mut steps = Vec::with_capacity(dos.len() + 1);
        let mut at = from;
        for (_, behavior, to) in dos {
            steps.push(Step {
                behavior,
                from: at,
                to,
            });
            at = to;
        }
        if park.is_some() {
            steps.push(Step {
                behavior: Behavior::Park,
                from: at,
                to: at,
            });
        }
        Ok(steps)
    }

    /// The cost terms of a plan.
    pub fn cost(&self, steps: &[Step], safety: &BTreeMap<(LaneIdx, LaneIdx), f64>) -> PlanCost {
        let mut c = PlanCost::default();
        for s in steps {
            match s.behavior {
                Behavior::Park | Behavior::Stop => {}
                b if b.is_merge() => {
                    c.behaviors += 1;
                    if let Some(&mu) = safety.get(&(s.from, s.to)) {
                        c.risk += risk_percent(mu) as f64;
                    }
                }
                b => {
                    c.behaviors += 1;
                    c.distance += self.lengths[s.to.index()];
                    if matches!(b, Behavior::TurnLeft | Behavior::TurnRight) {
                        c.turns += 1;
                    }
                }
            }
        }
        c
    }

    /// The optimal plan from `from` to `to` under `objective`, with the merge safety estimates
    /// `safety` (μ in 0–1 per (from lane, to lane)). Widens the horizon until a plan exists.
    pub fn solve(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
    ) -> Result<Vec<Step>, SolveError> {
        self.solve_constrained(from, to, safety, objective, None)
    }

    /// As [`Solver::solve`], with the first behavior forced to enter lane `l` (`(l, true)`) or
    /// forbidden to (`(l, false)`).
    pub fn solve_constrained(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
        first: Option<FirstStep>,
    ) -> Result<Vec<Step>, SolveError> {
        let steps = self.leg_steps(from, to);
        deepen(from, to, self.max_horizon, |horizon| {
            let windows = Self::windows(&steps, horizon);
            if let Windows::Corridor(w) = &windows {
                if w[from.index()].is_none() {
                    return Ok(None); // the goal is farther than the horizon: no plan fits
                }
            }
            if self.relaxation {
                // The relaxation's optimum is the model's when it fits the horizon; when the
                // relaxation has no plan, neither has the model.
                let whole;
                let lanes = match &windows {
                    Windows::Corridor(w) => w.as_slice(),
                    Windows::WholeTown => {
                        whole = vec![Some((0, horizon)); self.lengths.len()];
                        whole.as_slice()
                    }
                };
                let leg = PathLeg {
                    from,
                    to,
                    windows: lanes,
                    first,
                    safety,
                };
                match self.relaxed_optimum(&leg, objective)? {
                    None => return Ok(None),
                    Some(plan) if behaviors_of(&plan) <= horizon as usize => return Ok(Some(plan)),
                    Some(_) => {}
                }
            }
            let leg = StepLeg {
                from,
                to,
                safety,
                first,
                windows: &windows,
                horizon,
            };
            let program = self.program(&leg, Some(objective));
            Self::optimum(&program, horizon, from)
        })
    }

    /// The optimum of the path relaxation for `leg`, on this thread's grounded path program for
    /// `objective`.
    fn relaxed_optimum(
        &self,
        leg: &PathLeg<'_>,
        objective: Objective,
    ) -> Result<Option<Vec<Step>>, SolveError> {
        let ground = || {
            let mut rules = String::with_capacity(ACTION_RULES.len() + PATH_RULES.len());
            rules.push_str(ACTION_RULES);
            rules.push_str(PATH_RULES);
            PathControl::ground(&rules, &self.map_facts, self.lengths.len(), objective)
        };
        let symbols = paths::with_control(self.id, objective, ground, |pc| pc.solve(leg))?;
        Ok(match symbols {
            Some(symbols) => Some(Self::steps_of(&symbols, leg.from)?),
            None => None,
        })
    }

    /// The last (optimal) model of `program` at horizon `n`, as a plan from `from`; `None` when
    /// it has no model.
    fn optimum(program: &str, n: u32, from: LaneIdx) -> Result<Option<Vec<Step>>, SolveError> {
        // Branch and bound: core-guided optimisation (as the path programs use) is far slower on
        // the time-step program, whose cores are many and small (BENCHMARKS.md, planner speed).
        let mut ctl = control(vec![format!("-c n={n}"), "--opt-mode=opt".into()])?;
        ctl.add("base", &[], program)?;
        ctl.ground(&[Part::new("base", vec![])?])?;
        let mut handle = ctl.solve(SolveMode::YIELD, &[])?;
        let mut best: Option<Vec<Symbol>> = None;
        loop {
            handle.resume()?;
            match handle.model()? {
                Some(model) => best = Some(model.symbols(ShowType::SHOWN)?),
                None => break,
            }
        }
        handle.close()?;
        Ok(match best {
            Some(symbols) => Some(Self::steps_of(&symbols, from)?),
            None => None,
        })
    }

    /// Every plan from `from` to `to` within `horizon` behaviors (simple paths), unscored.
    pub fn enumerate(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        horizon: u32,
    ) -> Result<Vec<Vec<Step>>, SolveError> {
        let windows = Self::windows(&self.leg_steps(from, to), horizon);
        let leg = StepLeg {
            from,
            to,
            safety: &BTreeMap::new(),
            first: None,
            windows: &windows,
            horizon,
        };
        let program = self.program(&leg, None);
        let mut ctl = control(vec![format!("-c n={horizon}"), "0".into()])?;
        ctl.add("base", &[], &program)?;
        ctl.ground(&[Part::new("base", vec![])?])?;
        let mut handle = ctl.solve(SolveMode::YIELD, &[])?;
        let mut plans = Vec::new();
        loop {
            handle.resume()?;
            match handle.model()? {
                Some(model) => plans.push(Self::steps_of(&model.symbols(ShowType::SHOWN)?, from)?),
                None => break,
            }
        }
        handle.close()?;
        Ok(plans)
    }
}
