//! A uniform-grid spatial index over segments: exact ray casts, nearest-wall distances, disc
//! sweeps and line-of-sight checks.
//!
//! ## How a cast is answered
//! 1. **Sector lists** (module `sectors`): a unit ray of at most 256 cm (the sonar's 250 cm
//!    range) from inside the segments' bounding box tests the candidates listed for its 40 cm
//!    cell and octant of direction, nearest first, and stops at the first one whose distance
//!    bound lies beyond its best hit. The lists are built on the first such cast; a list longer
//!    than 8 entries (clutter, where a miss would test them all) is a stop entry that hands the
//!    ray to the walk, and the whole structure is left out where it would exceed 2^23 entries.
//! 2. **Short walk** ([`SegmentIndex::walk_short`]): a ray of at most 400 cm from the segments'
//!    cells walks the grid (Amanatides-Woo) with no exit test, since the grid is padded with
//!    enough empty cells that it cannot leave. A ray handed over by a stop entry goes there
//!    straight away, without the tests that choose the walk ([`SegmentIndex::cast_stop`]).
//! 3. **Walk** ([`SegmentIndex::walk`]): any other ray is clipped to the grid and walks to the
//!    exit.
//!
//! Both walks share one loop ([`SegmentIndex::walk_cells`], module `walk`), whose steps are
//! arithmetic and whose best-hit update is selects, not branches (for random directions both
//! are coin tosses); an empty cell costs one load of its two offsets and the step, and a
//! segment the ray misses costs only the ray test.
//!
//! ## Layout
//! The grid covers the segments' bounding box (padded slightly), plus rings of empty cells all
//! round (enough for the short walk, at least one), so a walk needs no per-axis step counters:
//! it stops where the ray would enter the outermost ring, and rounding can take it at most one
//! step into it. Each cell lists the segments that come within a small margin of it, in a flat
//! CSR array (`cell_start[c]..cell_start[c + 1]` indexes `cell_items`, in ascending segment
//! index); an entry holds the segment's ray-test data and its index inline (40 bytes, no
//! indirection in the walk).
//!
//! ## Fans
//! The sonar casts several rays from one sensor inside one cone. [`SegmentIndex::gather_fan`]
//! collects once the segments such rays can hit (the cells under the cone's bounding box, each
//! segment once, less those wholly outside the cone, ordered by a lower bound of their
//! distance) and [`SegmentIndex::cast_among`] casts a ray of the cone against those alone,
//! stopping at the first candidate that lies beyond its best hit. Where the sector lists answer
//! the cone's range (they are cheaper), and where the cone covers more than a few grid entries
//! (fine grids in cluttered worlds), the gather declines and each ray is a plain cast.
//!
//! ## Cell size
//! Chosen at build time from a cost model evaluated on the real rasterisation for cell sizes
//! `extent / 2^k`: the expected work of a ray that runs one mean free path
//! (`pi * area / (2 * total wall length)`) is `cells visited * (1 + tests per cell)`; the cheapest
//! size wins (at most `max(16 n, 4096)` cells, never more than 2^22).
//!
//! ## Exactness
//! Every query computes per-segment quantities through the same kernels as its brute-force
//! reference ([`SegmentIndex::cast_brute`], a loop over all segments), so results are
//! bit-identical, not merely close: the grid only decides *which* segments to look at. Segments
//! are registered in every cell they come within `margin` of (far larger than the rounding of a
//! ray's position), and a cast stops only once its best hit is no further than the exit of the
//! current cell, so no nearer segment can be left untested. Ties in distance go to the lower
//! segment index, in both the grid and the reference. The one theoretical exception is a ray
//! grazing a segment at an angle so small (below about 1e-9 rad) that the intersection distance
//! itself is ill-conditioned. [`SegmentIndex::cast_among`] and the sector lists apply the
//! walk's rule (nearest, then lower index) to a superset of the segments the ray can hit, so
//! they equal the walk too.
//!
//! Segments with non-finite coordinates are kept in [`SegmentIndex::segments`] (indices stay
//! stable) but ignored by every query.

use std::fmt;
use std::sync::OnceLock;

use glam::DVec2;

use super::sectors::{self, SectorLists};
use super::segment::{ray_data, ray_t, RayHit, Segment, END_SLACK};
pub(crate) use fan::FanCandidates;

/// A segment as start point and direction (`b - a`); NaN for non-finite input segments, which
/// makes every test on it fail.
#[derive(Debug, Clone, Copy)]
struct SegData {
    a: DVec2,
    d: DVec2,
}

