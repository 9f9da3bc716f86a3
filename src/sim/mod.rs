//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and the full simulation in the world (rendered IMs and exported
//! estimators; feature `render`). One simulated service run of a method is a *trip*.

pub mod abstract_sim;
#[cfg(feature = "render")]
pub mod full;
pub mod paired;

/// Share of merges that end in contact in the full simulation at 120 vehicles on the built-in
/// town, from TPAD (which takes every merge it meets) in the Table I run of BENCHMARKS.md *Full
/// simulation* (`glad sim full --estimator runs/mid/bundles --trials 100 --risk-per-percent 20`):
/// 12 of its 100 trips had a contact within 10 s of a merge, over 4.0 merges a trip — about 12 in
/// 400 (a trip with two such merges would count once, so this is a lower bound). Measured with the
/// world of that version; `--merge-unsafe-prior` takes a new measurement.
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
