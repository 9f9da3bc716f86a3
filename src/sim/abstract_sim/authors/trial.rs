//! One trial of their `main_abstract.py` loop and its outcome.

use serde::Serialize;

use super::perception::AuthorsPerception;
use crate::planner::authors::{
    get_taskplan, visited_penalty, AuthorsGraph, AuthorsRequest, LaneNo, Library, Weights,
};
use crate::sim::abstract_sim::np_random::NpRandom;

/// Lanes a trial may enter before it is stopped as stalled (a trip of the fixed request enters
/// about 25). Their code has no such bound: with some random requests a method can replan round a
/// loop of its library for ever. A stalled trial keeps the cost it has driven so far.
pub const MAX_LANE_MOVES: u32 = 1_000;

/// Collision price of the evaluation utility.
pub const COLLISION_PRICE: f64 = crate::planner::vocab::COLLISION_COST;

/// One trial's outcome (their saved row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct AuthorsTrial {
    /// Σ cost of the lanes entered (≈ m).
    pub cost: u32,
    /// Preference penalty of the visited order.
    pub pref: u32,
    /// Whether any jammed merge was taken.
    pub collided: bool,
    /// Jammed merges met (their `num_collision`).
    pub jams: u32,
    /// Jammed merges taken (their `has_collision`).
    pub collisions: u32,
    /// Merges perceived (replans).
    pub replans: u32,
    /// Whether the trial stopped at [`MAX_LANE_MOVES`].
    pub stalled: bool,
}

impl AuthorsTrial {
    /// −cost − pref − 15000 · \[collision\].
    pub fn utility(&self) -> f64 {
        -f64::from(self.cost)
            - f64::from(self.pref)
            - if self.collided { COLLISION_PRICE } else { 0.0 }
    }
}

/// Runs one trial of a method with `w` and `per` on `lib` (see the module doc); `None` when the
/// request has no initial plan.
pub fn run_authors_trial(
    g: &AuthorsGraph,
    lib: &Library,
    req: &AuthorsRequest,
    w: &Weights,
    per: &AuthorsPerception,
    lambda: f64,
    rng: &mut NpRandom,
) -> Option<AuthorsTrial> {
    let mut lane_risk = vec![0u32; g.lane_count() + 1];
    let mut visited: Vec<LaneNo> = Vec::new();
    let first = get_taskplan(lib, req, req.start, &visited, &lane_risk, w)?;
    let (mut site, mut flags, mut milestones) = (first.lanes, first.merge, first.milestones);
    let mut at = 0usize;
    let mut t = AuthorsTrial {
        cost: 0,
        pref: 0,
        collided: false,
        jams: 0,
        collisions: 0,
        replans: 0,
        stalled: false,
    };
    let mut moves = 0u32;
    let mut curr = site[0];
    let mut flag = flags[0];
    // take_action: drop the head of the site, enter the next lane, record a milestone visit.
    let advance = |site: &[LaneNo],
                   flags: &[bool],
                   at: &mut usize,
                   milestones: &[LaneNo],
                   visited: &mut Vec<LaneNo>,
                   t: &mut AuthorsTrial|
     -> (LaneNo, bool) {
        *at += 1;
        let l = site[*at];
        t.cost += g.cost(l);
        if milestones.contains(&l) && l != req.start && l != req.home {
            visited.push(l);
        }
        (l, flags[*at])
    };
    while curr != req.home {
        if moves >= MAX_LANE_MOVES {
            t.stalled = true;
            break;
        }
        if !flag {
            (curr, flag) = advance(&site, &flags, &mut at, &milestones, &mut visited, &mut t);
            moves += 1;
            continue;
        }
        let jam = rng.choice(&[lambda, 1.0 - lambda]) == 0;
        if jam {
            t.jams += 1;
        }
        lane_risk[curr as usize] = per.perceive(jam, rng);
        t.replans += 1;
        if let Some(p) = get_taskplan(lib, req, curr, &visited, &lane_risk, w) {
            (site, flags, milestones) = (p.lanes, p.merge, p.milestones);
            at = 0;
        }
        flag = flags[at];
        if flag {
            if jam {
                t.collisions += 1;
            }
            (curr, flag) = advance(&site, &flags, &mut at, &milestones, &mut visited, &mut t);
            moves += 1;
        }
    }
    t.collided = t.collisions > 0;
    t.pref = visited_penalty(req, &visited, req.penalty);
    Some(t)
}