/// A segment's ray-test data ([`ray_data`]) and its [`Segment::unit_normal`], on one cache line:
/// a cast through a sector list tests the segment and takes the normal of its hit from the same
/// line.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct RayRec {
    a: DVec2,
    d: DVec2,
    normal: DVec2,
}

/// One entry of a cell: the segment's ray-test data inline (no indirection in the hot loop; see
/// [`ray_data`]) and its index.
#[derive(Debug, Clone, Copy, Default)]
struct CellItem {
    a: DVec2,
    d: DVec2,
    id: u32,
}

/// `a < b ? a : b` (one `minsd`; no NaN handling needed where it is used).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// Rays up to this long (cm) from inside the segments' bounding box use the sector lists: the
/// sonar's default range, 250 cm, and a little more.
const SECTOR_RANGE_CM: f64 = 256.0;

/// Cell size of the sector lists (cm).
const SECTOR_CELL_CM: f64 = 40.0;

/// Rays up to this long (cm) starting among the segments' cells take the short walk, which
/// needs no exit distance: the grid is padded with enough empty cells that they cannot leave it
/// (see [`pad_rings`]). Above the sonar's 250 cm range, with room for its multipath echoes.
const SHORT_RAY_CM: f64 = 400.0;

/// Rings of empty cells around the segments' cells: enough for a ray of [`SHORT_RAY_CM`] from
/// any inner cell (its length in cells, plus two), at least two (the walk of longer rays stops
/// where it would enter the outermost ring), at most 64, and at most the square root of the
/// inner cell count, so the padding never dwarfs a small grid (the short walk then takes only
/// rays up to `(rings - 1)` cells long).
fn pad_rings(cell_cm: f64, inner_cells: usize) -> usize {
    let want = (SHORT_RAY_CM / cell_cm).ceil() + 2.0;
    let cap = 64.0f64.min((inner_cells as f64).sqrt().max(2.0));
    want.min(cap).max(2.0) as usize
}

/// Hard cap on the number of cells of a grid over a world: this index's (16 MiB of cell offsets)
/// and the free-space flood fill's ([`crate::world::FreeSpace`]), 2^22.
pub const MAX_CELLS: usize = 1 << 22;

/// A uniform grid over a fixed set of segments, built once.
#[derive(Clone)]
pub struct SegmentIndex {
    segments: Vec<Segment>,
    /// Exact `(a, b - a)` per segment (distances and sweeps).
    data: Vec<SegData>,
    /// Per segment, the form the ray test uses ([`ray_data`]: ends pushed out by the slack),
    /// and its unit normal.
    ray: Vec<RayRec>,
    bounds_min: DVec2,
    bounds_max: DVec2,
    /// Lower corner of the grid.
    lo: DVec2,
    /// Upper corner of the grid (`lo + (nx, ny) * cell`).
    hi: DVec2,
    cell_cm: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `(nx, ny)` as floats.
    n_f: DVec2,
    /// The cells that hold segments, in cell units: `[inner_lo, inner_hi)` on each axis (the
    /// rest is the padding of empty cells, [`pad_rings`] deep).
    inner_lo: f64,
    inner_hi: DVec2,
    /// How far a ray starting among the inner cells can go without leaving the grid (cm, per
    /// axis): casts up to this far take the short walk ([`SegmentIndex::walk_short`]).
    short_reach: f64,
    cell_start: Vec<u32>,
    cell_items: Vec<CellItem>,
    /// The segment index of each entry of `cell_items`, apart too, for the queries that need
    /// only the indices.
    cell_ids: Vec<u32>,
    /// The sector lists for short rays, built on the first cast that can use them (`None`
    /// where they would be too large).
    sectors: OnceLock<Option<Sectors>>,
}

/// The sector lists and whether a cast they hand to the walk (a stop entry) may take the short
/// walk straight away (see [`SegmentIndex::cast_stop`]).
#[derive(Debug, Clone)]
struct Sectors {
    lists: SectorLists,
    stop_short: bool,
}

impl fmt::Debug for SegmentIndex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SegmentIndex")
            .field("segments", &self.segments.len())
            .field("bounds", &(self.bounds_min, self.bounds_max))
            .field("cell_cm", &self.cell_cm)
            .field("cells", &(self.nx, self.ny))
            .field("items", &self.cell_items.len())
            .field("sectors", &self.sectors.get())
            .finish()
    }
}

