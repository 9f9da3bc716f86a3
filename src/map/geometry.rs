//! Plane geometry of lane centrelines: polylines in the travel direction, with arc length, projection
//! and headings. Coordinates are OpenDRIVE's inertial frame in metres (x east, y north); angles are in
//! radians, counter-clockwise from +x.

use serde::Serialize;

/// A 2-D point or vector, metres.
pub type Vec2 = [f32; 2];

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let mut a = a % std::f32::consts::TAU;
    if a > std::f32::consts::PI {
        a -= std::f32::consts::TAU;
    } else if a <= -std::f32::consts::PI {
        a += std::f32::consts::TAU;
    }
    a
}

/// A centreline in its travel direction: points with their cumulative arc length.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Centreline {
    /// Vertices (m), at least two, in travel order.
    pub points: Vec<Vec2>,
    /// Arc length (m) from the first vertex to each vertex; `s[0] == 0`.
    pub s: Vec<f32>,
    /// Bounding boxes of runs of [`SEGMENTS_PER_BOX`] segments (box `k` holds segments
    /// `k·SEGMENTS_PER_BOX ..`): [`Centreline::project`] skips a run whose box is farther than the
    /// nearest foot point found so far.
    #[serde(skip)]
    boxes: Vec<Aabb>,
    /// Bounding boxes of groups of [`BOXES_PER_GROUP`] boxes (group `g` holds boxes
    /// `g·BOXES_PER_GROUP ..`): a long line's projection skips a group farther than the nearest box,
    /// or than the best foot point, found so far (a box is never nearer than its group's box).
    #[serde(skip)]
    groups: Vec<Aabb>,
    /// The box of the whole line.
    #[serde(skip)]
    bounds: Aabb,
    /// Cosine of the sharpest turn (rad) between two consecutive segments: how much a projection's
    /// lateral offset can fall short of the point's distance to the line ([`Centreline::lateral_lower_bound`]).
    #[serde(skip)]
    cos_sharpest_turn: f32,
    /// Travel heading (rad) of each segment, `atan2` of its direction ([`Centreline::heading_at`]
    /// looks it up: the world asks for it at every overlap of every move).
    #[serde(skip)]
    headings: Vec<f32>,
}

/// Below this cosine of its sharpest turn (80°), a line gets no lateral lower bound.
pub const SHARP_TURN_COS: f32 = 0.17;

/// Segments per bounding box of a [`Centreline`].
pub const SEGMENTS_PER_BOX: usize = 8;

/// Boxes per group box of a [`Centreline`].
const BOXES_PER_GROUP: usize = 8;

/// An axis-aligned box `[min x, min y, max x, max y]` (m).
pub type Aabb = [f32; 4];

/// Distance (m) from `p` to the segment `a`–`b`.
fn segment_distance(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let u = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
    dist([a[0] + ab[0] * u, a[1] + ab[1] * u], p)
}

/// Squared distance (m²) from `p` to box `b`; 0 inside it.
fn box_distance2(b: &Aabb, p: Vec2) -> f32 {
    let dx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
    let dy = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
    dx * dx + dy * dy
}

/// The box of `points`.
fn bounding_box(points: impl IntoIterator<Item = Vec2>) -> Aabb {
    points.into_iter().fold(
        [
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        ],
        |b, p| {
            [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ]
        },
    )
}

/// A point's projection on a centreline with the line's heading at the station, the foot's segment
/// and an upper bound on the point's [`Centreline::lateral_lower_bound`]: enough to answer
/// [`Centreline::project_or_bound`] for a reach the point is within ([`Foot::within`]), so that one
/// projection serves a vehicle's station on its lane and its overlap with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// The projection.
    pub station: Station,
    /// The line's heading (rad) at the station, as [`Centreline::heading_at`] gives it.
    pub heading: f32,
    /// The segment the foot point lies on: where a projection of a point nearby starts
    /// ([`Centreline::foot_near`]).
    pub segment: usize,
    /// The lateral lower bound (m) from the box of the foot's segment, a box at least as far as
    /// the nearest: never below the point's own bound.
    pub bound_at_most: f32,
}

impl Foot {
    /// [`Centreline::project_or_bound`]'s answer for `reach` (m) when the bound is known to be
    /// within it (a projection); `None` when only the nearest box would tell.
    pub fn within(&self, reach: f32) -> Option<(Station, f32)> {
        (self.bound_at_most <= reach).then_some((self.station, self.heading))
    }
}

