//! The project's lane graph, baked from an imported OpenDRIVE network: driving lanes in their travel
//! direction, successors through junctions classified as straight / left / right, and left and right
//! neighbours within a lane section.

use std::collections::HashMap;

use serde::Serialize;

use super::geometry::{dist, wrap_angle, Centreline};

index_newtype! {
    /// A junction's place in [`LaneGraph::junction_ids`]: what the lanes of one junction share,
    /// compared as a number where right of way asks, per vehicle and substep, which lanes of a
    /// path lie in which junction.
    JunctionIdx of String
}

index_newtype! {
    /// A lane's place in [`LaneGraph::lanes`] (and in the per-lane tables built over it), written
    /// into the ASP facts and serialized as the bare number.
    LaneIdx of Lane
}

/// How a junction lane turns, from the heading change between its ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Turn {
    /// Less than 30° of heading change.
    Straight,
    /// Counter-clockwise by 30° or more.
    Left,
    /// Clockwise by 30° or more.
    Right,
}

/// Heading change (rad) below which a junction lane counts as straight.
pub const STRAIGHT_TOLERANCE_RAD: f32 = 30.0 * std::f32::consts::PI / 180.0;

impl Turn {
    /// Classifies a heading change `delta` (rad, counter-clockwise positive).
    pub fn from_heading_change(delta: f32) -> Self {
        let d = wrap_angle(delta);
        if d.abs() < STRAIGHT_TOLERANCE_RAD {
            Turn::Straight
        } else if d > 0.0 {
            Turn::Left
        } else {
            Turn::Right
        }
    }
}

/// One driving lane.
#[derive(Debug, Clone, Serialize)]
pub struct Lane {
    /// Index in [`LaneGraph::lanes`].
    pub id: LaneIdx,
    /// The OpenDRIVE `<road id>`.
    pub road: String,
    /// Zero-based lane-section index within the road.
    pub section: usize,
    /// The OpenDRIVE `<lane id>`: negative right of the reference line, positive left.
    pub od_lane: i32,
    /// The junction, when the lane belongs to a junction's connecting road (its `<junction id>`
    /// is [`LaneGraph::junction_ids`] there).
    pub junction: Option<JunctionIdx>,
    /// Centreline length (m).
    pub length: f32,
    /// Nominal width (m).
    pub width: f32,
    /// Centreline in the travel direction.
    pub centre: Centreline,
    /// Height of the road surface along the centreline: what tells a bridge from the street it
    /// crosses, which share the plane the world moves in.
    pub elevation: Elevation,
    /// For a junction lane, how it turns; `None` outside junctions.
    pub turn: Option<Turn>,
    /// Lanes reachable off the exit end.
    pub successors: Vec<LaneIdx>,
    /// Lanes that drive into this one.
    pub predecessors: Vec<LaneIdx>,
    /// The same-direction neighbour on the left, same lane section.
    pub left: Option<LaneIdx>,
    /// The same-direction neighbour on the right, same lane section.
    pub right: Option<LaneIdx>,
}

impl Lane {
    /// A short human name, `road:lane` (with `@section` when the road has several).
    pub fn name(&self) -> String {
        if self.section == 0 {
            format!("{}:{}", self.road, self.od_lane)
        } else {
            format!("{}@{}:{}", self.road, self.section, self.od_lane)
        }
    }
}

/// Height difference (m) between two road surfaces above which bodies on them are on different
/// levels (a bridge and the street under it) and cannot touch: a car is about 1.5 m tall and a
/// road bridge clears at least 4 m.
pub const LEVEL_SEPARATION_M: f32 = 3.0;

/// The height (m) of a lane's surface against arc length along its centreline, from the
/// importer's 3-D samples; one entry for a flat lane.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Elevation {
    /// `(arc length (m), height (m))`, ascending by arc length; at least one entry.
    samples: Vec<[f32; 2]>,
}

impl Elevation {
    /// The same height everywhere.
    pub fn flat(z: f32) -> Self {
        Self {
            samples: vec![[0.0, z]],
        }
    }

