//! How each method plans and perceives in the authors' protocol, and which of them are
//! approximations of unpublished code.

use super::perception::AuthorsPerception;
use crate::paper;
use crate::planner::authors::{Selector, Weights};
use crate::planner::Method;

/// How `m` plans and perceives in the authors' protocol (see the module doc).
pub fn method_setup(m: Method) -> (Weights, AuthorsPerception) {
    let glad = Weights {
        alpha: u64::from(paper::RISK_PER_PERCENT),
        penalty: 300,
        selector: Selector::CostRisk,
    };
    match m {
        Method::Glad => (glad, AuthorsPerception::ann()),
        Method::GladSvm => (glad, AuthorsPerception::svm()),
        Method::Tpad => (Weights { alpha: 0, ..glad }, AuthorsPerception::ann()),
        Method::Tmpud => (Weights { penalty: 0, ..glad }, AuthorsPerception::ann()),
        Method::Mini => (
            Weights {
                selector: Selector::NoCost,
                ..glad
            },
            AuthorsPerception::ann(),
        ),
    }
}

/// Whether `m` is an approximation in this protocol (its authors' code is unpublished).
pub fn is_approximation(m: Method) -> bool {
    match m {
        Method::Glad | Method::GladSvm => false,
        Method::Tpad | Method::Tmpud | Method::Mini => true,
    }
}
