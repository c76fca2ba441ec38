//! Learning a behaviour-based map from sonar sequences: PCA, ISODATA clustering and the
//! action-conditioned transition graph (paper sections 3-5).
//!
//! Every stage takes plain data (row-major `&[f64]` with a row length, `&[u32]` labels). The
//! module builds on the [`Dataset`](crate::dataset::Dataset) (what [`learn`] and the map file
//! read) and the crate's [`SimRng`](crate::rng::SimRng) (the seeded ISODATA draws), and on nothing
//! above them: choosing ISODATA's parameters automatically, which needs the probabilistic model, is
//! `evaluate::auto`.
//!
//! ```text
//! sequences (n × p) ─ pca::PcaModel::fit ─> model ─ transform ─> scores (n × k)
//!   ─ (optional scale_scores, the `--whiten` option) ─ isodata::fit ─> Clustering (states)
//!   ─ graph::TransitionGraph::from_sequences(states, actions, episodes) ─> graph
//! ```
//!
//! ## Determinism
//! Sums over data run in a fixed order written out in the code (explicit lanes combined in a
//! fixed order), and Rust never fuses a multiply and an add nor reassociates floating-point
//! operations, so the N × p cross-product pass, the ISODATA assignment passes and the transition
//! counts are bit-identical natively and in wasm32. The hot loops are compiled a second time with
//! AVX2 enabled and picked at run time (through the `pulp` crate that faer re-exports); that changes
//! the speed, never the result. Only the small p × p symmetric eigendecomposition goes to faer, whose
//! own kernels may use fused multiply-adds natively: eigenvectors can differ between targets in the
//! last bits (about 1e-16 relative).

pub mod graph;
pub mod isodata;
mod kernels;
pub mod map;
pub mod pca;

pub use graph::{
    GraphError, LogLikelihood, RowStats, TransitionCount, TransitionCounts, TransitionGraph,
};
pub use isodata::{
    assign_and_update, CheckedIsodataParams, Clustering, IsodataError, IsodataParams,
    IterationRecord, PassStats,
};
pub use map::{
    learn, learn_with_progress, sequence_scores, LearnSettings, LearnStage, Learned, Map, MapError,
    MapLayout, MapSummary, State,
};
pub use pca::{ComponentSelection, Normalize, PcaAccumulator, PcaError, PcaModel};

/// Divides every score by the square root of its component's eigenvalue (the `--whiten` option),
/// so each kept component has unit variance over the training data.
///
/// `scores` is row-major with `k` values per row (as returned by [`PcaModel::transform`]);
/// `eigenvalues[j]` belongs to column `j` (pass [`PcaModel::eigenvalues`]; extra values are
/// ignored). A column whose eigenvalue is missing, zero, negative or not finite is left unscaled,
/// so no NaN or infinity is ever produced. A trailing partial row is scaled like a full one; `k == 0`
/// does nothing.
pub fn scale_scores(scores: &mut [f64], k: usize, eigenvalues: &[f64]) {
    if k == 0 {
        return;
    }
    let divisors: Vec<f64> = (0..k)
        .map(|j| match eigenvalues.get(j) {
            Some(&lambda) if lambda.is_finite() && lambda > 0.0 => lambda.sqrt(),
            _ => 1.0,
        })
        .collect();
    for row in scores.chunks_mut(k) {
        for (value, divisor) in row.iter_mut().zip(&divisors) {
            *value /= *divisor;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_scores_divides_by_root_eigenvalue_and_skips_zero() {
        let mut scores = vec![2.0, 3.0, 5.0, -4.0, 6.0, 7.0];
        scale_scores(&mut scores, 3, &[4.0, 9.0, 0.0, 100.0]);
        assert_eq!(scores, vec![1.0, 1.0, 5.0, -2.0, 2.0, 7.0]);
        let mut untouched = vec![1.0, 2.0];
        scale_scores(&mut untouched, 0, &[4.0]);
        scale_scores(&mut untouched, 2, &[]);
        assert_eq!(untouched, vec![1.0, 2.0]);
    }
}