    /// The profile of 3-D samples `(point, height)` projected on `centre` (in any order and
    /// direction; samples closer than 1 cm of arc length merge). Flat (to 1 cm) becomes one entry.
    pub fn along(centre: &Centreline, samples: impl IntoIterator<Item = ([f32; 2], f32)>) -> Self {
        let mut out: Vec<[f32; 2]> = samples
            .into_iter()
            .map(|(p, z)| [centre.project(p).s, z])
            .collect();
        out.sort_by(|a, b| a[0].total_cmp(&b[0]));
        out.dedup_by(|b, a| b[0] - a[0] < 0.01);
        if out.is_empty() {
            return Self::flat(0.0);
        }
        let profile = Self { samples: out };
        let (lo, hi) = profile.range();
        if hi - lo < 0.01 {
            return Self::flat(lo);
        }
        profile
    }

    /// Height (m) at arc length `s` (m): linear between samples, held beyond the ends.
    pub fn at(&self, s: f32) -> f32 {
        let k = self.samples.partition_point(|p| p[0] <= s);
        match k {
            0 => self.samples[0][1],
            k if k == self.samples.len() => self.samples[k - 1][1],
            k => {
                let (a, b) = (self.samples[k - 1], self.samples[k]);
                a[1] + (b[1] - a[1]) * (s - a[0]) / (b[0] - a[0])
            }
        }
    }

    /// The lowest and highest height (m).
    pub fn range(&self) -> (f32, f32) {
        self.samples
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            })
    }
}

/// The driving lanes of a map and how they connect.
#[derive(Debug, Clone, Serialize)]
pub struct LaneGraph {
    /// All driving lanes, indexed by [`LaneIdx`].
    pub lanes: Vec<Lane>,
    /// Number of OpenDRIVE roads with at least one driving lane.
    pub roads: usize,
    /// The OpenDRIVE `<junction id>` of each junction with a driving lane, by [`JunctionIdx`], in
    /// the order their first lanes were imported.
    pub junction_ids: Vec<String>,
}

/// The shortest lane a merge is planned on (m): room for the motion layer's whole lane change
/// (25 m) and a metre to spare. OpenDRIVE maps split roads into lane sections, some only a few
/// metres long (Town05 has sections of 2 m); a car cannot change lanes on those, so the behavior
/// layer gets no merge there (it drives on to the next section and merges on that).
pub const MIN_MERGE_LANE_M: f32 = 26.0;

impl LaneGraph {
    /// Every pair of same-direction neighbours a merge joins: `(lane, its left neighbour)` for each
    /// lane outside junctions that has one and both at least [`MIN_MERGE_LANE_M`] long, in lane
    /// order (mergeleft goes from the first to the second, mergeright back; the `leftof` facts of
    /// the behavior layer).
    pub fn merge_pairs(&self) -> impl Iterator<Item = (LaneIdx, LaneIdx)> + '_ {
        self.lanes
            .iter()
            .filter(|l| l.junction.is_none())
            .filter_map(|l| l.left.map(|left| (l.id, left)))
            .filter(|&(lane, left)| self.merge_fits(lane, left))
    }

    /// Whether a merge between `lane` and its neighbour `other` is planned: both at least
    /// [`MIN_MERGE_LANE_M`] long.
    pub fn merge_fits(&self, lane: LaneIdx, other: LaneIdx) -> bool {
        self.lanes[lane].length >= MIN_MERGE_LANE_M && self.lanes[other].length >= MIN_MERGE_LANE_M
    }

    /// Bakes the graph from an imported network. Lanes that are not drivable (sidewalks, shoulders,
    /// medians) and temporary-layer lanes are left out.
    pub fn from_network(net: &xodr::RoadNetwork) -> Self {
        let Imported {
            mut lanes,
            index,
            links,
            junction_ids,
        } = import_lanes(net);
        let ours = |ids: &[xodr::LaneId]| -> Vec<LaneIdx> {
            ids.iter().filter_map(|l| index.get(l).copied()).collect()
        };
        let raw_successors: Vec<Vec<LaneIdx>> = links.iter().map(|l| ours(&l.successors)).collect();
        for (id, successors) in close_links(&lanes, &raw_successors).into_iter().enumerate() {
            let id = LaneIdx::new(id);
            for &s in &successors {
                lanes[s].predecessors.push(id);
            }
            lanes[id].successors = successors;
        }
        for (id, l) in links.iter().enumerate() {
            link_neighbours(&mut lanes, LaneIdx::new(id), &ours(&l.neighbours));
        }
        for lane in &mut lanes {
            lane.predecessors.sort_unstable();
            lane.predecessors.dedup();
        }
        unlink_dead_junction_lanes(&mut lanes);
        classify_turns(&mut lanes);
        let mut roads: Vec<&str> = lanes.iter().map(|l| l.road.as_str()).collect();
        roads.sort_unstable();
        roads.dedup();
        let roads = roads.len();
        Self {
            lanes,
            roads,
            junction_ids,
        }
    }

    /// The lane with this OpenDRIVE road id and lane id, in the first lane section that has it
    /// (or in `section` when given).
    pub fn find(&self, road: &str, od_lane: i32, section: Option<usize>) -> Option<LaneIdx> {
        self.lanes
            .iter()
            .filter(|l| {
                l.road == road && l.od_lane == od_lane && section.is_none_or(|s| s == l.section)
            })
            .map(|l| l.id)
            .next()
    }

    /// The lane nearest to `p` (m) whose travel heading is within `max_heading_diff` (rad) of
    /// `heading`, with the station of `p` on it.
    pub fn nearest_lane(
        &self,
        p: [f32; 2],
        heading: Option<(f32, f32)>,
    ) -> Option<(LaneIdx, super::geometry::Station)> {
        let mut best: Option<(f32, LaneIdx, super::geometry::Station)> = None;
        for lane in &self.lanes {
            let st = lane.centre.project(p);
            let d = st.t.abs() + st.beyond;
            if let Some((h, tol)) = heading {
                if wrap_angle(lane.centre.heading_at(st.s) - h).abs() > tol {
                    continue;
                }
            }
            if best.as_ref().is_none_or(|b| d < b.0) {
                best = Some((d, lane.id, st));
            }
        }
        best.map(|(_, id, st)| (id, st))
    }
}

