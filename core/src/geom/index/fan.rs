//! Fans: the segments that the rays of one sonar cone can hit, gathered once per cone (see the
//! module docs of `index`, "Fans").

use glam::DVec2;

use super::super::segment::{ray_t, RayHit};
use super::{fmin, CellItem, SegmentIndex};

/// The segments a fan of rays can hit, from [`SegmentIndex::gather_fan`] (reused between fans
/// to keep its buffers).
#[derive(Debug, Clone, Default)]
pub(crate) struct FanCandidates {
    /// The candidates (`items[..len]`) with a lower bound of their distance from the origin,
    /// nearest first.
    items: Vec<(f64, CellItem)>,
    len: usize,
    /// Whether `items` is complete for the fan below (else casts take the walk).
    valid: bool,
    origin: DVec2,
    right: DVec2,
    left: DVec2,
    range_cm: f64,
    /// One bit per segment while gathering (cleared again through `marked`).
    pub(super) seen: Vec<u64>,
    pub(super) marked: Vec<u32>,
}

/// Most grid entries a fan gather takes on (see [`SegmentIndex::gather_fan`]); beyond, casts
/// walk the grid.
const FAN_MAX_ENTRIES: usize = 24;

impl SegmentIndex {
    /// Collects into `out` every segment that a ray from `origin` could hit within `range_cm`
    /// when its direction lies in the fan from the unit vector `right` counter-clockwise to the
    /// unit vector `left` (less than 180° apart): the cells under the fan's bounding box, each
    /// segment once, less those wholly outside the fan's wedge (with a margin far above
    /// rounding). [`SegmentIndex::cast_among`] then casts the fan's rays against these alone.
    pub(crate) fn gather_fan(
        &self,
        origin: DVec2,
        right: DVec2,
        left: DVec2,
        range_cm: f64,
        out: &mut FanCandidates,
    ) {
        out.len = 0;
        out.valid = false;
        // Where the sector lists answer the fan's rays, they are cheaper than a gather.
        if self.sectors().is_some_and(|l| range_cm <= l.range_cm()) {
            return;
        }
        let finite = origin.is_finite() && right.is_finite() && left.is_finite();
        // Fans of (nearly) 180° or more, and silly ranges, take the plain walk.
        if !finite || !(0.0..=1e7).contains(&range_cm) || right.perp_dot(left) < -1e-9 {
            return;
        }
        if right.dot(left) < -0.9 {
            return;
        }
        let reach = range_cm * (1.0 + 1e-9) + 1e-6;
        let (mut lo, mut hi) = (origin, origin);
        for p in [origin + right * reach, origin + left * reach] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        for e in [DVec2::X, DVec2::Y, DVec2::NEG_X, DVec2::NEG_Y] {
            if right.perp_dot(e) >= -1e-9 && e.perp_dot(left) >= -1e-9 {
                let p = origin + e * reach;
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let grow = DVec2::splat(self.cell_cm * 1e-6 + 1e-6);
        let (lo, hi) = (lo - grow, hi + grow);
        out.origin = origin;
        out.right = right;
        out.left = left;
        out.range_cm = range_cm;
        if hi.x < self.lo.x || hi.y < self.lo.y || lo.x > self.hi.x || lo.y > self.hi.y {
            // Nothing under the fan: every ray misses.
            out.valid = true;
            return;
        }
        let (x0, y0) = self.cell_of(lo);
        let (x1, y1) = self.cell_of(hi);
        // Where the fan covers many entries (a fine grid in a cluttered world), the walks,
        // which stop at the first hit, are cheaper than testing them all.
        let mut total = 0;
        for cy in y0..=y1 {
            let row = cy * self.nx;
            total += (self.cell_start[row + x1 + 1] - self.cell_start[row + x0]) as usize;
        }
        if total > FAN_MAX_ENTRIES {
            return;
        }
        let words = self.segments.len() / 64 + 1;
        if out.seen.len() < words {
            out.seen.resize(words, 0);
        }
        let mid = right + left;
        // Far above the rounding of any hit point (about 1e-12 cm here) and of the collinear
        // tolerance of the ray test (1e-9 cm).
        let m = 1e-6;
        let mut n = 0;
        for cy in y0..=y1 {
            let row = cy * self.nx;
            let (s, e) = (
                self.cell_start[row + x0] as usize,
                self.cell_start[row + x1 + 1] as usize,
            );
            for it in &self.cell_items[s..e] {
                let (w, bit) = ((it.id / 64) as usize, 1u64 << (it.id % 64));
                if out.seen[w] & bit != 0 {
                    continue;
                }
                out.seen[w] |= bit;
                out.marked.push(it.id);
                let (p0, p1) = (it.a - origin, it.a + it.d - origin);
                let outside = (right.perp_dot(p0) < -m && right.perp_dot(p1) < -m)
                    || (left.perp_dot(p0) > m && left.perp_dot(p1) > m)
                    || (mid.dot(p0) < -m && mid.dot(p1) < -m);
                if outside {
                    continue;
                }
                // A lower bound of its distance: the larger axis gap to its bounding box.
                let (blo, bhi) = (p0.min(p1), p0.max(p1));
                let gap = blo.max(-bhi).max(DVec2::ZERO);
                let near = gap.x.max(gap.y);
                if near <= reach {
                    if n == out.items.len() {
                        out.items.push((near, *it));
                    } else {
                        out.items[n] = (near, *it);
                    }
                    n += 1;
                }
            }
        }
        out.len = n;
        for &id in &out.marked {
            out.seen[(id / 64) as usize] = 0;
        }
        out.marked.clear();
        out.items[..n].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        out.valid = true;
    }

    /// [`SegmentIndex::cast`] for a ray of the fan last given to [`SegmentIndex::gather_fan`]:
    /// the same result, found by testing only the gathered segments. A ray that is not from
    /// the fan's origin, not inside the fan or longer than its range (or any invalid input)
    /// takes [`SegmentIndex::cast`] itself.
    pub(crate) fn cast_among(
        &self,
        fan: &FanCandidates,
        origin: DVec2,
        dir_unit: DVec2,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        let covered = fan.valid
            && origin == fan.origin
            && max_dist_cm >= 0.0
            && fan.right.perp_dot(dir_unit) >= -1e-12
            && dir_unit.perp_dot(fan.left) >= -1e-12
            && dir_unit.dot(fan.right + fan.left) > 0.0
            && (dir_unit.length_squared() - 1.0).abs() < 1e-9;
        if !covered {
            return self.cast(origin, dir_unit, max_dist_cm);
        }
        // The walk's rule over the candidates, up to the gathered range: nearest first, then
        // the lower index. Every segment hit within that range is a candidate, so a hit found
        // there is the ray's hit; without one, a longer ray continues by the walk.
        let limit = fmin(max_dist_cm, fan.range_cm);
        let mut best_t = limit;
        let mut best_id = u32::MAX;
        for (near, it) in &fan.items[..fan.len] {
            // A hit is never nearer than the segment itself (up to far less than 1e-6 cm of
            // rounding and collinear tolerance), and the rest are further still.
            if *near - 1e-6 > best_t {
                break;
            }
            let t = ray_t(origin, dir_unit, it.a, it.d);
            if t <= best_t && (t < best_t || it.id < best_id) {
                best_t = t;
                best_id = it.id;
            }
        }
        if best_id == u32::MAX && max_dist_cm > fan.range_cm {
            return self.cast(origin, dir_unit, max_dist_cm);
        }
        (best_id != u32::MAX).then(|| self.hit(origin, dir_unit, best_t, best_id))
    }
}