/// Where a point lies relative to a centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// Arc length (m) of the foot point along the centreline, clamped to `[0, length]`.
    pub s: f32,
    /// Signed lateral offset (m) of the point, positive to the left of the travel direction.
    pub t: f32,
    /// Distance (m) past either end when the foot point is clamped; 0 inside the line.
    pub beyond: f32,
}

impl Centreline {
    /// Builds a centreline from vertices in travel order, dropping repeated vertices.
    ///
    /// Returns `None` when fewer than two distinct vertices remain.
    pub fn new(raw: impl IntoIterator<Item = Vec2>) -> Option<Self> {
        let mut points: Vec<Vec2> = Vec::new();
        for p in raw {
            if points.last().is_none_or(|q| dist(*q, p) > 1e-4) {
                points.push(p);
            }
        }
        if points.len() < 2 {
            return None;
        }
        let mut s = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        s.push(0.0);
        for w in points.windows(2) {
            acc += dist(w[0], w[1]);
            s.push(acc);
        }
        // Box k spans vertices k·N ..= (k+1)·N: its segments and their ends.
        let boxes = (0..points.len() - 1)
            .step_by(SEGMENTS_PER_BOX)
            .map(|first| {
                bounding_box(
                    points[first..(first + SEGMENTS_PER_BOX + 1).min(points.len())]
                        .iter()
                        .copied(),
                )
            })
            .collect::<Vec<Aabb>>();
        // A group's box is the box of its boxes' corners.
        let groups = boxes
            .chunks(BOXES_PER_GROUP)
            .map(|run| bounding_box(run.iter().flat_map(|b| [[b[0], b[1]], [b[2], b[3]]])))
            .collect();
        let cos_sharpest_turn = points
            .windows(3)
            .map(|w| {
                let (a, b) = (
                    [w[1][0] - w[0][0], w[1][1] - w[0][1]],
                    [w[2][0] - w[1][0], w[2][1] - w[1][1]],
                );
                (a[0] * b[0] + a[1] * b[1]) / (dist(w[0], w[1]) * dist(w[1], w[2]))
            })
            .fold(1.0f32, f32::min);
        let headings = points
            .windows(2)
            .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
            .collect();
        Some(Self {
            bounds: bounding_box(points.iter().copied()),
            points,
            s,
            boxes,
            groups,
            cos_sharpest_turn,
            headings,
        })
    }

    /// The box (m) that holds the whole line.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The boxes (m) of the line's runs of [`SEGMENTS_PER_BOX`] segments, in travel order.
    pub fn boxes(&self) -> &[Aabb] {
        &self.boxes
    }

    /// Cosine of the sharpest turn between two consecutive segments (1 for a straight line).
    pub fn cos_sharpest_turn(&self) -> f32 {
        self.cos_sharpest_turn
    }

    /// A lower bound (m) on `|project(p).t|` wherever `project(p).beyond == 0`, found without
    /// projecting: the point's distance to the nearest box of the line, shortened where the line
    /// turns sharply (at a vertex the offset is measured from the incoming segment's line: at least
    /// the distance times the cosine of the turn); 0 for lines with a turn of 80° or more
    /// ([`SHARP_TURN_COS`]). [`crate::map::lane_index`] rests on it.
    pub fn lateral_lower_bound(&self, p: Vec2) -> f32 {
        self.lateral_bound_from(self.nearest_box(p).0)
    }

    /// Total arc length (m).
    pub fn length(&self) -> f32 {
        *self.s.last().expect("at least two points")
    }

    fn segment_at(&self, s: f32) -> usize {
        match self.s.binary_search_by(|x| x.total_cmp(&s)) {
            Ok(i) => i.min(self.points.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.points.len() - 2),
        }
    }

    /// [`Centreline::segment_at`] for an `s` that is likely on segment `hint` (the segment a
    /// projection found): the same answer without the search when `s` lies in the segment's span.
    /// Arc lengths increase strictly (vertices closer than 0.1 mm are dropped), so within
    /// `[s[hint], s[hint + 1])` the search would land on `hint`, and on `s[hint + 1]` itself on the
    /// next vertex.
    fn segment_near(&self, s: f32, hint: usize) -> usize {
        let last = self.points.len() - 2;
        if hint <= last && self.s[hint] <= s {
            if s < self.s[hint + 1] {
                return hint;
            }
            if s == self.s[hint + 1] {
                return (hint + 1).min(last);
            }
        }
        self.segment_at(s)
    }

