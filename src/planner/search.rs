//! An exact search over the behavior layer's own model, for the simulations' inner loop: the same
//! behaviors and preconditions as `behaviors.lp` over the same facts (`src/map/facts.rs`), the same
//! horizons (12, then 24, then [`super::Solver::max_horizon`]), the same lexicographic objective
//! (priority 1: metres of the lanes entered — rounded as the `length/2` facts are — + 25 per turn +
//! the risk price × risk %, or MINI's per-behavior cost + risk; priority 0: the fewest behaviors,
//! or MINI's metres) and the same `first`/`notfirst` constraints. A shortest-path search over
//! (lane, behaviors so far) finds the optimum — A* on a riskless lower bound per goal, with ties
//! broken as Dijkstra's would be; it is a simple path, as the ASP program requires, because
//! removing a cycle never raises the cost and always lowers the behavior count. A test checks it
//! against clingo's optimum on many legs and estimates.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};

use super::vocab::{
    deepen, risk_percent, Behavior, FirstStep, Objective, SolveError, Step, TURN_COST,
};
use crate::map::facts::{links, Link};
use crate::map::{LaneGraph, LaneIdx};

/// What a search knows of one state `(lane, behaviors so far)`.
#[derive(Debug, Clone, Copy)]
struct StateEntry {
    /// The search that last reached it: an entry of an earlier search counts as unreached, so
    /// the buffers are never cleared.
    search: u64,
    /// Its best cost there: (priority 1, priority 0).
    cost: (u64, u64),
    /// The lane it was reached from (`None` at the start) and the behavior that took it there.
    from: Option<LaneIdx>,
    /// The behavior from `from`.
    behavior: Behavior,
}

impl StateEntry {
    /// An entry no search has reached.
    const UNREACHED: StateEntry = StateEntry {
        search: 0,
        cost: (0, 0),
        from: None,
        behavior: Behavior::Stop,
    };
}

/// A search's buffers, kept per thread between searches (the simulations run thousands).
#[derive(Default)]
struct Scratch {
    /// Per state `(lane, behaviors so far)`.
    states: Vec<StateEntry>,
    /// This search's number.
    search: u64,
    /// Open states by cost.
    heap: BinaryHeap<Reverse<(u64, u64, usize, LaneIdx)>>,
}

impl Scratch {
    /// Starts a new search over `size` states from state `start` (at no cost): every state of
    /// earlier searches counts as unreached, with no clearing.
    fn start(&mut self, size: usize, start: usize) {
        self.search += 1;
        if self.states.len() < size {
            self.states.resize(size, StateEntry::UNREACHED);
        }
        self.heap.clear();
        self.states[start] = StateEntry {
            search: self.search,
            ..StateEntry::UNREACHED
        };
    }

    /// The best cost of state `s` in this search, if reached.
    fn best(&self, s: usize) -> Option<(u64, u64)> {
        let e = self.states[s];
        (e.search == self.search).then_some(e.cost)
    }

    /// Offers state `s` the cost `cost`, through `behavior` from `lane` (whose state one behavior
    /// earlier is `state_of(lane)`): a lower cost takes the state, which must then be opened
    /// (`true`); an equal one keeps the cheaper, then lower-numbered, lane it came from.
    fn offer(
        &mut self,
        s: usize,
        cost: (u64, u64),
        lane: LaneIdx,
        behavior: Behavior,
        state_of: impl Fn(LaneIdx) -> usize,
    ) -> bool {
        match self.best(s) {
            Some(b) if b < cost => false,
            Some(b) if b == cost => {
                // A state reached at k + 1 ≥ 1 behaviors was reached from a lane.
                let prev = self.states[s].from.expect("reached from a lane");
                let prev_cost = self.best(state_of(prev)).expect("reached");
                let here = self.best(state_of(lane)).expect("reached");
                if (here, lane) < (prev_cost, prev) {
                    self.states[s].from = Some(lane);
                    self.states[s].behavior = behavior;
                }
                false
            }
            _ => {
                self.states[s] = StateEntry {
                    search: self.search,
                    cost,
                    from: Some(lane),
                    behavior,
                };
                true
            }
        }
    }

    /// The plan that reaches `to` after `k` behaviors, read back along the back pointers.
    fn back_track(
        &self,
        to: LaneIdx,
        k: usize,
        idx: impl Fn(LaneIdx, usize) -> usize,
    ) -> Vec<Step> {
        plan_back_from(to, k, |lane, at| {
            let StateEntry { from, behavior, .. } = self.states[idx(lane, at)];
            let prev = from.expect("a state after the first behavior was reached from a lane");
            (prev, behavior)
        })
    }
}

