//! The fitted PCA model: fitting from the accumulated statistics, standardizing and projecting.

use faer::traits::pulp::{Arch, Simd, WithSimd};
use serde::{Deserialize, Serialize};

use super::{
    check_dims, check_len, standardize_row, symmetric_eigen, u32_saturating, ComponentSelection,
    Normalize, PcaAccumulator, PcaError,
};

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
