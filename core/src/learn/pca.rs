//! Principal component analysis of sonar sequences (paper section 3, eqs. 1-2).
//!
//! A sequence of `m` snapshots of `r` sonar ranges is one row of `p = r·m` values. The rows are
//! standardized (see [`Normalize`]), the correlation matrix `R` (p × p) is decomposed,
//! `R ω_j = λ_j ω_j` (eq. 1), and a sequence `x` gets the scores `f_j = ω_j · x̂` (eq. 2) on the
//! `k` components kept by a [`ComponentSelection`] (by default the smallest `k` whose cumulative
//! proportion reaches 80 %, as in the paper).
//!
//! ## Conventions (fixed here, relied on elsewhere)
//! - **Population statistics.** Means and standard deviations divide by `n`, not `n - 1`, so the
//!   standardized training data has variance exactly 1 per column (the paper's "mean 0, variance 1")
//!   and `R = ZᵀZ / n`. The correlation matrix itself does not depend on this choice; the scores
//!   scale by `sqrt(n / (n - 1))` under the other one.
//! - **Constant variables.** A column whose variance is zero (or at most `(1e-12·|mean|)²`, i.e.
//!   constant up to rounding) is *constant*: its stored `std` is 0, its standardized value is 0 for
//!   every input, and its row and column of `R`, diagonal included, are 0. It therefore adds an
//!   eigenvalue 0, and the eigenvalues sum to the number of non-constant variables (the trace of `R`).
//!   No NaN is ever produced. A constant row under [`Normalize::RowsThenColumns`] becomes zeros.
//! - **One pass.** [`PcaAccumulator`] keeps the count, the column sums and the cross-products of the
//!   rows shifted by the first row (which keeps the sums small for data with large means such as
//!   ranges of 0-250 cm and makes an exactly constant column exactly 0), summed in a fixed order; one
//!   million 48-value sequences need no second copy of the data.
//! - **Ordering and signs.** Components are sorted by eigenvalue, largest first; each eigenvector is
//!   flipped so that its entry of largest magnitude is positive (the first such entry on ties), so
//!   runs are reproducible. Eigenvalues below zero (rounding) are stored as 0.

use std::fmt;
use std::str::FromStr;

use faer::traits::pulp::{Arch, Simd, WithSimd};
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::kernels::CrossSums;

/// Relative tolerance under which a column (or a row) counts as constant: `std <= 1e-12·|mean|`.
const CONSTANT_REL_TOL: f64 = 1e-12;

/// Errors of the PCA stage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PcaError {
    /// There are no rows to analyse.
    #[error("no rows to analyse")]
    NoRows,
    /// The row length is zero or does not fit in 32 bits.
    #[error("row length {dims} is outside 1..=4294967295")]
    BadDims { dims: u64 },
    /// The data is not a whole number of rows.
    #[error("data has {len} values, which is not a whole number of rows of {dims}")]
    RaggedData { len: u64, dims: u32 },
    /// A single row has the wrong length.
    #[error("row has {found} values, expected {expected}")]
    RowLength { expected: u64, found: u64 },
    /// An output buffer has the wrong length.
    #[error("output buffer has {found} slots, expected {expected}")]
    OutputLength { expected: u64, found: u64 },
    /// A value is NaN or infinite.
    #[error("row {row}, column {column}: {value} is not a finite number")]
    NonFinite { row: u64, column: u32, value: f64 },
    /// A value is finite but so far from the first row that differences overflow.
    #[error("row {row}, column {column}: {value} is too large to analyse")]
    ValueTooLarge { row: u64, column: u32, value: f64 },
    /// A variance threshold outside `(0, 1]`.
    #[error("cumulative-variance threshold {threshold} is outside (0, 1]")]
    ThresholdOutOfRange { threshold: f64 },
    /// A fixed component count outside `1..=dims`.
    #[error("{requested} components requested; expected 1 to {dims}")]
    ComponentsOutOfRange { requested: u32, dims: u32 },
    /// Every variable is constant, so there is no variance to describe.
    #[error("all {dims} variables are constant over {rows} rows; there is no variance to analyse")]
    NoVariance { rows: u64, dims: u32 },
    /// Two accumulators of different shapes cannot be merged.
    #[error(
        "cannot merge a {right_dims}-value {right_normalize} accumulator into a {left_dims}-value {left_normalize} one"
    )]
    MergeMismatch {
        left_dims: u32,
        left_normalize: Normalize,
        right_dims: u32,
        right_normalize: Normalize,
    },
    /// faer's symmetric eigensolver did not converge.
    #[error("the {dims} x {dims} symmetric eigendecomposition did not converge")]
    EigenNoConvergence { dims: u32 },
    /// An unknown name for a [`Normalize`] mode.
    #[error("unknown normalization `{name}`; expected `columns` or `rows-then-columns`")]
    UnknownNormalize { name: String },
}

/// How rows are standardized before the correlation matrix is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Normalize {
    /// Standardize each of the `p` variables with the training mean and standard deviation
    /// (the default; `R` is then the ordinary correlation matrix).
    #[default]
    Columns,
    /// First standardize each row (sequence) to mean 0 and standard deviation 1 over its `p`
    /// values (a constant row becomes zeros), then standardize the columns of the result. This
    /// removes overall distance from the pattern (the paper's reading of "for all rows").
    RowsThenColumns,
}

impl Normalize {
    /// Every mode, in declaration order.
    pub const ALL: [Normalize; 2] = [Normalize::Columns, Normalize::RowsThenColumns];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Normalize::Columns => "columns",
            Normalize::RowsThenColumns => "rows-then-columns",
        }
    }
}

impl fmt::Display for Normalize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Normalize {
    type Err = PcaError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Normalize::ALL
            .into_iter()
            .find(|mode| mode.name() == s)
            .ok_or_else(|| PcaError::UnknownNormalize { name: s.to_owned() })
    }
}

/// How many components to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ComponentSelection {
    /// The smallest `k` whose cumulative proportion of variance is at least this threshold, in
    /// `(0, 1]` (the paper: about 0.80).
    Variance(f64),
    /// Exactly this many components, in `1..=p`.
    Fixed(u32),
}

impl Default for ComponentSelection {
    fn default() -> Self {
        ComponentSelection::Variance(0.80)
    }
}

