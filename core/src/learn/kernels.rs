//! The two hot loops of the learning pipeline, written with explicit lanes in a fixed summation
//! order: the PCA cross-product pass and the ISODATA assignment pass.
//!
//! Each sum below has one order written in the code (rows in sequence inside a chunk, chunks in
//! sequence; dimensions in sequence inside a distance). Rust never fuses a multiply with an add and
//! LLVM never reassociates floating-point operations, so the compiler may only vectorise *across*
//! independent accumulators, which leaves every result bit-identical on every target. The loops are
//! dispatched through `pulp` (re-exported by faer): on x86-64 with AVX2 they run in a copy compiled
//! with AVX2 enabled (4 lanes instead of SSE2's 2), elsewhere in the portable copy. The numbers are
//! the same either way; only the speed differs.
//!
//! The assignment pass has two exact paths per point. With a hint (the point's previous centre)
//! it computes the distance `r` to that centre and compares only the centres lying within `2r` of
//! it (the triangle inequality rules out the others, with a safety margin over rounding); when
//! more than a handful are left, or without a hint, it compares the point with every centre in
//! vector lanes: first in f32 (twice the lanes), which with a proven error bound leaves the few
//! centres that can be the nearest (almost always one), then those in f64. All paths give the
//! full f64 argmin bit for bit, so hints and the screen change the speed only.
//!
//! Each dispatched loop is a small struct implementing `WithSimd` with an `#[inline(always)]`
//! body, and everything it calls is `#[inline(always)]` too: a closure would be compiled as a
//! separate function without the wider instructions.

use faer::traits::pulp::{Arch, Simd, WithSimd};

/// Rows gathered before their cross-products are added in (one L1-sized block: 64 × 48 × 8 bytes).
pub(crate) const CHUNK_ROWS: usize = 64;
/// Height of a cross-product tile (variables `i`).
const TILE_ROWS: usize = 4;
/// Width of a cross-product tile (variables `j`); rows are padded with zeros to a multiple of it.
const TILE_COLS: usize = 8;

/// The row length rounded up to a whole number of tiles.
pub(crate) fn padded_dims(dims: usize) -> usize {
    dims.div_ceil(TILE_COLS) * TILE_COLS
}

/// One-pass sums over shifted rows `y = x - shift`: `Σ y` and the upper triangle of `Σ y yᵀ`.
///
/// Rows are copied into a pending chunk of [`CHUNK_ROWS`] rows; a full chunk is summed row by row
/// into chunk-local accumulators that are then added into the totals. The result therefore depends
/// only on the sequence of rows, never on how they were handed over (one by one or in blocks).
#[derive(Debug, Clone)]
pub(crate) struct CrossSums {
    dims: usize,
    padded: usize,
    /// `Σ y_i`, length `dims`.
    sum: Vec<f64>,
    /// `Σ y_i y_j` for `j >= i` (tile-wise upper triangle), `padded × padded` row-major.
    cross: Vec<f64>,
    /// Pending shifted rows, `CHUNK_ROWS × padded`; columns `dims..padded` stay zero.
    pending: Vec<f64>,
    pending_rows: usize,
    /// Per-column finiteness check (`y · 0` is 0 for a finite `y`, NaN otherwise).
    check: Vec<f64>,
    /// Scratch for a chunk's column sums.
    chunk_sum: Vec<f64>,
}

impl CrossSums {
    pub(crate) fn new(dims: usize) -> Self {
        let padded = padded_dims(dims);
        Self {
            dims,
            padded,
            sum: vec![0.0; dims],
            cross: vec![0.0; padded * padded],
            pending: vec![0.0; CHUNK_ROWS * padded],
            pending_rows: 0,
            check: vec![0.0; dims],
            chunk_sum: vec![0.0; dims],
        }
    }

    pub(crate) fn padded(&self) -> usize {
        self.padded
    }

    /// Appends `rows` (whole rows of `dims` values) shifted by `shift`. Returns `false` when some
    /// shifted value is not finite; the sums then hold garbage and the caller must restore a copy.
    pub(crate) fn ingest(&mut self, rows: &[f64], shift: &[f64]) -> bool {
        Arch::new().dispatch(IngestOp {
            sums: self,
            rows,
            shift,
        })
    }

