//! Sector lists: for short rays, every segment such a ray can hit, per grid cell and octant of
//! direction, nearest first.
//!
//! A ray of at most [`SectorLists::range_cm`] from a point of cell `c` with a direction in
//! octant `k` can only hit segments listed under `(c, k)`: those that come within the range of
//! the cell and that some direction of the octant reaches from some point of the cell. Each entry
//! holds a lower bound of the segment's distance from any point of the cell, and the list is
//! sorted by it, so a cast tests candidates in that order and stops at the first one whose bound
//! lies beyond its best hit (as [`super::SegmentIndex::cast_among`] does for a fan). The walk
//! over grid cells is replaced by one short list, which suits the sonar's rays: short and random
//! in direction. Where a list would be long (clutter: a ray that misses would test every entry)
//! it is replaced by a stop entry and such rays walk the grid, which stops at the first hit.
//!
//! ## Layout
//! Every (cell, octant) has a group of [`GROUP`] entries (32 bytes) at a place computed from the
//! cell and the octant alone, so a cast's first load is its list, not a word that says where the
//! list is: in a large world, where a random ray's data is not in the cache, that is one
//! dependent miss less. A list of up to four entries fills its group (padded with end entries,
//! bound +inf); a longer one keeps its first three there and continues in an overflow array, up
//! to an end entry; one longer than [`MAX_LIST`] is a single stop entry. The groups cost memory
//! where lists are short or empty: `cells × 256` bytes. A bit per group says whether it is a
//! stop entry (`cells` bytes, small enough to stay in the cache): a cast reads the bit before the
//! group, so a cast that walks never waits for its group (in `boxes5000`, where two casts in
//! three walk, this made casts 6-11 % faster; `docs/reproduce.md`).
//!
//! Sizes on the benchmark worlds (`cargo bench -p sonarmap-core --bench sonar_scan` prints
//! them: groups, overflow entries, and the candidate entries found before long lists are
//! replaced): `worlds/corridors.json` 6,944 groups over 31 × 28 cells and 403 overflow entries
//! (about 220 KiB); the cluttered `boxes5000` (5,000 walls over 50 m) 127,008 groups and 111,708
//! overflow entries for 1,566,887 candidates (about 5 MB); `tiled5000` (5,000 walls over
//! 224 m × 156 m) 1.75 million groups and 87,095 overflow entries (57 MB). Built on the first
//! short cast: under 2 ms for `corridors.json`, about 0.16 s and 0.28 s natively for the two
//! 5,000-wall worlds (`SONARMAP_BENCH_PASSES=1 SONARMAP_BENCH_RANGE=0 SONARMAP_BENCH_WORLD=W perf
//! stat` on the bench binary, less the same with `W=none`; upper bounds, as they include drawing
//! the rays). Worlds that would need more than 2^23 entries in groups (64 MB; about 4 ha in
//! 40 cm cells) keep the grid walk.
//!
//! ## Octants
//! Octant `k` holds the directions whose pseudo-angle ([`pseudo_angle`], a monotone stand-in
//! for the angle that needs one division) lies in `[k/2, (k + 1)/2]`: `k * 45°` to
//! `(k + 1) * 45°`. A query picks the octant with three comparisons ([`octant`]); on a boundary
//! either neighbour is right, since both include it.
//!
//! ## Exactness
//! The lists only choose which segments to test, with the same kernel as the brute force, so a
//! cast through them is bit-identical to it (see the module docs of `index`). The build is
//! conservative by margins far above rounding: the cell is grown by [`MARGIN_CM`] before the
//! distance bound and the directions are taken; the bound is rounded down to `f32`; the angular
//! span of a segment is widened by an amount that covers the collinear tolerance of the ray
//! test, and a segment within `1e-4` cm of the cell goes into every octant.

use glam::DVec2;

use super::segment::distance_ad;

/// How far the cell is grown (cm) before bounds and directions are taken.
const MARGIN_CM: f64 = 1e-6;

/// Longest list kept (a longer one is replaced by a stop entry).
const MAX_LIST: usize = 8;

/// The segment of a stop entry (see [`SectorLists`]): no segment; the walk answers.
pub(crate) const STOP: u32 = u32::MAX;