impl ComponentSelection {
    /// Checks the selection against the row length `dims` (threshold in `(0, 1]`, count in
    /// `1..=dims`).
    pub fn validate(self, dims: usize) -> Result<(), PcaError> {
        match self {
            ComponentSelection::Variance(threshold) if !(threshold > 0.0 && threshold <= 1.0) => {
                Err(PcaError::ThresholdOutOfRange { threshold })
            }
            ComponentSelection::Fixed(k) if k == 0 || k as usize > dims => {
                Err(PcaError::ComponentsOutOfRange {
                    requested: k,
                    dims: u32_saturating(dims),
                })
            }
            _ => Ok(()),
        }
    }

    /// The number of components to keep given the cumulative proportions (length `p`, last 1).
    pub fn count(self, cumulative: &[f64]) -> Result<usize, PcaError> {
        let dims = u32_saturating(cumulative.len());
        match self {
            ComponentSelection::Variance(threshold) => {
                if !(threshold > 0.0 && threshold <= 1.0) {
                    return Err(PcaError::ThresholdOutOfRange { threshold });
                }
                Ok(cumulative
                    .iter()
                    .position(|&c| c >= threshold)
                    .map_or(cumulative.len(), |j| j + 1))
            }
            ComponentSelection::Fixed(k) => {
                if k == 0 || k > dims {
                    Err(PcaError::ComponentsOutOfRange { requested: k, dims })
                } else {
                    Ok(k as usize)
                }
            }
        }
    }
}

/// One-pass accumulation of the statistics PCA needs: count, column sums and cross-products of
/// the rows shifted by the first row, summed in a fixed order (see the module docs).
///
/// Under [`Normalize::RowsThenColumns`] each row is standardized as it is pushed. Rows can be pushed
/// one at a time or in blocks with the same result bit for bit; accumulators filled separately can
/// be [merged](Self::merge) (equal to a single pass up to rounding).
#[derive(Debug, Clone)]
pub struct PcaAccumulator {
    dims: usize,
    normalize: Normalize,
    rows: u64,
    /// The first row pushed (after row standardization); empty before it.
    shift: Vec<f64>,
    sums: CrossSums,
    /// Scratch for row standardization.
    scratch: Vec<f64>,
}

impl PcaAccumulator {
    /// An empty accumulator for rows of `dims` values.
    pub fn new(dims: usize, normalize: Normalize) -> Result<Self, PcaError> {
        check_dims(dims)?;
        Ok(Self {
            dims,
            normalize,
            rows: 0,
            shift: Vec::new(),
            sums: CrossSums::new(dims),
            scratch: Vec::new(),
        })
    }

    /// The row length.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// The normalization applied.
    pub fn normalize(&self) -> Normalize {
        self.normalize
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Adds one row. A row of the wrong length or with a non-finite value is rejected and nothing
    /// is recorded. (For many rows at once [`push_rows`](Self::push_rows) is faster; the result is
    /// the same bit for bit.)
    pub fn push(&mut self, row: &[f64]) -> Result<(), PcaError> {
        if row.len() != self.dims {
            return Err(PcaError::RowLength {
                expected: self.dims as u64,
                found: row.len() as u64,
            });
        }
        if let Some((column, &value)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PcaError::NonFinite {
                row: self.rows,
                column: u32_saturating(column),
                value,
            });
        }
        // Check everything that could fail before touching the sums, so no snapshot is needed.
        let mut prepared = std::mem::take(&mut self.scratch);
        prepared.resize(self.dims, 0.0);
        match self.normalize {
            Normalize::Columns => prepared.copy_from_slice(row),
            Normalize::RowsThenColumns => standardize_row(row, &mut prepared),
        }
        let shift: &[f64] = if self.shift.is_empty() {
            &prepared
        } else {
            &self.shift
        };
        let bad = prepared
            .iter()
            .zip(shift)
            .position(|(v, s)| !(v - s).is_finite());
        if let Some(column) = bad {
            self.scratch = prepared;
            return Err(PcaError::ValueTooLarge {
                row: self.rows,
                column: u32_saturating(column),
                value: row[column],
            });
        }
        if self.shift.is_empty() {
            self.shift = prepared.clone();
        }
        let ok = self.sums.ingest(&prepared, &self.shift);
        self.scratch = prepared;
        debug_assert!(ok, "a checked row failed to ingest");
        self.rows += 1;
        Ok(())
    }

    /// Adds whole rows (row-major, `dims` values each). Atomic: if any row is bad (ragged length,
    /// non-finite value), nothing of this call is recorded and the error names the row (counted
    /// from the first row ever pushed) and column.
    pub fn push_rows(&mut self, data: &[f64]) -> Result<(), PcaError> {
        if data.len() % self.dims != 0 {
            return Err(PcaError::RaggedData {
                len: data.len() as u64,
                dims: u32_saturating(self.dims),
            });
        }
        if data.is_empty() {
            return Ok(());
        }
        let snapshot = self.clone();
        match self.ingest_block(data) {
            Ok(()) => Ok(()),
            Err(e) => {
                *self = snapshot;
                Err(e)
            }
        }
    }

    /// Ingests whole rows; on error the state is garbage and the caller restores a snapshot.
    fn ingest_block(&mut self, data: &[f64]) -> Result<(), PcaError> {
        let dims = self.dims;
        let first_row = self.rows;
        match self.normalize {
            Normalize::Columns => {
                if self.shift.is_empty() {
                    self.shift = data[..dims].to_vec();
                }
                if !self.sums.ingest(data, &self.shift) {
                    return Err(locate_bad_value(data, dims, first_row, &self.shift));
                }
            }
            Normalize::RowsThenColumns => {
                // Standardize a block of rows at a time, then ingest it.
                const BLOCK_ROWS: usize = 256;
                self.scratch.resize(BLOCK_ROWS * dims, 0.0);
                for (b, block) in data.chunks(BLOCK_ROWS * dims).enumerate() {
                    let scratch = &mut self.scratch[..block.len()];
                    for (src, dst) in block.chunks_exact(dims).zip(scratch.chunks_exact_mut(dims)) {
                        standardize_row(src, dst);
                    }
                    if self.shift.is_empty() {
                        self.shift = scratch[..dims].to_vec();
                    }
                    if !self.sums.ingest(scratch, &self.shift) {
                        let block_first = first_row + (b * BLOCK_ROWS) as u64;
                        return Err(locate_bad_value(block, dims, block_first, &[]));
                    }
                }
            }
        }
        self.rows += (data.len() / dims) as u64;
        Ok(())
    }