    #[inline(always)]
    fn ingest_impl(&mut self, rows: &[f64], shift: &[f64]) -> bool {
        let dims = self.dims;
        let padded = self.padded;
        for row in rows.chunks_exact(dims) {
            let start = self.pending_rows * padded;
            let dst = &mut self.pending[start..start + dims];
            for (((d, &x), &s), c) in dst
                .iter_mut()
                .zip(row)
                .zip(shift)
                .zip(self.check.iter_mut())
            {
                let y = x - s;
                *c += y * 0.0;
                *d = y;
            }
            self.pending_rows += 1;
            if self.pending_rows == CHUNK_ROWS {
                self.flush_pending();
            }
        }
        self.check.iter().all(|&c| c == 0.0)
    }

    /// Adds the pending rows into the totals now (used before merging).
    pub(crate) fn flush(&mut self) {
        if self.pending_rows > 0 {
            let rows = self.pending_rows;
            Arch::new().dispatch(AddChunkOp {
                chunk: &self.pending[..rows * self.padded],
                dims: self.dims,
                padded: self.padded,
                chunk_sum: &mut self.chunk_sum,
                sum: &mut self.sum,
                cross: &mut self.cross,
            });
            self.pending_rows = 0;
        }
    }

    #[inline(always)]
    fn flush_pending(&mut self) {
        let rows = self.pending_rows;
        add_chunk(
            &self.pending[..rows * self.padded],
            self.dims,
            self.padded,
            &mut self.chunk_sum,
            &mut self.sum,
            &mut self.cross,
        );
        self.pending_rows = 0;
    }

    /// The totals including the pending rows, as if they had been flushed: `(Σ y, Σ y yᵀ)`.
    pub(crate) fn totals(&self) -> (Vec<f64>, Vec<f64>) {
        let mut sum = self.sum.clone();
        let mut cross = self.cross.clone();
        if self.pending_rows > 0 {
            let mut chunk_sum = vec![0.0; self.dims];
            let rows = self.pending_rows;
            Arch::new().dispatch(AddChunkOp {
                chunk: &self.pending[..rows * self.padded],
                dims: self.dims,
                padded: self.padded,
                chunk_sum: &mut chunk_sum,
                sum: &mut sum,
                cross: &mut cross,
            });
        }
        (sum, cross)
    }

    /// Replaces the totals (after merging); pending rows must have been flushed.
    pub(crate) fn set_totals(&mut self, sum: Vec<f64>, cross: Vec<f64>) {
        self.sum = sum;
        self.cross = cross;
    }
}

struct IngestOp<'a> {
    sums: &'a mut CrossSums,
    rows: &'a [f64],
    shift: &'a [f64],
}

impl WithSimd for IngestOp<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) -> bool {
        self.sums.ingest_impl(self.rows, self.shift)
    }
}

struct AddChunkOp<'a> {
    chunk: &'a [f64],
    dims: usize,
    padded: usize,
    chunk_sum: &'a mut [f64],
    sum: &'a mut [f64],
    cross: &'a mut [f64],
}

impl WithSimd for AddChunkOp<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        add_chunk(
            self.chunk,
            self.dims,
            self.padded,
            self.chunk_sum,
            self.sum,
            self.cross,
        );
    }
}

