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

use faer::{Mat, Side};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::kernels::CrossSums;
use crate::dataset::MAX_DIMS;

pub use model::PcaModel;

/// Relative tolerance under which a column (or a row) counts as constant: `std <= 1e-12·|mean|`.
const CONSTANT_REL_TOL: f64 = 1e-12;

/// Errors of the PCA stage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PcaError {
    /// There are no rows to analyse.
    #[error("no rows to analyse")]
    NoRows,
    /// The row length is zero or more than [`MAX_DIMS`] (which keeps the `p × p` matrices small).
    #[error("row length {dims} is outside 1..={max} (values per sequence)")]
    BadDims { dims: u64, max: u32 },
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
    crate::order::sort_by(&mut pairs, |a, b| b.0.total_cmp(&a.0));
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
    if dims == 0 || dims > MAX_DIMS {
        Err(PcaError::BadDims {
            dims: dims as u64,
            max: MAX_DIMS as u32,
        })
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

mod model;
#[cfg(test)]
mod tests;