/// The lanes of a network before they are linked.
struct Imported {
    /// Every permanent driving lane with a usable centreline, in the network's order.
    lanes: Vec<Lane>,
    /// The network's lane ids to ours.
    index: HashMap<xodr::LaneId, LaneIdx>,
    /// Per lane, its links as the network gives them.
    links: Vec<RawLinks>,
    /// The junctions' OpenDRIVE ids ([`LaneGraph::junction_ids`]).
    junction_ids: Vec<String>,
}

/// A lane's successors and neighbours by the network's lane ids.
struct RawLinks {
    successors: Vec<xodr::LaneId>,
    neighbours: Vec<xodr::LaneId>,
}

/// The lanes of the project's graph, unlinked ([`Imported`]).
fn import_lanes(net: &xodr::RoadNetwork) -> Imported {
    let mut index: HashMap<xodr::LaneId, LaneIdx> = HashMap::new();
    let mut lanes = Vec::new();
    let mut links = Vec::new();
    let mut junction_ids: Vec<String> = Vec::new();
    for lane in net.driving_lanes() {
        if lane.kind != xodr::LaneType::Driving || lane.layer != xodr::Layer::Permanent {
            continue;
        }
        let Some(rl) = net.road_lane(lane.id) else {
            continue;
        };
        let Some(road) = net.road(rl.road) else {
            continue;
        };
        let mut pts: Vec<[f32; 2]> = lane.center.points().iter().map(|p| [p.x, p.y]).collect();
        if lane.direction == xodr::Direction::Backward {
            pts.reverse();
        }
        trim_end_hooks(&mut pts);
        let Some(centre) = Centreline::new(pts) else {
            continue;
        };
        let elevation = Elevation::along(
            &centre,
            lane.center.points().iter().map(|p| ([p.x, p.y], p.z)),
        );
        let id = LaneIdx::new(lanes.len());
        index.insert(lane.id, id);
        links.push(RawLinks {
            successors: lane.successors.clone(),
            neighbours: lane.neighbors.clone(),
        });
        let junction = road.junction().map(|j| {
            let known = junction_ids.iter().position(|k| k == j);
            JunctionIdx::new(known.unwrap_or_else(|| {
                junction_ids.push(j.to_owned());
                junction_ids.len() - 1
            }))
        });
        lanes.push(Lane {
            id,
            road: road.od_id().to_owned(),
            section: rl.section,
            od_lane: rl.od_id,
            junction,
            length: centre.length(),
            width: lane.width,
            centre,
            elevation,
            turn: None,
            successors: Vec::new(),
            predecessors: Vec::new(),
            left: None,
            right: None,
        });
    }
    Imported {
        lanes,
        index,
        links,
        junction_ids,
    }
}