    /// Adds another accumulator's rows (same `dims` and normalization). The result equals a single
    /// pass over both sets of rows up to rounding (the summation grouping differs).
    pub fn merge(&mut self, other: &PcaAccumulator) -> Result<(), PcaError> {
        if other.dims != self.dims || other.normalize != self.normalize {
            return Err(PcaError::MergeMismatch {
                left_dims: u32_saturating(self.dims),
                left_normalize: self.normalize,
                right_dims: u32_saturating(other.dims),
                right_normalize: other.normalize,
            });
        }
        if other.rows == 0 {
            return Ok(());
        }
        if self.rows == 0 {
            *self = other.clone();
            return Ok(());
        }
        self.sums.flush();
        let (mut sum, mut cross) = self.sums.totals();
        let (other_sum, other_cross) = other.sums.totals();
        // Re-express the other's sums about this shift: y' = y + d with d = other.shift - shift.
        let dims = self.dims;
        let padded = self.sums.padded();
        let n_other = other.rows as f64;
        let d: Vec<f64> = other
            .shift
            .iter()
            .zip(&self.shift)
            .map(|(o, s)| o - s)
            .collect();
        for i in 0..dims {
            for j in i..dims {
                let idx = i * padded + j;
                cross[idx] += other_cross[idx]
                    + d[i] * other_sum[j]
                    + other_sum[i] * d[j]
                    + n_other * d[i] * d[j];
            }
        }
        for i in 0..dims {
            sum[i] += other_sum[i] + n_other * d[i];
        }
        self.sums.set_totals(sum, cross);
        self.rows += other.rows;
        Ok(())
    }

    /// Column means of the (row-standardized, if so configured) data; empty before the first row.
    pub fn means(&self) -> Vec<f64> {
        self.moments().map(|m| m.mean).unwrap_or_default()
    }

    /// Column population standard deviations (0 for a constant column); empty before the first row.
    pub fn stds(&self) -> Vec<f64> {
        self.moments().map(|m| m.std).unwrap_or_default()
    }

    /// The correlation matrix `R`, `dims × dims` row-major (constant variables give zero rows and
    /// columns, see the module docs); empty before the first row.
    pub fn correlation(&self) -> Vec<f64> {
        self.moments().map(|m| m.correlation).unwrap_or_default()
    }

    fn moments(&self) -> Option<Moments> {
        if self.rows == 0 {
            return None;
        }
        let dims = self.dims;
        let padded = self.sums.padded();
        let n = self.rows as f64;
        let (sum, cross) = self.sums.totals();
        let at = |i: usize, j: usize| {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            cross[a * padded + b]
        };
        let mean: Vec<f64> = (0..dims).map(|i| self.shift[i] + sum[i] / n).collect();
        let cov = |i: usize, j: usize| (at(i, j) - sum[i] * sum[j] / n) / n;
        let std: Vec<f64> = (0..dims)
            .map(|i| {
                let s = cov(i, i).max(0.0).sqrt();
                if s <= CONSTANT_REL_TOL * mean[i].abs() {
                    0.0
                } else {
                    s
                }
            })
            .collect();
        let mut correlation = vec![0.0; dims * dims];
        for i in 0..dims {
            if std[i] == 0.0 {
                continue;
            }
            correlation[i * dims + i] = 1.0;
            for j in i + 1..dims {
                if std[j] == 0.0 {
                    continue;
                }
                let r = (cov(i, j) / (std[i] * std[j])).clamp(-1.0, 1.0);
                correlation[i * dims + j] = r;
                correlation[j * dims + i] = r;
            }
        }
        Some(Moments {
            mean,
            std,
            correlation,
        })
    }
}

struct Moments {
    mean: Vec<f64>,
    std: Vec<f64>,
    correlation: Vec<f64>,
}

/// A fitted PCA: the standardization, the full spectrum and the kept components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PcaModel {
    /// How rows were standardized.
    pub normalize: Normalize,
    /// Values per row, `p`.
    pub dims: u32,
    /// Training rows.
    pub rows: u64,
    /// Training column means (after row standardization under `RowsThenColumns`), length `p`.
    pub mean: Vec<f64>,
    /// Training column population standard deviations, 0 for a constant column, length `p`.
    pub std: Vec<f64>,
    /// All `p` eigenvalues of `R`, largest first, clamped at 0.
    pub eigenvalues: Vec<f64>,
    /// Each eigenvalue's share of their sum, length `p`.
    pub proportion: Vec<f64>,
    /// Running sum of `proportion` (the paper's "cumulative proportion"); the last entry is 1.
    pub cumulative: Vec<f64>,
    /// The kept unit eigenvectors `ω_j`, each of length `p`, largest eigenvalue first.
    pub components: Vec<Vec<f64>>,
}

impl PcaModel {
    /// Fits a model to `data` (row-major, `dims` values per row) in one pass.
    pub fn fit(
        data: &[f64],
        dims: usize,
        normalize: Normalize,
        selection: ComponentSelection,
    ) -> Result<PcaModel, PcaError> {
        check_dims(dims)?;
        if data.is_empty() {
            return Err(PcaError::NoRows);
        }
        let mut acc = PcaAccumulator::new(dims, normalize)?;
        acc.push_rows(data)?;
        Self::fit_accumulator(&acc, selection)
    }

