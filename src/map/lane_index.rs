//! Which lanes a vehicle's body can overlap, by where its centre is: a uniform grid over the map
//! whose cells list every lane that comes within reach of them. Built once per map; the world asks
//! it, per vehicle and substep, which lanes to test its body against, instead of projecting the
//! vehicle on every lane of its neighbours' paths.
//!
//! Exactness: a lane is left out of a cell only where, for every point of the cell, the point lies
//! farther than the lane's *reach* from every box of the lane's centreline — its half width plus
//! [`MAX_HALF_DIAGONAL_M`], divided by the cosine of the lane's sharpest turn, plus a margin. By
//! [`Centreline::lateral_lower_bound`](super::geometry::Centreline::lateral_lower_bound), a body
//! centred there (with a half diagonal up to [`MAX_HALF_DIAGONAL_M`]) is then more than half the
//! lane's width plus its own half extent off the lane's centre, so it cannot overlap the lane.
//! Lanes that turn too sharply for the bound are listed everywhere.

use super::geometry::{Aabb, Vec2, SHARP_TURN_COS};
use super::graph::{Lane, LaneIdx};

/// Largest half diagonal (m) of a body the index answers for (the catalogue's largest car is
/// 5.2 × 2.1 m: 2.8 m); a larger body must be tested against every lane.
pub const MAX_HALF_DIAGONAL_M: f32 = 3.5;

/// Cell side (m).
const CELL_M: f32 = 8.0;

/// Added to every lane's reach (m), for rounding.
const MARGIN_M: f32 = 0.25;

/// How far (m) the grid reaches beyond the lanes' centrelines: a body on an outermost lane, or
/// beside it, is still inside the grid (off it, every lane must be asked).
const BORDER_M: f32 = 20.0;

/// The lanes within reach of each cell of a grid over the map.
#[derive(Debug, Clone, Default)]
pub struct LaneIndex {
    /// The box (m) the cells cover.
    bounds: Aabb,
    cols: usize,
    rows: usize,
    /// Lanes per cell (row-major), ascending.
    cells: Vec<Vec<LaneIdx>>,
    /// Lanes whose sharpest turn defeats the bound: within reach of every point.
    everywhere: Vec<LaneIdx>,
}

impl LaneIndex {
    /// Indexes `lanes`.
    pub fn new(lanes: &[Lane]) -> Self {
        let mut bounds = [
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        ];
        for b in lanes.iter().map(|l| l.centre.bounds()) {
            bounds = [
                bounds[0].min(b[0]),
                bounds[1].min(b[1]),
                bounds[2].max(b[2]),
                bounds[3].max(b[3]),
            ];
        }
        if lanes.is_empty() {
            bounds = [0.0; 4];
        }
        let bounds = [
            bounds[0] - BORDER_M,
            bounds[1] - BORDER_M,
            bounds[2] + BORDER_M,
            bounds[3] + BORDER_M,
        ];
        let span = |lo: f32, hi: f32| ((hi - lo) / CELL_M).floor() as usize + 1;
        let (cols, rows) = (span(bounds[0], bounds[2]), span(bounds[1], bounds[3]));
        let mut index = Self {
            bounds,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
            everywhere: Vec::new(),
        };
        for lane in lanes {
            let idx = lane.id;
            let cos = lane.centre.cos_sharpest_turn();
            if cos < SHARP_TURN_COS {
                index.everywhere.push(idx);
                continue;
            }
            let reach = (lane.width / 2.0 + MAX_HALF_DIAGONAL_M) / cos + MARGIN_M;
            for b in lane.centre.boxes() {
                let (c0, r0) = index.cell_of([b[0] - reach, b[1] - reach]);
                let (c1, r1) = index.cell_of([b[2] + reach, b[3] + reach]);
                for r in r0..=r1 {
                    for c in c0..=c1 {
                        let cell = &mut index.cells[r * cols + c];
                        if cell.last() != Some(&idx) {
                            cell.push(idx);
                        }
                    }
                }
            }
        }
        index
    }

    /// The column and row of `p`, clamped to the grid.
    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let index =
            |x: f32, lo: f32, n: usize| (((x - lo) / CELL_M).floor().max(0.0) as usize).min(n - 1);
        (
            index(p[0], self.bounds[0], self.cols),
            index(p[1], self.bounds[1], self.rows),
        )
    }

    /// Whether `p` lies in the grid's box (outside it, clamping to a border cell would not be
    /// exact: ask every lane).
    fn covers(&self, p: Vec2) -> bool {
        p[0] >= self.bounds[0]
            && p[0] <= self.bounds[2]
            && p[1] >= self.bounds[1]
            && p[1] <= self.bounds[3]
    }

    /// The lanes a body centred at `p` (half diagonal up to [`MAX_HALF_DIAGONAL_M`]) may overlap:
    /// `None` when `p` lies off the indexed box (then any lane may), else two ascending lists
    /// (the cell's lanes, and the lanes listed everywhere).
    pub fn lanes_near(&self, p: Vec2) -> Option<(&[LaneIdx], &[LaneIdx])> {
        if !self.covers(p) {
            return None;
        }
        let (c, r) = self.cell_of(p);
        Some((&self.cells[r * self.cols + c], &self.everywhere))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use rand::{Rng, SeedableRng};

    /// Random points over Town05 and glad-town: every lane the index leaves out of a point's cell
    /// has a lateral lower bound beyond its half width plus the largest half diagonal, so no body
    /// centred there could overlap it; and the index does leave most lanes out.
    #[test]
    fn a_lane_left_out_is_out_of_reach() {
        let town05 = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr")).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for map in [Map::builtin(), town05] {
            let lanes = &map.graph.lanes;
            let index = LaneIndex::new(lanes);
            // No lane hooks off sideways (the graph trims the importer's hooks), so none needs
            // listing everywhere.
            assert!(
                index.everywhere.is_empty(),
                "{}: {:?}",
                map.name,
                index.everywhere
            );
            let (mut listed, mut asked) = (0usize, 0usize);
            for _ in 0..3000 {
                let b = index.bounds;
                let p = [rng.random_range(b[0]..b[2]), rng.random_range(b[1]..b[3])];
                let (near, everywhere) = index.lanes_near(p).expect("inside the box");
                listed += near.len() + everywhere.len();
                asked += lanes.len();
                for lane in lanes.iter() {
                    let idx = lane.id;
                    if near.contains(&idx) || everywhere.contains(&idx) {
                        continue;
                    }
                    let bound = lane.centre.lateral_lower_bound(p);
                    assert!(
                        bound > lane.width / 2.0 + MAX_HALF_DIAGONAL_M,
                        "{}: lane {idx} left out at {p:?} with bound {bound}",
                        map.name
                    );
                }
            }
            assert!(
                listed * 10 < asked,
                "{}: {listed} of {asked} lanes listed",
                map.name
            );
        }
    }
}