/// Adds one chunk of shifted rows (`rows × padded`, zero padding) into `sum` and the tile-wise upper
/// triangle of `cross`. Every entry is a sequential sum over the chunk's rows, then added to the
/// running total: one fixed order.
#[inline(always)]
fn add_chunk(
    chunk: &[f64],
    dims: usize,
    padded: usize,
    chunk_sum: &mut [f64],
    sum: &mut [f64],
    cross: &mut [f64],
) {
    chunk_sum.fill(0.0);
    for row in chunk.chunks_exact(padded) {
        for (s, &y) in chunk_sum.iter_mut().zip(&row[..dims]) {
            *s += y;
        }
    }
    for (total, &s) in sum.iter_mut().zip(chunk_sum.iter()) {
        *total += s;
    }
    for ib in (0..dims).step_by(TILE_ROWS) {
        let first_jb = ib / TILE_COLS * TILE_COLS;
        for jb in (first_jb..padded).step_by(TILE_COLS) {
            let mut acc = [[0.0f64; TILE_COLS]; TILE_ROWS];
            for row in chunk.chunks_exact(padded) {
                let xi = &row[ib..ib + TILE_ROWS];
                let xj = &row[jb..jb + TILE_COLS];
                for (acc_i, &a) in acc.iter_mut().zip(xi) {
                    for (acc_ij, &b) in acc_i.iter_mut().zip(xj) {
                        *acc_ij += a * b;
                    }
                }
            }
            for (i, acc_i) in acc.iter().enumerate() {
                let start = (ib + i) * padded + jb;
                for (total, &v) in cross[start..start + TILE_COLS].iter_mut().zip(acc_i) {
                    *total += v;
                }
            }
        }
    }
}

/// Centres per distance block in the assignment pass (8 accumulators of 4 lanes with AVX2).
const CENTRE_BLOCK: usize = 32;
/// Lanes of the argmin and the padding unit of the centre table.
const CENTRE_LANES: usize = 8;

/// Centres stored dimension-major (`coords[d * padded + c]`), padded to a multiple of
/// [`CENTRE_LANES`] so one point is compared with all centres in vector lanes; plus, for the
/// hinted path, the centres row-major and each centre's other centres sorted by distance.
#[derive(Debug, Clone)]
pub(crate) struct CentreTable {
    dims: usize,
    count: usize,
    padded: usize,
    coords: Vec<f64>,
    /// Row-major copy, `count × dims`.
    rows: Vec<f64>,
    /// `count` rounded up to a multiple of [`SCREEN_TAIL`].
    padded32: usize,
    /// The centres rounded to f32, dimension-major like `coords` but `padded32` wide, for the
    /// screening pass.
    coords32: Vec<f32>,
    /// Largest Euclidean norm of a centre; `None` when a centre is too large (or too small) for
    /// the f32 screen to be safe, and every point then takes the exact path.
    screen_norm: Option<f64>,
    /// Neighbours kept per centre: `min(count - 1, HINT_MAX_CANDIDATES + 1)`.
    kept: usize,
    /// For centre `a`, entries `a·kept ..`: its `kept` nearest other centres by increasing
    /// distance (ties by index) ...
    neighbours: Vec<u32>,
    /// ... and those distances.
    neighbour_dist: Vec<f64>,
    /// Whether the neighbour lists were built (else hints are ignored).
    hints: bool,
}

/// Points and centres of norm at least this take the exact path. Below it the f32 squares stay
/// below `(2·1e18)² = 4e36`, so sums of up to 80 of them stay below `f32::MAX ≈ 3.4e38`; a larger
/// `dims` could overflow to infinity, which the screen detects and then falls back too.
const SCREEN_MAX_NORM: f64 = 1e18;
/// Unit roundoff of f32 (round to nearest).
const F32_UNIT: f64 = 1.0 / 16_777_216.0;
/// Absolute slack of the screen: covers f32 underflow (subnormal inputs, squares that flush).
const SCREEN_ABS_SLACK: f64 = 1e-30;

/// Relative safety margin of the triangle-inequality test (rounding errors are ~1e-16).
const TRIANGLE_MARGIN: f64 = 1e-9;
/// The hinted path is used when at most this many centres survive the triangle test; beyond that
/// the vector path over all centres is faster.
const HINT_MAX_CANDIDATES: usize = 16;

impl CentreTable {
    /// From row-major centres (`count × dims`).
    pub(crate) fn new(centres: &[f64], dims: usize) -> Self {
        Self::build(centres, dims, true)
    }

    /// Like [`CentreTable::new`] without the neighbour lists, for a pass in which no point has a
    /// hint (hints are then ignored; the answers are the same).
    pub(crate) fn without_hints(centres: &[f64], dims: usize) -> Self {
        Self::build(centres, dims, false)
    }

