//! The grid walks of [`SegmentIndex::cast`] (see the module docs of `index`).

use glam::DVec2;

use super::super::segment::{ray_t, RayHit};
use super::{fmin, SegmentIndex};

/// Where a grid walk starts: the cell (flat index; the padded grid has fewer than 2^32 cells,
/// see [`MAX_CELLS`](super::MAX_CELLS) and [`pad_rings`](super::pad_rings)), the distances
/// along the ray to its next boundary on each axis, and per axis the distance per cell (finite:
/// `f64::MAX` for a zero component) and the flat-index step (wrapping).
#[derive(Debug, Clone, Copy)]
struct WalkStart {
    cell: u32,
    tx: f64,
    ty: f64,
    dtx: f64,
    dty: f64,
    sx: u32,
    sy: u32,
}

impl SegmentIndex {
    /// [`SegmentIndex::cast`] by a walk. `short` (only for a ray whose sector list is a stop
    /// entry: a unit direction, `0 <= max_dist_cm <=` the lists' range, from a point of their
    /// cells, where no such ray can come near the grid's edge: the padding is deeper than the
    /// lists' range and their margin over the segments' box, as it is unless the grid is tiny)
    /// takes the short walk without the tests of [`SegmentIndex::cast_walk`].
    #[cold]
    #[inline(never)]
    pub(super) fn cast_stop(
        &self,
        short: bool,
        origin: DVec2,
        dir_unit: DVec2,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        if short {
            let g = (origin - self.lo) * self.inv_cell;
            return self.walk_short(origin, dir_unit, g, max_dist_cm);
        }
        self.cast_walk(origin, dir_unit, max_dist_cm)
    }

    /// [`SegmentIndex::cast`] by a grid walk. The origin in cell units: the common case, a
    /// valid ray starting inside the grid, goes straight to the walk; everything else (outside,
    /// NaN, bad limits) takes the slow path.
    #[inline(never)]
    pub(super) fn cast_walk(
        &self,
        origin: DVec2,
        dir_unit: DVec2,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        let g = (origin - self.lo) * self.inv_cell;
        // Short rays among the segments' cells (the sonar's) cannot leave the padded grid.
        let reach = DVec2::splat(max_dist_cm) * dir_unit.abs();
        let short = (max_dist_cm >= 0.0)
            & (reach.x <= self.short_reach)
            & (reach.y <= self.short_reach)
            & (g.x >= self.inner_lo)
            & (g.y >= self.inner_lo)
            & (g.x < self.inner_hi.x)
            & (g.y < self.inner_hi.y);
        if short {
            return self.walk_short(origin, dir_unit, g, max_dist_cm);
        }
        let inside = (g.x >= 0.0) & (g.y >= 0.0) & (g.x < self.n_f.x) & (g.y < self.n_f.y);
        if inside & (max_dist_cm >= 0.0) & dir_unit.is_finite() {
            self.walk(origin, dir_unit, g, 0.0, max_dist_cm, max_dist_cm)
        } else {
            self.cast_from_outside(origin, dir_unit, max_dist_cm)
        }
    }