/// The geometry of one candidate grid.
#[derive(Debug, Clone, Copy)]
struct GridShape {
    lo: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    margin: f64,
}

impl GridShape {
    fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Calls `f(cell)` for every cell the segment `a + s d` comes within `margin` of.
    fn for_each_cell(&self, a: DVec2, d: DVec2, mut f: impl FnMut(usize)) {
        let b = a + d;
        let m = self.margin;
        let inv = 1.0 / self.cell;
        let col = |x: f64| {
            ((x - self.lo.x) * inv)
                .floor()
                .clamp(0.0, (self.nx - 1) as f64) as usize
        };
        let row = |y: f64| {
            ((y - self.lo.y) * inv)
                .floor()
                .clamp(0.0, (self.ny - 1) as f64) as usize
        };
        let (c0, c1) = (col(a.x.min(b.x) - m), col(a.x.max(b.x) + m));
        for cx in c0..=c1 {
            // The part of the segment inside this column (inflated by the margin).
            let xl = self.lo.x + cx as f64 * self.cell - m;
            let xr = self.lo.x + (cx + 1) as f64 * self.cell + m;
            let (s0, s1) = if d.x != 0.0 {
                let sa = (xl - a.x) / d.x;
                let sb = (xr - a.x) / d.x;
                (sa.min(sb).max(0.0), sa.max(sb).min(1.0))
            } else {
                (0.0, 1.0)
            };
            if s0 > s1 {
                continue;
            }
            let (y0, y1) = (a.y + d.y * s0, a.y + d.y * s1);
            let (r0, r1) = (row(y0.min(y1) - m), row(y0.max(y1) + m));
            for cy in r0..=r1 {
                f(cy * self.nx + cx);
            }
        }
    }
}

/// Exact `(a, b - a)` of every segment; NaN for a segment that is not finite.
fn seg_data(segments: &[Segment]) -> Vec<SegData> {
    let nan = DVec2::splat(f64::NAN);
    segments
        .iter()
        .map(|s| {
            if s.is_finite() && (s.b - s.a).is_finite() {
                SegData {
                    a: s.a,
                    d: s.b - s.a,
                }
            } else {
                SegData { a: nan, d: nan }
            }
        })
        .collect()
}

/// The bounding box of the finite segments (zero when there are none), their total and
/// largest length.
struct Extent {
    min: DVec2,
    max: DVec2,
    total_len: f64,
    max_len: f64,
}

impl Extent {
    fn of(data: &[SegData], finite: &[usize]) -> Extent {
        let (mut bmin, mut bmax) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        let mut total_len = 0.0;
        let mut max_len: f64 = 0.0;
        for &i in finite {
            let s = data[i];
            bmin = bmin.min(s.a).min(s.a + s.d);
            bmax = bmax.max(s.a).max(s.a + s.d);
            let len = s.d.length();
            total_len += len;
            max_len = max_len.max(len);
        }
        if finite.is_empty() {
            bmin = DVec2::ZERO;
            bmax = DVec2::ZERO;
        }
        Extent {
            min: bmin,
            max: bmax,
            total_len,
            max_len,
        }
    }
}

/// The grid (before padding) with the lowest cost in the model of the module docs, trying cell
/// sizes from the whole extent down by halves while the grid stays under the cell cap.
fn choose_grid(data: &[SegData], finite: &[usize], extent: &Extent) -> GridShape {
    let (bmin, bmax) = (extent.min, extent.max);
    let span = (bmax - bmin).max_element();
    let pad = span * 1e-6 + 1e-6;
    let lo = bmin - DVec2::splat(pad);
    let size = (bmax - bmin) + DVec2::splat(2.0 * pad);
    let shape_for = |cell: f64| {
        let nx = ((size.x / cell).ceil() as usize).max(1);
        let ny = ((size.y / cell).ceil() as usize).max(1);
        GridShape {
            lo,
            cell,
            nx,
            ny,
            margin: 1e-6 * cell + 2.0 * END_SLACK * extent.max_len + 1e-8,
        }
    };
    let n = finite.len();
    let cell_cap = (16 * n).clamp(4096, MAX_CELLS);
    let area = size.x * size.y;
    let free_path = if extent.total_len > 0.0 {
        std::f64::consts::PI * area / (2.0 * extent.total_len)
    } else {
        size.max_element()
    };
    let mut best = shape_for(size.max_element());
    let mut best_cost = f64::INFINITY;
    if n > 0 {
        let mut cell = size.max_element();
        loop {
            let shape = shape_for(cell);
            if shape.cells() > cell_cap {
                break;
            }
            let mut items = 0usize;
            for &i in finite {
                shape.for_each_cell(data[i].a, data[i].d, |_| items += 1);
            }
            let per_cell = items as f64 / shape.cells() as f64;
            let visited = 1.0 + 4.0 / std::f64::consts::PI * free_path / cell;
            let cost = visited * (1.0 + per_cell);
            if cost < best_cost {
                best_cost = cost;
                best = shape;
            }
            cell *= 0.5;
        }
    }
    best
}