    fn build(centres: &[f64], dims: usize, hints: bool) -> Self {
        let count = centres.len().checked_div(dims).unwrap_or(0);
        let padded = count.div_ceil(CENTRE_LANES).max(1) * CENTRE_LANES;
        let mut coords = vec![0.0; dims * padded];
        let rows = centres[..count * dims].to_vec();
        let padded32 = count.div_ceil(SCREEN_TAIL).max(1) * SCREEN_TAIL;
        let mut coords32 = vec![0.0f32; dims * padded32];
        let mut max_norm = 0.0f64;
        for (c, centre) in rows.chunks_exact(dims.max(1)).enumerate() {
            for (d, &v) in centre.iter().enumerate() {
                coords[d * padded + c] = v;
                coords32[d * padded32 + c] = v as f32;
            }
            max_norm = max_norm.max(squared_norm(centre).sqrt());
        }
        let screen_norm = (max_norm < SCREEN_MAX_NORM).then_some(max_norm);
        // The hinted path gives up beyond HINT_MAX_CANDIDATES candidates, so it only ever needs
        // to know the nearest HINT_MAX_CANDIDATES + 1 neighbours of each centre: select them
        // (linear) and sort only those, instead of sorting all count - 1 (this table is rebuilt
        // at every assignment of ISODATA, and the full sort cost more than the pass itself at
        // 3000 points and 117 centres). (distance, index) is a total order, so the unstable
        // selection and sort give exactly the stable sort's first entries.
        let others = if hints { count.saturating_sub(1) } else { 0 };
        let kept = others.min(HINT_MAX_CANDIDATES + 1);
        let mut neighbours = Vec::with_capacity(count * kept);
        let mut neighbour_dist = Vec::with_capacity(count * kept);
        let mut row: Vec<(f64, u32)> = Vec::with_capacity(others);
        let order = |x: &(f64, u32), y: &(f64, u32)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
        // Each pair's distance once (the arithmetic is symmetric: (a - b)² = (b - a)²).
        let pairs = if hints { count } else { 0 };
        let mut pair = vec![0.0; pairs * pairs];
        for a in 0..pairs {
            for b in a + 1..count {
                let d = squared_distance(
                    &rows[a * dims..(a + 1) * dims],
                    &rows[b * dims..(b + 1) * dims],
                )
                .sqrt();
                pair[a * count + b] = d;
                pair[b * count + a] = d;
            }
        }
        for a in 0..pairs {
            row.clear();
            let distances = &pair[a * count..(a + 1) * count];
            row.extend(
                (0..count)
                    .filter(|&b| b != a)
                    .map(|b| (distances[b], b as u32)),
            );
            if kept < others {
                row.select_nth_unstable_by(kept, order);
            }
            let nearest = &mut row[..kept];
            nearest.sort_unstable_by(order);
            neighbours.extend(nearest.iter().map(|r| r.1));
            neighbour_dist.extend(nearest.iter().map(|r| r.0));
        }
        Self {
            dims,
            count,
            padded,
            coords,
            rows,
            padded32,
            coords32,
            screen_norm,
            kept,
            neighbours,
            neighbour_dist,
            hints,
        }
    }

    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// The nearest centre to `x` using centre `hint` and the triangle inequality, or `None` when
    /// too many centres could be nearer (then the caller runs the vector path).
    ///
    /// With `r = |x - c_hint|`, a centre `c` with `|c - c_hint| > 2r` is farther from `x` than
    /// `c_hint` (`|x - c| >= |c - c_hint| - r > r`); the test keeps a relative margin of 1e-9 over
    /// the rounding of the computed distances, so a skipped centre is strictly farther in the
    /// computed values too. The candidates left are compared with the same arithmetic as the vector
    /// path (lowest index on ties), so the answer is exactly the full argmin.
    #[inline(always)]
    fn nearest_with_hint(&self, x: &[f64], hint: usize) -> Option<(u32, f64)> {
        if !self.hints {
            return None;
        }
        let dims = self.dims;
        let centre = self.rows.get(hint * dims..(hint + 1) * dims)?;
        let r2 = squared_distance(x, centre);
        let limit = 2.0 * r2.sqrt() * (1.0 + TRIANGLE_MARGIN);
        let kept = self.kept;
        let dist = &self.neighbour_dist[hint * kept..(hint + 1) * kept];
        // `kept` is all other centres or HINT_MAX_CANDIDATES + 1 of them: in the second case a
        // full count means at least that many candidates, and the vector path takes over.
        let candidates = dist.partition_point(|&d| d <= limit);
        if candidates > HINT_MAX_CANDIDATES {
            return None;
        }
        let mut best = (hint as u32, r2);
        for &c in &self.neighbours[hint * kept..hint * kept + candidates] {
            let ci = c as usize;
            let d2 = squared_distance(x, &self.rows[ci * dims..(ci + 1) * dims]);
            if d2 < best.1 || (d2 == best.1 && c < best.0) {
                best = (c, d2);
            }
        }
        Some(best)
    }
}

