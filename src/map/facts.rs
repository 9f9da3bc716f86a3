//! ASP facts of a lane graph, for the behavior layer's clingo program.
//!
//! Predicates (lane names are `l<index>` atoms):
//! - `lane(L).` every driving lane outside junctions;
//! - `length(L, M).` its length, whole metres;
//! - `leftof(L2, L1).` L2 is the same-direction neighbour on the left of L1 (same lane section),
//!   both long enough to merge on ([`super::graph::MIN_MERGE_LANE_M`]);
//! - `lturn(L1, L2).` / `rturn(L1, L2).` from L1 a left / right turn through a junction ends on L2;
//! - `passsignal(L1, L2).` from L1 straight across a junction onto L2;
//! - `next(L1, L2).` L2 continues L1 directly, without a junction (a road or section boundary).

use std::collections::BTreeSet;

use super::graph::{LaneGraph, LaneIdx, Turn};

/// A connection between two non-junction lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Link {
    /// Straight continuation without a junction.
    Next,
    /// Straight across a junction.
    PassSignal,
    /// Left turn through a junction.
    LeftTurn,
    /// Right turn through a junction.
    RightTurn,
}

/// Every (from, to, link) between lanes outside junctions, following junction lanes through.
pub fn links(graph: &LaneGraph) -> BTreeSet<(LaneIdx, LaneIdx, Link)> {
    let mut out = BTreeSet::new();
    for lane in graph.lanes.iter().filter(|l| l.junction.is_none()) {
        for &s in &lane.successors {
            let succ = &graph.lanes[s];
            match succ.turn {
                None => {
                    out.insert((lane.id, s, Link::Next));
                }
                Some(_) => {
                    // Walk through chained junction lanes to the first lane outside the junction
                    // (however many lane sections the connecting road has: Town05's have up to
                    // ten, some a few centimetres long).
                    let mut frontier = vec![s];
                    let mut seen = BTreeSet::from([s]);
                    while let Some(j) = frontier.pop() {
                        for &k in &graph.lanes[j].successors {
                            if graph.lanes[k].junction.is_none() {
                                // Classify by the heading change from this lane's exit to the entry
                                // of the lane after the junction.
                                let delta = graph.lanes[k].centre.end_headings().0
                                    - lane.centre.end_headings().1;
                                let link = match Turn::from_heading_change(delta) {
                                    Turn::Straight => Link::PassSignal,
                                    Turn::Left => Link::LeftTurn,
                                    Turn::Right => Link::RightTurn,
                                };
                                out.insert((lane.id, k, link));
                            } else if seen.insert(k) {
                                frontier.push(k);
                            }
                        }
                    }
                }
            }
        }
    }
    out
}

/// A lane's constant in the ASP programs: `l<index>`.
pub fn lane_atom(lane: LaneIdx) -> String {
    format!("l{lane}")
}

/// The lane a constant of the ASP programs names ([`lane_atom`]); `None` for any other name.
pub fn lane_of_atom(name: &str) -> Option<LaneIdx> {
    name.strip_prefix('l')
        .and_then(|index| index.parse().ok())
        .map(LaneIdx::new)
}

/// The facts as clingo source text, one fact a line, in a stable order.
pub fn asp_facts(graph: &LaneGraph) -> String {
    asp_fact_lines(graph)
        .into_iter()
        .map(|(_, line)| line)
        .collect()
}

/// The facts of [`asp_facts`], each line (with its newline) beside the lanes it names, in the
/// same order: a program can keep only the facts of the lanes it needs.
pub fn asp_fact_lines(graph: &LaneGraph) -> Vec<(Vec<LaneIdx>, String)> {
    let mut out = Vec::new();
    for lane in graph.lanes.iter().filter(|l| l.junction.is_none()) {
        out.push((
            vec![lane.id],
            format!(
                "lane({a}). length({a}, {}).\n",
                lane.length.round() as i64,
                a = lane_atom(lane.id),
            ),
        ));
        // Only where a merge fits ([`LaneGraph::merge_pairs`]).
        if let Some(left) = lane.left.filter(|&left| graph.merge_fits(lane.id, left)) {
            out.push((
                vec![left, lane.id],
                format!("leftof({}, {}).\n", lane_atom(left), lane_atom(lane.id)),
            ));
        }
    }
    for (a, b, link) in links(graph) {
        let pred = match link {
            Link::Next => "next",
            Link::PassSignal => "passsignal",
            Link::LeftTurn => "lturn",
            Link::RightTurn => "rturn",
        };
        out.push((
            vec![a, b],
            format!("{pred}({}, {}).\n", lane_atom(a), lane_atom(b)),
        ));
    }
    out
}