    /// The point (m) at arc length `s`, clamped to the line; beyond the ends the line is extended
    /// along its end tangents.
    pub fn point_at(&self, s: f32) -> Vec2 {
        let i = self.segment_at(s.clamp(0.0, self.length()));
        let (a, b) = (self.points[i], self.points[i + 1]);
        let len = self.s[i + 1] - self.s[i];
        let u = (s - self.s[i]) / len;
        [a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u]
    }

    /// Travel heading (rad) at arc length `s`.
    pub fn heading_at(&self, s: f32) -> f32 {
        self.headings[self.segment_at(s.clamp(0.0, self.length()))]
    }

    /// Heading (rad) of the first and of the last segment.
    pub fn end_headings(&self) -> (f32, f32) {
        (self.heading_at(0.0), self.heading_at(self.length()))
    }

    /// The point at arc length `s` shifted `t` metres to the left of the travel direction.
    pub fn offset_point(&self, s: f32, t: f32) -> Vec2 {
        let p = self.point_at(s);
        let h = self.heading_at(s);
        [p[0] - h.sin() * t, p[1] + h.cos() * t]
    }

    /// Projects `p` on the line: the nearest foot point over all segments.
    ///
    /// The first segment of those nearest wins (as a scan in travel order finds it); runs of
    /// segments whose box lies farther than the best foot point so far are skipped, the nearest
    /// run first, which gives the scan's answer bit for bit at a fraction of its cost.
    pub fn project(&self, p: Vec2) -> Station {
        self.project_from(p, self.nearest_box(p).1).0
    }

    /// [`Centreline::project`], or `None` without projecting when [`Centreline::lateral_lower_bound`]
    /// already puts `p` farther than `reach` (m) from the line (the box distances serve both).
    pub fn project_within(&self, p: Vec2, reach: f32) -> Option<Station> {
        let (nearest, run) = self.nearest_box(p);
        (self.lateral_bound_from(nearest) <= reach).then(|| self.project_from(p, run).0)
    }

    /// [`Centreline::project_within`] with the line's heading (rad) at the station (what
    /// [`Centreline::heading_at`] gives there, looked up from the foot's segment), or the lateral
    /// lower bound (m) when it rejects.
    pub fn project_or_bound(&self, p: Vec2, reach: f32) -> Result<(Station, f32), f32> {
        let (nearest, run) = self.nearest_box(p);
        let bound = self.lateral_bound_from(nearest);
        if bound <= reach {
            let (station, segment) = self.project_from(p, run);
            Ok((station, self.heading_of(&station, segment)))
        } else {
            Err(bound)
        }
    }

    /// The projection of `p` with its heading, segment and bound ([`Foot`]), the search starting
    /// at the run of segment `near` when given (the foot of a point nearby): a projection's answer
    /// does not depend on the run it starts from (the nearest foot point, the lower segment on a
    /// tie, and a run is skipped only when its box is farther than a foot point found), so the
    /// nearest box need not be found first. A point that is not finite starts at the nearest box,
    /// as [`Centreline::project`] does.
    pub fn foot_near(&self, p: Vec2, near: Option<usize>) -> Foot {
        let run = match near {
            Some(segment) if p[0].is_finite() && p[1].is_finite() => {
                (segment / SEGMENTS_PER_BOX).min(self.boxes.len() - 1)
            }
            _ => self.nearest_box(p).1,
        };
        let (station, segment) = self.project_from(p, run);
        Foot {
            station,
            heading: self.heading_of(&station, segment),
            segment,
            bound_at_most: self
                .lateral_bound_from(box_distance2(&self.boxes[segment / SEGMENTS_PER_BOX], p)),
        }
    }

    /// [`Centreline::heading_at`] the station of a foot on `segment`.
    fn heading_of(&self, station: &Station, segment: usize) -> f32 {
        let at = station.s.clamp(0.0, self.length());
        self.headings[self.segment_near(at, segment)]
    }