/// A stop entry, the whole of a long list's group (bound 0: every cast reaches it). No other
/// entry has the segment [`STOP`], so a cast can tell a stop entry by its segment alone.
pub(crate) const STOP_ENTRY: [u32; 2] = [0, STOP];

/// Segment ids at or above this are marks: [`STOP`], [`END_MARK`], or `CONT + i`, a
/// continuation whose list goes on at `overflow[i]`.
pub(crate) const CONT: u32 = 1 << 31;

/// The segment of an end entry: never read, since its bound (+inf) stops every cast first.
const END_MARK: u32 = STOP - 1;

/// Entries per (cell, octant) group: 32 bytes, two groups to a cache line.
pub(crate) const GROUP: usize = 4;

/// The end of a list (bound +inf: every cast stops there).
const END: [u32; 2] = [0x7f80_0000, END_MARK];

/// Most entries the groups may hold (8 bytes each); a larger world keeps the grid walk.
const MAX_ENTRIES: usize = 1 << 23;
// The overflow holds fewer entries than there are pairs (at most MAX_ENTRIES), so its
// positions always fit below the continuation mark.
const _: () = assert!(2 * MAX_ENTRIES < CONT as usize);
// ... and below the end mark.
const _: () = assert!(CONT as usize + 2 * MAX_ENTRIES < END_MARK as usize);

/// The pseudo-angle of `v` in `[0, 4)`: 0 along +x, 1 along +y, 2 along -x, 3 along -y,
/// piecewise `y / (|x| + |y|)` in between (monotone in the angle). NaN for a zero vector.
fn pseudo_angle(v: DVec2) -> f64 {
    let s = v.x.abs() + v.y.abs();
    if v.y >= 0.0 {
        if v.x >= 0.0 {
            v.y / s
        } else {
            1.0 - v.x / s
        }
    } else if v.x < 0.0 {
        2.0 - v.y / s
    } else {
        3.0 + v.x / s
    }
}

/// The octant of a direction (see the module docs), without a branch: the quadrant's signs and
/// whether `|y| > |x|` index a table. On a boundary it is one of the two octants that share it.
#[inline(always)]
pub(crate) fn octant(d: DVec2) -> usize {
    const TABLE: [u8; 8] = [0, 1, 3, 2, 7, 6, 4, 5];
    let idx = ((d.y < 0.0) as usize) << 2
        | ((d.x < 0.0) as usize) << 1
        | ((d.y.abs() > d.x.abs()) as usize);
    TABLE[idx] as usize
}

/// Distance from `p` to the axis-aligned box `[lo, hi]` (0 inside).
fn point_box_distance(p: DVec2, lo: DVec2, hi: DVec2) -> f64 {
    (lo - p).max(p - hi).max(DVec2::ZERO).length()
}

/// Whether the segment `a + s d` meets the box `[lo, hi]` (Liang-Barsky clipping).
fn segment_meets_box(a: DVec2, d: DVec2, lo: DVec2, hi: DVec2) -> bool {
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        if d[k] == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return false;
            }
        } else {
            let (ta, tb) = ((lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]);
            s0 = s0.max(ta.min(tb));
            s1 = s1.min(ta.max(tb));
        }
    }
    s0 <= s1
}

/// Distance between the box `[lo, hi]` and the segment `a + s d` (0 where they meet).
fn box_segment_distance(a: DVec2, d: DVec2, lo: DVec2, hi: DVec2) -> f64 {
    if segment_meets_box(a, d, lo, hi) {
        return 0.0;
    }
    let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
    let mut best = point_box_distance(a, lo, hi).min(point_box_distance(a + d, lo, hi));
    for c in corners {
        best = best.min(distance_ad(a, d, c));
    }
    best
}

