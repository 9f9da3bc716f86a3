//! A uniform grid over the map of where the world's active vehicles are, rebuilt whenever they
//! move: the leader, neighbour and gap searches ask it for the vehicles within their perception
//! range instead of walking every vehicle, which keeps a substep's cost linear in the vehicle count.
//!
//! Cells are square, one perception range wide, so the vehicles within range of a point lie in the
//! 3 × 3 cells around it. Positions outside the map's box fall into its border cells (clamping
//! keeps the cell of every point within range inside the queried block). Each cell lists its
//! vehicles in id order and a query returns ids in ascending order, so a search over the grid
//! visits candidates in the order a walk of every vehicle would, and breaks ties the same way.

use crate::map::geometry::{dist, Aabb, Vec2};

/// A vehicle's index in the world ([`super::VehicleId`]).
type Id = usize;

/// Where the active vehicles are, by cell.
#[derive(Debug, Clone)]
pub struct VehicleGrid {
    /// The box (m) the cells cover: `[min x, min y, max x, max y]`.
    bounds: Aabb,
    /// Cell side (m), at least 1.
    cell_m: f32,
    /// Columns and rows.
    cols: usize,
    rows: usize,
    /// Vehicle ids per cell (row-major), ascending.
    cells: Vec<Vec<Id>>,
}

impl VehicleGrid {
    /// An empty grid over `bounds` (m) with cells `cell_m` metres wide.
    pub fn new(bounds: Aabb, cell_m: f32) -> Self {
        let cell_m = cell_m.max(1.0);
        let span =
            |lo: f32, hi: f32| (((hi - lo).max(0.0) / cell_m).floor() as usize + 1).min(4096);
        let (cols, rows) = (span(bounds[0], bounds[2]), span(bounds[1], bounds[3]));
        Self {
            bounds,
            cell_m,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        }
    }

    /// The column and row of `p`, clamped to the grid.
    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let index = |x: f32, lo: f32, n: usize| {
            (((x - lo) / self.cell_m).floor().max(0.0) as usize).min(n - 1)
        };
        (
            index(p[0], self.bounds[0], self.cols),
            index(p[1], self.bounds[1], self.rows),
        )
    }

    /// Files a vehicle at `p` that was just spawned (its id above every filed one).
    pub fn insert(&mut self, id: Id, p: Vec2) {
        let (c, r) = self.cell_of(p);
        self.cells[r * self.cols + c].push(id);
    }

    /// Files the active vehicles, `(id, centre)` in ascending id order, each under its cell.
    pub fn rebuild(&mut self, active: impl IntoIterator<Item = (Id, Vec2)>) {
        for cell in &mut self.cells {
            cell.clear();
        }
        for (id, p) in active {
            let (c, r) = self.cell_of(p);
            self.cells[r * self.cols + c].push(id);
        }
    }

    /// The filed vehicles whose centres (`position` of an id) lie within `range` metres of `p`,
    /// ascending by id, into `out` (cleared first).
    pub fn within(&self, position: impl Fn(Id) -> Vec2, p: Vec2, range: f32, out: &mut Vec<Id>) {
        out.clear();
        let (c0, r0) = self.cell_of([p[0] - range, p[1] - range]);
        let (c1, r1) = self.cell_of([p[0] + range, p[1] + range]);
        for r in r0..=r1 {
            for c in c0..=c1 {
                out.extend(
                    self.cells[r * self.cols + c]
                        .iter()
                        .copied()
                        .filter(|&id| dist(position(id), p) <= range),
                );
            }
        }
        out.sort_unstable();
    }
}