/// The segments of every cell in CSR form: cell `c` holds entries `start[c]..start[c + 1]` of
/// `items` (and of `ids`, the same segments' indices).
struct CellLists {
    start: Vec<u32>,
    items: Vec<CellItem>,
    ids: Vec<u32>,
}

impl CellLists {
    /// Two passes over the finite segments: count per cell, then place.
    fn fill(shape: &GridShape, data: &[SegData], ray: &[RayRec], finite: &[usize]) -> CellLists {
        let mut start = vec![0u32; shape.cells() + 1];
        for &i in finite {
            shape.for_each_cell(data[i].a, data[i].d, |c| start[c + 1] += 1);
        }
        for c in 0..shape.cells() {
            start[c + 1] += start[c];
        }
        let mut fill: Vec<u32> = start[..shape.cells()].to_vec();
        let blank = CellItem {
            a: DVec2::ZERO,
            d: DVec2::ZERO,
            id: 0,
        };
        let mut items = vec![blank; start[shape.cells()] as usize];
        let mut ids = vec![0u32; items.len()];
        for &i in finite {
            let r = ray[i];
            shape.for_each_cell(data[i].a, data[i].d, |c| {
                items[fill[c] as usize] = CellItem {
                    a: r.a,
                    d: r.d,
                    id: i as u32,
                };
                ids[fill[c] as usize] = i as u32;
                fill[c] += 1;
            });
        }
        CellLists { start, items, ids }
    }
}

impl SegmentIndex {
    /// Builds the index (see the module docs for how the cell size is chosen).
    pub fn new(segments: Vec<Segment>) -> Self {
        let data = seg_data(&segments);
        let finite: Vec<usize> = (0..data.len()).filter(|&i| data[i].a.is_finite()).collect();
        let extent = Extent::of(&data, &finite);
        let best = choose_grid(&data, &finite, &extent);

        // One ring of empty cells around the grid: a walk stops at the exit of the inner cells
        // (see `walk`), and rounding may take it one step further, never out of the array.
        let pad = pad_rings(best.cell, best.cells());
        let shape = GridShape {
            lo: best.lo - DVec2::splat(best.cell * pad as f64),
            nx: best.nx + 2 * pad,
            ny: best.ny + 2 * pad,
            ..best
        };
        let ray: Vec<RayRec> = data
            .iter()
            .zip(&segments)
            .map(|(s, seg)| {
                let (a, d) = ray_data(s.a, s.d);
                RayRec {
                    a,
                    d,
                    normal: seg.unit_normal(),
                }
            })
            .collect();
        let cells = CellLists::fill(&shape, &data, &ray, &finite);

        Self {
            segments,
            data,
            ray,
            bounds_min: extent.min,
            bounds_max: extent.max,
            lo: shape.lo,
            hi: shape.lo + DVec2::new(shape.nx as f64, shape.ny as f64) * shape.cell,
            cell_cm: shape.cell,
            inv_cell: 1.0 / shape.cell,
            nx: shape.nx,
            ny: shape.ny,
            n_f: DVec2::new(shape.nx as f64, shape.ny as f64),
            inner_lo: pad as f64,
            inner_hi: DVec2::new((shape.nx - pad) as f64, (shape.ny - pad) as f64),
            short_reach: (pad - 1) as f64 * shape.cell,
            cell_start: cells.start,
            cell_items: cells.items,
            cell_ids: cells.ids,
            sectors: OnceLock::new(),
        }
    }

    /// The sector lists (built on first use; see the module docs).
    fn sectors(&self) -> Option<&SectorLists> {
        self.sector_data().map(|s| &s.lists)
    }

