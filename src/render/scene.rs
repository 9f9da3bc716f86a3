//! The static scene of a map as triangle meshes: ground, the xodr road surface (roads and raised
//! sidewalks with kerbs), painted lane markings, and simple buildings placed off the roads; and the car
//! mesh every vehicle instance is drawn from. Each vertex carries a colour and a semantic class.

use bytemuck::{Pod, Zeroable};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::map::Map;

/// Semantic classes rendered with the frames (the values in `/segmentation`).
pub mod class {
    /// Nothing drawn: sky.
    pub const SKY: u8 = 0;
    /// Drivable road surface.
    pub const ROAD: u8 = 1;
    /// Painted lane markings.
    pub const LANE_MARKING: u8 = 2;
    /// Any vehicle.
    pub const VEHICLE: u8 = 3;
    /// Sidewalks and kerbs.
    pub const SIDEWALK: u8 = 4;
    /// Ground, buildings and everything else static.
    pub const STATIC: u8 = 5;
    /// Class names by value.
    pub const NAMES: [&str; 6] = [
        "sky",
        "road",
        "lane_marking",
        "vehicle",
        "sidewalk",
        "static",
    ];
}

/// One vertex: position (m), normal, sRGB colour (alpha 1 = tinted by the instance, 0 = fixed) and
/// class.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    /// Position (m), z up.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Colour, 0–1.
    pub colour: [f32; 4],
    /// Semantic class ([`class`]).
    pub class_id: u32,
}

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle indices.
    pub indices: Vec<u32>,
}

