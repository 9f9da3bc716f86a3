//! The layered planner on one map: chooses the service plan (order and POIs) whose legs' behavior
//! plans score best under a method's objective, and replans a service when a merge's μ changes. Leg
//! plans are cached, so replanning the same situation twice costs one solve.

use std::collections::HashMap;
use std::sync::Mutex;

use serde::Serialize;

use super::method::{LegSolver, Method, AUTHORS_RISK_PER_PERCENT};
use super::service::{ResolvedRequest, ServicePlan};
use super::unseen::UnseenPrices;
use super::vocab::{
    objective_value, risk_percent, FirstStep, Objective, PlanCost, SafetyTable, SolveError, Step,
};
use super::Solver;
use crate::map::{LaneIdx, Map};

/// A chosen service plan with its behavior plans.
#[derive(Debug, Clone, Serialize)]
pub struct ChosenPlan {
    /// Order and POIs.
    pub service: ServicePlan,
    /// Behavior plan of each leg.
    pub legs: Vec<Vec<Step>>,
    /// Summed cost terms.
    pub cost: PlanCost,
    /// Preferences violated.
    pub violations: u32,
    /// Their penalty.
    pub penalty: f64,
    /// What the method minimised: leg objectives (+ penalty when it weighs preferences).
    pub objective: f64,
}

/// The caches' hasher: fast on small integer keys, and the same in every run.
type FastHash = foldhash::fast::FixedState;

/// A leg and how it is asked for: the part of the cache key that does not depend on the
/// estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct LegKey {
    from: LaneIdx,
    to: LaneIdx,
    objective: Objective,
    first: Option<FirstStep>,
}

/// The estimates a leg was solved under: (merge from, merge to, μ in percent), sorted.
type Estimates = Vec<(LaneIdx, LaneIdx, i64)>;

thread_local! {
    /// The estimates of the leg being looked up (reused: a lookup allocates nothing).
    static ESTIMATES: std::cell::RefCell<Estimates> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Solved legs by how they were asked for and the estimates they were solved under.
#[derive(Default)]
struct LegCache {
    legs: HashMap<LegKey, HashMap<Estimates, Vec<Step>, FastHash>, FastHash>,
    /// Plans held.
    plans: usize,
}

/// Plans a [`LegCache`] holds before it forgets those solved under estimates (a simulation's
/// trip rarely meets another trip's estimates; the legs without estimates are kept).
const LEG_CACHE_PLANS: usize = 200_000;

impl LegCache {
    fn get(&self, leg: &LegKey, estimates: &[(LaneIdx, LaneIdx, i64)]) -> Option<&Vec<Step>> {
        self.legs.get(leg)?.get(estimates)
    }

    fn insert(&mut self, leg: LegKey, estimates: Estimates, plan: Vec<Step>) {
        if self.plans >= LEG_CACHE_PLANS {
            for plans in self.legs.values_mut() {
                plans.retain(|e, _| e.is_empty());
            }
            self.plans = self.legs.values().map(HashMap::len).sum();
        }
        if self
            .legs
            .entry(leg)
            .or_default()
            .insert(estimates, plan)
            .is_none()
        {
            self.plans += 1;
        }
    }
}

/// `safety` as cache-key estimates, into `out`.
fn estimates_into(safety: &SafetyTable, out: &mut Estimates) {
    out.clear();
    out.extend(
        safety
            .iter()
            .map(|(&(a, b), &mu)| (a, b, (mu.clamp(0.0, 1.0) * 100.0).round() as i64)),
    );
}

/// The planner on one map. Leg plans are cached by (from, to, safety, objective), so replanning the
/// same situation twice costs one solve.
pub struct Planner<'m> {
    map: &'m Map,
    solver: Solver,
    cache: Mutex<LegCache>,
    risk_per_percent: u32,
    leg_solver: LegSolver,
}

impl<'m> Planner<'m> {
    /// A planner for `map` with the authors' price of risk.
    pub fn new(map: &'m Map) -> Self {
        Self::with_risk_price(map, AUTHORS_RISK_PER_PERCENT)
    }

    /// A planner for `map` whose service plans price each percent of merge risk at
    /// `risk_per_percent` (for methods that weigh safety).
    pub fn with_risk_price(map: &'m Map, risk_per_percent: u32) -> Self {
        Self {
            map,
            solver: Solver::new(&map.graph),
            cache: Mutex::new(LegCache::default()),
            risk_per_percent,
            leg_solver: LegSolver::Clingo,
        }
    }

