//! One uniform grid for the crate's broad phases: the roadmap's milestones (radius queries)
//! and the obstacles (box queries) each keep their items in one.

use glam::Vec2;

/// A uniform grid over a rectangle, each cell a list of items. Points outside the rectangle
/// fall in the border cells, and queries clamp the same way, so they still find them.
#[derive(Debug, Clone)]
pub(crate) struct Grid<T> {
    origin: Vec2,
    cell: f32,
    cols: i32,
    rows: i32,
    cells: Vec<Vec<T>>,
}

impl<T: Copy + PartialEq> Default for Grid<T> {
    /// One cell at the origin.
    fn default() -> Self {
        Self::new(Vec2::ZERO, Vec2::ZERO, 1.0)
    }
}

impl<T: Copy + PartialEq> Grid<T> {
    /// A grid from `lo` over `span` with square cells of side `cell` (the caller keeps the
    /// count of cells sensible), at least one cell each way.
    #[expect(
        clippy::cast_possible_truncation,
        reason = "the caller bounds the cell count"
    )]
    pub(crate) fn new(lo: Vec2, span: Vec2, cell: f32) -> Self {
        let cols = ((span.x / cell).floor() as i32 + 1).max(1);
        let rows = ((span.y / cell).floor() as i32 + 1).max(1);
        Self {
            origin: lo,
            cell,
            cols,
            rows,
            cells: (0..cols * rows).map(|_| Vec::new()).collect(),
        }
    }

    /// How many cells there are.
    #[cfg(test)]
    pub(crate) fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// The side of a cell.
    pub(crate) fn cell_size(&self) -> f32 {
        self.cell
    }

    /// The cell (column, row) of `p`, clamped to the grid.
    #[expect(
        clippy::cast_possible_truncation,
        reason = "saturating, then clamped to the grid"
    )]
    #[inline]
    pub(crate) fn cell_of(&self, p: Vec2) -> (i32, i32) {
        // Clamped to >= 0 before the cast (NaN too), truncation is floor; the cast saturates
        // and the `min` takes it to the border.
        let q = ((p - self.origin) / self.cell).max(Vec2::ZERO);
        (
            (q.x as i32).min(self.cols - 1),
            (q.y as i32).min(self.rows - 1),
        )
    }

    fn index(&self, (c, r): (i32, i32)) -> usize {
        (r * self.cols + c) as usize
    }

    /// Stores `item` in the cell of `p`.
    pub(crate) fn insert(&mut self, item: T, p: Vec2) {
        let i = self.index(self.cell_of(p));
        self.cells[i].push(item);
    }

    /// Stores `item` in every cell the box `lo`..`hi` touches.
    pub(crate) fn insert_box(&mut self, item: T, lo: Vec2, hi: Vec2) {
        let ((c0, r0), (c1, r1)) = (self.cell_of(lo), self.cell_of(hi));
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = self.index((c, r));
                self.cells[i].push(item);
            }
        }
    }

    /// Removes `item` from the cell of `p`.
    pub(crate) fn remove(&mut self, item: T, p: Vec2) {
        let i = self.index(self.cell_of(p));
        self.cells[i].retain(|&x| x != item);
    }

    /// How many cells the box `lo`..`hi` touches.
    pub(crate) fn cells_touched(&self, lo: Vec2, hi: Vec2) -> i32 {
        let ((c0, r0), (c1, r1)) = (self.cell_of(lo), self.cell_of(hi));
        (c1 - c0 + 1) * (r1 - r0 + 1)
    }

    /// Calls `f` with each cell the box `lo`..`hi` touches, with its (column, row), row by
    /// row, until `f` returns `true`; returns whether it did. Plain loops: the broad phases
    /// call this for every edge a build tests.
    #[inline]
    pub(crate) fn any_cell_in(
        &self,
        lo: Vec2,
        hi: Vec2,
        f: impl FnMut((i32, i32), &[T]) -> bool,
    ) -> bool {
        self.any_cell_between(self.cell_of(lo), self.cell_of(hi), f)
    }

    /// As [`Grid::any_cell_in`], for the cells from `(c0, r0)` to `(c1, r1)` the caller has
    /// already found.
    #[inline]
    pub(crate) fn any_cell_between(
        &self,
        (c0, r0): (i32, i32),
        (c1, r1): (i32, i32),
        mut f: impl FnMut((i32, i32), &[T]) -> bool,
    ) -> bool {
        for r in r0..=r1 {
            for c in c0..=c1 {
                if f((c, r), &self.cells[(r * self.cols + c) as usize]) {
                    return true;
                }
            }
        }
        false
    }

    /// Every item stored within `radius` of `p`, and maybe a little farther (the caller
    /// checks), into `out`.
    pub(crate) fn near(&self, p: Vec2, radius: f32, out: &mut Vec<T>) {
        out.clear();
        let reach = Vec2::splat(radius);
        self.any_cell_in(p - reach, p + reach, |_, items| {
            out.extend_from_slice(items);
            false
        });
    }

    /// A grid over `points` holding each one's item from `item(index)`, every cell
    /// allocated once to its exact size.
    pub(crate) fn filled(mut self, points: &[Vec2], item: impl Fn(usize) -> T) -> Self {
        let cells: Vec<usize> = points
            .iter()
            .map(|&p| self.index(self.cell_of(p)))
            .collect();
        let mut count = vec![0usize; self.cells.len()];
        for &c in &cells {
            count[c] += 1;
        }
        for (bucket, &n) in self.cells.iter_mut().zip(&count) {
            bucket.reserve_exact(n);
        }
        for (i, &c) in cells.iter().enumerate() {
            self.cells[c].push(item(i));
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_outside_the_grid_are_found_in_its_border_cells() {
        let mut grid: Grid<u32> = Grid::new(Vec2::ZERO, Vec2::splat(10.0), 2.0);
        grid.insert(1, Vec2::new(-50.0, 3.0));
        grid.insert(2, Vec2::new(5.0, 5.0));
        let mut out = Vec::new();
        grid.near(Vec2::new(-49.0, 3.0), 1.0, &mut out);
        assert_eq!(out, [1]);
        grid.near(Vec2::new(5.0, 5.0), 10.0, &mut out);
        out.sort_unstable();
        assert_eq!(out, [1, 2]);
        grid.remove(1, Vec2::new(-50.0, 3.0));
        grid.near(Vec2::ZERO, 100.0, &mut out);
        assert_eq!(out, [2]);
    }

    #[test]
    fn a_box_is_stored_in_every_cell_it_touches() {
        let mut grid: Grid<u32> = Grid::new(Vec2::ZERO, Vec2::splat(10.0), 2.0);
        grid.insert_box(7, Vec2::new(1.0, 1.0), Vec2::new(5.0, 3.0));
        assert_eq!(
            grid.cells_touched(Vec2::new(1.0, 1.0), Vec2::new(5.0, 3.0)),
            6
        );
        let mut hits = Vec::new();
        grid.any_cell_in(Vec2::ZERO, Vec2::splat(10.0), |cell, items| {
            if items.contains(&7) {
                hits.push(cell);
            }
            false
        });
        assert_eq!(hits, [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]);
        // NaN goes to a border cell, not out of bounds.
        assert_eq!(grid.cell_of(Vec2::NAN), (0, 0));
    }
}
