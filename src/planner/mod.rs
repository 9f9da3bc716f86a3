//! The GLAD layered planner: the service layer chooses an order of the tasks and their POIs, the
//! behavior layer (ASP, solved by clingo) plans the driving behaviors of each leg, and merge safety
//! estimates enter the behavior layer's cost as risk. GLAD and its baselines differ only in what they
//! weigh ([`Method`]).

pub mod asp;
pub mod safety;
pub mod service;

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

use serde::Serialize;

pub use asp::{Behavior, Objective, PlanCost, SolveError, Solver, Step};
pub use service::{RequestError, ResolvedRequest, ServicePlan, ServiceRequest};

use crate::map::{LaneIdx, Map};

/// Safety estimates per merge: μ for (from lane, to lane).
pub type SafetyTable = BTreeMap<(LaneIdx, LaneIdx), f64>;

/// A planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// GLAD with the SE-ANN estimator: cost + risk + preferences.
    Glad,
    /// GLAD with the SE-SVM estimator.
    GladSvm,
    /// Ignores safety: cost + preferences.
    Tpad,
    /// Ignores preferences; risk from a non-visual model of the target lane's vehicles.
    Tmpud,
    /// Cost = behaviors × 80, keeps safety and preferences.
    Mini,
}

impl Method {
    /// All methods, GLAD first.
    pub const ALL: [Method; 5] = [
        Method::Glad,
        Method::GladSvm,
        Method::Tpad,
        Method::Tmpud,
        Method::Mini,
    ];

    /// Display name.
    pub fn label(self) -> &'static str {
        match self {
            Method::Glad => "GLAD",
            Method::GladSvm => "GLAD-SVM",
            Method::Tpad => "TPAD",
            Method::Tmpud => "TMPUD",
            Method::Mini => "MINI",
        }
    }

    /// The behavior layer's objective.
    pub fn objective(self) -> Objective {
        match self {
            Method::Tpad => Objective::Distance { risk_weight: 0 },
            Method::Mini => Objective::Behaviors { per_behavior: 80 },
            _ => Objective::Distance { risk_weight: 1 },
        }
    }

    /// Whether it weighs the preferences.
    pub fn uses_preferences(self) -> bool {
        self != Method::Tmpud
    }

    /// Whether it estimates merge safety at all.
    pub fn uses_safety(self) -> bool {
        self != Method::Tpad
    }
}

/// The value of a leg plan under an objective.
pub fn objective_value(objective: Objective, c: &PlanCost) -> f64 {
    match objective {
        Objective::Distance { risk_weight } => {
            c.distance + 25.0 * c.turns as f64 + risk_weight as f64 * c.risk
        }
        Objective::Behaviors { per_behavior } => per_behavior as f64 * c.behaviors as f64 + c.risk,
    }
}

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

type CacheKey = (
    LaneIdx,
    LaneIdx,
    Vec<(LaneIdx, LaneIdx, i64)>,
    u32,
    u32,
    Option<(LaneIdx, bool)>,
);

/// The planner on one map. Leg plans are cached by (from, to, safety, objective), so replanning the
/// same situation twice costs one solve.
pub struct Planner<'m> {
    map: &'m Map,
    solver: Solver,
    cache: Mutex<HashMap<CacheKey, Vec<Step>>>,
}

fn key(
    from: LaneIdx,
    to: LaneIdx,
    safety: &SafetyTable,
    objective: Objective,
    first: Option<(LaneIdx, bool)>,
) -> CacheKey {
    let s = safety
        .iter()
        .map(|(&(a, b), &mu)| (a, b, (mu.clamp(0.0, 1.0) * 100.0).round() as i64))
        .collect();
    let (kind, w) = match objective {
        Objective::Distance { risk_weight } => (0, risk_weight),
        Objective::Behaviors { per_behavior } => (1, per_behavior),
    };
    (from, to, s, kind, w, first)
}

impl<'m> Planner<'m> {
    /// A planner for `map`.
    pub fn new(map: &'m Map) -> Self {
        Self {
            map,
            solver: Solver::new(&map.graph),
            cache: Mutex::new(HashMap::new()),
        }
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
        first: Option<(LaneIdx, bool)>,
    ) -> Result<Vec<Step>, SolveError> {
        let k = key(from, to, safety, objective, first);
        if let Some(p) = self.cache.lock().expect("cache").get(&k) {
            return Ok(p.clone());
        }
        let plan = self
            .solver
            .solve_constrained(from, to, safety, objective, first)?;
        self.cache.lock().expect("cache").insert(k, plan.clone());
        Ok(plan)
    }

    /// Replans a leg at a merge whose safety was just estimated as `mu` (GLAD's Algorithm 1): the
    /// best plan that takes the merge now against the best one that does not, each solved by clingo
    /// without the estimate (and cached), compared with the merge's risk added. This is the optimum
    /// of the full objective with `safety = {(from, merge_to): mu}`, since a simple path from `from`
    /// can take that merge only as its first step. Keeps the merge on a tie.
    pub fn replan_at_merge(
        &self,
        from: LaneIdx,
        merge_to: LaneIdx,
        goal: LaneIdx,
        mu: f64,
        objective: Objective,
    ) -> Result<Vec<Step>, SolveError> {
        let none = SafetyTable::new();
        let take = self.leg_constrained(from, goal, &none, objective, Some((merge_to, true)));
        let avoid = self.leg_constrained(from, goal, &none, objective, Some((merge_to, false)));
        let value = |plan: &[Step], with_risk: bool| {
            let mut c = self.solver.cost(plan, &none);
            if with_risk {
                c.risk = 500.0 * (100.0 - (mu.clamp(0.0, 1.0) * 100.0).round());
            }
            objective_value(objective, &c)
        };
        match (take, avoid) {
            (Ok(t), Ok(a)) => Ok(if value(&a, false) < value(&t, true) {
                a
            } else {
                t
            }),
            (Ok(t), Err(_)) => Ok(t),
            (Err(_), Ok(a)) => Ok(a),
            (Err(e), Err(_)) => Err(e),
        }
    }

    /// The best service plan of a request for a method, with merge safety `safety`.
    pub fn plan(
        &self,
        req: &ResolvedRequest,
        method: Method,
        safety: &SafetyTable,
    ) -> Result<ChosenPlan, SolveError> {
        let objective = method.objective();
        let mut best: Option<ChosenPlan> = None;
        for sp in req.service_plans() {
            let mut legs = Vec::new();
            let mut cost = PlanCost::default();
            let mut value = 0.0;
            for w in sp.waypoints.windows(2) {
                let leg = self.leg(w[0], w[1], safety, objective)?;
                let c = self.solver.cost(&leg, safety);
                value += objective_value(objective, &c);
                cost.distance += c.distance;
                cost.turns += c.turns;
                cost.risk += c.risk;
                cost.behaviors += c.behaviors;
                legs.push(leg);
            }
            let (violations, penalty) = req.violations(&sp.order);
            if method.uses_preferences() {
                value += penalty;
            }
            if best.as_ref().is_none_or(|b| value < b.objective - 1e-9) {
                best = Some(ChosenPlan {
                    service: sp,
                    legs,
                    cost,
                    violations,
                    penalty,
                    objective: value,
                });
            }
        }
        best.ok_or(SolveError::NoPlan {
            from: req.start,
            to: req.destination,
            horizon: self.solver.max_horizon,
        })
    }
}
