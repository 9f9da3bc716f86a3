//! Frustum culling of the static scene: its triangles, in the order the scene was built, are cut
//! into clusters of consecutive triangles that lie close together, each with its bounding box; a
//! view draws only the clusters whose box meets its frustum, as few index ranges as the runs of
//! visible clusters allow.
//!
//! The order of the triangles drawn is the scene's own (a culled cluster is skipped, nothing is
//! reordered), and a cluster is culled only when its box lies wholly outside one plane of the
//! frustum, so no culled triangle could have covered a pixel: every view renders the same pixels
//! as drawing the whole scene, at the cost of only what it can see.

use std::ops::Range;

use glam::{Mat4, Vec3, Vec4};

use super::scene::MeshData;

/// Most triangles in one cluster.
pub const TRIANGLES_PER_CLUSTER: usize = 96;

/// Widest horizontal extent (m) a cluster of more than one triangle may reach.
pub const CLUSTER_EXTENT_M: f32 = 24.0;

/// The static scene cut into clusters.
#[derive(Debug, Clone, Default)]
pub struct Clusters {
    /// Index range (into the scene's index buffer) of each cluster, in scene order, contiguous.
    indices: Vec<Range<u32>>,
    /// Bounding box `(min, max)` (m) of each cluster's vertices.
    boxes: Vec<(Vec3, Vec3)>,
}

impl Clusters {
    /// Cuts `mesh` into clusters of at most [`TRIANGLES_PER_CLUSTER`] consecutive triangles whose
    /// box stays within [`CLUSTER_EXTENT_M`] horizontally (a single larger triangle — the
    /// ground — makes a cluster of its own).
    pub fn new(mesh: &MeshData) -> Self {
        let mut out = Self::default();
        let corner = |i: u32| Vec3::from(mesh.vertices[i as usize].position);
        let mut start = 0u32;
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let first = 3 * t as u32;
            let (tlo, thi) = tri.iter().fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(a, b), &i| (a.min(corner(i)), b.max(corner(i))),
            );
            let (nlo, nhi) = (lo.min(tlo), hi.max(thi));
            let count = (first - start) as usize / 3;
            let too_wide = (nhi.x - nlo.x).max(nhi.y - nlo.y) > CLUSTER_EXTENT_M;
            if count > 0 && (count >= TRIANGLES_PER_CLUSTER || too_wide) {
                out.indices.push(start..first);
                out.boxes.push((lo, hi));
                start = first;
                (lo, hi) = (tlo, thi);
            } else {
                (lo, hi) = (nlo, nhi);
            }
        }
        let end = (mesh.indices.len() / 3 * 3) as u32;
        if end > start {
            out.indices.push(start..end);
            out.boxes.push((lo, hi));
        }
        out
    }

    /// How many clusters.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the scene had no triangles.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The index ranges to draw for the view `view_proj` (wgpu's clip space: depth 0 to 1), in
    /// scene order, runs of visible clusters merged, into `out` (cleared first).
    pub fn visible(&self, view_proj: &Mat4, out: &mut Vec<Range<u32>>) {
        out.clear();
        let planes = frustum_planes(view_proj);
        for (range, &(lo, hi)) in self.indices.iter().zip(&self.boxes) {
            if planes.iter().any(|&p| box_outside(p, lo, hi)) {
                continue;
            }
            match out.last_mut() {
                Some(last) if last.end == range.start => last.end = range.end,
                _ => out.push(range.clone()),
            }
        }
    }

    /// Triangles in the given ranges.
    pub fn triangles(ranges: &[Range<u32>]) -> u32 {
        ranges.iter().map(|r| (r.end - r.start) / 3).sum()
    }
}

/// The six planes `(a, b, c, d)` of a view-projection's frustum, inside where
/// `a·x + b·y + c·z + d ≥ 0`: left, right, bottom, top, near (clip depth 0), far (clip depth 1).
fn frustum_planes(m: &Mat4) -> [Vec4; 6] {
    let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2]
}

/// Whether the box `lo..hi` lies wholly on the outer side of `plane` (its corner farthest along
/// the plane's normal is outside), with a millimetre of slack for rounding.
fn box_outside(plane: Vec4, lo: Vec3, hi: Vec3) -> bool {
    let n = plane.truncate();
    let far_corner = Vec3::select(n.cmpge(Vec3::ZERO), hi, lo);
    n.dot(far_corner) + plane.w < -1e-3 * n.length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::Vertex;

    fn quad_mesh(centres: &[[f32; 2]]) -> MeshData {
        let mut m = MeshData::default();
        for c in centres {
            let base = m.vertices.len() as u32;
            for (dx, dy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                m.vertices.push(Vertex {
                    position: [c[0] + dx, c[1] + dy, 0.0],
                    normal: [0.0, 0.0, 1.0],
                    colour: [1.0; 4],
                    class_id: 1,
                });
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        m
    }

    /// A camera at the origin looking along +x (100° field of view, far plane 220 m) keeps the
    /// quads ahead within range and culls those behind, beside and past the far plane; the runs
    /// keep the scene's order.
    #[test]
    fn a_view_keeps_what_lies_ahead_and_culls_the_rest() {
        // far apart so that every quad is its own cluster
        let mesh = quad_mesh(&[
            [50.0, 0.0],   // ahead
            [-50.0, 0.0],  // behind
            [80.0, 10.0],  // ahead, a little left
            [0.0, 100.0],  // beside (90° off the axis)
            [400.0, 0.0],  // past the far plane
            [150.0, 30.0], // ahead
        ]);
        let clusters = Clusters::new(&mesh);
        assert_eq!(clusters.len(), 6);
        let view = Mat4::look_to_rh(Vec3::new(0.0, 0.0, 2.0), Vec3::X, Vec3::Z);
        let proj = Mat4::perspective_rh(100f32.to_radians(), 1.0, 0.1, 220.0);
        let mut runs = Vec::new();
        clusters.visible(&(proj * view), &mut runs);
        assert_eq!(runs, vec![0..6, 12..18, 30..36]);
        assert_eq!(Clusters::triangles(&runs), 6);
    }

    /// Consecutive triangles close together share a cluster up to the count limit; a far jump
    /// or a wide triangle starts a new one.
    #[test]
    fn clusters_follow_the_scene_order_and_stay_compact() {
        let near: Vec<[f32; 2]> = (0..100).map(|i| [i as f32 * 0.1, 0.0]).collect();
        let mesh = quad_mesh(&near);
        let clusters = Clusters::new(&mesh);
        // 200 triangles, 96 a cluster
        assert_eq!(clusters.indices, vec![0..288, 288..576, 576..600]);
        let mesh = quad_mesh(&[[0.0, 0.0], [1.0, 0.0], [100.0, 0.0]]);
        assert_eq!(Clusters::new(&mesh).indices, vec![0..12, 12..18]);
    }
}