    /// How far (m) `p` can move and still project beyond the same end of the line, given its
    /// projection `station` there (`station.beyond > 0`): the end vertex E stays the nearest
    /// point of the line while `p` stays beyond E and E stays nearer than every other segment —
    /// at least `min(beyond, (D − |p − E|) / 2)` for a move of that length, D being a lower bound
    /// on `p`'s distance to the other segments (each distance changes by at most the distance
    /// moved). 0 when `station` is not beyond an end.
    pub fn beyond_margin(&self, p: Vec2, station: &Station) -> f32 {
        if station.beyond <= 0.0 {
            return 0.0;
        }
        let last = self.points.len() - 2;
        let (end, vertex) = if station.s <= 0.0 {
            (0, self.points[0])
        } else {
            (last, self.points[last + 1])
        };
        let d_end = dist(p, vertex);
        // Only a segment nearer than this could shorten the margin below `beyond`.
        let enough = d_end + 2.0 * station.beyond;
        let mut other = f32::INFINITY;
        for (k, b) in self.boxes.iter().enumerate() {
            let lower = box_distance2(b, p).sqrt();
            if lower >= enough.min(other) {
                other = other.min(lower);
                continue;
            }
            for i in k * SEGMENTS_PER_BOX..((k + 1) * SEGMENTS_PER_BOX).min(last + 1) {
                if i != end {
                    other = other.min(segment_distance(self.points[i], self.points[i + 1], p));
                }
            }
        }
        station.beyond.min((other - d_end) / 2.0).max(0.0)
    }

    /// The smallest squared distance (m²) from `p` to a box of the line, and the first box at
    /// that distance (by `total_cmp`, as `min_by` over the boxes picks it).
    ///
    /// The group nearest `p` goes first, so that the best box so far is near; then, in order, the
    /// groups that could still hold a nearer box, or as near a box with a lower index (a box is
    /// never nearer than its group's box, and every box before the answer is farther than it).
    fn nearest_box(&self, p: Vec2) -> (f32, usize) {
        let mut first_group = 0;
        let mut first_d2 = f32::NAN;
        if self.groups.len() > 1 {
            for (g, group) in self.groups.iter().enumerate() {
                let d2 = box_distance2(group, p);
                if g == 0 || d2.total_cmp(&first_d2).is_lt() {
                    (first_group, first_d2) = (g, d2);
                }
            }
        }
        let (mut nearest, mut run, mut run_d2) = (f32::INFINITY, usize::MAX, f32::NAN);
        let scan = |g: usize, nearest: &mut f32, run: &mut usize, run_d2: &mut f32| {
            let first = g * BOXES_PER_GROUP;
            let end = (first + BOXES_PER_GROUP).min(self.boxes.len());
            for (k, b) in (first..end).zip(&self.boxes[first..end]) {
                let d2 = box_distance2(b, p);
                *nearest = nearest.min(d2);
                let order = d2.total_cmp(run_d2);
                if *run == usize::MAX || order.is_lt() || (order.is_eq() && k < *run) {
                    (*run, *run_d2) = (k, d2);
                }
            }
        };
        scan(first_group, &mut nearest, &mut run, &mut run_d2);
        for (g, group) in self.groups.iter().enumerate() {
            if g == first_group {
                continue;
            }
            let order = box_distance2(group, p).total_cmp(&run_d2);
            if order.is_lt() || (order.is_eq() && g < first_group) {
                scan(g, &mut nearest, &mut run, &mut run_d2);
            }
        }
        (nearest, run)
    }

    /// The lateral lower bound (m) from the smallest squared box distance.
    fn lateral_bound_from(&self, nearest_d2: f32) -> f32 {
        if self.cos_sharpest_turn < SHARP_TURN_COS {
            return 0.0;
        }
        (nearest_d2.sqrt() * self.cos_sharpest_turn - 1e-3).max(0.0)
    }