impl MeshData {
    fn push_quad(
        &mut self,
        corners: [[f32; 3]; 4],
        normal: [f32; 3],
        colour: [f32; 4],
        class_id: u8,
    ) {
        let base = self.vertices.len() as u32;
        for p in corners {
            self.vertices.push(Vertex {
                position: p,
                normal,
                colour,
                class_id: class_id as u32,
            });
        }
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// An axis-aligned box from `lo` to `hi` (m), five faces (no bottom).
    fn push_box(&mut self, lo: [f32; 3], hi: [f32; 3], colour: [f32; 4], class_id: u8) {
        let [x0, y0, z0] = lo;
        let [x1, y1, z1] = hi;
        self.push_quad(
            [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
            [0.0, 0.0, 1.0],
            colour,
            class_id,
        );
        self.push_quad(
            [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],
            [0.0, -1.0, 0.0],
            colour,
            class_id,
        );
        self.push_quad(
            [[x1, y1, z0], [x0, y1, z0], [x0, y1, z1], [x1, y1, z1]],
            [0.0, 1.0, 0.0],
            colour,
            class_id,
        );
        self.push_quad(
            [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
            [1.0, 0.0, 0.0],
            colour,
            class_id,
        );
        self.push_quad(
            [[x0, y1, z0], [x0, y0, z0], [x0, y0, z1], [x0, y1, z1]],
            [-1.0, 0.0, 0.0],
            colour,
            class_id,
        );
    }
}

fn rgb(r: u8, g: u8, b: u8) -> [f32; 4] {
    [r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 0.0]
}

/// Builds the static scene of a map. Deterministic: buildings come from an RNG seeded by the map's hash.
pub fn static_scene(map: &Map) -> MeshData {
    let mut mesh = MeshData::default();
    let (lo, hi) = map.bounds();
    let pad = 250.0;
    mesh.push_quad(
        [
            [lo[0] - pad, lo[1] - pad, -0.05],
            [hi[0] + pad, lo[1] - pad, -0.05],
            [hi[0] + pad, hi[1] + pad, -0.05],
            [lo[0] - pad, hi[1] + pad, -0.05],
        ],
        [0.0, 0.0, 1.0],
        rgb(112, 128, 92),
        class::STATIC,
    );
    // Road surface from the xodr tessellation, coloured by lane type.
    let surface = map.network.surface_mesh();
    for span in &surface.lanes {
        let Some(lane) = map.network.lane(span.lane) else {
            continue;
        };
        let (colour, cls) = match lane.kind {
            xodr::LaneType::Sidewalk | xodr::LaneType::Curb => {
                (rgb(172, 168, 160), class::SIDEWALK)
            }
            k if k.is_drivable() => (rgb(70, 70, 74), class::ROAD),
            _ => (rgb(96, 100, 90), class::STATIC),
        };
        let base = mesh.vertices.len() as u32;
        let v0 = span.vertices.start;
        for i in span.vertices.clone() {
            let p = surface.vertices[i as usize];
            let n = surface.normals[i as usize];
            mesh.vertices.push(Vertex {
                position: [p.x, p.y, p.z],
                normal: [n.x, n.y, n.z],
                colour,
                class_id: cls as u32,
            });
        }
        for &ix in &surface.indices[span.indices.start as usize..span.indices.end as usize] {
            mesh.indices.push(base + (ix - v0));
        }
        if cls == class::SIDEWALK {
            push_kerbs(
                &mut mesh,
                &surface.vertices[span.vertices.start as usize..span.vertices.end as usize],
            );
        }
    }
    // Painted lines, raised a little above the surface.
    for mark in map.network.road_marks() {
        for line in &mark.lines {
            let colour = if line.color.eq_ignore_ascii_case("yellow") {
                rgb(225, 190, 60)
            } else {
                rgb(235, 235, 230)
            };
            for piece in &line.pieces {
                let c = piece.map(|p| [p.x, p.y, p.z + 0.02]);
                mesh.push_quad(c, [0.0, 0.0, 1.0], colour, class::LANE_MARKING);
            }
        }
    }
    add_buildings(map, &mut mesh);
    mesh
}

/// Kerbs: a vertical face under both edges of a raised lane (a sidewalk), whose tessellated
/// vertices alternate between its two edges.
fn push_kerbs(mesh: &mut MeshData, vertices: &[xodr::Point]) {
    let n = vertices.len();
    for side in 0..2 {
        for k in (side..n.saturating_sub(2)).step_by(2) {
            let (a, b) = (vertices[k], vertices[k + 2]);
            if a.z < 0.02 && b.z < 0.02 {
                continue;
            }
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let len = (dx * dx + dy * dy).sqrt().max(1e-6);
            let sign = if side == 0 { 1.0 } else { -1.0 };
            let normal = [-dy / len * sign, dx / len * sign, 0.0];
            mesh.push_quad(
                [
                    [a.x, a.y, 0.0],
                    [b.x, b.y, 0.0],
                    [b.x, b.y, b.z],
                    [a.x, a.y, a.z],
                ],
                normal,
                rgb(150, 146, 140),
                class::SIDEWALK,
            );
        }
    }
}

/// Boxes on a jittered grid wherever no driving lane comes within reach.
fn add_buildings(map: &Map, mesh: &mut MeshData) {
    let seed = u64::from_str_radix(&map.sha256[..16], 16).unwrap_or(0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = map.bounds();
    let step = 16.0;
    let palette = [
        rgb(190, 170, 140),
        rgb(150, 80, 60),
        rgb(160, 160, 165),
        rgb(205, 195, 175),
        rgb(120, 110, 100),
    ];
    let mut y = lo[1] - 30.0;
    while y < hi[1] + 30.0 {
        let mut x = lo[0] - 30.0;
        while x < hi[0] + 30.0 {
            let (w, d) = (
                rng.random_range(7.0..12.0f32),
                rng.random_range(7.0..12.0f32),
            );
            let h = rng.random_range(5.0..22.0f32);
            let colour = palette[rng.random_range(0..palette.len())];
            let c = [
                x + rng.random_range(-2.0..2.0),
                y + rng.random_range(-2.0..2.0),
            ];
            let clear = 0.5 * (w * w + d * d).sqrt() + 9.0;
            let near_road = map.graph.lanes.iter().any(|l| {
                let st = l.centre.project(c);
                st.t.abs() < clear && st.beyond < clear
            });
            if !near_road {
                mesh.push_box(
                    [c[0] - w / 2.0, c[1] - d / 2.0, 0.0],
                    [c[0] + w / 2.0, c[1] + d / 2.0, h],
                    colour,
                    class::STATIC,
                );
            }
            x += step;
        }
        y += step;
    }
}

/// The car every vehicle is drawn from, in a unit frame: length, width and height 1, origin at the
/// centre of the footprint, +x forward. The body is tinted by the instance colour; glass and tyres
/// keep their own.
pub fn car_mesh() -> MeshData {
    let mut m = MeshData::default();
    let paint = [1.0, 1.0, 1.0, 1.0];
    // Body: the lower 55 %, clear of the ground by 12 %.
    m.push_box([-0.5, -0.5, 0.12], [0.5, 0.5, 0.55], paint, class::VEHICLE);
    // Cabin: glass, set back from the nose.
    m.push_box(
        [-0.32, -0.45, 0.55],
        [0.22, 0.45, 1.0],
        rgb(45, 55, 70),
        class::VEHICLE,
    );
    // Roof in paint colour over the glass.
    m.push_box(
        [-0.30, -0.43, 0.97],
        [0.20, 0.43, 1.0],
        paint,
        class::VEHICLE,
    );
    // Tyres.
    for (x, y) in [(0.33, 0.44), (0.33, -0.44), (-0.33, 0.44), (-0.33, -0.44)] {
        m.push_box(
            [x - 0.08, y - 0.07, 0.0],
            [x + 0.08, y + 0.07, 0.2],
            rgb(20, 20, 20),
            class::VEHICLE,
        );
    }
    m
}
