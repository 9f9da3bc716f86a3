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
        Some(Self { points, s })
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
        let i = self.segment_at(s.clamp(0.0, self.length()));
        let (a, b) = (self.points[i], self.points[i + 1]);
        (b[1] - a[1]).atan2(b[0] - a[0])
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
    pub fn project(&self, p: Vec2) -> Station {
        let mut best = (f32::INFINITY, 0usize, 0.0f32);
        for i in 0..self.points.len() - 1 {
            let (a, b) = (self.points[i], self.points[i + 1]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            let u = (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0);
            let f = [a[0] + ab[0] * u, a[1] + ab[1] * u];
            let d = dist(f, p);
            if d < best.0 {
                best = (d, i, u);
            }
        }
        let (_, i, u) = best;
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
        Station {
            s: self.s[i] + u * seg_len,
            t: cross / seg_len,
            beyond,
        }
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

    #[test]
    fn wrap_angle_stays_in_range() {
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-6);
    }
}
