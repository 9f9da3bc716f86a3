//! The planner's shared vocabulary: driving behaviors and plan steps, how a plan is scored (objective,
//! cost terms, risk in percent), the solver errors and the iterative-deepening schedule. The behavior
//! layer's two solvers — clingo ([`super::asp`]) and the exact search ([`super::search`]) — both speak
//! it, and neither needs the other for it.

use serde::Serialize;

use std::collections::BTreeMap;

use crate::map::LaneIdx;

/// Safety estimates per merge: μ for (from lane, to lane).
pub type SafetyTable = BTreeMap<(LaneIdx, LaneIdx), f64>;

/// A driving behavior.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Behavior {
    /// Change into the lane on the left.
    MergeLeft,
    /// Change into the lane on the right.
    MergeRight,
    /// Turn left through a junction.
    TurnLeft,
    /// Turn right through a junction.
    TurnRight,
    /// Go straight on: across a junction or onto the next lane.
    GoStraight,
    /// Park at the goal.
    Park,
    /// Stop (the plan's end).
    Stop,
}

impl Behavior {
    /// The ASP name.
    pub fn name(self) -> &'static str {
        match self {
            Behavior::MergeLeft => "mergeleft",
            Behavior::MergeRight => "mergeright",
            Behavior::TurnLeft => "turnleft",
            Behavior::TurnRight => "turnright",
            Behavior::GoStraight => "gostraight",
            Behavior::Park => "park",
            Behavior::Stop => "stop",
        }
    }

    /// The behavior of an ASP name (`mergeleft` …), `None` for any other name.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "mergeleft" => Behavior::MergeLeft,
            "mergeright" => Behavior::MergeRight,
            "turnleft" => Behavior::TurnLeft,
            "turnright" => Behavior::TurnRight,
            "gostraight" => Behavior::GoStraight,
            "park" => Behavior::Park,
            "stop" => Behavior::Stop,
            _ => return None,
        })
    }

    /// Whether it is a lane change.
    pub fn is_merge(self) -> bool {
        matches!(self, Behavior::MergeLeft | Behavior::MergeRight)
    }
    /// The side of a merge behavior; `None` for the others.
    pub fn merge_side(self) -> Option<crate::trial::MergeSide> {
        match self {
            Behavior::MergeLeft => Some(crate::trial::MergeSide::Left),
            Behavior::MergeRight => Some(crate::trial::MergeSide::Right),
            _ => None,
        }
    }
}

/// One step of a behavior plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Step {
    /// The behavior.
    pub behavior: Behavior,
    /// The lane it starts in.
    pub from: LaneIdx,
    /// The lane it ends in.
    pub to: LaneIdx,
}

/// The authors' cost of one turn in a leg's distance objective (metres), in the ASP programs,
/// the exact search and [`objective_value`] alike.
pub const TURN_COST: u32 = 25;

/// The evaluation utility's penalty for a violated preference (the paper's 300).
pub const PREFERENCE_PENALTY: f64 = 300.0;

/// The evaluation utility's cost of a collision or unsafe merge (the paper's 15,000).
pub const COLLISION_COST: f64 = 15_000.0;

/// How a plan is scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Objective {
    /// The authors' cost: metres driven + 25 per turn + `risk_per_percent` × risk (%).
    Distance {
        /// Price of one percent of merge risk (500 in the authors' code; 0 ignores safety, as
        /// TPAD does).
        risk_per_percent: u32,
    },
    /// MINI: `per_behavior` per behavior + `risk_per_percent` × risk (%).
    Behaviors {
        /// Cost of one behavior (80 in the paper).
        per_behavior: u32,
        /// Price of one percent of merge risk.
        risk_per_percent: u32,
    },
}

/// A constraint on a leg's first behavior.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FirstStep {
    /// The first behavior must enter this lane.
    Enter(LaneIdx),
    /// The first behavior must not enter this lane.
    Avoid(LaneIdx),
}

impl FirstStep {
    /// Whether a first behavior into `next` keeps the constraint.
    pub fn allows(self, next: LaneIdx) -> bool {
        match self {
            FirstStep::Enter(l) => next == l,
            FirstStep::Avoid(l) => next != l,
        }
    }
}

/// The cost terms of a behavior plan.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanCost {
    /// Metres driven on the lanes entered.
    pub distance: f64,
    /// Turns.
    pub turns: u32,
    /// Risk in percent, `100 − round(100 μ)`, summed over the plan's estimated merges.
    pub risk: f64,
    /// Behaviors (parking excluded).
    pub behaviors: u32,
}

impl std::ops::AddAssign<&PlanCost> for PlanCost {
    /// Adds a leg's terms to a plan's sum.
    fn add_assign(&mut self, leg: &PlanCost) {
        self.distance += leg.distance;
        self.turns += leg.turns;
        self.risk += leg.risk;
        self.behaviors += leg.behaviors;
    }
}

/// A solver failure.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// clingo itself failed (its message; the vocabulary does not depend on clingo).
    #[error("clingo: {0}")]
    Clingo(String),
    /// The solver's answer is not a plan (an atom that names no lane or no behavior).
    #[error("the solver's answer is not a plan: {0}")]
    Answer(String),
    /// No plan exists within the horizon.
    #[error("no behavior plan from lane {from} to lane {to} within {horizon} behaviors")]
    NoPlan {
        /// Start lane.
        from: LaneIdx,
        /// Goal lane.
        to: LaneIdx,
        /// The horizon tried last.
        horizon: u32,
    },
}

/// The risk in percent of a merge estimated safe with probability `mu`: `100 − round(100 μ)`, as
/// the ASP program's `risk/2` counts it.
pub fn risk_percent(mu: f64) -> u32 {
    100 - (mu.clamp(0.0, 1.0) * 100.0).round() as u32
}

/// The behavior layer's search schedule, shared by clingo and the exact search: a leg to itself is
/// one park; otherwise `solve(horizon)` at horizons 12, 24, … up to `max_horizon` (the first is
/// `max_horizon` itself where that is below 12) until one has a plan (the optimum within that
/// horizon).
pub(crate) fn deepen(
    from: LaneIdx,
    to: LaneIdx,
    max_horizon: u32,
    mut solve: impl FnMut(u32) -> Result<Option<Vec<Step>>, SolveError>,
) -> Result<Vec<Step>, SolveError> {
    if from == to {
        return Ok(vec![Step {
            behavior: Behavior::Park,
            from,
            to,
        }]);
    }
    let mut horizon = 12.min(max_horizon);
    loop {
        if let Some(plan) = solve(horizon)? {
            return Ok(plan);
        }
        if horizon >= max_horizon {
            return Err(SolveError::NoPlan { from, to, horizon });
        }
        horizon = (horizon * 2).min(max_horizon);
    }
}

/// The value of a leg plan under an objective.
pub fn objective_value(objective: Objective, c: &PlanCost) -> f64 {
    match objective {
        Objective::Distance { risk_per_percent } => {
            c.distance + f64::from(TURN_COST) * c.turns as f64 + risk_per_percent as f64 * c.risk
        }
        Objective::Behaviors {
            per_behavior,
            risk_per_percent,
        } => per_behavior as f64 * c.behaviors as f64 + risk_per_percent as f64 * c.risk,
    }
}