/// The octants (bit `k` for octant `k`) of the directions from the box `[lo, hi]` to the segment
/// `a + s d`, which lies at distance `gap > 0` from it, widened by `eps` pseudo-angle units.
fn octants_towards(a: DVec2, d: DVec2, lo: DVec2, hi: DVec2, eps: f64) -> u8 {
    // The directions from the box to the segment are those of the points of the segment minus
    // the box, a convex polygon spanned by these eight vectors that does not contain the origin
    // (the gap is positive), so its angular span is under 180° and runs from the smallest to the
    // largest of their angles measured from any one of them.
    let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
    let p0 = pseudo_angle(a - lo);
    let (mut min, mut max) = (0.0f64, 0.0f64);
    for e in [a, a + d] {
        for c in corners {
            let mut r = pseudo_angle(e - c) - p0;
            if r > 2.0 {
                r -= 4.0;
            } else if r <= -2.0 {
                r += 4.0;
            }
            min = min.min(r);
            max = max.max(r);
        }
    }
    let (from, to) = (p0 + min - eps, p0 + max + eps);
    // Octants from the one holding `from` to the one holding `to`, cyclically.
    let first = (from * 2.0).floor() as i64;
    let last = (to * 2.0).floor() as i64;
    let mut bits = 0u8;
    for k in first..=last.min(first + 8) {
        bits |= 1 << k.rem_euclid(8);
    }
    bits
}

/// The cells of the sector lists and how far from a cell a segment is listed.
struct PairGrid {
    lo: DVec2,
    nx: usize,
    ny: usize,
    cell_cm: f64,
    /// Segments up to this far from a cell (its box widened by [`MARGIN_CM`]) are listed.
    reach: f64,
}

impl PairGrid {
    /// `(list index, bound, segment)` for every segment within reach of every cell, in each
    /// octant of directions from the cell towards it (unsorted); `None` past [`MAX_ENTRIES`].
    fn pairs(&self, segs: &[(DVec2, DVec2)]) -> Option<Vec<(u32, f32, u32)>> {
        let (lo, nx, ny, cell_cm, reach) = (self.lo, self.nx, self.ny, self.cell_cm, self.reach);
        let cell_box = |cx: usize, cy: usize| {
            let c0 = lo + DVec2::new(cx as f64, cy as f64) * cell_cm;
            (
                c0 - DVec2::splat(MARGIN_CM),
                c0 + DVec2::splat(cell_cm + MARGIN_CM),
            )
        };
        // The column (row) of an offset from `lo`, clamped to the grid.
        let clamp_col = |x: f64, n: usize| ((x / cell_cm).floor().max(0.0) as usize).min(n - 1);
        let mut pairs: Vec<(u32, f32, u32)> = Vec::new();
        for (id, &(a, d)) in segs.iter().enumerate() {
            if !(a.is_finite() && d.is_finite()) {
                continue;
            }
            let (smin, smax) = (a.min(a + d), a.max(a + d));
            let x0 = clamp_col(smin.x - reach - lo.x, nx);
            let x1 = clamp_col(smax.x + reach - lo.x, nx);
            let y0 = clamp_col(smin.y - reach - lo.y, ny);
            let y1 = clamp_col(smax.y + reach - lo.y, ny);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    let (blo, bhi) = cell_box(cx, cy);
                    let gap = box_segment_distance(a, d, blo, bhi);
                    if gap > reach {
                        continue;
                    }
                    // The ray test accepts a parallel segment up to 1e-9 cm off the ray's line,
                    // so near segments get a wider span (and touching ones every octant).
                    let bits = if gap < 1e-4 {
                        0xff
                    } else {
                        octants_towards(a, d, blo, bhi, 1e-9 + 1e-7 / gap)
                    };
                    let mut bound = gap as f32;
                    if bound as f64 > gap {
                        bound = f32::from_bits(bound.to_bits() - 1);
                    }
                    let cell = (cy * nx + cx) as u32;
                    for k in 0..8u32 {
                        if bits & (1 << k) != 0 {
                            pairs.push((cell * 8 + k, bound, id as u32));
                        }
                    }
                    if pairs.len() > MAX_ENTRIES {
                        return None;
                    }
                }
            }
        }
        Some(pairs)
    }
}

