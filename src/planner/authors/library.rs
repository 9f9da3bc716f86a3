//! The leg library: every plan of at most `horizon` actions between two milestone lanes, listed in
//! a fixed order, as their `get_taskplan_library.py` builds it with clingo on their three ASP files.
//!
//! The semantics (their `rulesDriving.asp` and `problem.asp`, enumerated with `-n 0`, no
//! optimisation): one action a step until the car is on the destination lane at a step > 0; a leg
//! stops at its first arrival; a lane change followed at once by the opposite change is no plan; a
//! lane change may reach the destination only as the first action; there is no simple-path rule
//! (584 of their 2,426 plans revisit a lane); a leg from a lane to itself has no plan. The depth-first
//! [`enumerate`] tries the actions in [`Action::DFS_ORDER`], which gives the same set of plans as
//! their library for all 27 pairs of the fixed request, in an order of our own.
//!
//! Which plan is listed first matters (the selector of [`super::select`] falls back to the first
//! candidate and keeps the earlier of equal ones), so a [`LegOrder`] file can impose another order:
//! `scripts/authors-leg-order.py` writes one from a clone of the authors' repository. It must list,
//! per pair, exactly the enumerated plans.
//!
//! Plan cost (their `get_taskplan_library.py`): Σ cost of every lane of the plan (first and last
//! included) − the cost of each lane a lane change starts from + `turn_cost` per turn.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::graph::{Action, AuthorsGraph, AuthorsRequest, LaneNo};

/// One leg plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegPlan {
    /// The lanes, from the source to the destination (one more than the actions).
    pub lanes: Vec<LaneNo>,
    /// Per lane, whether a lane change (a merge) starts from it; the last is always `false`.
    pub merge: Vec<bool>,
    /// Turns taken.
    pub turns: u32,
    /// Planning cost (≈ m, see the module doc).
    pub cost: u32,
}

impl LegPlan {
    /// The lanes merges start from, in order.
    pub fn merge_sources(&self) -> impl Iterator<Item = LaneNo> + '_ {
        self.lanes
            .iter()
            .zip(&self.merge)
            .filter(|(_, &m)| m)
            .map(|(&l, _)| l)
    }

    fn from_actions(g: &AuthorsGraph, lanes: &[LaneNo], actions: &[Action]) -> Self {
        let mut merge: Vec<bool> = actions.iter().map(|a| a.is_change()).collect();
        merge.push(false);
        let turns = actions.iter().filter(|a| a.is_turn()).count() as u32;
        let cost = lanes
            .iter()
            .zip(&merge)
            .filter(|(_, &m)| !m)
            .map(|(&l, _)| g.cost(l))
            .sum::<u32>()
            + g.turn_cost * turns;
        Self {
            lanes: lanes.to_vec(),
            merge,
            turns,
            cost,
        }
    }
}

/// Every leg plan from `from` to `to` (see the module doc), depth first in
/// [`Action::DFS_ORDER`]; empty when `from == to`.
pub fn enumerate(g: &AuthorsGraph, from: LaneNo, to: LaneNo) -> Vec<LegPlan> {
    fn go(
        g: &AuthorsGraph,
        to: LaneNo,
        lanes: &mut Vec<LaneNo>,
        actions: &mut Vec<Action>,
        out: &mut Vec<LegPlan>,
    ) {
        let i = actions.len();
        let cur = *lanes.last().expect("a lane");
        if i > 0 && cur == to {
            // A lane change may reach the goal only as the first action.
            if !(actions[i - 1].is_change() && i > 1) {
                out.push(LegPlan::from_actions(g, lanes, actions));
            }
            return;
        }
        if i as u32 == g.horizon {
            return;
        }
        let undo = actions.last().and_then(|a| a.opposite_change());
        for a in Action::DFS_ORDER {
            if Some(a) == undo {
                continue;
            }
            if let Some(nx) = g.step(cur, a) {
                lanes.push(nx);
                actions.push(a);
                go(g, to, lanes, actions, out);
                lanes.pop();
                actions.pop();
            }
        }
    }
    let mut out = Vec::new();
    if from != to && g.has_lane(from) && g.has_lane(to) {
        go(g, to, &mut vec![from], &mut Vec::new(), &mut out);
    }
    out
}