/// Files each neighbour of lane `id` as its left or right one: by the sign of the cross product
/// of the travel direction with the offset to the neighbour's centre at mid-length, the nearest
/// on each side kept.
fn link_neighbours(lanes: &mut [Lane], id: LaneIdx, neighbours: &[LaneIdx]) {
    for &n in neighbours {
        let me = &lanes[id];
        let mid = me.length / 2.0;
        let p = me.centre.point_at(mid);
        let q = lanes[n].centre.point_at(lanes[n].centre.project(p).s);
        let h = me.centre.heading_at(mid);
        let cross = h.cos() * (q[1] - p[1]) - h.sin() * (q[0] - p[0]);
        if cross > 0.0 {
            lanes[id].left = nearest(lanes, id, lanes[id].left, n);
        } else {
            lanes[id].right = nearest(lanes, id, lanes[id].right, n);
        }
    }
}

/// Classifies each junction lane's turn. A junction path may be split over several lanes (lane
/// sections, chained connecting roads): the heading change is taken over its whole chain, first
/// entry to last exit, following the first predecessor and successor inside the junction.
fn classify_turns(lanes: &mut [Lane]) {
    for id in (0..lanes.len()).map(LaneIdx::new) {
        if lanes[id].junction.is_none() {
            continue;
        }
        let inside = |l: &Lane, k: &Vec<LaneIdx>| {
            k.iter().copied().find(|&n| lanes[n].junction == l.junction)
        };
        let (mut first, mut last) = (id, id);
        for _ in 0..8 {
            match inside(&lanes[first], &lanes[first].predecessors) {
                Some(p) if p != id => first = p,
                _ => break,
            }
        }
        for _ in 0..8 {
            match inside(&lanes[last], &lanes[last].successors) {
                Some(n) if n != id => last = n,
                _ => break,
            }
        }
        let delta = lanes[last].centre.end_headings().1 - lanes[first].centre.end_headings().0;
        lanes[id].turn = Some(Turn::from_heading_change(delta));
    }
}

/// Of two candidate neighbours on one side, the one whose centre is nearer to lane `id`'s centre.
fn nearest(
    lanes: &[Lane],
    id: LaneIdx,
    current: Option<LaneIdx>,
    candidate: LaneIdx,
) -> Option<LaneIdx> {
    let Some(cur) = current else {
        return Some(candidate);
    };
    let p = lanes[id].centre.point_at(lanes[id].length / 2.0);
    let d = |n: LaneIdx| lanes[n].centre.project(p).t.abs();
    Some(if d(candidate) < d(cur) {
        candidate
    } else {
        cur
    })
}

/// Largest distance (m) between a lane's end and a successor's start for the link to be kept.
/// The importer links a few of Town05's lanes to successors that start elsewhere: 28 junction
/// lanes to a lane one lane width (3.5 m) to the side (lane sections whose lane numbering shifts),
/// 4 to lanes 50 m away; a vehicle on such a link would cut across everything between. Every
/// other link of Town05 (1,607) and every link of glad-town closes to within 0.5 m.
pub const MAX_LINK_GAP_M: f32 = 1.0;

