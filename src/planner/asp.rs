//! The behavior layer's solver: the ASP rules of `behaviors.lp`, the map's lane facts and a problem,
//! solved by clingo. The objective is added per method (`#minimize` over cost facts), so the optimum
//! comes out of clingo's branch-and-bound; [`Solver::enumerate`] lists every plan instead, for the
//! authors' enumerate-and-score approach and for checking optimality.

use std::collections::BTreeMap;
use std::fmt::Write;

use clingo::{control, ClingoError, Part, ShowType, SolveMode, Symbol};

use super::search::BehaviorGraph;
use super::vocab::{deepen, risk_percent, Behavior, Objective, PlanCost, SolveError, Step};
use crate::map::{facts, LaneGraph, LaneIdx};

/// The rules, kept in the project as ASP source.
pub const BEHAVIOR_RULES: &str = include_str!("behaviors.lp");

/// The solver, holding the map's facts.
///
/// A leg's program holds only the facts of its *corridor* at the horizon tried: the lanes whose
/// fewest behaviors from the start plus fewest behaviors to the goal fit the horizon. Every lane
/// of a plan within the horizon is such a lane, so the plans — and the optimum — are the same as
/// with the whole town's facts; grounding shrinks from the town to the corridor.
pub struct Solver {
    map_facts: String,
    /// The facts line by line with the lanes each names.
    fact_lines: Vec<(Vec<LaneIdx>, String)>,
    /// Whether legs are grounded on their corridor (the default) or on the whole town.
    corridor: bool,
    lengths: Vec<f64>,
    /// Largest horizon tried (behaviors).
    pub max_horizon: u32,
    behaviors: BehaviorGraph,
}

fn atom(l: LaneIdx) -> String {
    format!("l{l}")
}

fn lane_of(sym: &Symbol) -> Result<LaneIdx, ClingoError> {
    let name = sym.name()?;
    Ok(name.trim_start_matches('l').parse().unwrap_or(usize::MAX))
}

impl Solver {
    /// A solver for the lane graph's facts.
    pub fn new(graph: &LaneGraph) -> Self {
        let fact_lines = facts::asp_fact_lines(graph);
        Self {
            map_facts: fact_lines.iter().map(|(_, l)| l.as_str()).collect(),
            fact_lines,
            corridor: true,
            lengths: graph.lanes.iter().map(|l| l.length as f64).collect(),
            max_horizon: 40,
            behaviors: BehaviorGraph::new(graph),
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
        first: Option<(LaneIdx, bool)>,
    ) -> Result<Vec<Step>, SolveError> {
        self.behaviors
            .search(from, to, safety, objective, first, self.max_horizon)
    }

    /// Sets whether a leg's program holds only its corridor's facts (on by default; the plans
    /// are the same either way) or the whole town's.
    pub fn set_corridor(&mut self, on: bool) {
        self.corridor = on;
    }

    /// The map's facts for a leg at `horizon`: the corridor's (`within` holds the lanes kept),
    /// or all of them.
    fn facts_for(&self, within: Option<&[bool]>) -> std::borrow::Cow<'_, str> {
        match within {
            None => std::borrow::Cow::Borrowed(&self.map_facts),
            Some(keep) => std::borrow::Cow::Owned(
                self.fact_lines
                    .iter()
                    .filter(|(lanes, _)| lanes.iter().all(|&l| keep[l]))
                    .map(|(_, line)| line.as_str())
                    .collect(),
            ),
        }
    }

    /// Per lane, whether it lies on the corridor within `horizon` behaviors, from the fewest
    /// behaviors from the start (`steps_from`) and to the goal (`steps_to`) of each lane.
    fn corridor(steps_from: &[u32], steps_to: &[u32], horizon: u32) -> Vec<bool> {
        steps_from
            .iter()
            .zip(steps_to)
            .map(|(&x, &y)| x != u32::MAX && y != u32::MAX && x + y <= horizon)
            .collect()
    }