    /// The same planner with legs solved by `leg_solver`.
    pub fn with_leg_solver(mut self, leg_solver: LegSolver) -> Self {
        self.leg_solver = leg_solver;
        self
    }

    /// Who solves the legs.
    pub fn leg_solver(&self) -> LegSolver {
        self.leg_solver
    }

    /// `e` with lanes named (`road:lane`) instead of numbered, and POIs where a lane has one.
    pub fn describe(&self, e: &SolveError) -> String {
        match e {
            SolveError::NoPlan { from, to, horizon } => {
                let name = |l: LaneIdx| {
                    let lane = self.map.graph.lanes[l].name();
                    match self.map.pois.iter().find(|p| p.lane == l) {
                        Some(p) => format!("{lane} ({})", p.name),
                        None => lane,
                    }
                };
                format!(
                    "no behavior plan from lane {} to lane {} within {horizon} behaviors: the second \
                     cannot be reached from the first on {}",
                    name(*from),
                    name(*to),
                    self.map.name
                )
            }
            e => e.to_string(),
        }
    }

    /// The price of one percent of merge risk.
    pub fn risk_per_percent(&self) -> u32 {
        self.risk_per_percent
    }

    /// The map.
    pub fn map(&self) -> &'m Map {
        self.map
    }

    /// The solver.
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// The optimal behavior plan of one leg.
    pub fn leg(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &SafetyTable,
        objective: Objective,
    ) -> Result<Vec<Step>, SolveError> {
        self.leg_constrained(from, to, safety, objective, None)
    }

    fn leg_constrained(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &SafetyTable,
        objective: Objective,
        first: Option<FirstStep>,
    ) -> Result<Vec<Step>, SolveError> {
        let leg = LegKey {
            from,
            to,
            objective,
            first,
        };
        let known = ESTIMATES.with_borrow_mut(|estimates| {
            estimates_into(safety, estimates);
            let cache = self.cache.lock().expect("cache");
            cache.get(&leg, estimates).cloned()
        });
        if let Some(plan) = known {
            return Ok(plan);
        }
        let plan = match self.leg_solver {
            LegSolver::Clingo => self
                .solver
                .solve_constrained(from, to, safety, objective, first)?,
            LegSolver::Search => self
                .solver
                .search_constrained(from, to, safety, objective, first)?,
        };
        let mut estimates = Estimates::new();
        estimates_into(safety, &mut estimates);
        self.cache
            .lock()
            .expect("cache")
            .insert(leg, estimates, plan.clone());
        Ok(plan)
    }

    /// The optimal plan of one leg under `safety` whose first behavior is constrained by `first`
    /// (the detour of [`super::unseen::detour_cost`]).
    pub fn leg_first(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &SafetyTable,
        objective: Objective,
        first: FirstStep,
    ) -> Result<Vec<Step>, SolveError> {
        self.leg_constrained(from, to, safety, objective, Some(first))
    }

    /// The optimal plan of one leg under the merge estimates remembered so far (`memory`: μ per
    /// merge, as the authors' `lane_risk`). Exact, and nearly always without a new clingo solve:
    /// the plan optimal without estimates is still optimal when it takes none of the risky
    /// remembered merges (risk only raises the value of other plans); when its only risky merge is
    /// its first behavior (the merge at hand), the best plan that avoids it (solved without
    /// estimates, with `notfirst`) decides, as long as that one takes no risky merge either. Only
    /// otherwise does clingo solve with the estimates. Keeps the merge on a tie.
    pub fn leg_under(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        memory: &SafetyTable,
        objective: Objective,
    ) -> Result<Vec<Step>, SolveError> {
        let none = SafetyTable::new();
        let base = self.leg(from, to, &none, objective)?;
        let risky: Vec<usize> = risky_merges(&base, memory).collect();
        if risky.is_empty() {
            return Ok(base);
        }
        let value = |plan: &[Step]| objective_value(objective, &self.solver.cost(plan, memory));
        if risky == [0] {
            match self.leg_constrained(
                from,
                to,
                &none,
                objective,
                Some(FirstStep::Avoid(base[0].to)),
            ) {
                Ok(avoid) if risky_merges(&avoid, memory).next().is_none() => {
                    return Ok(if value(&avoid) < value(&base) {
                        avoid
                    } else {
                        base
                    });
                }
                Ok(_) => {}
                Err(SolveError::NoPlan { .. }) => return Ok(base),
                Err(e) => return Err(e),
            }
        }
        if memory.values().all(|&mu| risk_percent(mu) > 0) {
            return self.leg_constrained(from, to, memory, objective, None);
        }
        let risky_memory: SafetyTable = memory
            .iter()
            .filter(|(_, &mu)| risk_percent(mu) > 0)
            .map(|(&k, &mu)| (k, mu))
            .collect();
        self.leg_constrained(from, to, &risky_memory, objective, None)
    }

    /// Replans a leg at a merge whose safety was just estimated as `mu`, with no other estimate
    /// remembered: [`Planner::leg_under`] with `{(from, merge_to): mu}`.
    pub fn replan_at_merge(
        &self,
        from: LaneIdx,
        merge_to: LaneIdx,
        goal: LaneIdx,
        mu: f64,
        objective: Objective,
    ) -> Result<Vec<Step>, SolveError> {
        self.leg_under(
            from,
            goal,
            &SafetyTable::from([((from, merge_to), mu)]),
            objective,
        )
    }

    /// The best rest of a service plan from lane `at`, once the tasks `done` (in the order they
    /// were done) are behind (paper Algorithm 1's OptimalPlan): every remaining order and POI
    /// choice, each leg from [`Planner::leg_under`] with the remembered estimates `memory` over
    /// the prices of the merges not yet looked at (`unseen`, per leg goal), the penalty of the whole order (done + rest) when the method weighs preferences. In the result
    /// `service.order` is the whole order; `service.pois`, `service.waypoints` (starting at `at`)
    /// and `legs` cover what remains. Service plans with an unreachable leg are skipped; the error
    /// is returned only when none is left.
    pub fn replan_service(
        &self,
        req: &ResolvedRequest,
        method: Method,
        at: LaneIdx,
        done: &[usize],
        memory: &SafetyTable,
        unseen: &UnseenPrices,
    ) -> Result<ChosenPlan, SolveError> {
        let objective = method.objective_with(self.risk_per_percent);
        let mut best: Option<Candidate<'_>> = None;
        let mut legs = SolvedLegs::default();
        // Service plans that differ only in the POIs of tasks already done have the same rest:
        // each (order, waypoints after `at`) is costed once. Replanning runs at every merge of a
        // simulated trip, so these small lists are scanned instead of hashed or allocated.
        let mut seen: Vec<(&[usize], &[LaneIdx])> = Vec::new();
        'plans: for sp in req.service_plans() {
            if !sp.order.starts_with(done) {
                continue;
            }
            let rest = &sp.waypoints[done.len() + 1..];
            if seen
                .iter()
                .any(|&(order, r)| order == sp.order.as_slice() && r == rest)
            {
                continue;
            }
            seen.push((&sp.order, rest));
            let mut cost = PlanCost::default();
            let mut value = 0.0;
            let mut from = at;
            for &to in rest {
                let Some(leg) = legs.solve(self, (from, to), memory, unseen, objective)? else {
                    continue 'plans;
                };
                value += leg.value;
                cost += &leg.cost;
                from = to;
            }
            let (violations, penalty) = req.violations(&sp.order);
            if method.uses_preferences() {
                value += penalty;
            }
            if best.as_ref().is_none_or(|b| value < b.value - 1e-9) {
                best = Some(Candidate {
                    plan: sp,
                    rest,
                    cost,
                    violations,
                    penalty,
                    value,
                });
            }
        }
        match best {
            Some(b) => Ok(b.chosen(at, done, &legs)),
            None => Err(legs.last_error.unwrap_or(SolveError::NoPlan {
                from: at,
                to: req.destination,
                horizon: self.solver.max_horizon,
            })),
        }
    }

    /// The best service plan of a request for a method, with merge safety `safety` and every
    /// other merge free.
    pub fn plan(
        &self,
        req: &ResolvedRequest,
        method: Method,
        safety: &SafetyTable,
    ) -> Result<ChosenPlan, SolveError> {
        self.plan_with(req, method, safety, &UnseenPrices::free())
    }

    /// The best service plan of a request for a method, with merge safety `safety` and the other
    /// merges at their `unseen` prices.
    pub fn plan_with(
        &self,
        req: &ResolvedRequest,
        method: Method,
        safety: &SafetyTable,
        unseen: &UnseenPrices,
    ) -> Result<ChosenPlan, SolveError> {
        self.replan_service(req, method, req.start, &[], safety, unseen)
    }
}