/// The plan that reaches `to` after `k` behaviors, from each state's back pointer
/// (`back(lane, behaviors so far)`: the lane it came from and the behavior that took it there),
/// closed by parking at `to`.
fn plan_back_from(
    to: LaneIdx,
    k: usize,
    back: impl Fn(LaneIdx, usize) -> (LaneIdx, Behavior),
) -> Vec<Step> {
    let mut steps = Vec::with_capacity(k + 1);
    let (mut lane, mut at) = (to, k);
    while at > 0 {
        let (prev, behavior) = back(lane, at);
        steps.push(Step {
            behavior,
            from: prev,
            to: lane,
        });
        lane = prev;
        at -= 1;
    }
    steps.reverse();
    steps.push(Step {
        behavior: Behavior::Park,
        from: to,
        to,
    });
    steps
}

/// One leg to search, fixed over its horizons: from and to which lane, μ per merge, the
/// objective and the constraint on its first behavior.
#[derive(Clone, Copy)]
struct Leg<'a> {
    /// The lane it starts in.
    from: LaneIdx,
    /// The lane it ends in.
    to: LaneIdx,
    /// μ per merge.
    safety: &'a BTreeMap<(LaneIdx, LaneIdx), f64>,
    /// What it minimises.
    objective: Objective,
    /// What its first behavior must do, if anything.
    first: Option<FirstStep>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The behaviors available from each lane, as the ASP program's `can/3`.
#[derive(Debug, Clone)]
pub struct BehaviorGraph {
    /// `moves[l]`: `(behavior, lane entered)` from lane `l` (empty for junction lanes).
    moves: Vec<Vec<(Behavior, LaneIdx)>>,
    /// Lane lengths rounded to whole metres, as the `length/2` facts.
    metres: Vec<u64>,
    /// Whether a lane is a `lane/1` fact (outside junctions).
    planned: Vec<bool>,
    /// Per goal and objective, each lane's lower bound on the cost still to pay (A*'s
    /// heuristic), computed on first use.
    bounds: BoundCache,
}

/// Which lower bound: per goal lane, for the distance objective or for MINI's per-behavior cost.
type BoundKey = (LaneIdx, Option<u32>);

/// Lower bounds by goal and objective, shared between threads; a clone starts empty.
#[derive(Default)]
struct BoundCache(std::sync::Mutex<std::collections::HashMap<BoundKey, std::sync::Arc<Vec<u64>>>>);

impl Clone for BoundCache {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for BoundCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BoundCache")
    }
}

impl BehaviorGraph {
    /// The behaviors of a lane graph.
    pub fn new(graph: &LaneGraph) -> Self {
        let n = graph.lanes.len();
        let mut moves = vec![Vec::new(); n];
        for (lane, left) in graph.merge_pairs() {
            moves[lane.index()].push((Behavior::MergeLeft, left));
        }
        // rightof is leftof read the other way round.
        for (lane, left) in graph.merge_pairs() {
            moves[left.index()].push((Behavior::MergeRight, lane));
        }
        for (a, b, link) in links(graph) {
            let behavior = match link {
                Link::LeftTurn => Behavior::TurnLeft,
                Link::RightTurn => Behavior::TurnRight,
                Link::PassSignal | Link::Next => Behavior::GoStraight,
            };
            if !moves[a.index()].contains(&(behavior, b)) {
                moves[a.index()].push((behavior, b));
            }
        }
        Self {
            moves,
            metres: graph
                .lanes
                .iter()
                .map(|l| l.length.round() as u64)
                .collect(),
            planned: graph.lanes.iter().map(|l| l.junction.is_none()).collect(),
            bounds: BoundCache::default(),
        }
    }

    /// The behaviors available from lane `from`: `(behavior, lane entered)`, merges first.
    pub fn moves(&self, from: LaneIdx) -> &[(Behavior, LaneIdx)] {
        &self.moves[from.index()]
    }

    /// Fewest behaviors from `from` to each lane (`u32::MAX` where none leads).
    pub fn steps_from(&self, from: LaneIdx) -> Vec<u32> {
        let mut steps = vec![u32::MAX; self.moves.len()];
        steps[from.index()] = 0;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(l) = queue.pop_front() {
            for &(_, next) in &self.moves[l.index()] {
                if steps[next.index()] == u32::MAX {
                    steps[next.index()] = steps[l.index()] + 1;
                    queue.push_back(next);
                }
            }
        }
        steps
    }