/// Where one assignment pass writes its results.
#[derive(Debug)]
pub(crate) struct AssignOutput<'a> {
    /// In: the previous assignment (any value; a valid centre index is used as a hint, which speeds
    /// the pass up but never changes its result); out: the nearest centre of each point.
    pub(crate) assignments: &'a mut [u32],
    /// Out, if given: each point's squared distance to its centre.
    pub(crate) min_sq: Option<&'a mut [f64]>,
    /// Out: per-centre coordinate sums (`count × dims`), summed in point order.
    pub(crate) sums: &'a mut [f64],
    /// Out: per-centre member counts.
    pub(crate) counts: &'a mut [u64],
}

/// Totals of one assignment pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AssignTotals {
    /// Σ over points (in order) of the squared distance to the nearest centre.
    pub(crate) sse: f64,
    /// Points whose assignment differs from the one passed in.
    pub(crate) changed: u64,
}

/// Assigns every point to its nearest centre (exact `Σ_d (x_d - c_d)²`, dimensions in order; ties go
/// to the lowest centre index) and accumulates per-centre sums and counts. The table must have at
/// least one centre; `data` holds whole points of `table.dims` values and the output slices have
/// matching lengths (checked by the callers).
pub(crate) fn assign(data: &[f64], table: &CentreTable, out: AssignOutput<'_>) -> AssignTotals {
    Arch::new().dispatch(AssignOp { data, table, out })
}

struct AssignOp<'a> {
    data: &'a [f64],
    table: &'a CentreTable,
    out: AssignOutput<'a>,
}

impl WithSimd for AssignOp<'_> {
    type Output = AssignTotals;

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) -> AssignTotals {
        assign_impl(self.data, self.table, self.out)
    }
}

#[inline(always)]
fn assign_impl(data: &[f64], table: &CentreTable, out: AssignOutput<'_>) -> AssignTotals {
    let dims = table.dims;
    let padded = table.padded;
    let count = table.count;
    let AssignOutput {
        assignments,
        mut min_sq,
        sums,
        counts,
    } = out;
    sums.fill(0.0);
    counts.fill(0);
    let mut dist = vec![0.0f64; padded];
    let mut dist32 = vec![0.0f32; table.padded32];
    let mut x32 = vec![0.0f32; dims];
    let mut sse = 0.0;
    let mut changed = 0u64;
    let whole_blocks = padded / CENTRE_BLOCK * CENTRE_BLOCK;
    for (i, x) in data.chunks_exact(dims).enumerate() {
        let hint = assignments.get(i).map_or(usize::MAX, |&a| a as usize);
        let hinted = if hint < count {
            table.nearest_with_hint(x, hint)
        } else {
            None
        };
        let (best, best_sq) = match hinted {
            Some(found) => found,
            None => screened_nearest(x, table, &mut x32, &mut dist32).unwrap_or_else(|| {
                let mut start = 0;
                while start < whole_blocks {
                    block_distances::<f64, CENTRE_BLOCK>(
                        x,
                        &table.coords,
                        padded,
                        start,
                        &mut dist,
                    );
                    start += CENTRE_BLOCK;
                }
                while start < padded {
                    block_distances::<f64, CENTRE_LANES>(
                        x,
                        &table.coords,
                        padded,
                        start,
                        &mut dist,
                    );
                    start += CENTRE_LANES;
                }
                for d in &mut dist[count..] {
                    *d = f64::INFINITY;
                }
                lane_argmin(&dist)
            }),
        };
        if let Some(a) = assignments.get_mut(i) {
            if *a != best {
                changed += 1;
                *a = best;
            }
        }
        if let Some(m) = min_sq.as_deref_mut().and_then(|m| m.get_mut(i)) {
            *m = best_sq;
        }
        sse += best_sq;
        let b = best as usize;
        if let Some(c) = counts.get_mut(b) {
            *c += 1;
        }
        if let Some(s) = sums.get_mut(b * dims..(b + 1) * dims) {
            for (s, &v) in s.iter_mut().zip(x) {
                *s += v;
            }
        }
    }
    AssignTotals { sse, changed }
}

