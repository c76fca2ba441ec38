//! Free space: points at least the body radius from every wall and obstacle edge that are
//! reachable from the start pose without crossing one.
//!
//! Reachability is computed once by a flood fill over a grid of `CELL_CM` cells. Two neighbouring
//! cells whose centres both have clearance at least the body radius cannot have an edge between
//! them (it would pass within half a cell of one centre), so clearance alone decides connectivity
//! as long as the cell is smaller than the body diameter.

use super::WorldError;
use crate::geom::{DVec2, SegmentIndex, MAX_CELLS};
use crate::rng::SimRng;

/// Grid resolution of the reachability flood fill (cm).
pub const CELL_CM: f64 = 5.0;

/// The reachable free space of a world.
#[derive(Debug, Clone)]
pub struct FreeSpace {
    origin: DVec2,
    cell_cm: f64,
    cols: usize,
    rows: usize,
    radius_cm: f64,
    reachable: Vec<bool>,
    /// Indices of reachable cells, in row-major order (for uniform sampling).
    cells: Vec<u32>,
    index: SegmentIndex,
}

/// The flood fill's grid over a world: where it starts, its cell size and its shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FloodGrid {
    pub origin: DVec2,
    pub cell_cm: f64,
    pub cols: usize,
    pub rows: usize,
}

impl FloodGrid {
    /// The grid that covers the box `lo..hi` (the walls' and obstacles' bounds) and `start`, with
    /// one cell to spare all round, in cells of [`CELL_CM`] (or the body radius if smaller).
    /// Refused, before anything is allocated, if it would have more than [`MAX_CELLS`] cells
    /// (2^22: a 102 m square room at 5 cm): the fill runs on every edit of a world in the page.
    pub fn covering(
        lo: DVec2,
        hi: DVec2,
        start: DVec2,
        radius_cm: f64,
    ) -> Result<FloodGrid, WorldError> {
        let cell_cm = CELL_CM.min(radius_cm);
        let origin = DVec2::new(lo.x.min(start.x) - cell_cm, lo.y.min(start.y) - cell_cm);
        let top = DVec2::new(hi.x.max(start.x) + cell_cm, hi.y.max(start.y) + cell_cm);
        let size = top - origin;
        // In floats, so that no extent (even 1e308 cm) can overflow before it is refused.
        let cols = (size.x / cell_cm).ceil().max(1.0);
        let rows = (size.y / cell_cm).ceil().max(1.0);
        let cells = cols * rows;
        if cells.is_nan() || cells > MAX_CELLS as f64 {
            return Err(WorldError::TooLarge {
                width_cm: size.x - 2.0 * cell_cm,
                height_cm: size.y - 2.0 * cell_cm,
                cell_cm,
                cells,
                max_cells: MAX_CELLS as u64,
            });
        }
        Ok(FloodGrid {
            origin,
            cell_cm,
            cols: cols as usize,
            rows: rows as usize,
        })
    }
}

impl FreeSpace {
    /// Flood-fill the free space reachable from `start` over a grid already checked by
    /// [`FloodGrid::covering`].
    pub(crate) fn fill(
        grid: FloodGrid,
        index: &SegmentIndex,
        start: DVec2,
        radius_cm: f64,
    ) -> FreeSpace {
        let FloodGrid {
            origin,
            cell_cm,
            cols,
            rows,
        } = grid;
        let mut fs = FreeSpace {
            origin,
            cell_cm,
            cols,
            rows,
            radius_cm,
            reachable: vec![false; cols * rows],
            cells: Vec::new(),
            index: index.clone(),
        };
        let clear = |c: usize, r: usize| {
            let p = fs.centre(c, r);
            index.nearest_distance(p, radius_cm).is_none()
        };
        let sc = ((start.x - origin.x) / cell_cm) as usize;
        let sr = ((start.y - origin.y) / cell_cm) as usize;
        let mut seen = vec![false; cols * rows];
        let mut stack = vec![(sc.min(cols - 1), sr.min(rows - 1))];
        let mut reachable = vec![false; cols * rows];
        while let Some((c, r)) = stack.pop() {
            let i = r * cols + c;
            if seen[i] {
                continue;
            }
            seen[i] = true;
            if !clear(c, r) {
                continue;
            }
            reachable[i] = true;
            if c > 0 {
                stack.push((c - 1, r));
            }
            if c + 1 < cols {
                stack.push((c + 1, r));
            }
            if r > 0 {
                stack.push((c, r - 1));
            }
            if r + 1 < rows {
                stack.push((c, r + 1));
            }
        }
        fs.cells = (0..reachable.len() as u32)
            .filter(|&i| reachable[i as usize])
            .collect();
        fs.reachable = reachable;
        fs
    }

    fn centre(&self, c: usize, r: usize) -> DVec2 {
        self.origin
            + DVec2::new(
                (c as f64 + 0.5) * self.cell_cm,
                (r as f64 + 0.5) * self.cell_cm,
            )
    }

    fn cell_of(&self, p: DVec2) -> Option<usize> {
        let q = (p - self.origin) / self.cell_cm;
        if q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        let (c, r) = (q.x as usize, q.y as usize);
        (c < self.cols && r < self.rows).then_some(r * self.cols + c)
    }

    /// Whether `p` is free: at least the body radius from every edge, in a reachable cell.
    pub fn contains(&self, p: DVec2) -> bool {
        match self.cell_of(p) {
            Some(i) => {
                self.reachable[i] && self.index.nearest_distance(p, self.radius_cm).is_none()
            }
            None => false,
        }
    }

    /// Approximate free area in m² (reachable cells × cell area).
    pub fn area_m2(&self) -> f64 {
        self.cells.len() as f64 * self.cell_cm * self.cell_cm / 10_000.0
    }

    /// Number of reachable grid cells.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// A uniformly drawn free point (`None` only if the free space is empty).
    pub fn sample(&self, rng: &mut SimRng) -> Option<DVec2> {
        if self.cells.is_empty() {
            return None;
        }
        for _ in 0..64 {
            let i = self.cells[rng.below(self.cells.len() as u64) as usize] as usize;
            let (c, r) = (i % self.cols, i / self.cols);
            let corner = self.origin + DVec2::new(c as f64, r as f64) * self.cell_cm;
            let p = corner + DVec2::new(rng.uniform() * self.cell_cm, rng.uniform() * self.cell_cm);
            if self.contains(p) {
                return Some(p);
            }
        }
        let i = self.cells[0] as usize;
        Some(self.centre(i % self.cols, i / self.cols))
    }
}