    /// Fewest behaviors from each lane to `to` (`u32::MAX` where none leads there).
    pub fn steps_to(&self, to: LaneIdx) -> Vec<u32> {
        let mut into: Vec<Vec<LaneIdx>> = vec![Vec::new(); self.moves.len()];
        for (l, moves) in self.moves.iter().enumerate() {
            for &(_, next) in moves {
                into[next.index()].push(LaneIdx::new(l));
            }
        }
        let mut steps = vec![u32::MAX; self.moves.len()];
        steps[to.index()] = 0;
        let mut queue = std::collections::VecDeque::from([to]);
        while let Some(l) = queue.pop_front() {
            for &prev in &into[l.index()] {
                if steps[prev.index()] == u32::MAX {
                    steps[prev.index()] = steps[l.index()] + 1;
                    queue.push_back(prev);
                }
            }
        }
        steps
    }

    /// The optimal plan from `from` to `to` (see the module doc); `safety` holds μ per merge.
    pub fn search(
        &self,
        from: LaneIdx,
        to: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
        first: Option<FirstStep>,
        max_horizon: u32,
    ) -> Result<Vec<Step>, SolveError> {
        let leg = Leg {
            from,
            to,
            safety,
            objective,
            first,
        };
        deepen(from, to, max_horizon, |horizon| {
            Ok(self.search_within(&leg, horizon))
        })
    }

    /// The ASP program's value of a plan: `(priority 1, priority 0)` summed over its behaviors.
    pub fn value(
        &self,
        plan: &[Step],
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
    ) -> (u64, u64) {
        plan.iter()
            .filter(|s| !matches!(s.behavior, Behavior::Park | Behavior::Stop))
            .map(|s| self.step_cost(s.behavior, s.from, s.to, safety, objective))
            .fold((0, 0), |a, c| (a.0 + c.0, a.1 + c.1))
    }

    /// `(priority 1, priority 0)` cost of one behavior from `at` into `next`.
    fn step_cost(
        &self,
        behavior: Behavior,
        at: LaneIdx,
        next: LaneIdx,
        safety: &BTreeMap<(LaneIdx, LaneIdx), f64>,
        objective: Objective,
    ) -> (u64, u64) {
        let merge = behavior.is_merge();
        let risk = if merge {
            safety
                .get(&(at, next))
                .map_or(0, |&mu| risk_percent(mu) as u64)
        } else {
            0
        };
        let metres = if merge { 0 } else { self.metres[next.index()] };
        let turn = matches!(behavior, Behavior::TurnLeft | Behavior::TurnRight);
        match objective {
            Objective::Distance { risk_per_percent } => (
                metres
                    + if turn { u64::from(TURN_COST) } else { 0 }
                    + risk_per_percent as u64 * risk,
                1,
            ),
            Objective::Behaviors {
                per_behavior,
                risk_per_percent,
            } => (per_behavior as u64 + risk_per_percent as u64 * risk, metres),
        }
    }

