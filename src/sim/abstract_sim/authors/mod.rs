//! The authors' protocol of the abstract simulation (`glad sim abstract authors`): their
//! `main_abstract.py` loop on their 156-lane graph with the planner of
//! [`crate::planner::authors`], numpy's random stream ([`NpRandom`], seed 42 per method and λ),
//! their exact risk histograms, 20 batches × 100 trials per point, and their statistics.
//!
//! A trial (their `main_abstract.py:98-251`): the car starts on the start lane with no risk
//! remembered and the cost-optimal plan. On a lane it is planned to merge from, it draws a jam
//! (probability λ), a verdict (TP/FN when jammed, TN/FP otherwise) and a risk bin, remembers
//! `int(100 p)` for that lane, and replans the rest of the service from there. If the new plan
//! still merges from this lane the car merges, and a jam is a collision; otherwise it follows the
//! new plan. Arriving on a lane of the current milestone list records a visit (the start and home
//! excepted; a milestone passed through on the way counts). Evaluation: cost = Σ cost of the lanes
//! entered (the start excluded, both lanes of every merge included, no turn cost); preference
//! penalty of the visited order; utility = −cost − pref − 15000 · \[collision\].
//!
//! GLAD and GLAD-SVM are their code. **TPAD, TMPUD and MINI are approximations** (their code is
//! unpublished): TPAD weighs risk 0 (it still perceives, so the random stream stays as theirs);
//! TMPUD plans without the preference term (penalty 0 in planning, 300 in evaluation; their results
//! folder for TMPUD is `nopref_ANN_*` and their plot labels "NoPref" as TMPUD); MINI chooses legs by
//! `utils.min_cost_risk_2lanes_nocost` as written (mixed units). All three perceive with SE-ANN.
//!
//! Where their code would stop with an error (a replan finds no plan), the car keeps its current
//! plan; a trial that has not reached home after [`MAX_LANE_MOVES`] lanes stops and is counted as
//! stalled. Neither happens with the fixed request.

mod perception;
mod requests;
mod run;
mod setup;
mod summary;
mod trial;

pub use perception::AuthorsPerception;
pub use requests::{random_request, Requests};
pub use run::{run_authors, AuthorsConfig, AuthorsRun, AuthorsSimError};
pub use setup::{is_approximation, method_setup};
pub use summary::{summarise_authors, AuthorsSummary, BatchTotals, PaperPoint};
pub use trial::{run_authors_trial, AuthorsTrial, COLLISION_PRICE, MAX_LANE_MOVES};