    /// Fits a model from accumulated statistics.
    pub fn fit_accumulator(
        acc: &PcaAccumulator,
        selection: ComponentSelection,
    ) -> Result<PcaModel, PcaError> {
        let dims = acc.dims;
        let dims32 = u32_saturating(dims);
        selection.validate(dims)?;
        let Some(moments) = acc.moments() else {
            return Err(PcaError::NoRows);
        };
        if moments.std.iter().all(|&s| s == 0.0) {
            return Err(PcaError::NoVariance {
                rows: acc.rows,
                dims: dims32,
            });
        }
        let (eigenvalues, vectors) = symmetric_eigen(&moments.correlation, dims)?;
        let total: f64 = eigenvalues.iter().sum();
        let proportion: Vec<f64> = eigenvalues.iter().map(|l| l / total).collect();
        let mut running = 0.0;
        let cumulative: Vec<f64> = eigenvalues
            .iter()
            .map(|l| {
                running += l;
                running / total
            })
            .collect();
        let k = selection.count(&cumulative)?;
        Ok(PcaModel {
            normalize: acc.normalize,
            dims: dims32,
            rows: acc.rows,
            mean: moments.mean,
            std: moments.std,
            eigenvalues,
            proportion,
            cumulative,
            components: vectors.into_iter().take(k).collect(),
        })
    }

    /// The number of kept components, `k`.
    pub fn kept(&self) -> usize {
        self.components.len()
    }

    /// The cumulative proportion of variance of the kept components.
    pub fn cumulative_kept(&self) -> f64 {
        self.kept()
            .checked_sub(1)
            .and_then(|j| self.cumulative.get(j))
            .copied()
            .unwrap_or(0.0)
    }

    /// `x̂`: the row standardized as in training (`(x - mean) / std`, 0 for a constant column; under
    /// `RowsThenColumns` the row is first standardized by itself). A NaN input gives NaN output.
    pub fn standardize(&self, row: &[f64], out: &mut [f64]) -> Result<(), PcaError> {
        let p = self.dims as usize;
        check_len(row.len(), p, false)?;
        check_len(out.len(), p, true)?;
        self.standardize_unchecked(row, out);
        Ok(())
    }

    #[inline(always)]
    fn standardize_unchecked(&self, row: &[f64], out: &mut [f64]) {
        match self.normalize {
            Normalize::Columns => out.copy_from_slice(row),
            Normalize::RowsThenColumns => standardize_row(row, out),
        }
        for ((v, &m), &s) in out.iter_mut().zip(&self.mean).zip(&self.std) {
            *v = if s == 0.0 { 0.0 } else { (*v - m) / s };
        }
    }

    /// The scores `f_j = ω_j · x̂` (eq. 2) of one row on the `k` kept components.
    pub fn scores(&self, row: &[f64], out: &mut [f64]) -> Result<(), PcaError> {
        let p = self.dims as usize;
        check_len(row.len(), p, false)?;
        check_len(out.len(), self.kept(), true)?;
        let mut scratch = vec![0.0; p];
        let table = self.component_table();
        self.scores_unchecked(row, &mut scratch, &table, out);
        Ok(())
    }

    /// Components transposed, `p × k` row-major, for projecting with the `k` scores as lanes.
    fn component_table(&self) -> Vec<f64> {
        let k = self.kept();
        let p = self.dims as usize;
        let mut table = vec![0.0; p * k];
        for (j, w) in self.components.iter().enumerate() {
            for (i, &v) in w.iter().enumerate().take(p) {
                table[i * k + j] = v;
            }
        }
        table
    }

    /// Scores with each `f_j` summed over `i = 0..p` in order (the same for `scores` and `transform`).
    #[inline(always)]
    fn scores_unchecked(&self, row: &[f64], scratch: &mut [f64], table: &[f64], out: &mut [f64]) {
        self.standardize_unchecked(row, scratch);
        let k = out.len();
        out.fill(0.0);
        if k == 0 {
            return;
        }
        for (&x, w) in scratch.iter().zip(table.chunks_exact(k)) {
            for (f, &wv) in out.iter_mut().zip(w) {
                *f += x * wv;
            }
        }
    }

    /// Scores of every row of `data` (row-major, `dims` values each): `n × k` row-major.
    pub fn transform(&self, data: &[f64]) -> Result<Vec<f64>, PcaError> {
        let p = self.dims as usize;
        if data.len() % p != 0 {
            return Err(PcaError::RaggedData {
                len: data.len() as u64,
                dims: self.dims,
            });
        }
        if let Some(pos) = data.iter().position(|v| !v.is_finite()) {
            return Err(PcaError::NonFinite {
                row: (pos / p) as u64,
                column: u32_saturating(pos % p),
                value: data[pos],
            });
        }
        let k = self.kept();
        let n = data.len() / p;
        let mut out = vec![0.0; n * k];
        if k == 0 {
            return Ok(out);
        }
        let table = self.component_table();
        Arch::new().dispatch(ProjectOp {
            model: self,
            data,
            table: &table,
            out: &mut out,
        });
        Ok(out)
    }

    /// The standardized row rebuilt from its `k` scores, `x̂ ≈ Σ_j f_j ω_j` (for tests and
    /// figures; the row standardization of `RowsThenColumns` is not undone).
    pub fn reconstruct(&self, scores: &[f64], out: &mut [f64]) -> Result<(), PcaError> {
        check_len(scores.len(), self.kept(), false)?;
        check_len(out.len(), self.dims as usize, true)?;
        out.fill(0.0);
        for (&f, w) in scores.iter().zip(&self.components) {
            for (o, &wv) in out.iter_mut().zip(w) {
                *o += f * wv;
            }
        }
        Ok(())
    }
}

/// The projection loop of [`PcaModel::transform`], compiled with the widest vectors available
/// (see `kernels`; the result is the same bit for bit).
struct ProjectOp<'a> {
    model: &'a PcaModel,
    data: &'a [f64],
    table: &'a [f64],
    out: &'a mut [f64],
}

impl WithSimd for ProjectOp<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        let p = self.model.dims as usize;
        let k = self.model.kept();
        let mut scratch = vec![0.0; p];
        for (row, f) in self.data.chunks_exact(p).zip(self.out.chunks_exact_mut(k)) {
            self.model
                .scores_unchecked(row, &mut scratch, self.table, f);
        }
    }
}