/// The successor links (by lane) that close, from the importer's: a link whose successor starts
/// more than [`MAX_LINK_GAP_M`] from the lane's end is dropped, and where it passed through a
/// short stub lane (the importer's sideways lane at a shifted lane section, 3.5 m long), the
/// link that bypasses the stub is made instead: the lane to the stub's successor, or the stub's
/// predecessor to the lane's successor, when those close. Sorted, without repeats.
fn close_links(lanes: &[Lane], raw: &[Vec<LaneIdx>]) -> Vec<Vec<LaneIdx>> {
    let closes = |a: LaneIdx, b: LaneIdx| {
        dist(
            lanes[a].centre.point_at(lanes[a].length),
            lanes[b].centre.point_at(0.0),
        ) <= MAX_LINK_GAP_M
    };
    let mut raw_predecessors = vec![Vec::new(); lanes.len()];
    for (a, succ) in raw.iter().enumerate() {
        for &b in succ {
            raw_predecessors[b.index()].push(LaneIdx::new(a));
        }
    }
    let mut out: Vec<Vec<LaneIdx>> = vec![Vec::new(); lanes.len()];
    for (a, succ) in raw.iter().enumerate() {
        let (at, a) = (a, LaneIdx::new(a));
        for &b in succ {
            if closes(a, b) {
                out[at].push(b);
                continue;
            }
            for &c in raw[b.index()].iter().filter(|&&c| closes(a, c)) {
                out[at].push(c);
            }
            for &p in raw_predecessors[at].iter().filter(|&&p| closes(p, b)) {
                out[p.index()].push(b);
            }
        }
    }
    for succ in &mut out {
        succ.sort_unstable();
        succ.dedup();
    }
    out
}

/// Unlinks junction lanes that lead nowhere or that nothing leads into (after the links of
/// [`MAX_LINK_GAP_M`] were dropped), until none is left: a junction lane only connects roads, and
/// a route into a dead junction lane would end inside the junction. Lane indices stay as they are;
/// the lanes are merely unreachable.
fn unlink_dead_junction_lanes(lanes: &mut [Lane]) {
    loop {
        let dead: Vec<LaneIdx> = lanes
            .iter()
            .filter(|l| {
                l.junction.is_some()
                    && (l.successors.is_empty() || l.predecessors.is_empty())
                    && !(l.successors.is_empty() && l.predecessors.is_empty())
            })
            .map(|l| l.id)
            .collect();
        if dead.is_empty() {
            return;
        }
        for id in dead {
            for p in std::mem::take(&mut lanes[id].predecessors) {
                lanes[p].successors.retain(|&s| s != id);
            }
            for s in std::mem::take(&mut lanes[id].successors) {
                lanes[s].predecessors.retain(|&p| p != id);
            }
        }
    }
}

/// Turns sharper than this (cosine of 60°) between an end segment of a lane's centreline and the
/// next segment in mark the end segment as a tessellation hook.
const HOOK_COS: f32 = 0.5;

/// Drops the end vertices of a centreline that hook off sideways: where a lane section ends, the
/// importer's last (or first) sample of some junction lanes lies one lane width to the side, at a
/// right angle to the lane (on Town05, 33 of 1,524 lanes), while the neighbouring lane connects at
/// the sample before. The hook is no road: a vehicle would swerve into it, and a point far off
/// along the segment before it would project onto the lane with no lateral offset. Vertices
/// closer than 1 mm are merged first, as [`Centreline::new`] does, so their zero-length segments
/// hide no turn.
fn trim_end_hooks(pts: &mut Vec<[f32; 2]>) {
    pts.dedup_by(|b, a| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt() <= 1e-4);
    let cos = |a: [f32; 2], b: [f32; 2], c: [f32; 2]| {
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]))
    };
    while pts.len() > 2
        && cos(pts[pts.len() - 3], pts[pts.len() - 2], pts[pts.len() - 1]) < HOOK_COS
    {
        pts.pop();
    }
    while pts.len() > 2 && cos(pts[0], pts[1], pts[2]) < HOOK_COS {
        pts.remove(0);
    }
}

#[cfg(test)]
mod hook_tests {
    use super::*;

    /// A lane heading west whose last sample jumps 3.5 m south, and one whose first sample
    /// comes in from the side: both hooks go, a gentle bend stays.
    #[test]
    fn end_hooks_are_trimmed_and_bends_kept() {
        let mut pts = vec![[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0], [-2.0, -3.5]];
        trim_end_hooks(&mut pts);
        assert_eq!(pts, vec![[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0]]);
        let mut pts = vec![[0.0, 3.5], [0.0, 0.0], [1.0, 0.0], [2.0, 0.1], [3.0, 0.3]];
        trim_end_hooks(&mut pts);
        assert_eq!(pts, vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.1], [3.0, 0.3]]);
    }
}