/// The nearest centre to `x` found by screening in f32 and deciding in f64, or `None` when the
/// screen is not safe for this point (then the caller runs the exact f64 vector path).
///
/// The screen computes `d̃_c = Σ (x̃ − c̃)²` in f32 for every centre (twice the lanes of f64).
/// With `u = 2⁻²⁴`, rounding `x` and `c` to f32 moves `‖x − c‖` by at most
/// `e = u (‖x‖ + max ‖c‖)`, and the f32 subtractions, squares and `dims − 1` additions give
/// `d̃_c = ‖x̃ − c̃‖² (1 + η)` with `|η| ≤ γ = k u / (1 − k u)`, `k = dims + 2`. So the true minimum
/// distance is at most `U = √(d̃_b / (1 − γ)) + e` (`b` the screen's minimum), and a centre can be
/// the true nearest only if `√(d̃_c / (1 + γ)) − e ≤ U`, i.e. `d̃_c ≤ (1 + γ)(U + e)²`. Every
/// centre passing that test (almost always only `b`) gets its exact f64 distance, dimensions in
/// order exactly as the vector path, and the lowest exact distance wins (lowest index on ties).
/// The result is therefore the exact argmin bit for bit; the bound is doubled for margin.
#[inline(always)]
fn screened_nearest(
    x: &[f64],
    table: &CentreTable,
    x32: &mut [f32],
    dist32: &mut [f32],
) -> Option<(u32, f64)> {
    let centre_norm = table.screen_norm?;
    let dims = table.dims;
    let padded = table.padded32;
    let count = table.count;
    let x_norm = squared_norm(x).sqrt();
    if x_norm.is_nan() || x_norm >= SCREEN_MAX_NORM || count == 0 {
        return None;
    }
    for (s, &v) in x32.iter_mut().zip(x) {
        *s = v as f32;
    }
    let mut start = 0;
    let whole_blocks = padded / SCREEN_BLOCK * SCREEN_BLOCK;
    while start < whole_blocks {
        block_distances::<f32, SCREEN_BLOCK>(x32, &table.coords32, padded, start, dist32);
        start += SCREEN_BLOCK;
    }
    while start < padded {
        block_distances::<f32, SCREEN_TAIL>(x32, &table.coords32, padded, start, dist32);
        start += SCREEN_TAIL;
    }
    // The padding lanes must not win the minimum nor pass the threshold.
    for d in &mut dist32[count..padded] {
        *d = f32::INFINITY;
    }
    let dist32 = &dist32[..padded];
    // Lane-wise minimum over whole 8-lane chunks (`padded` is a multiple of 8), vectorisable;
    // no NaN can occur (see below).
    let mut lanes = [f32::INFINITY; CENTRE_LANES];
    for chunk in dist32.chunks_exact(CENTRE_LANES) {
        for (m, &d) in lanes.iter_mut().zip(chunk) {
            *m = if d < *m { d } else { *m };
        }
    }
    let mut screen_min = f32::INFINITY;
    for &d in &lanes {
        screen_min = if d < screen_min { d } else { screen_min };
    }
    let k = (dims + 2) as f64 * F32_UNIT;
    let gamma = 2.0 * k / (1.0 - k);
    let e = 2.0 * F32_UNIT * (x_norm + centre_norm) + SCREEN_ABS_SLACK;
    let upper = ((f64::from(screen_min) + SCREEN_ABS_SLACK) / (1.0 - gamma)).sqrt() + e;
    let threshold = (1.0 + gamma) * (upper + e) * (upper + e) + SCREEN_ABS_SLACK;
    // Compare in f32 against the threshold rounded up, so no candidate is lost to rounding.
    let mut t32 = threshold as f32;
    if !t32.is_finite() || !screen_min.is_finite() {
        // Cannot happen within the norm limits (all f32 values stay finite); be safe anyway.
        return None;
    }
    if f64::from(t32) < threshold {
        t32 = f32::from_bits(t32.to_bits() + 1);
    }
    let mut best = (u32::MAX, f64::INFINITY);
    for (k, chunk) in dist32.chunks_exact(CENTRE_LANES).enumerate() {
        // One vector compare per chunk; most chunks hold no candidate.
        let mut hit = false;
        for &d in chunk {
            hit |= d <= t32;
        }
        if !hit {
            continue;
        }
        for (lane, &d) in chunk.iter().enumerate() {
            let c = k * CENTRE_LANES + lane;
            if d <= t32 && c < count {
                let exact = squared_distance(x, &table.rows[c * dims..(c + 1) * dims]);
                if exact < best.1 || best.0 == u32::MAX {
                    best = (c as u32, exact);
                }
            }
        }
    }
    (best.0 != u32::MAX && best.1.is_finite()).then_some(best)
}