    /// The projection of `p` and the foot's segment, given the nearest box (`nearest_run`): that
    /// run first, then every other run whose box is within the best distance so far.
    fn project_from(&self, p: Vec2, nearest_run: usize) -> (Station, usize) {
        let segments = self.points.len() - 1;
        // (distance, segment, parameter along it) of the nearest foot point so far.
        let mut best: Option<(f32, usize, f32)> = None;
        let scan_run = |k: usize, best: &mut Option<(f32, usize, f32)>| {
            for i in k * SEGMENTS_PER_BOX..((k + 1) * SEGMENTS_PER_BOX).min(segments) {
                let (a, b) = (self.points[i], self.points[i + 1]);
                let ab = [b[0] - a[0], b[1] - a[1]];
                let len2 = ab[0] * ab[0] + ab[1] * ab[1];
                let u = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
                let f = [a[0] + ab[0] * u, a[1] + ab[1] * u];
                let d = dist(f, p);
                if best.is_none_or(|(bd, bi, _)| d < bd || (d == bd && i < bi)) {
                    *best = Some((d, i, u));
                }
            }
        };
        scan_run(nearest_run, &mut best);
        // A foot point in a box is at least the box's distance away (less a rounding margin), and
        // a box at least its group's; the best distance only shrinks, so a group out of reach
        // now holds no box the scan would enter later.
        let reach2 = |best: &Option<(f32, usize, f32)>| {
            let reach = best.map_or(f32::INFINITY, |b| b.0) + 1e-3;
            reach * reach
        };
        for (g, group) in self.groups.iter().enumerate() {
            // (A NaN distance is out of reach too, as for a box.)
            let within = box_distance2(group, p)
                .partial_cmp(&reach2(&best))
                .is_some_and(|o| o.is_le());
            if !within {
                continue;
            }
            let first = g * BOXES_PER_GROUP;
            let end = (first + BOXES_PER_GROUP).min(self.boxes.len());
            for k in (first..end).filter(|&k| k != nearest_run) {
                if box_distance2(&self.boxes[k], p) <= reach2(&best) {
                    scan_run(k, &mut best);
                }
            }
        }
        let (_, i, u) = best.expect("a centreline has a segment in its nearest box");
        let (a, b) = (self.points[i], self.points[i + 1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let seg_len = self.s[i + 1] - self.s[i];
        // Unclamped foot on the first or last segment tells how far past an end the point is.
        let raw_u = ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / (seg_len * seg_len);
        let mut beyond = 0.0;
        if i == 0 && raw_u < 0.0 {
            beyond = -raw_u * seg_len;
        } else if i == self.points.len() - 2 && raw_u > 1.0 {
            beyond = (raw_u - 1.0) * seg_len;
        }
        let cross = ab[0] * (p[1] - a[1]) - ab[1] * (p[0] - a[0]);
        let station = Station {
            s: self.s[i] + u * seg_len,
            t: cross / seg_len,
            beyond,
        };
        (station, i)
    }
}

/// Euclidean distance (m) between two points.
pub fn dist(a: Vec2, b: Vec2) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_and_offsets_on_an_l_shaped_line() {
        let c = Centreline::new([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]).unwrap();
        assert_eq!(c.length(), 20.0);
        let st = c.project([4.0, 1.5]);
        assert!((st.s - 4.0).abs() < 1e-5 && (st.t - 1.5).abs() < 1e-5 && st.beyond == 0.0);
        let st = c.project([11.0, 5.0]); // right of the northbound leg
        assert!((st.s - 15.0).abs() < 1e-5 && (st.t + 1.0).abs() < 1e-5);
        let st = c.project([-3.0, 0.0]);
        assert!((st.beyond - 3.0).abs() < 1e-5);
        let p = c.offset_point(5.0, 2.0);
        assert!((p[0] - 5.0).abs() < 1e-5 && (p[1] - 2.0).abs() < 1e-5);
        assert!((c.heading_at(15.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    /// The projection as a plain scan of every segment in travel order (the first nearest wins).
    fn project_by_scan(c: &Centreline, p: Vec2) -> Station {
        let mut best = (f32::INFINITY, 0usize, 0.0f32);
        for i in 0..c.points.len() - 1 {
            let (a, b) = (c.points[i], c.points[i + 1]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            let u = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
            let d = dist([a[0] + ab[0] * u, a[1] + ab[1] * u], p);
            if d < best.0 {
                best = (d, i, u);
            }
        }
        let (_, i, u) = best;
        let (a, b) = (c.points[i], c.points[i + 1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let seg_len = c.s[i + 1] - c.s[i];
        let raw_u = ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / (seg_len * seg_len);
        let mut beyond = 0.0;
        if i == 0 && raw_u < 0.0 {
            beyond = -raw_u * seg_len;
        } else if i == c.points.len() - 2 && raw_u > 1.0 {
            beyond = (raw_u - 1.0) * seg_len;
        }
        Station {
            s: c.s[i] + u * seg_len,
            t: (ab[0] * (p[1] - a[1]) - ab[1] * (p[0] - a[0])) / seg_len,
            beyond,
        }
    }

    /// Random wandering lines (gentle curves, hairpins, loops that come back on themselves) and
    /// random points near and far: the boxed projection gives the scan's station bit for bit, and
    /// the lateral lower bound never exceeds a projection's offset.
    #[test]
    fn boxed_projection_matches_the_scan_and_the_lateral_bound_holds() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut bounded = 0;
        for line in 0..300 {
            // Up to 37 boxes in 5 groups: the group-first search of the nearest box is exercised.
            let n = rng.random_range(2..300);
            let Some(c) = random_line(&mut rng, n, [0.02f32, 0.2, 1.0, 3.0][line % 4]) else {
                continue;
            };
            let b = c.bounds();
            for _ in 0..200 {
                let q = [
                    rng.random_range(b[0] - 30.0..b[2] + 30.0),
                    rng.random_range(b[1] - 30.0..b[3] + 30.0),
                ];
                let (fast, slow) = (c.project(q), project_by_scan(&c, q));
                assert_eq!(fast, slow, "line {line} point {q:?}");
                // The foot, its heading and the bound agree with the plain computations.
                let plain_bound = c.lateral_bound_from(
                    c.boxes()
                        .iter()
                        .map(|b| box_distance2(b, q))
                        .fold(f32::INFINITY, f32::min),
                );
                // From the nearest box and from any segment's run alike.
                let segments = c.points.len() - 1;
                let hint = rng.random_range(0..segments);
                for near in [None, Some(hint)] {
                    let foot = c.foot_near(q, near);
                    assert_eq!(foot.station, slow, "line {line} point {q:?} from {near:?}");
                    assert_eq!(foot.heading.to_bits(), c.heading_at(slow.s).to_bits());
                    assert!(foot.bound_at_most >= plain_bound);
                    for reach in [0.5, 3.0, 10.0] {
                        match foot.within(reach) {
                            Some(found) => assert_eq!(c.project_or_bound(q, reach), Ok(found)),
                            None => assert!(foot.bound_at_most > reach),
                        }
                    }
                }
                if fast.beyond == 0.0 {
                    let lb = c.lateral_lower_bound(q);
                    assert!(
                        lb <= fast.t.abs() + 1e-4,
                        "line {line} {q:?}: {lb} > |{}|",
                        fast.t
                    );
                    bounded += (lb > 0.0) as usize;
                }
            }
        }
        assert!(bounded > 1000, "the bound should bite: {bounded}");
    }

    /// A random line of `n` vertices, 0.3–4 m apart, turning by up to `max_turn` (rad) at each.
    fn random_line(
        rng: &mut rand_chacha::ChaCha8Rng,
        n: usize,
        max_turn: f32,
    ) -> Option<Centreline> {
        use rand::Rng;
        let (mut p, mut h) = ([0.0f32, 0.0], rng.random_range(-3.0..3.0f32));
        let pts: Vec<Vec2> = (0..n)
            .map(|_| {
                let q = p;
                h += rng.random_range(-max_turn..=max_turn);
                let step = rng.random_range(0.3..4.0f32);
                p = [p[0] + step * h.cos(), p[1] + step * h.sin()];
                q
            })
            .collect();
        Centreline::new(pts)
    }

    /// A point beyond an end of a line still projects beyond that end after any move shorter than
    /// its [`Centreline::beyond_margin`] (random lines, sharp and gentle, points past either end,
    /// moves in random directions up to the margin less 1 cm).
    #[test]
    fn a_point_beyond_an_end_stays_beyond_within_its_margin() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let (mut checked, mut positive) = (0, 0);
        for line in 0..300 {
            let n = rng.random_range(2..60);
            let Some(c) = random_line(&mut rng, n, [0.02f32, 0.2, 1.0, 3.0][line % 4]) else {
                continue;
            };
            let b = c.bounds();
            for _ in 0..200 {
                let q = [
                    rng.random_range(b[0] - 20.0..b[2] + 20.0),
                    rng.random_range(b[1] - 20.0..b[3] + 20.0),
                ];
                let st = c.project(q);
                if st.beyond <= 0.0 {
                    continue;
                }
                let margin = c.beyond_margin(q, &st);
                positive += (margin > 0.05) as usize;
                for _ in 0..5 {
                    let r = (margin - 0.01).max(0.0) * rng.random_range(0.0..1.0f32);
                    let a = rng.random_range(0.0..std::f32::consts::TAU);
                    let moved = [q[0] + r * a.cos(), q[1] + r * a.sin()];
                    let after = c.project(moved);
                    assert!(
                        after.beyond > 0.0 && (after.s == 0.0) == (st.s == 0.0),
                        "line {line}: {q:?} (margin {margin}) moved {r} to {moved:?}: {after:?}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(
            checked > 5000 && positive > 1000,
            "{checked} checked, {positive} with a margin"
        );
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-6);
    }
}