/// The groups (one per cell and octant of `cells` cells) and the overflow of the sorted `pairs`.
fn grouped(pairs: &[(u32, f32, u32)], cells: usize) -> (Vec<[[u32; 2]; GROUP]>, Vec<[u32; 2]>) {
    let mut groups = vec![[END; GROUP]; cells * 8];
    let mut overflow: Vec<[u32; 2]> = Vec::new();
    let mut rest = pairs;
    for (slot, group) in groups.iter_mut().enumerate() {
        // This list's pairs (they are sorted by list index).
        let n = rest.iter().take_while(|p| p.0 as usize == slot).count();
        let (list, after) = rest.split_at(n);
        rest = after;
        let entry = |p: &(u32, f32, u32)| [p.1.to_bits(), p.2];
        if list.len() > MAX_LIST {
            // A long list (clutter) is a stop entry (bound 0, no segment: [`STOP`]), which
            // sends the cast to the grid walk: the walk stops at the first hit, where a
            // missing ray would test every entry of the list.
            group[0] = STOP_ENTRY;
        } else {
            // The whole list if it fits, else all but the last slot and a continuation
            // there, which carries the bound of the first entry it leads to.
            let inline = if list.len() <= GROUP {
                list.len()
            } else {
                GROUP - 1
            };
            for (g, p) in group.iter_mut().zip(&list[..inline]) {
                *g = entry(p);
            }
            if inline < list.len() {
                let at = overflow.len() as u32; // below CONT: see MAX_ENTRIES
                group[GROUP - 1] = [list[inline].1.to_bits(), CONT + at];
                overflow.extend(list[inline..].iter().map(entry));
                overflow.push(END);
            }
        }
    }
    (groups, overflow)
}

/// The lists (see the module docs), built for the segments given in the ray test's form.
///
/// Laid out in groups (see the module docs): entries are the distance bound (`f32` bits, rounded
/// down) and the segment's index, or a mark: [`STOP`], a continuation ([`CONT`]) or an end
/// ([`END_MARK`]).
#[derive(Clone)]
pub(crate) struct SectorLists {
    lo: DVec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    n_f: DVec2,
    range_cm: f64,
    /// One group of [`GROUP`] entries per cell and octant (`cell * 8 + octant`): the list if it
    /// is that short (padded with end entries, bound +inf), else its first `GROUP - 1` entries
    /// and a continuation into `overflow`, or a stop entry for a long list.
    groups: Vec<[[u32; 2]; GROUP]>,
    /// The rest of the lists that do not fit their group, each ended by an end entry.
    overflow: Vec<[u32; 2]>,
    /// How many (cell, octant, segment) entries there were before the long lists were replaced.
    candidates: usize,
    /// One bit per group, set for a stop entry: a cast reads it (a small array, in the cache)
    /// instead of the group itself to learn that it must walk.
    stops: Vec<u64>,
}

impl std::fmt::Debug for SectorLists {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SectorLists")
            .field("cells", &(self.nx, self.ny))
            .field("cell_cm", &(1.0 / self.inv_cell))
            .field("range_cm", &self.range_cm)
            .field("groups", &self.groups.len())
            .field("overflow", &self.overflow.len())
            .field("candidates", &self.candidates)
            .finish()
    }
}

impl SectorLists {
    /// Lists for rays up to `range_cm` from points of the box `[bmin, bmax]` (the segments'
    /// bounding box), in cells of `cell_cm`, over the segments `(a, d)` (non-finite ones are
    /// skipped). `None` where they would take more than [`MAX_ENTRIES`].
    pub(crate) fn build(
        segs: &[(DVec2, DVec2)],
        bmin: DVec2,
        bmax: DVec2,
        range_cm: f64,
        cell_cm: f64,
    ) -> Option<Self> {
        if !(range_cm > 0.0 && cell_cm > 0.0 && bmin.is_finite() && bmax.is_finite()) {
            return None;
        }
        let lo = bmin - DVec2::splat(cell_cm * 1e-3);
        let size = bmax - lo + DVec2::splat(cell_cm * 1e-3);
        let nx = ((size.x / cell_cm).ceil() as usize).max(1);
        let ny = ((size.y / cell_cm).ceil() as usize).max(1);
        if nx.saturating_mul(ny) > MAX_ENTRIES / (8 * GROUP) || segs.len() >= CONT as usize {
            return None;
        }
        let grid = PairGrid {
            lo,
            nx,
            ny,
            cell_cm,
            reach: range_cm * (1.0 + 1e-9) + MARGIN_CM,
        };
        let mut pairs = grid.pairs(segs)?;
        pairs.sort_unstable_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
        let (groups, overflow) = grouped(&pairs, nx * ny);
        let mut stops = vec![0u64; groups.len().div_ceil(64)];
        for (slot, group) in groups.iter().enumerate() {
            if group[0] == STOP_ENTRY {
                stops[slot / 64] |= 1 << (slot % 64);
            }
        }
        Some(Self {
            stops,
            lo,
            inv_cell: 1.0 / cell_cm,
            nx,
            ny,
            n_f: DVec2::new(nx as f64, ny as f64),
            range_cm,
            groups,
            overflow,
            candidates: pairs.len(),
        })
    }