/// Centres per f32 screening block (8 accumulators of 8 lanes with AVX2) ...
const SCREEN_BLOCK: usize = 64;
/// ... and per tail block; the f32 table is padded to a multiple of this.
const SCREEN_TAIL: usize = 32;

/// `Σ x_d²`, dimensions in order.
#[inline(always)]
fn squared_norm(x: &[f64]) -> f64 {
    let mut acc = 0.0;
    for &v in x {
        acc += v * v;
    }
    acc
}

/// Squared distances from `x` to centres `start..start + B`, written to `out[start..start + B]`;
/// dimensions are added in order. In `f64` for the exact distances, in `f32` for the screen.
#[inline(always)]
fn block_distances<T, const B: usize>(
    x: &[T],
    coords: &[T],
    padded: usize,
    start: usize,
    out: &mut [T],
) where
    T: Copy + Default + std::ops::Sub<Output = T> + std::ops::Mul<Output = T> + std::ops::AddAssign,
{
    let mut acc = [T::default(); B];
    for (d, &xd) in x.iter().enumerate() {
        let row = &coords[d * padded + start..d * padded + start + B];
        for (a, &c) in acc.iter_mut().zip(row) {
            let t = xd - c;
            *a += t * t;
        }
    }
    out[start..start + B].copy_from_slice(&acc);
}

/// Index and value of the smallest entry, the lowest index among equal values (`dist.len()` is a
/// multiple of [`CENTRE_LANES`]).
#[inline(always)]
fn lane_argmin(dist: &[f64]) -> (u32, f64) {
    // Indices as 64-bit lanes, the width of the compare mask, so selecting costs one blend.
    let mut best = [f64::INFINITY; CENTRE_LANES];
    let mut index = [0u64; CENTRE_LANES];
    let mut base = [0u64; CENTRE_LANES];
    for (lane, b) in base.iter_mut().enumerate() {
        *b = lane as u64;
    }
    for chunk in dist.chunks_exact(CENTRE_LANES) {
        for (((b, ix), &v), &here) in best.iter_mut().zip(index.iter_mut()).zip(chunk).zip(&base) {
            let better = v < *b;
            *b = if better { v } else { *b };
            *ix = if better { here } else { *ix };
        }
        for b in &mut base {
            *b += CENTRE_LANES as u64;
        }
    }
    let mut best_index = index[0];
    let mut best_value = best[0];
    for (&v, &ix) in best.iter().zip(&index).skip(1) {
        if v < best_value || (v == best_value && ix < best_index) {
            best_value = v;
            best_index = ix;
        }
    }
    (u32::try_from(best_index).unwrap_or(u32::MAX), best_value)
}

/// Squared Euclidean distance, dimensions in order (the same order as the assignment pass, so the
/// scalar and the vector paths agree bit for bit).
#[inline(always)]
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (&x, &y) in a.iter().zip(b) {
        let t = x - y;
        acc += t * t;
    }
    acc
}

#[cfg(test)]
mod tests;