/// A leg solved and costed once per replanning: its plan, cost terms and objective value.
struct SolvedLeg {
    steps: Vec<Step>,
    cost: PlanCost,
    value: f64,
}

/// The legs solved during one replanning (service plans share legs: 24 plans, far fewer
/// distinct waypoint pairs), `None` where the leg has no plan, and the last such failure.
#[derive(Default)]
struct SolvedLegs {
    legs: Vec<((LaneIdx, LaneIdx), Option<SolvedLeg>)>,
    last_error: Option<SolveError>,
}

impl SolvedLegs {
    /// The leg `(from, to)` under `memory` over the `unseen` prices of its goal, solved on first
    /// use; `None` when it has no plan.
    fn solve(
        &mut self,
        planner: &Planner,
        leg: (LaneIdx, LaneIdx),
        memory: &SafetyTable,
        unseen: &UnseenPrices,
        objective: Objective,
    ) -> Result<Option<&SolvedLeg>, SolveError> {
        let k = match self.legs.iter().position(|(l, _)| *l == leg) {
            Some(k) => k,
            None => {
                let priced;
                let memory = if unseen.is_free() {
                    memory
                } else {
                    priced = unseen.leg_memory(leg.1, memory);
                    &priced
                };
                let solved = match planner.leg_under(leg.0, leg.1, memory, objective) {
                    Ok(steps) => {
                        let cost = planner.solver.cost(&steps, memory);
                        let value = objective_value(objective, &cost);
                        Some(SolvedLeg { steps, cost, value })
                    }
                    Err(e @ SolveError::NoPlan { .. }) => {
                        self.last_error = Some(e);
                        None
                    }
                    Err(e) => return Err(e),
                };
                self.legs.push((leg, solved));
                self.legs.len() - 1
            }
        };
        Ok(self.legs[k].1.as_ref())
    }

