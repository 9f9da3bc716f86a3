//! A* over the lane graph: the connecting lanes a turn or a straight crosses its junction on (cost:
//! metres of lane; heuristic: straight-line distance, so the search is exact).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use crate::map::geometry::dist;
use crate::map::{LaneGraph, LaneIdx};

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f32,
    g: f32,
    lane: LaneIdx,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f, ties on lane index for a stable order.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.lane.cmp(&self.lane))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A* from the exit of lane `from` to lane `to` through junction lanes only: the lanes entered after
/// `from` (ending with `to`) and their length (m). `None` when no junction path joins them.
pub fn junction_path(graph: &LaneGraph, from: LaneIdx, to: LaneIdx) -> Option<(Vec<LaneIdx>, f32)> {
    let lanes = &graph.lanes;
    let goal_start = lanes[to].centre.point_at(0.0);
    let h = |l: LaneIdx| {
        let c = &lanes[l].centre;
        dist(c.point_at(c.length()), goal_start) + lanes[to].length
    };
    let mut best: HashMap<LaneIdx, (f32, LaneIdx)> = HashMap::new();
    let mut open = BinaryHeap::new();
    for &s in &lanes[from].successors {
        let g = lanes[s].length;
        if best.get(&s).is_none_or(|b| g < b.0) {
            best.insert(s, (g, from));
            open.push(Open {
                f: if s == to { g } else { g + h(s) },
                g,
                lane: s,
            });
        }
    }
    while let Some(Open { g, lane, .. }) = open.pop() {
        if best.get(&lane).is_some_and(|b| g > b.0) {
            continue;
        }
        if lane == to {
            let mut path = vec![to];
            let mut at = to;
            while let Some(&(_, prev)) = best.get(&at) {
                if prev == from {
                    break;
                }
                path.push(prev);
                at = prev;
            }
            path.reverse();
            return Some((path, g));
        }
        if lanes[lane].junction.is_none() {
            // Only junction lanes lie between the two lanes of one behavior.
            continue;
        }
        for &s in &lanes[lane].successors {
            let gs = g + lanes[s].length;
            if best.get(&s).is_none_or(|b| gs < b.0) {
                best.insert(s, (gs, lane));
                open.push(Open {
                    f: if s == to { gs } else { gs + h(s) },
                    g: gs,
                    lane: s,
                });
            }
        }
    }
    None
}
