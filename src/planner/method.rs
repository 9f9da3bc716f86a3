//! What each planning method weighs in the behavior layer ([`Method::objective`]; the methods
//! themselves are [`crate::method`], re-exported here); who solves a leg ([`LegSolver`]); the
//! authors' price of merge risk.

use serde::{Deserialize, Serialize};

use super::vocab::Objective;
pub use crate::method::{LegCost, Method, MethodSpec, Perception};

/// Who solves a leg's behavior plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LegSolver {
    /// clingo, on the ASP program (`behaviors.lp`) and the map's facts.
    #[default]
    Clingo,
    /// The exact search (`planner::search`) over the same model: the same optimum, thousands of times
    /// faster (no grounding), for simulations that replan at every merge.
    Search,
}

/// The behavior layer's objective of each method (what it weighs, from its [`Method::spec`]).
impl Method {
    /// The behavior layer's objective with the authors' price of risk
    /// ([`AUTHORS_RISK_PER_PERCENT`]).
    pub fn objective(self) -> Objective {
        self.objective_with(AUTHORS_RISK_PER_PERCENT)
    }

    /// The behavior layer's objective with `risk_per_percent` per percent of merge risk (0 for a
    /// method that does not estimate risk).
    pub fn objective_with(self, risk_per_percent: u32) -> Objective {
        let spec = self.spec();
        let risk_per_percent = if spec.perceives.is_some() {
            risk_per_percent
        } else {
            0
        };
        match spec.cost {
            LegCost::Distance => Objective::Distance { risk_per_percent },
            LegCost::Behaviors { per_behavior } => Objective::Behaviors {
                per_behavior,
                risk_per_percent,
            },
        }
    }
}

/// The authors' price of merge risk, [`crate::paper::RISK_PER_PERCENT`]: 500 per percent
/// (`risk_alpha × int(100 p)` in their code; the paper's Eq. 1 reads α₂ = 500 per unit of μ, i.e.
/// 5 a percent).
pub const AUTHORS_RISK_PER_PERCENT: u32 = crate::paper::RISK_PER_PERCENT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_keeps_its_objective() {
        let r = 150;
        assert_eq!(
            Method::Glad.objective_with(r),
            Objective::Distance {
                risk_per_percent: r
            }
        );
        assert_eq!(
            Method::Tpad.objective_with(r),
            Objective::Distance {
                risk_per_percent: 0
            }
        );
        assert_eq!(
            Method::Mini.objective_with(r),
            Objective::Behaviors {
                per_behavior: 80,
                risk_per_percent: r
            }
        );
    }
}
