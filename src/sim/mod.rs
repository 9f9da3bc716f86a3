//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and the full simulation in the world (rendered IMs and exported
//! estimators; feature `render`). One simulated service run of a method is a *trip*.

pub mod abstract_sim;
#[cfg(feature = "render")]
pub mod full;
pub mod paired;

/// Share of merges that end in contact in the full simulation at 120 vehicles on the built-in
/// town, measured on TPAD (which takes every merge it meets): 12 contacts in 400 merges of 100
/// trips (`glad sim full --methods tpad --trials 100`, BENCHMARKS.md *Full simulation*).
pub const MERGE_CONTACT_SHARE_120: f64 = 0.03;

/// The paper's name of a planner method, to read its reference numbers in [`crate::paper`].
pub(crate) fn paper_method(m: crate::planner::Method) -> crate::paper::Method {
    use crate::paper::Method as Paper;
    use crate::planner::Method;
    match m {
        Method::Glad => Paper::Glad,
        Method::GladSvm => Paper::GladSvm,
        Method::Tmpud => Paper::Tmpud,
        Method::Tpad => Paper::Tpad,
        Method::Mini => Paper::Mini,
    }
}