    #[allow(clippy::too_many_arguments)]
    fn program(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Option<Objective>,
        first: Option<(LaneIdx, bool)>,
        within: Option<&[bool]>,
    ) -> String {
        let facts = self.facts_for(within);
        let mut p = String::with_capacity(facts.len() + BEHAVIOR_RULES.len() + 2048);
        p.push_str(BEHAVIOR_RULES);
        p.push_str(&facts);
        let _ = writeln!(p, "start({}). goal({}).", atom(from), atom(to));
        match first {
            Some((l, true)) => {
                let _ = writeln!(p, "first({}).", atom(l));
            }
            Some((l, false)) => {
                let _ = writeln!(p, "notfirst({}).", atom(l));
            }
            None => {}
        }
        for (&(a, b), &mu) in safety {
            let pct = (mu.clamp(0.0, 1.0) * 100.0).round() as i64;
            let _ = writeln!(p, "safety({}, {}, {pct}).", atom(a), atom(b));
        }
        match objective {
            Some(Objective::Distance { risk_per_percent }) => {
                let _ = writeln!(p, "#minimize {{ M@1, I, d : drive(I, M) ; 25@1, I, t : turned(I) ; {risk_per_percent} * R@1, I, r : risk(I, R) }}.");
                // Among equally cheap plans, the one with the fewest behaviors (no needless merges).
                let _ = writeln!(p, "#minimize {{ 1@0, I, b : do(_, _, I) }}.");
            }
            Some(Objective::Behaviors {
                per_behavior,
                risk_per_percent,
            }) => {
                let _ = writeln!(p, "#minimize {{ {per_behavior}@1, I, b : do(_, _, I) ; {risk_per_percent} * R@1, I, r : risk(I, R) }}.");
                let _ = writeln!(p, "#minimize {{ M@0, I, d : drive(I, M) }}.");
            }
            None => {}
        }
        p
    }

    fn steps_of(symbols: &[Symbol], from: LaneIdx) -> Result<Vec<Step>, ClingoError> {
        let mut dos: Vec<(i32, Behavior, LaneIdx)> = Vec::new();
        let mut park = None;
        for s in symbols {
            match s.name()? {
                "do" => {
                    let a = s.arguments()?;
                    let behavior = Behavior::parse(a[0].name()?).unwrap_or(Behavior::Stop);
                    dos.push((a[2].number()?, behavior, lane_of(&a[1])?));
                }
                "park" => park = Some(s.arguments()?[0].number()?),
                _ => {}
            }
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
                    c.distance += self.lengths[s.to];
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
        first: Option<(LaneIdx, bool)>,
    ) -> Result<Vec<Step>, SolveError> {
        // Fewest behaviors to each lane and from each lane to the goal, once per leg.
        let (steps_from, steps_to) = if self.corridor {
            (self.behaviors.steps_from(from), self.behaviors.steps_to(to))
        } else {
            (Vec::new(), Vec::new())
        };
        deepen(from, to, self.max_horizon, |horizon| {
            let within = self
                .corridor
                .then(|| Self::corridor(&steps_from, &steps_to, horizon));
            if within.as_ref().is_some_and(|w| !w[from]) {
                return Ok(None); // the goal is farther than the horizon: no plan fits
            }
            let program = self.program(from, to, safety, Some(objective), first, within.as_deref());
            let mut ctl = control(vec![format!("-c n={horizon}"), "--opt-mode=opt".into()])?;
            ctl.add("base", &[], &program)?;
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
        })
    }

    /// Every plan from `from` to `to` within `horizon` behaviors (simple paths), unscored.
    pub fn enumerate(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        horizon: u32,
    ) -> Result<Vec<Vec<Step>>, SolveError> {
        let within = self.corridor.then(|| {
            let (a, b) = (self.behaviors.steps_from(from), self.behaviors.steps_to(to));
            Self::corridor(&a, &b, horizon)
        });
        let program = self.program(from, to, &BTreeMap::new(), None, None, within.as_deref());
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