/// Eigenvalues (descending, clamped at 0) and unit eigenvectors (sign-normalized) of the symmetric
/// `dims × dims` row-major matrix `r`.
fn symmetric_eigen(r: &[f64], dims: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), PcaError> {
    let m = Mat::<f64>::from_fn(dims, dims, |i, j| r[i * dims + j]);
    let evd = m
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| PcaError::EigenNoConvergence {
            dims: u32_saturating(dims),
        })?;
    let values: Vec<f64> = evd.S().column_vector().iter().copied().collect();
    let u = evd.U();
    let mut pairs: Vec<(f64, Vec<f64>)> = (0..dims)
        .rev()
        .map(|j| {
            let mut v: Vec<f64> = u.col(j).iter().copied().collect();
            fix_sign(&mut v);
            (values[j].max(0.0), v)
        })
        .collect();
    // faer returns ascending order; the reversal is already descending, the stable sort only
    // guards against a solver that does not sort.
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    Ok(pairs.into_iter().unzip())
}

/// Flips `v` so that its entry of largest magnitude (the first on ties) is positive.
fn fix_sign(v: &mut [f64]) {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if x.abs() > v[best].abs() {
            best = i;
        }
    }
    if v.get(best).is_some_and(|&x| x < 0.0) {
        for x in v.iter_mut() {
            *x = -*x;
        }
    }
}

/// Standardizes one row by its own mean and population standard deviation; a constant row (up to
/// rounding) becomes zeros.
#[inline(always)]
fn standardize_row(src: &[f64], dst: &mut [f64]) {
    let n = src.len() as f64;
    let mean = src.iter().sum::<f64>() / n;
    let var = src.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    let std = var.sqrt();
    if !(mean.is_finite() && std.is_finite()) {
        // Overflow: poison the row so the caller reports it.
        dst.fill(f64::NAN);
    } else if std > CONSTANT_REL_TOL * mean.abs() {
        for (d, &x) in dst.iter_mut().zip(src) {
            *d = (x - mean) / std;
        }
    } else {
        dst.fill(0.0);
    }
}

/// The first non-finite (or overflowing) value of a block that failed to ingest.
fn locate_bad_value(data: &[f64], dims: usize, first_row: u64, shift: &[f64]) -> PcaError {
    if let Some(pos) = data.iter().position(|v| !v.is_finite()) {
        return PcaError::NonFinite {
            row: first_row + (pos / dims) as u64,
            column: u32_saturating(pos % dims),
            value: data[pos],
        };
    }
    let overflow = data
        .iter()
        .enumerate()
        .position(|(i, v)| shift.get(i % dims).is_some_and(|s| !(v - s).is_finite()));
    let pos = overflow.unwrap_or(0);
    PcaError::ValueTooLarge {
        row: first_row + (pos / dims) as u64,
        column: u32_saturating(pos % dims),
        value: data.get(pos).copied().unwrap_or(f64::NAN),
    }
}

fn check_dims(dims: usize) -> Result<(), PcaError> {
    if dims == 0 || u32::try_from(dims).is_err() {
        Err(PcaError::BadDims { dims: dims as u64 })
    } else {
        Ok(())
    }
}

fn check_len(found: usize, expected: usize, output: bool) -> Result<(), PcaError> {
    if found == expected {
        Ok(())
    } else if output {
        Err(PcaError::OutputLength {
            expected: expected as u64,
            found: found as u64,
        })
    } else {
        Err(PcaError::RowLength {
            expected: expected as u64,
            found: found as u64,
        })
    }
}

