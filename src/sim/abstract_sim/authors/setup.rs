//! How each method plans and perceives in the authors' protocol, read from what the method is
//! ([`Method::spec`]), and which of them are approximations of unpublished code.

use super::perception::AuthorsPerception;
use crate::paper;
use crate::planner::authors::{Selector, Weights};
use crate::planner::{LegCost, Method, Perception};

/// The authors' penalty of one violated preference.
const PREFERENCE_PENALTY: u32 = 300;

/// How `m` plans and perceives in the authors' protocol: the price of risk where it perceives
/// (none for TPAD), the preference penalty where it weighs preferences (none for TMPUD), the
/// fewest behaviors where it prices behaviors (MINI, their `nocost` runs) and else cost with risk.
/// Every method perceives through the authors' SE-ANN counts but GLAD-SVM, through their SE-SVM
/// counts: their code has no model of TMPUD's rule (their `nopref_ANN` runs), and TPAD's draws
/// are ignored at a zero price of risk (their `nosafe_ANN` runs).
pub fn method_setup(m: Method) -> (Weights, AuthorsPerception) {
    let spec = m.spec();
    let weights = Weights {
        alpha: match spec.perceives {
            Some(_) => u64::from(paper::RISK_PER_PERCENT),
            None => 0,
        },
        penalty: if spec.uses_preferences {
            PREFERENCE_PENALTY
        } else {
            0
        },
        selector: match spec.cost {
            LegCost::Distance => Selector::CostRisk,
            LegCost::Behaviors { .. } => Selector::NoCost,
        },
    };
    let perception = match spec.perceives {
        Some(Perception::SeSvm) => AuthorsPerception::svm(),
        Some(Perception::SeAnn | Perception::TargetLaneGap) | None => AuthorsPerception::ann(),
    };
    (weights, perception)
}

/// Whether `m` is an approximation in this protocol (its authors' code is unpublished:
/// [`crate::planner::MethodSpec::authors_code`]).
pub fn is_approximation(m: Method) -> bool {
    !m.spec().authors_code
}