    /// The steps of a leg solved with a plan.
    fn steps(&self, leg: (LaneIdx, LaneIdx)) -> &[Step] {
        self.legs
            .iter()
            .find_map(|(l, s)| (*l == leg).then_some(s.as_ref()).flatten())
            .map(|s| s.steps.as_slice())
            .expect("a leg of the chosen plan was solved with a plan")
    }
}

/// A service plan costed during replanning: its waypoints after the current lane, summed cost,
/// preference violations and penalty, and objective value.
struct Candidate<'a> {
    plan: &'a ServicePlan,
    rest: &'a [LaneIdx],
    cost: PlanCost,
    violations: u32,
    penalty: f64,
    value: f64,
}

impl Candidate<'_> {
    /// The chosen plan from lane `at`, the tasks `done` behind: what remains of the service plan
    /// and its legs.
    fn chosen(self, at: LaneIdx, done: &[usize], legs: &SolvedLegs) -> ChosenPlan {
        let mut waypoints = Vec::with_capacity(self.rest.len() + 1);
        waypoints.push(at);
        waypoints.extend_from_slice(self.rest);
        let plan_legs = waypoints
            .windows(2)
            .map(|w| legs.steps((w[0], w[1])).to_vec())
            .collect();
        ChosenPlan {
            service: ServicePlan {
                pois: self.plan.pois[done.len()..].to_vec(),
                order: self.plan.order.clone(),
                waypoints,
            },
            legs: plan_legs,
            cost: self.cost,
            violations: self.violations,
            penalty: self.penalty,
            objective: self.value,
        }
    }
}

/// Indices of the merges of `plan` that `memory` calls risky (risk percent > 0).
fn risky_merges<'a>(plan: &'a [Step], memory: &'a SafetyTable) -> impl Iterator<Item = usize> + 'a {
    plan.iter().enumerate().filter_map(move |(i, s)| {
        let mu = memory.get(&(s.from, s.to))?;
        (s.behavior.is_merge() && risk_percent(*mu) > 0).then_some(i)
    })
}