fn u32_saturating(x: usize) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    //! Pins down: one pass equals two passes, the spectrum's invariants (orthonormal vectors,
    //! eigenvalues summing to the non-constant variables, `Rω = λω`), agreement with an independent
    //! Jacobi eigensolver, constant columns without NaN, row standardization, and the errors.
    use super::*;
    use crate::rng::SimRng;
    use proptest::prelude::*;

    /// `n × p` rows of correlated "sonar-like" data: a few latent factors, large means (cm ranges).
    fn sonar_like(n: usize, p: usize, seed: u64) -> Vec<f64> {
        let mut rng = SimRng::seed_from_u64(seed);
        let factors = 3;
        let loadings: Vec<f64> = (0..factors * p).map(|_| rng.normal() * 30.0).collect();
        let base: Vec<f64> = (0..p).map(|_| 60.0 + 150.0 * rng.uniform()).collect();
        let mut data = Vec::with_capacity(n * p);
        for _ in 0..n {
            let z: Vec<f64> = (0..factors).map(|_| rng.normal()).collect();
            for j in 0..p {
                let mut v = base[j] + 5.0 * rng.normal();
                for f in 0..factors {
                    v += z[f] * loadings[f * p + j];
                }
                data.push(v.clamp(0.0, 250.0));
            }
        }
        data
    }

    /// Means, population stds and the correlation matrix the textbook way (two passes).
    fn two_pass(data: &[f64], p: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = (data.len() / p) as f64;
        let mut mean = vec![0.0; p];
        for row in data.chunks_exact(p) {
            for j in 0..p {
                mean[j] += row[j];
            }
        }
        for m in &mut mean {
            *m /= n;
        }
        let mut cov = vec![0.0; p * p];
        for row in data.chunks_exact(p) {
            for i in 0..p {
                for j in 0..p {
                    cov[i * p + j] += (row[i] - mean[i]) * (row[j] - mean[j]);
                }
            }
        }
        for c in &mut cov {
            *c /= n;
        }
        let std: Vec<f64> = (0..p).map(|i| cov[i * p + i].sqrt()).collect();
        let mut r = vec![0.0; p * p];
        for i in 0..p {
            for j in 0..p {
                if std[i] > 0.0 && std[j] > 0.0 {
                    r[i * p + j] = cov[i * p + j] / (std[i] * std[j]);
                }
            }
        }
        (mean, std, r)
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    fn fit(data: &[f64], p: usize, selection: ComponentSelection) -> PcaModel {
        PcaModel::fit(data, p, Normalize::Columns, selection).expect("fit")
    }

    #[test]
    fn one_pass_equals_two_pass_for_large_means() {
        for &(n, p) in &[(5000, 48), (777, 13), (3, 5)] {
            let data = sonar_like(n, p, 11);
            let mut acc = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
            acc.push_rows(&data).expect("push");
            let (mean, std, r) = two_pass(&data, p);
            assert!(max_abs_diff(&acc.means(), &mean) < 1e-9, "means n={n}");
            assert!(max_abs_diff(&acc.stds(), &std) < 1e-9, "stds n={n}");
            assert!(max_abs_diff(&acc.correlation(), &r) < 1e-9, "R n={n}");
        }
    }

    #[test]
    fn push_one_by_one_equals_push_rows_bit_for_bit_and_merge_is_close() {
        let p = 12;
        let data = sonar_like(1000, p, 5);
        let mut block = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        block.push_rows(&data).expect("push");
        let mut single = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        for row in data.chunks_exact(p) {
            single.push(row).expect("push");
        }
        let mut pieces = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        pieces.push_rows(&data[..300 * p]).expect("push");
        pieces.push_rows(&data[300 * p..]).expect("push");
        assert_eq!(block.correlation(), single.correlation());
        assert_eq!(block.correlation(), pieces.correlation());
        assert_eq!(block.means(), single.means());

        let mut left = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        let mut right = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        left.push_rows(&data[..437 * p]).expect("push");
        right.push_rows(&data[437 * p..]).expect("push");
        left.merge(&right).expect("merge");
        assert_eq!(left.rows(), 1000);
        assert!(max_abs_diff(&left.means(), &block.means()) < 1e-10);
        assert!(max_abs_diff(&left.stds(), &block.stds()) < 1e-10);
        assert!(max_abs_diff(&left.correlation(), &block.correlation()) < 1e-12);
        let mut empty = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
        empty.merge(&block).expect("merge into empty");
        assert_eq!(empty.correlation(), block.correlation());
        let other = PcaAccumulator::new(p + 1, Normalize::Columns).expect("acc");
        assert!(matches!(
            left.merge(&other),
            Err(PcaError::MergeMismatch { .. })
        ));
    }

    #[test]
    fn spectrum_invariants_hold() {
        let p = 20;
        let data = sonar_like(2000, p, 3);
        let model = fit(&data, p, ComponentSelection::Fixed(p as u32));
        let acc = {
            let mut a = PcaAccumulator::new(p, Normalize::Columns).expect("acc");
            a.push_rows(&data).expect("push");
            a
        };
        let r = acc.correlation();
        let sum: f64 = model.eigenvalues.iter().sum();
        assert!((sum - p as f64).abs() < 1e-9, "trace {sum}");
        for w in model.eigenvalues.windows(2) {
            assert!(w[0] >= w[1]);
        }
        for (j, (wj, &lambda)) in model.components.iter().zip(&model.eigenvalues).enumerate() {
            for (i, wi) in model.components.iter().enumerate() {
                let dot: f64 = wi.iter().zip(wj).map(|(a, b)| a * b).sum();
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((dot - expected).abs() < 1e-12, "ω{i}·ω{j} = {dot}");
            }
            for row in 0..p {
                let rw: f64 = (0..p).map(|c| r[row * p + c] * wj[c]).sum();
                assert!(
                    (rw - lambda * wj[row]).abs() < 1e-9,
                    "Rω = λω, component {j}"
                );
            }
            // Sign convention: the largest-magnitude entry is positive.
            let big = wj
                .iter()
                .fold(0.0f64, |m, v| if v.abs() > m.abs() { *v } else { m });
            assert!(big > 0.0);
        }
        assert_eq!(*model.cumulative.last().expect("non-empty"), 1.0);
    }

    #[test]
    fn variance_selection_keeps_the_smallest_k_reaching_the_threshold() {
        let p = 24;
        let data = sonar_like(1500, p, 8);
        let model = fit(&data, p, ComponentSelection::Variance(0.8));
        let k = model.kept();
        assert!(model.cumulative[k - 1] >= 0.8);
        assert!(k == 1 || model.cumulative[k - 2] < 0.8);
        assert_eq!(model.cumulative_kept(), model.cumulative[k - 1]);
        let all = fit(&data, p, ComponentSelection::Variance(1.0));
        assert!(all.kept() <= p);
        assert_eq!(all.cumulative_kept(), 1.0);
    }

    #[test]
    fn training_scores_have_mean_zero_and_variance_lambda() {
        let p = 10;
        let data = sonar_like(3000, p, 21);
        let model = fit(&data, p, ComponentSelection::Fixed(4));
        let scores = model.transform(&data).expect("transform");
        let n = 3000.0;
        for j in 0..4 {
            let mean: f64 = scores.iter().skip(j).step_by(4).sum::<f64>() / n;
            let var: f64 = scores.iter().skip(j).step_by(4).map(|f| f * f).sum::<f64>() / n;
            assert!(mean.abs() < 1e-9, "mean {mean}");
            assert!((var - model.eigenvalues[j]).abs() < 1e-9, "var {var}");
        }
        // scores() of one row equals transform() bit for bit.
        let mut one = vec![0.0; 4];
        model.scores(&data[7 * p..8 * p], &mut one).expect("scores");
        assert_eq!(one, scores[7 * 4..8 * 4]);
    }

    #[test]
    fn reconstruction_error_falls_monotonically_with_k() {
        let p = 16;
        let data = sonar_like(800, p, 2);
        let mut previous = f64::INFINITY;
        let mut x_hat = vec![0.0; p];
        let mut rebuilt = vec![0.0; p];
        for k in 1..=p {
            let model = fit(&data, p, ComponentSelection::Fixed(k as u32));
            let scores = model.transform(&data).expect("transform");
            let mut err = 0.0;
            for (row, f) in data.chunks_exact(p).zip(scores.chunks_exact(k)) {
                model.standardize(row, &mut x_hat).expect("standardize");
                model.reconstruct(f, &mut rebuilt).expect("reconstruct");
                err += x_hat
                    .iter()
                    .zip(&rebuilt)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>();
            }
            // The residual is n times the discarded eigenvalues.
            let discarded: f64 = model.eigenvalues[k..].iter().sum();
            assert!((err / 800.0 - discarded).abs() < 1e-8, "k={k}");
            assert!(err <= previous + 1e-9, "k={k}: {err} > {previous}");
            previous = err;
        }
        assert!(previous < 1e-15 * 800.0 * p as f64 + 1e-12);
    }

    #[test]
    fn constant_columns_give_zero_eigenvalues_and_no_nan() {
        let p = 6;
        let mut data = sonar_like(500, p, 4);
        for row in data.chunks_exact_mut(p) {
            row[1] = 123.25;
            row[4] = 0.0;
        }
        let model = fit(&data, p, ComponentSelection::Fixed(p as u32));
        assert_eq!(model.std[1], 0.0);
        assert_eq!(model.std[4], 0.0);
        let sum: f64 = model.eigenvalues.iter().sum();
        assert!((sum - 4.0).abs() < 1e-9, "sum {sum}");
        assert!(model.eigenvalues[4].abs() < 1e-12 && model.eigenvalues[5].abs() < 1e-12);
        let scores = model.transform(&data).expect("transform");
        assert!(scores.iter().all(|v| v.is_finite()));
        assert!(model
            .components
            .iter()
            .flatten()
            .chain(&model.proportion)
            .chain(&model.cumulative)
            .all(|v| v.is_finite()));
        let mut x_hat = vec![1.0; p];
        model
            .standardize(&[9.0; 6], &mut x_hat)
            .expect("standardize");
        assert_eq!((x_hat[1], x_hat[4]), (0.0, 0.0));
        // All constant: nothing to analyse.
        let flat = vec![5.0; 40];
        assert_eq!(
            PcaModel::fit(&flat, 4, Normalize::Columns, ComponentSelection::default()),
            Err(PcaError::NoVariance { rows: 10, dims: 4 })
        );
    }

    #[test]
    fn rows_then_columns_ignores_row_offset_and_scale() {
        let p = 8;
        let data = sonar_like(600, p, 9);
        let mut rng = SimRng::seed_from_u64(1);
        let mut scaled = data.clone();
        for row in scaled.chunks_exact_mut(p) {
            let (a, b) = (0.5 + 2.0 * rng.uniform(), 100.0 * rng.uniform());
            for v in row {
                *v = a * *v + b;
            }
        }
        let sel = ComponentSelection::Fixed(3);
        let m1 = PcaModel::fit(&data, p, Normalize::RowsThenColumns, sel).expect("fit");
        let m2 = PcaModel::fit(&scaled, p, Normalize::RowsThenColumns, sel).expect("fit");
        assert!(max_abs_diff(&m1.eigenvalues, &m2.eigenvalues) < 1e-9);
        let s1 = m1.transform(&data).expect("t");
        let s2 = m2.transform(&scaled).expect("t");
        assert!(max_abs_diff(&s1, &s2) < 1e-8);
        // Row-standardized data: each row has mean 0, so the column means sum to 0.
        assert!(m1.mean.iter().sum::<f64>().abs() < 1e-9);
        // A constant row becomes zeros, not NaN.
        let mut with_flat = data.clone();
        with_flat[..p].fill(42.0);
        let m3 = PcaModel::fit(&with_flat, p, Normalize::RowsThenColumns, sel).expect("fit");
        let mut out = vec![0.0; p];
        m3.standardize(&[42.0; 8], &mut out).expect("standardize");
        assert!(out.iter().all(|v| v.is_finite()));
        // Columns mode is not invariant (sanity check that the test can fail).
        let c1 = fit(&data, p, sel);
        let c2 = fit(&scaled, p, sel);
        assert!(max_abs_diff(&c1.eigenvalues, &c2.eigenvalues) > 1e-3);
    }

    #[test]
    fn normalize_names_round_trip() {
        for mode in Normalize::ALL {
            assert_eq!(mode.to_string().parse::<Normalize>(), Ok(mode));
            let json = serde_json::to_string(&mode).expect("serialize");
            assert_eq!(json, format!("\"{mode}\""));
            assert_eq!(
                serde_json::from_str::<Normalize>(&json).expect("parse"),
                mode
            );
        }
        assert_eq!(Normalize::default(), Normalize::Columns);
        assert!(matches!(
            "rows".parse::<Normalize>(),
            Err(PcaError::UnknownNormalize { .. })
        ));
        let json = serde_json::to_string(&ComponentSelection::default()).expect("serialize");
        assert_eq!(json, r#"{"variance":0.8}"#);
    }

    #[test]
    fn bad_input_is_rejected_with_its_position_and_nothing_is_recorded() {
        let sel = ComponentSelection::default();
        assert_eq!(
            PcaModel::fit(&[], 3, Normalize::Columns, sel),
            Err(PcaError::NoRows)
        );
        assert_eq!(
            PcaModel::fit(&[1.0; 7], 3, Normalize::Columns, sel),
            Err(PcaError::RaggedData { len: 7, dims: 3 })
        );
        assert_eq!(
            PcaModel::fit(&[1.0; 6], 0, Normalize::Columns, sel),
            Err(PcaError::BadDims { dims: 0 })
        );
        let mut data = sonar_like(200, 4, 1);
        data[4 * 150 + 2] = f64::NAN;
        for normalize in Normalize::ALL {
            let err = PcaModel::fit(&data, 4, normalize, sel).expect_err("NaN");
            assert!(
                matches!(
                    err,
                    PcaError::NonFinite {
                        row: 150,
                        column: 2,
                        ..
                    }
                ),
                "{err:?}"
            );
        }
        let good = sonar_like(10, 4, 2);
        let mut acc = PcaAccumulator::new(4, Normalize::Columns).expect("acc");
        acc.push_rows(&good).expect("push");
        let before = acc.correlation();
        let err = acc.push_rows(&data).expect_err("NaN");
        assert!(
            matches!(
                err,
                PcaError::NonFinite {
                    row: 160,
                    column: 2,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(acc.rows(), 10);
        assert_eq!(acc.correlation(), before);
        assert!(matches!(
            acc.push(&[1.0, 2.0]),
            Err(PcaError::RowLength { .. })
        ));
        assert!(matches!(
            acc.push(&[1.0, f64::INFINITY, 2.0, 3.0]),
            Err(PcaError::NonFinite {
                row: 10,
                column: 1,
                ..
            })
        ));
        assert_eq!(acc.rows(), 10);
        let mut far = PcaAccumulator::new(2, Normalize::Columns).expect("acc");
        far.push(&[0.0, -1.0e308]).expect("first row");
        let err = far.push(&[1.0, 1.0e308]).expect_err("overflow");
        assert!(
            matches!(
                err,
                PcaError::ValueTooLarge {
                    row: 1,
                    column: 1,
                    ..
                }
            ),
            "{err:?}"
        );
        let err = far
            .push_rows(&[1.0, 2.0, 1.0, 1.0e308])
            .expect_err("overflow");
        assert!(
            matches!(
                err,
                PcaError::ValueTooLarge {
                    row: 2,
                    column: 1,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(far.rows(), 1);
        let data = sonar_like(50, 4, 3);
        for bad in [0.0, -0.1, 1.5, f64::NAN] {
            assert!(matches!(
                PcaModel::fit(
                    &data,
                    4,
                    Normalize::Columns,
                    ComponentSelection::Variance(bad)
                ),
                Err(PcaError::ThresholdOutOfRange { .. })
            ));
        }
        for bad in [0, 5] {
            assert_eq!(
                PcaModel::fit(&data, 4, Normalize::Columns, ComponentSelection::Fixed(bad)),
                Err(PcaError::ComponentsOutOfRange {
                    requested: bad,
                    dims: 4
                })
            );
        }
        let model = fit(&data, 4, ComponentSelection::Fixed(2));
        let mut out = vec![0.0; 3];
        assert!(matches!(
            model.scores(&[0.0; 4], &mut out),
            Err(PcaError::OutputLength { .. })
        ));
        assert!(matches!(
            model.transform(&[0.0; 5]),
            Err(PcaError::RaggedData { .. })
        ));
    }

    #[test]
    fn fits_are_reproducible_and_serialize() {
        let data = sonar_like(400, 12, 6);
        let a = fit(&data, 12, ComponentSelection::default());
        let b = fit(&data, 12, ComponentSelection::default());
        assert_eq!(a, b);
        // serde_json without its `float_roundtrip` feature may parse the last bit differently.
        let json = serde_json::to_string(&a).expect("serialize");
        let back: PcaModel = serde_json::from_str(&json).expect("parse");
        assert_eq!(
            (back.normalize, back.dims, back.rows),
            (a.normalize, a.dims, a.rows)
        );
        assert!(max_abs_diff(&back.mean, &a.mean) < 1e-12);
        assert!(max_abs_diff(&back.eigenvalues, &a.eigenvalues) < 1e-12);
        assert!(max_abs_diff(&back.components[0], &a.components[0]) < 1e-12);
    }

    /// Cyclic Jacobi rotations: an eigensolver independent of faer, for small matrices.
    fn jacobi_eigen(a: &[f64], n: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut m = a.to_vec();
        let mut v = vec![0.0; n * n];
        for i in 0..n {
            v[i * n + i] = 1.0;
        }
        for _sweep in 0..100 {
            let off: f64 = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| m[i * n + j] * m[i * n + j])
                .sum();
            if off < 1e-30 {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    let apq = m[p * n + q];
                    if apq.abs() < 1e-300 {
                        continue;
                    }
                    let theta = (m[q * n + q] - m[p * n + p]) / (2.0 * apq);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for k in 0..n {
                        let mkp = m[k * n + p];
                        let mkq = m[k * n + q];
                        m[k * n + p] = c * mkp - s * mkq;
                        m[k * n + q] = s * mkp + c * mkq;
                    }
                    for k in 0..n {
                        let mpk = m[p * n + k];
                        let mqk = m[q * n + k];
                        m[p * n + k] = c * mpk - s * mqk;
                        m[q * n + k] = s * mpk + c * mqk;
                    }
                    for k in 0..n {
                        let vkp = v[k * n + p];
                        let vkq = v[k * n + q];
                        v[k * n + p] = c * vkp - s * vkq;
                        v[k * n + q] = s * vkp + c * vkq;
                    }
                }
            }
        }
        let mut pairs: Vec<(f64, Vec<f64>)> = (0..n)
            .map(|j| {
                let mut col: Vec<f64> = (0..n).map(|i| v[i * n + j]).collect();
                fix_sign(&mut col);
                (m[j * n + j], col)
            })
            .collect();
        pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
        pairs.into_iter().unzip()
    }

    #[test]
    fn faer_agrees_with_jacobi_on_small_matrices() {
        let mut rng = SimRng::seed_from_u64(77);
        for n in [1, 2, 3, 5, 8] {
            for _ in 0..5 {
                let b: Vec<f64> = (0..n * n).map(|_| rng.normal()).collect();
                // A symmetric matrix with distinct eigenvalues (almost surely).
                let mut a = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        a[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>();
                    }
                }
                let (lf, vf) = symmetric_eigen(&a, n).expect("faer");
                let (lj, vj) = jacobi_eigen(&a, n);
                let scale = lj[0].abs().max(1.0);
                for (x, y) in lf.iter().zip(&lj) {
                    assert!(
                        (x - y.max(0.0)).abs() < 1e-10 * scale,
                        "n={n}: {lf:?} vs {lj:?}"
                    );
                }
                for (x, y) in vf.iter().zip(&vj) {
                    assert!(max_abs_diff(x, y) < 1e-7, "n={n}: {x:?} vs {y:?}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn prop_orthonormal_and_trace(
            seed in 0u64..1000,
            n in 2usize..60,
            p in 1usize..10,
            offset in -500.0f64..500.0,
        ) {
            let mut rng = SimRng::seed_from_u64(seed);
            let data: Vec<f64> = (0..n * p).map(|_| offset + 20.0 * rng.normal()).collect();
            let model = PcaModel::fit(&data, p, Normalize::Columns, ComponentSelection::Fixed(p as u32));
            let model = match model {
                Ok(m) => m,
                Err(PcaError::NoVariance { .. }) => return Ok(()),
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let nonconstant = model.std.iter().filter(|&&s| s > 0.0).count() as f64;
            let sum: f64 = model.eigenvalues.iter().sum();
            prop_assert!((sum - nonconstant).abs() < 1e-9);
            for (i, a) in model.components.iter().enumerate() {
                for (j, b) in model.components.iter().enumerate() {
                    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
                    let expected = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((dot - expected).abs() < 1e-9);
                }
            }
            let (mean, std, _) = two_pass(&data, p);
            let tol = 1e-9 * (1.0 + offset.abs());
            prop_assert!(max_abs_diff(&model.mean, &mean) < tol);
            for (a, b) in model.std.iter().zip(&std) {
                prop_assert!(*a == 0.0 || (a - b).abs() < 1e-9);
            }
        }
    }
}