    /// [`SegmentIndex::cast`] for rays starting outside the grid (and invalid input): clip the
    /// ray to the grid box, then walk from where it enters.
    #[inline(never)]
    fn cast_from_outside(
        &self,
        origin: DVec2,
        dir_unit: DVec2,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        if (max_dist_cm.is_nan() || max_dist_cm < 0.0)
            || !origin.is_finite()
            || !dir_unit.is_finite()
            || self.cell_items.is_empty()
        {
            return None;
        }
        let (mut t0, mut t1) = (0.0f64, max_dist_cm);
        for k in 0..2 {
            let (o, d, lo, hi) = (origin[k], dir_unit[k], self.lo[k], self.hi[k]);
            if d == 0.0 {
                if o < lo || o > hi {
                    return None;
                }
            } else {
                let (ta, tb) = ((lo - o) / d, (hi - o) / d);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 {
            return None;
        }
        // The entry point in cell units (on the grid's edge up to rounding; `walk` clamps).
        let g = (origin + dir_unit * t0 - self.lo) * self.inv_cell;
        self.walk(origin, dir_unit, g, t0, t1, max_dist_cm)
    }

    /// The grid walk (Amanatides-Woo) for the ray `origin + t dir`, entering the grid at
    /// distance `t0` at `g` (cell units, inside the grid), up to `t1` (`<= max_dist_cm`).
    #[inline(always)]
    fn walk(
        &self,
        origin: DVec2,
        dir: DVec2,
        g: DVec2,
        t0: f64,
        t1: f64,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        // Per axis: the distance along the ray to the next cell boundary (`tx`, `ty`), its
        // increment per cell, the flat-index step and the steps left before leaving the grid.
        // A zero direction component never steps (infinite distance).
        // (`as` saturates: negative to 0; `frac` may then be slightly below 0 or, on the top
        // edge, up to 1, which only moves the first boundary by rounding.)
        let (nx, ny) = (self.nx, self.ny);
        let cx = (g.x as u32 as usize).min(nx - 1);
        let cy = (g.y as u32 as usize).min(ny - 1);
        let h = self.cell_cm;
        let (fx, fy) = (g.x - cx as f64, g.y - cy as f64);
        // A zero component never steps: its first boundary is at infinity. The steps are kept
        // finite (`f64::MAX` at most) so the exit distance below is never `inf - inf`.
        let (dtx, dty) = (
            fmin(h / dir.x.abs(), f64::MAX),
            fmin(h / dir.y.abs(), f64::MAX),
        );
        let nx32 = nx as u32;
        let (tx, sx, lx) = if dir.x > 0.0 {
            (t0 + (1.0 - fx) * dtx, 1u32, nx - 1 - cx)
        } else if dir.x < 0.0 {
            (t0 + fx * dtx, 1u32.wrapping_neg(), cx)
        } else {
            (f64::INFINITY, 0, 0)
        };
        let (ty, sy, ly) = if dir.y > 0.0 {
            (t0 + (1.0 - fy) * dty, nx32, ny - 1 - cy)
        } else if dir.y < 0.0 {
            (t0 + fy * dty, nx32.wrapping_neg(), cy)
        } else {
            (f64::INFINITY, 0, 0)
        };
        // Where the ray would step into the ring of empty cells around the grid (`l - 1` more
        // boundaries on each axis; negative when it starts in the ring heading out). Nothing can
        // be hit beyond, so the walk needs no per-axis step counters: rounding may take it one
        // step into the ring, which is empty and still inside the array.
        let exit = fmin(tx + (lx as f64 - 1.0) * dtx, ty + (ly as f64 - 1.0) * dty);
        let end = fmin(t1, exit);
        let cell = (cy * nx + cx) as u32;
        let start = WalkStart {
            cell,
            tx,
            ty,
            dtx,
            dty,
            sx,
            sy,
        };
        self.walk_cells(origin, dir, start, Some(end), max_dist_cm)
    }

    /// The loop of [`SegmentIndex::walk`] and [`SegmentIndex::walk_short`]: from the start
    /// cell, test each cell's segments and step to the next until the next boundary lies
    /// beyond the best hit or `end` (`None` for the short walk, which ends at the best hit).
    #[inline(always)]
    fn walk_cells(
        &self,
        origin: DVec2,
        dir: DVec2,
        start: WalkStart,
        end: Option<f64>,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        let WalkStart {
            mut cell,
            mut tx,
            mut ty,
            dtx,
            dty,
            sx,
            sy,
        } = start;
        // Hits beyond `max_dist_cm` are refused by starting from it (an id of u32::MAX means
        // none yet; a hit at exactly `max_dist_cm` is accepted through the tie rule; a miss is
        // +inf, never below `f64::MAX`).
        let mut best_t = fmin(max_dist_cm, f64::MAX);
        let mut best_id = u32::MAX;
        // Where the walk ends: the best hit or `end` (updated after each cell with entries).
        let limit_of = |best_t: f64| match end {
            Some(end) => fmin(best_t, end),
            None => best_t,
        };
        let mut limit = limit_of(best_t);
        let starts = &self.cell_start[..];
        let items = &self.cell_items[..];
        loop {
            // One bounds check for both offsets (`cell` is a `u32`, so `c + 2` cannot wrap; the
            // padding keeps the walk inside the array).
            let c = cell as usize;
            let &[s, e] = &starts[c..c + 2] else {
                unreachable!("two offsets")
            };
            if s != e {
                for it in &items[s as usize..e as usize] {
                    let t = ray_t(origin, dir, it.a, it.d);
                    // A miss (+inf) is never better (the best is at most `f64::MAX`): skip the
                    // update. Otherwise nearest, then the lower index (selects: a hit is a coin
                    // toss too).
                    if t != f64::INFINITY {
                        let better = (t < best_t) | ((t == best_t) & (it.id < best_id));
                        best_id = if better { it.id } else { best_id };
                        best_t = fmin(t, best_t);
                    }
                }
                limit = limit_of(best_t);
            }
            // Step along the axis whose boundary comes first (selected, not branched on: for
            // most directions the choice alternates irregularly), until that boundary is
            // beyond the best hit or the end of the ray.
            let along_x = tx < ty;
            if fmin(tx, ty) >= limit {
                break;
            }
            cell = cell.wrapping_add(if along_x { sx } else { sy });
            // Arithmetic, not a select (which the compiler would turn back into a branch):
            // adding 0 * a finite step leaves the other boundary exactly as it was.
            let kx = along_x as u8 as f64;
            tx += kx * dtx;
            ty += (1.0 - kx) * dty;
        }
        if best_id == u32::MAX {
            None
        } else {
            Some(self.hit(origin, dir, best_t, best_id))
        }
    }

    /// [`SegmentIndex::walk`] for a ray that cannot leave the grid (see
    /// [`SHORT_RAY_CM`](super::SHORT_RAY_CM)): no exit distance, so the walk ends at the best
    /// hit or at `max_dist_cm`. `g` is the origin in cell units, more than the ray's reach plus
    /// one cell inside the grid on each axis (among the inner cells, or see
    /// [`SegmentIndex::cast_stop`]); `dir` is finite (else the callers' tests fail), and may be
    /// zero.
    #[inline(always)]
    fn walk_short(&self, origin: DVec2, dir: DVec2, g: DVec2, max_dist_cm: f64) -> Option<RayHit> {
        let nx = self.nx as u32;
        // `g` is positive and below the grid's size, so `as` is the floor (through `u32`: one
        // instruction, where a conversion to `usize` takes several).
        let (cx, cy) = (g.x as u32, g.y as u32);
        let (px, py) = (dir.x > 0.0, dir.y > 0.0);
        // Distance per cell along each axis (`f64::MAX` for a zero component, so that a step
        // times 0 is 0), and to the first boundary: the far side of the cell in the direction
        // of travel. A zero component takes the near side, `f64::MAX` times its distance in
        // cells away: where that is within the ray (the origin on that side, or an absurdly
        // long ray), the walk steps once into the neighbour across it, and then never again on
        // that axis; an extra cell only adds segments to test, so the answer is the same.
        let dt = (DVec2::splat(self.cell_cm) / dir.abs()).min(DVec2::splat(f64::MAX));
        let side = DVec2::new((cx + px as u32) as f64, (cy + py as u32) as f64);
        let t = (side - g).abs() * dt;
        let sx = if px { 1u32 } else { 1u32.wrapping_neg() };
        let sy = if py { nx } else { nx.wrapping_neg() };
        let start = WalkStart {
            cell: cy * nx + cx,
            tx: t.x,
            ty: t.y,
            dtx: dt.x,
            dty: dt.y,
            sx,
            sy,
        };
        // The best hit never exceeds `max_dist_cm`, so it is also where the walk ends.
        self.walk_cells(origin, dir, start, None, max_dist_cm)
    }
}
