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

/// What the grid files: a vehicle's place in the world's per-vehicle tables (the world's
/// `VehicleId`), which also indexes the neighbour lists.
pub trait Slot: Copy + Ord {
    /// Its position in a per-vehicle table.
    fn slot(self) -> usize;
}

impl Slot for usize {
    fn slot(self) -> usize {
        self
    }
}

/// Where the active vehicles are, by cell.
#[derive(Debug, Clone)]
pub struct VehicleGrid<Id> {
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

impl<Id: Slot> VehicleGrid<Id> {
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

    /// For every filed vehicle, the other filed vehicles whose centres lie within `range` metres
    /// of its own, ascending by id, into `lists[id.slot()]` (every list is cleared first) — what
    /// [`VehicleGrid::within`] gives each of them, itself left out, with the distance of each pair
    /// computed once (it is symmetric to the bit). Pairs within range lie in the same or adjacent
    /// cells, as cells are at least `range` wide (clamping to the border cells keeps that); where
    /// they are not (`range` wider than a cell), each vehicle is asked by [`VehicleGrid::within`].
    pub fn neighbour_lists(
        &self,
        position: impl Fn(Id) -> Vec2,
        range: f32,
        lists: &mut [Vec<Id>],
    ) {
        for list in lists.iter_mut() {
            list.clear();
        }
        if range > self.cell_m {
            for cell in &self.cells {
                for &id in cell {
                    let mut out = std::mem::take(&mut lists[id.slot()]);
                    self.within(&position, position(id), range, &mut out);
                    out.retain(|&o| o != id);
                    lists[id.slot()] = out;
                }
            }
            return;
        }
        let mut link = |a: Id, pa: Vec2, b: Id| {
            if dist(position(b), pa) <= range {
                lists[a.slot()].push(b);
                lists[b.slot()].push(a);
            }
        };
        for r in 0..self.rows {
            for c in 0..self.cols {
                let here = &self.cells[r * self.cols + c];
                for (k, &a) in here.iter().enumerate() {
                    let pa = position(a);
                    for &b in &here[k + 1..] {
                        link(a, pa, b);
                    }
                }
                // The four neighbours after this cell in row-major order: each pair of adjacent
                // cells is visited once.
                for (dr, dc) in [(0, 1), (1, -1), (1, 0), (1, 1)] {
                    let (r2, c2) = (r + dr, c as isize + dc);
                    if r2 >= self.rows || c2 < 0 || c2 as usize >= self.cols {
                        continue;
                    }
                    let there = &self.cells[r2 * self.cols + c2 as usize];
                    for &a in here {
                        let pa = position(a);
                        for &b in there {
                            link(a, pa, b);
                        }
                    }
                }
            }
        }
        for cell in &self.cells {
            for &id in cell {
                lists[id.slot()].sort_unstable();
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The neighbour lists are what a query per vehicle returns, itself left out: on random
    /// scenes with points inside and outside the grid's box, cells as wide as the range, wider,
    /// and narrower (then each vehicle is queried).
    #[test]
    fn neighbour_lists_equal_a_query_per_vehicle() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (cell, range) in [(60.0, 60.0), (80.0, 60.0), (30.0, 60.0)] {
            for _ in 0..20 {
                let n = rng.random_range(0..150);
                let points: Vec<Vec2> = (0..n)
                    .map(|_| {
                        [
                            rng.random_range(-50.0..450.0),
                            rng.random_range(-50.0..350.0),
                        ]
                    })
                    .collect();
                let mut grid = VehicleGrid::new([0.0, 0.0, 400.0, 300.0], cell);
                grid.rebuild(points.iter().copied().enumerate());
                let mut lists = vec![Vec::new(); n];
                grid.neighbour_lists(|i| points[i], range, &mut lists);
                for (i, list) in lists.iter().enumerate() {
                    let mut expected = Vec::new();
                    grid.within(|j| points[j], points[i], range, &mut expected);
                    expected.retain(|&j| j != i);
                    assert_eq!(
                        list, &expected,
                        "vehicle {i}, cells {cell} m, range {range} m"
                    );
                }
            }
        }
    }
}