/// The (source, destination) pairs of a request's library, in the order of their
/// `get_taskplan_library.py` (permutations of start, school, gas 1, gas 2, grocery 1, grocery 2,
/// home; the start is never a destination, home never a source, the two gas stations and the two
/// grocery stores never paired with each other): 27 pairs.
pub fn request_pairs(req: &AuthorsRequest) -> Vec<(LaneNo, LaneNo)> {
    let seq = [
        req.start,
        req.school,
        req.gas[0],
        req.gas[1],
        req.grocery[0],
        req.grocery[1],
        req.home,
    ];
    let same_kind = |a: LaneNo, b: LaneNo| {
        (req.gas.contains(&a) && req.gas.contains(&b))
            || (req.grocery.contains(&a) && req.grocery.contains(&b))
    };
    let mut out = Vec::new();
    for &x in &seq {
        for &y in &seq {
            if x == y || y == req.start || x == req.home || same_kind(x, y) {
                continue;
            }
            if !out.contains(&(x, y)) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Leg plans of many pairs, enumerated once each (for random requests, which share pairs).
#[derive(Debug, Default)]
pub struct LegCache {
    legs: HashMap<(LaneNo, LaneNo), Arc<Vec<LegPlan>>>,
}

impl LegCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The plans of `from → to`, enumerated on first use.
    pub fn get(&mut self, g: &AuthorsGraph, from: LaneNo, to: LaneNo) -> Arc<Vec<LegPlan>> {
        self.legs
            .entry((from, to))
            .or_insert_with(|| Arc::new(enumerate(g, from, to)))
            .clone()
    }
}

/// The leg library of one request: the plans of each of its pairs, in order.
#[derive(Debug, Clone)]
pub struct Library {
    legs: HashMap<(LaneNo, LaneNo), Arc<Vec<LegPlan>>>,
}

impl Library {
    /// The library of `req` in the enumerator's order.
    pub fn build(g: &AuthorsGraph, req: &AuthorsRequest) -> Self {
        Self::build_cached(g, req, &mut LegCache::new())
    }

    /// The library of `req`, taking the plans from `cache`.
    pub fn build_cached(g: &AuthorsGraph, req: &AuthorsRequest, cache: &mut LegCache) -> Self {
        let legs = request_pairs(req)
            .into_iter()
            .map(|(x, y)| ((x, y), cache.get(g, x, y)))
            .collect();
        Self { legs }
    }

    /// The library of `req` in the order of `order`, which must list, for every pair with plans,
    /// exactly the enumerated plans (each once).
    pub fn with_order(
        g: &AuthorsGraph,
        req: &AuthorsRequest,
        order: &LegOrder,
    ) -> Result<Self, LegOrderError> {
        let bad = |reason: String| LegOrderError::Mismatch {
            path: order.path.clone(),
            reason,
        };
        let mut legs = HashMap::new();
        for (x, y) in request_pairs(req) {
            let plans = enumerate(g, x, y);
            let listed = order.plans.get(&(x, y)).map_or(&[][..], |v| &v[..]);
            let mut by_lanes: HashMap<&[LaneNo], &LegPlan> =
                plans.iter().map(|p| (&p.lanes[..], p)).collect();
            if listed.len() != plans.len() {
                return Err(bad(format!(
                    "pair {x} {y}: lists {} plans, the enumeration has {}",
                    listed.len(),
                    plans.len()
                )));
            }
            let mut ordered = Vec::with_capacity(plans.len());
            for lanes in listed {
                match by_lanes.remove(&lanes[..]) {
                    Some(p) => ordered.push(p.clone()),
                    None => {
                        return Err(bad(format!(
                            "pair {x} {y}: plan {} is not an enumerated plan or is listed twice",
                            join(lanes)
                        )))
                    }
                }
            }
            legs.insert((x, y), Arc::new(ordered));
        }
        let wanted: HashSet<(LaneNo, LaneNo)> = request_pairs(req).into_iter().collect();
        if let Some(&(x, y)) = order.plans.keys().find(|p| !wanted.contains(p)) {
            return Err(bad(format!("pair {x} {y} is not a pair of the request")));
        }
        Ok(Self { legs })
    }

    /// The plans of `from → to`, in library order; empty for a pair the library does not hold.
    pub fn leg(&self, from: LaneNo, to: LaneNo) -> &[LegPlan] {
        self.legs.get(&(from, to)).map_or(&[], |v| &v[..])
    }

    /// Plans over all pairs.
    pub fn len(&self) -> usize {
        self.legs.values().map(|v| v.len()).sum()
    }

    /// Whether the library holds no plan.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

fn join(lanes: &[LaneNo]) -> String {
    lanes
        .iter()
        .map(|l| l.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A leg order file: per (source, destination) pair, its plans in the order to list them. One plan
/// a line, `src dst: lane lane …` (the lanes from `src` to `dst`); blank lines and lines starting
/// with `#` are skipped; lines of one pair keep their relative order.
#[derive(Debug, Clone)]
pub struct LegOrder {
    /// The file it was read from.
    pub path: PathBuf,
    plans: HashMap<(LaneNo, LaneNo), Vec<Vec<LaneNo>>>,
}

/// A leg order file that cannot be used. Each names the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum LegOrderError {
    /// The file could not be read.
    #[error("cannot read leg order file {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line is not `src dst: lane lane …`.
    #[error("leg order file {path}, line {line}: {reason}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file's plans are not a reordering of the enumerated ones.
    #[error("leg order file {path} is not a reordering of the enumerated leg plans: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        reason: String,
    },
}

impl LegOrder {
    /// Reads a leg order file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, LegOrderError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| LegOrderError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses leg order text; `path` labels errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, LegOrderError> {
        let mut plans: HashMap<(LaneNo, LaneNo), Vec<Vec<LaneNo>>> = HashMap::new();
        for (k, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let bad = |reason: String| LegOrderError::Syntax {
                path: path.to_owned(),
                line: k + 1,
                reason,
            };
            let (head, tail) = line
                .split_once(':')
                .ok_or_else(|| bad("expected `src dst: lane lane …`".into()))?;
            let num = |s: &str| {
                s.parse::<LaneNo>()
                    .map_err(|_| bad(format!("`{s}` is not a lane number")))
            };
            let head: Vec<LaneNo> = head.split_whitespace().map(num).collect::<Result<_, _>>()?;
            let lanes: Vec<LaneNo> = tail.split_whitespace().map(num).collect::<Result<_, _>>()?;
            let [x, y] = head[..] else {
                return Err(bad("expected two lanes before `:`".into()));
            };
            if lanes.len() < 2 || lanes[0] != x || lanes[lanes.len() - 1] != y {
                return Err(bad(format!("the plan must run from {x} to {y}")));
            }
            plans.entry((x, y)).or_default().push(lanes);
        }
        Ok(Self {
            path: path.to_owned(),
            plans,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enumeration_counts_of_the_fixed_request() {
        let g = AuthorsGraph::builtin();
        let n = |x, y| enumerate(&g, x, y).len();
        assert_eq!(n(37, 17), 80);
        assert_eq!(n(37, 107), 117);
        assert_eq!(n(107, 17), 152);
        assert_eq!(n(17, 138), 86);
        assert_eq!(n(138, 47), 82);
        assert_eq!(n(60, 47), 100);
        assert_eq!(n(17, 17), 0);
        let pairs = request_pairs(&g.request);
        assert_eq!(pairs.len(), 27);
        assert_eq!(Library::build(&g, &g.request).len(), 2426);
    }

    #[test]
    fn plans_follow_the_semantics() {
        let g = AuthorsGraph::builtin();
        for (x, y) in request_pairs(&g.request) {
            let plans = enumerate(&g, x, y);
            let distinct: HashSet<&Vec<LaneNo>> = plans.iter().map(|p| &p.lanes).collect();
            assert_eq!(distinct.len(), plans.len(), "{x} {y}");
            for p in &plans {
                assert!(p.lanes.len() as u32 <= g.horizon + 1);
                assert_eq!(p.lanes[0], x);
                assert_eq!(*p.lanes.last().unwrap(), y);
                assert!(!p.lanes[1..p.lanes.len() - 1].contains(&y));
                assert!(!p.merge.last().unwrap());
            }
        }
    }

    #[test]
    fn leg_costs_of_the_hand_examples() {
        let g = AuthorsGraph::builtin();
        let find = |x, y, lanes: &[LaneNo]| {
            enumerate(&g, x, y)
                .into_iter()
                .find(|p| p.lanes == lanes)
                .expect("enumerated")
        };
        let p = find(37, 17, &[37, 21, 25, 29, 127, 153, 17]);
        assert_eq!(p.cost, 412);
        let p = find(37, 107, &[37, 21, 22, 136, 135, 107]);
        assert_eq!(p.cost, 242);
        assert_eq!(p.merge_sources().collect::<Vec<_>>(), vec![21, 136]);
    }

    #[test]
    fn a_leg_order_reorders_and_is_checked() {
        let g = AuthorsGraph::builtin();
        let lib = Library::build(&g, &g.request);
        let mut text = String::from("# reversed\n");
        for (x, y) in request_pairs(&g.request) {
            for p in lib.leg(x, y).iter().rev() {
                text.push_str(&format!("{x} {y}: {}\n", join(&p.lanes)));
            }
        }
        let order = LegOrder::parse(&text, Path::new("rev.txt")).unwrap();
        let rev = Library::with_order(&g, &g.request, &order).unwrap();
        assert_eq!(rev.leg(37, 17)[0], *lib.leg(37, 17).last().unwrap());
        assert_eq!(rev.len(), 2426);
        // One plan dropped: refused, naming the file and the pair.
        let short: String = text.lines().skip(2).map(|l| format!("{l}\n")).collect();
        let order = LegOrder::parse(&short, Path::new("short.txt")).unwrap();
        let e = Library::with_order(&g, &g.request, &order).unwrap_err();
        assert!(e.to_string().contains("short.txt"), "{e}");
        // A plan that is not enumerated.
        let odd = text.replacen("37 17: 37", "37 17: 37 38", 1);
        let order = LegOrder::parse(&odd, Path::new("odd.txt")).unwrap();
        assert!(Library::with_order(&g, &g.request, &order).is_err());
        let e = LegOrder::parse("37 17 37 17\n", Path::new("s.txt")).unwrap_err();
        assert!(e.to_string().contains("s.txt, line 1"), "{e}");
    }
}