    /// The behaviors open from state `(lane, k)` of a leg from `from`, each with the lane it
    /// enters, in [`BehaviorGraph::moves`] order: into a planned lane other than `from` (a plan
    /// is a simple path), and at `k = 0` only where `first` allows. The search and its test's
    /// reference expand states by this one rule.
    fn expansions(
        &self,
        lane: LaneIdx,
        k: usize,
        from: LaneIdx,
        first: Option<FirstStep>,
    ) -> impl Iterator<Item = (Behavior, LaneIdx)> + '_ {
        self.moves[lane.index()]
            .iter()
            .copied()
            .filter(move |&(_, next)| {
                next != from
                    && self.planned[next.index()]
                    && !(k == 0 && first.is_some_and(|f| !f.allows(next)))
            })
    }

    /// Per lane, a lower bound on the priority-1 cost from it to `to` (`u64::MAX` where `to`
    /// cannot be reached): the distance objective's metres and turns without risk (risk only
    /// adds), or MINI's per-behavior cost times the fewest behaviors. Consistent — no behavior
    /// costs less than the drop of the bound across it — so A* on it finds Dijkstra's optimum.
    fn lower_bounds(&self, to: LaneIdx, objective: Objective) -> std::sync::Arc<Vec<u64>> {
        let key = match objective {
            Objective::Distance { .. } => (to, None),
            Objective::Behaviors { per_behavior, .. } => (to, Some(per_behavior)),
        };
        if let Some(b) = self.bounds.0.lock().expect("bounds").get(&key) {
            return b.clone();
        }
        let n = self.moves.len();
        let mut into: Vec<Vec<(Behavior, LaneIdx)>> = vec![Vec::new(); n];
        for (l, moves) in self.moves.iter().enumerate() {
            for &(behavior, next) in moves {
                if self.planned[next.index()] {
                    into[next.index()].push((behavior, LaneIdx::new(l)));
                }
            }
        }
        let riskless = match objective {
            Objective::Distance { .. } => Objective::Distance {
                risk_per_percent: 0,
            },
            Objective::Behaviors { per_behavior, .. } => Objective::Behaviors {
                per_behavior,
                risk_per_percent: 0,
            },
        };
        let none = BTreeMap::new();
        let mut bound = vec![u64::MAX; n];
        bound[to.index()] = 0;
        let mut heap = BinaryHeap::from([Reverse((0u64, to))]);
        while let Some(Reverse((c, lane))) = heap.pop() {
            if c != bound[lane.index()] {
                continue;
            }
            for &(behavior, prev) in &into[lane.index()] {
                let d = self.step_cost(behavior, prev, lane, &none, riskless).0;
                if c + d < bound[prev.index()] {
                    bound[prev.index()] = c + d;
                    heap.push(Reverse((c + d, prev)));
                }
            }
        }
        let bound = std::sync::Arc::new(bound);
        self.bounds
            .0
            .lock()
            .expect("bounds")
            .insert(key, bound.clone());
        bound
    }

    fn search_within(&self, leg: &Leg<'_>, horizon: u32) -> Option<Vec<Step>> {
        if !self.planned[leg.from.index()] {
            return None;
        }
        SCRATCH.with_borrow_mut(|scratch| self.search_in(scratch, leg, horizon))
    }

    /// [`BehaviorGraph::search_within`] on reused buffers.
    ///
    /// A state `(lane, k)` is skipped when the same lane was reached in at most `k` behaviors at
    /// no higher cost: every continuation of it is open to that one (as much horizon left or
    /// more) at no higher cost, so it is on no optimal plan with the fewest behaviors — the plan
    /// returned, its value and its back pointers are those of the search without the rule.
    fn search_in(&self, scratch: &mut Scratch, leg: &Leg<'_>, horizon: u32) -> Option<Vec<Step>> {
        let Leg {
            from,
            to,
            safety,
            objective,
            first,
        } = *leg;
        let n = self.moves.len();
        let h = horizon as usize;
        let bound = self.lower_bounds(to, objective);
        if bound[from.index()] == u64::MAX {
            return None;
        }
        // State (lane, behaviors so far); cost (priority 1, priority 0); back pointers. Open
        // states are ordered by cost plus the lower bound still to pay (A*), then behaviors,
        // then lane; on a tie of cost a state keeps the cheaper, then lower-numbered, lane it
        // came from — the order in which Dijkstra would have reached it first.
        let idx = |lane: LaneIdx, k: usize| lane.index() * (h + 1) + k;
        scratch.start(n * (h + 1), idx(from, 0));
        scratch
            .heap
            .push(Reverse((bound[from.index()], 0u64, 0usize, from)));
        let mut found: Option<(u64, u64, usize)> = None;
        while let Some(Reverse((e1, e0, k, lane))) = scratch.heap.pop() {
            let Some((c1, c0)) = scratch.best(idx(lane, k)) else {
                continue;
            };
            if (c1 + bound[lane.index()], c0) != (e1, e0) {
                continue; // reached more cheaply since this entry was pushed
            }
            if let Some((f1, f0, _)) = found {
                if (e1, e0) >= (f1, f0) {
                    break;
                }
            }
            if lane == to {
                found = Some((c1, c0, k));
                continue;
            }
            if k == h {
                continue;
            }
            for (behavior, next) in self.expansions(lane, k, from, first) {
                if bound[next.index()] == u64::MAX {
                    continue;
                }
                let (d1, d0) = self.step_cost(behavior, lane, next, safety, objective);
                let cost = (c1 + d1, c0 + d0);
                let s = idx(next, k + 1);
                let dominated =
                    (idx(next, 0)..s).any(|e| scratch.best(e).is_some_and(|b| b <= cost));
                if !dominated && scratch.offer(s, cost, lane, behavior, |l| idx(l, k)) {
                    scratch
                        .heap
                        .push(Reverse((cost.0 + bound[next.index()], cost.1, k + 1, next)));
                }
            }
        }
        let (_, _, k) = found?;
        Some(scratch.back_track(to, k, idx))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The search before A* and the dominance rule: plain Dijkstra over (lane, behaviors so
    /// far), fresh buffers — the reference the search must match plan for plan, ties included.
    fn dijkstra(g: &BehaviorGraph, leg: &Leg<'_>, horizon: u32) -> Option<Vec<Step>> {
        let Leg {
            from,
            to,
            safety,
            objective,
            first,
        } = *leg;
        let n = g.moves.len();
        let h = horizon as usize;
        // State (lane, behaviors so far); cost (priority 1, priority 0); back pointers.
        let idx = |lane: LaneIdx, k: usize| lane.index() * (h + 1) + k;
        let mut best: Vec<Option<(u64, u64)>> = vec![None; n * (h + 1)];
        let mut back: Vec<Option<(LaneIdx, Behavior)>> = vec![None; n * (h + 1)];
        let mut heap = BinaryHeap::new();
        if !g.planned[from.index()] {
            return None;
        }
        best[idx(from, 0)] = Some((0, 0));
        heap.push(Reverse((0u64, 0u64, 0usize, from)));
        let mut found: Option<(u64, u64, usize)> = None;
        while let Some(Reverse((c1, c0, k, lane))) = heap.pop() {
            if best[idx(lane, k)] != Some((c1, c0)) {
                continue;
            }
            if let Some((f1, f0, _)) = found {
                if (c1, c0) >= (f1, f0) {
                    break;
                }
            }
            if lane == to {
                found = Some((c1, c0, k));
                continue;
            }
            if k == h {
                continue;
            }
            for (behavior, next) in g.expansions(lane, k, from, first) {
                let (d1, d0) = g.step_cost(behavior, lane, next, safety, objective);
                let cost = (c1 + d1, c0 + d0);
                let s = idx(next, k + 1);
                if best[s].is_none_or(|b| cost < b) {
                    best[s] = Some(cost);
                    back[s] = Some((lane, behavior));
                    heap.push(Reverse((cost.0, cost.1, k + 1, next)));
                }
            }
        }
        let (_, _, k) = found?;
        Some(plan_back_from(to, k, |lane, at| {
            back[idx(lane, at)].expect("a reached state has a back pointer")
        }))
    }

    /// On random legs of the built-in town, random estimates, both objectives and first-step
    /// constraints, the search returns exactly the reference's plan (not only its value).
    #[test]
    fn the_search_returns_dijkstras_plans() {
        let map = crate::map::Map::builtin();
        let g = BehaviorGraph::new(&map.graph);
        let planned: Vec<LaneIdx> = (0..g.moves.len())
            .filter(|&l| g.planned[l])
            .map(LaneIdx::new)
            .collect();
        let merges: Vec<(LaneIdx, LaneIdx)> = planned
            .iter()
            .flat_map(|&l| {
                g.moves[l.index()]
                    .iter()
                    .filter(|m| m.0.is_merge())
                    .map(move |m| (l, m.1))
            })
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut compared = 0;
        for case in 0..400 {
            let from = planned[rng.random_range(0..planned.len())];
            let to = planned[rng.random_range(0..planned.len())];
            let mut safety: BTreeMap<(LaneIdx, LaneIdx), f64> = BTreeMap::new();
            for &m in &merges {
                if rng.random_bool(0.3) {
                    safety.insert(m, [0.0, 0.3, 0.5, 0.9, 0.995][rng.random_range(0..5)]);
                }
            }
            let objective = if case % 3 == 0 {
                Objective::Behaviors {
                    per_behavior: 80,
                    risk_per_percent: [0, 5, 150][rng.random_range(0..3)],
                }
            } else {
                Objective::Distance {
                    risk_per_percent: [5, 20, 150, 500][rng.random_range(0..4)],
                }
            };
            let first = match (case % 4, g.moves[from.index()].first()) {
                (1, Some(&(_, l))) => Some(FirstStep::Enter(l)),
                (2, Some(&(_, l))) => Some(FirstStep::Avoid(l)),
                _ => None,
            };
            let horizon = [4, 12, 24][case % 3];
            let leg = Leg {
                from,
                to,
                safety: &safety,
                objective,
                first,
            };
            let expected = dijkstra(&g, &leg, horizon);
            let got = g.search_within(&leg, horizon);
            assert_eq!(
                got, expected,
                "case {case}: {from} → {to} at {horizon}, {objective:?}, {first:?}"
            );
            compared += usize::from(expected.is_some());
        }
        assert!(compared > 200, "{compared} legs with a plan");
    }
}