    /// The entries from `overflow[at]` to the end of that list (see [`CONT`]).
    pub(crate) fn overflow(&self, at: u32) -> &[[u32; 2]] {
        &self.overflow[at as usize..]
    }

    /// The box the cells cover (`origin` of [`SectorLists::list`] inside it, else `None`).
    pub(crate) fn extent(&self) -> (DVec2, DVec2) {
        (self.lo, self.lo + self.n_f / self.inv_cell)
    }

    /// The longest ray (cm) the lists answer.
    pub(crate) fn range_cm(&self) -> f64 {
        self.range_cm
    }

    /// The group of [`SectorLists::lookup`] alone (for the tests).
    #[cfg(test)]
    pub(crate) fn list(&self, origin: DVec2, dir: DVec2) -> Option<&[[u32; 2]; GROUP]> {
        self.lookup(origin, dir).map(|(_, group)| group)
    }

    /// The group that starts the list for a ray from `origin` along the (unit) direction `dir`
    /// (`[bound bits, segment]` entries, nearest first, or marks: see [`SectorLists`]), and
    /// whether it is a stop entry, or `None` if the origin lies outside the cells. Whether it is
    /// a stop entry is read from a bit per group, not from the group, so a cast that walks never
    /// loads its group (in a cluttered world most casts walk, and the groups are megabytes).
    #[inline(always)]
    pub(crate) fn lookup(&self, origin: DVec2, dir: DVec2) -> Option<(bool, &[[u32; 2]; GROUP])> {
        let g = (origin - self.lo) * self.inv_cell;
        let inside = (g.x >= 0.0) & (g.y >= 0.0) & (g.x < self.n_f.x) & (g.y < self.n_f.y);
        if !inside {
            return None;
        }
        // In range (checked above), so the cheap conversion through `u32` is exact.
        let cell = g.y as u32 as usize * self.nx + g.x as u32 as usize;
        let slot = cell * 8 + octant(dir);
        let stop = (self.stops[slot / 64] >> (slot % 64)) & 1 != 0;
        Some((stop, &self.groups[slot]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn pseudo_angles_and_octants_agree() {
        for i in 0..3600 {
            let a = i as f64 * std::f64::consts::TAU / 3600.0;
            let d = v(libm::cos(a), libm::sin(a));
            let p = pseudo_angle(d);
            let k = octant(d);
            // The octant's closed pseudo-angle interval holds the direction.
            let (lo, hi) = (k as f64 / 2.0, (k + 1) as f64 / 2.0);
            let in_range = (lo - 1e-12..=hi + 1e-12).contains(&p)
                || (k == 7 && p < 1e-12)
                || (k == 0 && p > 4.0 - 1e-12);
            assert!(in_range, "angle {a} pseudo {p} octant {k}");
        }
        assert_eq!(octant(v(1.0, 0.0)), 0);
        assert_eq!(octant(v(0.0, 1.0)), 1);
        assert_eq!(octant(v(-1.0, 0.0)), 3);
        assert_eq!(octant(v(0.0, -1.0)), 6);
    }

    #[test]
    fn a_wall_east_of_a_cell_is_in_the_eastern_octants_only() {
        let lo = v(0.0, 0.0);
        let hi = v(10.0, 10.0);
        // A wall from (50, -5) to (50, 15): directions from the box span about -20° to 45°.
        let bits = octants_towards(v(50.0, -5.0), v(0.0, 20.0), lo, hi, 1e-9);
        assert_eq!(bits, 0b1000_0001, "{bits:08b}");
        assert_eq!(
            box_segment_distance(v(50.0, -5.0), v(0.0, 20.0), lo, hi),
            40.0
        );
        assert_eq!(
            box_segment_distance(v(5.0, -5.0), v(0.0, 20.0), lo, hi),
            0.0
        );
    }
}