    /// The sector lists and what the casts need to know about them (built on first use).
    fn sector_data(&self) -> Option<&Sectors> {
        self.sectors
            .get_or_init(|| {
                if self.cell_items.is_empty() {
                    return None;
                }
                let segs: Vec<(DVec2, DVec2)> = self.ray.iter().map(|s| (s.a, s.d)).collect();
                let lists = SectorLists::build(
                    &segs,
                    self.bounds_min,
                    self.bounds_max,
                    SECTOR_RANGE_CM,
                    SECTOR_CELL_CM,
                )?;
                // A ray of the lists' range from anywhere in their cells stays more than two
                // cells inside the grid: the short walk needs one more cell than the ray's
                // reach, plus one for rounding.
                let (lo, hi) = lists.extent();
                let room = lists.range_cm() + 2.0 * self.cell_cm;
                let stop_short =
                    (lo - self.lo).min_element() > room && (self.hi - hi).min_element() > room;
                Some(Sectors { lists, stop_short })
            })
            .as_ref()
    }

    /// The segments, in the order given to [`SegmentIndex::new`] (hit indices refer to it).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.segments.len()
    }

    /// Whether there are no segments.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// The bounding box `(min, max)` of all finite segments (`(0, 0), (0, 0)` when there are none).
    pub fn bounds(&self) -> (DVec2, DVec2) {
        (self.bounds_min, self.bounds_max)
    }

    /// Edge length of a grid cell (cm) and the grid's size in cells `(nx, ny)`.
    pub fn grid_shape(&self) -> (f64, usize, usize) {
        (self.cell_cm, self.nx, self.ny)
    }

    /// The segment indices listed in cell `(cx, cy)`.
    fn cell_ids(&self, cx: usize, cy: usize) -> &[u32] {
        let c = cy * self.nx + cx;
        let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
        &self.cell_ids[s..e]
    }

    fn hit(&self, origin: DVec2, dir: DVec2, t: f64, id: u32) -> RayHit {
        RayHit::new(origin, dir, t, self.ray[id as usize].normal, id)
    }

    /// The nearest hit of the ray `origin + t * dir_unit`, `0 <= t <= max_dist_cm`, found by
    /// walking the grid cells along the ray (Amanatides-Woo) and stopping as soon as the best
    /// hit so far lies within the current cell. Identical to [`SegmentIndex::cast_brute`]
    /// (distance and segment; ties go to the lower segment index).
    pub fn cast(&self, origin: DVec2, dir_unit: DVec2, max_dist_cm: f64) -> Option<RayHit> {
        // The common case, a short unit ray from a cell with a short list, takes the list; the
        // walks are apart (not inlined), so that this path saves and restores few registers.
        if let Some(sectors) = self.sector_data() {
            let lists = &sectors.lists;
            let unit = (dir_unit.length_squared() - 1.0).abs() < 1e-9;
            if unit & (max_dist_cm >= 0.0) & (max_dist_cm <= lists.range_cm()) {
                if let Some((stop, group)) = lists.lookup(origin, dir_unit) {
                    if stop {
                        return self.cast_stop(sectors.stop_short, origin, dir_unit, max_dist_cm);
                    }
                    return self.cast_list(lists, group, origin, dir_unit, max_dist_cm);
                }
            }
        }
        self.cast_stop(false, origin, dir_unit, max_dist_cm)
    }

    /// The cast through one sector list: its candidates nearest first, up to the first whose
    /// distance bound lies beyond the best hit (every segment the ray can hit is listed, and its
    /// hit is at least `1e-6` cm beyond its bound; see the `sectors` module docs). The list
    /// starts in `group` and may go on in the lists' overflow.
    #[inline(always)]
    fn cast_list(
        &self,
        lists: &SectorLists,
        group: &[[u32; 2]; sectors::GROUP],
        origin: DVec2,
        dir: DVec2,
        max_dist_cm: f64,
    ) -> Option<RayHit> {
        let mut best_t = max_dist_cm;
        let mut best_id = u32::MAX;
        let ray = &self.ray[..];
        let mut entries: &[[u32; 2]] = group;
        let mut i = 0;
        while let Some(&[bound, id]) = entries.get(i) {
            if f32::from_bits(bound) as f64 > best_t {
                break;
            }
            i += 1;
            let Some(s) = ray.get(id as usize) else {
                // A mark the best hit has not stopped at: a continuation, as the list goes on
                // in the overflow, up to its end entry (bound +inf). `cast` sends stop entries
                // to the walk before this loop; the fallback for one stays, as a guard, and
                // because without it the compiler lays the loop out worse (corridors.json
                // 34 -> 27 M rays/s in alternated runs of the fixed-passes bench).
                if id == sectors::STOP {
                    return self.cast_walk(origin, dir, max_dist_cm);
                }
                entries = lists.overflow(id - sectors::CONT);
                i = 0;
                continue;
            };
            let t = ray_t(origin, dir, s.a, s.d);
            if t <= best_t && (t < best_t || id < best_id) {
                best_t = t;
                best_id = id;
            }
        }
        (best_id != u32::MAX).then(|| self.hit(origin, dir, best_t, best_id))
    }

    /// The reference for [`SegmentIndex::cast`]: every segment tested in index order.
    pub fn cast_brute(&self, origin: DVec2, dir_unit: DVec2, max_dist_cm: f64) -> Option<RayHit> {
        if (max_dist_cm.is_nan() || max_dist_cm < 0.0)
            || !origin.is_finite()
            || !dir_unit.is_finite()
        {
            return None;
        }
        let mut best_t = fmin(max_dist_cm, f64::MAX);
        let mut best_id = u32::MAX;
        for (id, s) in self.ray.iter().enumerate() {
            let t = ray_t(origin, dir_unit, s.a, s.d);
            if t < best_t || (t == best_t && best_id == u32::MAX) {
                best_t = t;
                best_id = id as u32;
            }
        }
        (best_id != u32::MAX).then(|| self.hit(origin, dir_unit, best_t, best_id))
    }

    /// Every segment endpoint within `radius_cm` of `p` (each once), found through the grid,
    /// so the cost depends on the walls near `p`, not on the size of the world. Used for the
    /// sonar's edge echoes.
    pub fn endpoints_near(&self, p: DVec2, radius_cm: f64, out: &mut Vec<DVec2>) {
        self.endpoints_near_with(p, radius_cm, out, &mut FanCandidates::default());
    }

    /// [`SegmentIndex::endpoints_near`] with the segment marks of `scratch` (a gather's
    /// buffers, left as they were) to visit each segment once without allocating.
    pub(crate) fn endpoints_near_with(
        &self,
        p: DVec2,
        radius_cm: f64,
        out: &mut Vec<DVec2>,
        scratch: &mut FanCandidates,
    ) {
        out.clear();
        if !(p.is_finite() && radius_cm >= 0.0) || self.segments.is_empty() {
            return;
        }
        let (x0, y0) = self.cell_of(p - DVec2::splat(radius_cm));
        let (x1, y1) = self.cell_of(p + DVec2::splat(radius_cm));
        let words = self.segments.len() / 64 + 1;
        if scratch.seen.len() < words {
            scratch.seen.resize(words, 0);
        }
        let r2 = radius_cm * radius_cm;
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &id in self.cell_ids(cx, cy) {
                    let (w, bit) = ((id / 64) as usize, 1u64 << (id % 64));
                    if scratch.seen[w] & bit != 0 {
                        continue;
                    }
                    scratch.seen[w] |= bit;
                    scratch.marked.push(id);
                    let seg = &self.segments[id as usize];
                    for e in [seg.a, seg.b] {
                        if (e - p).length_squared() <= r2 {
                            out.push(e);
                        }
                    }
                }
            }
        }
        for &id in &scratch.marked {
            scratch.seen[(id / 64) as usize] = 0;
        }
        scratch.marked.clear();
        out.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        out.dedup();
    }

    /// The clamped cell containing `p` (which may lie outside the grid).
    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        // `as usize` saturates (negative and NaN to 0), so this is a clamped floor (and avoids a
        // call to `floor`, which is not an instruction on baseline x86-64).
        let cx = (((p.x - self.lo.x) * self.inv_cell) as usize).min(self.nx - 1);
        let cy = (((p.y - self.lo.y) * self.inv_cell) as usize).min(self.ny - 1);
        (cx, cy)
    }

    /// Whether the straight path from `a` to `b` crosses or touches any segment. A zero-length
    /// path is blocked only if `a` lies on a segment; non-finite points count as blocked.
    pub fn segment_blocked(&self, a: DVec2, b: DVec2) -> bool {
        if !a.is_finite() || !b.is_finite() {
            return true;
        }
        let d = b - a;
        let len = d.length();
        if len == 0.0 {
            return self.nearest_distance(a, 0.0).is_some();
        }
        self.cast(a, d / len, len).is_some()
    }
}

mod fan;
mod near;
#[cfg(test)]
mod tests;
mod walk;
