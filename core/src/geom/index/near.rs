//! Distance queries: the nearest wall, and how far the robot's body can move (disc sweeps),
//! each with its brute-force reference.

use glam::DVec2;

use super::super::segment::{distance_ad, sweep_disc_segment};
use super::SegmentIndex;

impl SegmentIndex {
    /// Distance from `p` to the nearest segment, if it is at most `max_dist_cm`
    /// (`f64::INFINITY` for no limit). Searches rings of cells outwards from `p`'s cell.
    pub fn nearest_distance(&self, p: DVec2, max_dist_cm: f64) -> Option<f64> {
        if (max_dist_cm.is_nan() || max_dist_cm < 0.0)
            || !p.is_finite()
            || self.cell_items.is_empty()
        {
            return None;
        }
        let (cx, cy) = self.cell_of(p);
        let (cx, cy) = (cx as isize, cy as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let mut best = f64::INFINITY;
        let visit = |x: isize, y: isize, best: &mut f64| {
            if x < 0 || y < 0 || x >= nx || y >= ny {
                return;
            }
            for &id in self.cell_ids(x as usize, y as usize) {
                let s = &self.data[id as usize];
                let d = distance_ad(s.a, s.d, p);
                if d < *best {
                    *best = d;
                }
            }
        };
        let max_ring = nx.max(ny);
        for r in 0..=max_ring {
            // Every cell of ring r is at least (r - 1) cells away from p.
            let lower = (r - 1).max(0) as f64 * self.cell_cm;
            if lower > best.min(max_dist_cm) {
                break;
            }
            if r == 0 {
                visit(cx, cy, &mut best);
                continue;
            }
            for x in (cx - r)..=(cx + r) {
                visit(x, cy - r, &mut best);
                visit(x, cy + r, &mut best);
            }
            for y in (cy - r + 1)..=(cy + r - 1) {
                visit(cx - r, y, &mut best);
                visit(cx + r, y, &mut best);
            }
        }
        (best <= max_dist_cm).then_some(best)
    }

    /// The reference for [`SegmentIndex::nearest_distance`]: every segment measured.
    pub fn nearest_distance_brute(&self, p: DVec2, max_dist_cm: f64) -> Option<f64> {
        if (max_dist_cm.is_nan() || max_dist_cm < 0.0) || !p.is_finite() {
            return None;
        }
        let mut best = f64::INFINITY;
        for s in &self.data {
            let d = distance_ad(s.a, s.d, p);
            if d < best {
                best = d;
            }
        }
        (best <= max_dist_cm).then_some(best)
    }

    /// How far a disc of `radius_cm` centred at `from` can move along `dir_unit`, up to
    /// `dist_cm`, before it touches any segment: the exact first contact of the disc's centre
    /// with the segments grown by the radius (their bodies offset by `radius_cm` on both sides,
    /// and circles of `radius_cm` around their end points). Returns `dist_cm` when nothing is in
    /// the way, and 0 if the disc already overlaps a segment (distance below `radius_cm`) or
    /// `from`, `dir_unit`, `dist_cm` or `radius_cm` is NaN. A negative radius counts as 0.
    pub fn sweep_circle(&self, from: DVec2, dir_unit: DVec2, dist_cm: f64, radius_cm: f64) -> f64 {
        if (dist_cm.is_nan() || dist_cm <= 0.0)
            || !from.is_finite()
            || !dir_unit.is_finite()
            || radius_cm.is_nan()
        {
            return 0.0;
        }
        if self.cell_items.is_empty() {
            return dist_cm;
        }
        let radius = radius_cm.max(0.0);
        // No contact can happen beyond the far side of the grid.
        let reach = (from - (self.lo + self.hi) * 0.5).length()
            + (self.hi - self.lo).length()
            + radius
            + self.cell_cm;
        let travel = dist_cm.min(reach);
        let to = from + dir_unit * travel;
        let grow = DVec2::splat(radius + self.cell_cm * 1e-6 + 1e-8);
        let (bmin, bmax) = (from.min(to) - grow, from.max(to) + grow);
        if bmax.x < self.lo.x || bmax.y < self.lo.y || bmin.x > self.hi.x || bmin.y > self.hi.y {
            return dist_cm;
        }
        let (x0, y0) = self.cell_of(bmin);
        let (x1, y1) = self.cell_of(bmax);
        let mut best = dist_cm;
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &id in self.cell_ids(cx, cy) {
                    let s = &self.data[id as usize];
                    if let Some(t) = sweep_disc_segment(from, dir_unit, radius, s.a, s.d) {
                        if t < best {
                            best = t;
                            if best == 0.0 {
                                return 0.0;
                            }
                        }
                    }
                }
            }
        }
        best
    }

    /// The reference for [`SegmentIndex::sweep_circle`]: every segment swept against.
    pub fn sweep_circle_brute(
        &self,
        from: DVec2,
        dir_unit: DVec2,
        dist_cm: f64,
        radius_cm: f64,
    ) -> f64 {
        if (dist_cm.is_nan() || dist_cm <= 0.0)
            || !from.is_finite()
            || !dir_unit.is_finite()
            || radius_cm.is_nan()
        {
            return 0.0;
        }
        let radius = radius_cm.max(0.0);
        let mut best = dist_cm;
        for s in &self.data {
            if let Some(t) = sweep_disc_segment(from, dir_unit, radius, s.a, s.d) {
                best = best.min(t);
            }
        }
        best
    }
}
