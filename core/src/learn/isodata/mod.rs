//! ISODATA clustering of principal-component scores into states (paper section 4).
//!
//! Ball & Hall's ISODATA in Tou & Gonzalez's formulation: k-means assignment and update, with
//! clusters that are too small discarded, clusters that are too wide split and centres that are
//! too close lumped, under the parameters of [`IsodataParams`]. Distances are Euclidean, as in the
//! paper (the caller decides whether scores are whitened first, see
//! [`scale_scores`](crate::learn::scale_scores)).
//!
//! ```
//! use sonarmap_core::learn::isodata::{self, IsodataParams};
//! let points = [0.0, 0.0, 0.1, 0.0, 5.0, 5.0, 5.1, 5.0];
//! let params = IsodataParams::new().min_members(1).desired_clusters(2).check().unwrap();
//! let clustering = isodata::fit(&points, 2, &params).unwrap();
//! assert_eq!(clustering.centres.len(), 2);
//! assert_eq!(clustering.classify(&[4.9, 5.2]), clustering.assignments[2]);
//! ```

mod algorithm;
mod params;

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use algorithm::{assign_and_update, fit, fit_with_progress, PassStats};
pub use params::{defaults, CheckedIsodataParams, IsodataParams};

use super::kernels::squared_distance;

/// Errors of the clustering stage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IsodataError {
    /// A parameter outside its range.
    #[error("ISODATA parameter `{name}` is {value}; expected {expected}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// There are no points to cluster.
    #[error("no points to cluster")]
    NoPoints,
    /// The point length is zero or does not fit in 32 bits.
    #[error("point length {dims} is outside 1..=4294967295")]
    BadDims { dims: u64 },
    /// The data is not a whole number of points.
    #[error("data has {len} values, which is not a whole number of points of {dims}")]
    RaggedData { len: u64, dims: u32 },
    /// A coordinate is NaN or infinite.
    #[error("point {point}, dimension {dim}: {value} is not a finite number")]
    NonFinite { point: u64, dim: u32, value: f64 },
    /// The centres are not a whole, non-empty number of points.
    #[error("centres have {len} values; expected a non-zero multiple of {dims}")]
    BadCentres { len: u64, dims: u32 },
    /// A centre coordinate is NaN or infinite.
    #[error("centre {centre}, dimension {dim}: {value} is not a finite number")]
    NonFiniteCentre { centre: u64, dim: u32, value: f64 },
    /// An output buffer of the wrong length.
    #[error("`{name}` has {found} slots, expected {expected}")]
    OutputLength {
        name: &'static str,
        expected: u64,
        found: u64,
    },
    /// A point to classify of the wrong length.
    #[error("point has {found} values, expected {expected}")]
    PointLength { expected: u32, found: u64 },
}

/// What one ISODATA iteration did (the run's history, for reports and figures).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// 1-based. Iterations past `max_iterations` are the final k-means passes that settle the
    /// assignment (no splits or lumps there).
    pub iteration: u32,
    /// Clusters at the end of the iteration.
    pub clusters: u32,
    /// Clusters split in this iteration.
    pub splits: u32,
    /// Pairs lumped in this iteration.
    pub merges: u32,
    /// Clusters discarded for having fewer than `min_members` members.
    pub discarded: u32,
    /// Sum over points of the squared distance to the nearest centre at this iteration's
    /// assignment step.
    pub sse: f64,
}

/// The result of ISODATA: the states.
///
/// Cluster ids run `0..n` with the largest cluster first (ties: the cluster holding the earlier
/// point first), so equal partitions give equal labels. Every point is assigned, no cluster is
/// empty, and `classify` of a training point returns its assignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Values per point.
    pub dims: u32,
    /// Cluster centres, each of length `dims`.
    pub centres: Vec<Vec<f64>>,
    /// The cluster of each point, in input order.
    pub assignments: Vec<u32>,
    /// Members per cluster.
    pub sizes: Vec<u32>,
    /// Per-cluster RMS distance of the members to the centre.
    pub spread: Vec<f64>,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
}

impl Clustering {
    /// Number of clusters.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// `true` when there are no clusters (never for a result of [`fit`]).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The nearest centre to `x` (lowest id on ties), with the same arithmetic as the assignment
    /// pass. `x` should have `dims` values; extra values are ignored and missing ones contribute
    /// nothing (use [`try_classify`](Self::try_classify) to have the length checked). Returns 0
    /// when there are no clusters.
    pub fn classify(&self, x: &[f64]) -> u32 {
        let mut best = 0u32;
        let mut best_sq = f64::INFINITY;
        for (c, centre) in self.centres.iter().enumerate() {
            let d = squared_distance(x, centre);
            if d < best_sq {
                best_sq = d;
                best = u32::try_from(c).unwrap_or(u32::MAX);
            }
        }
        best
    }

    /// [`classify`](Self::classify) with the length of `x` checked.
    pub fn try_classify(&self, x: &[f64]) -> Result<u32, IsodataError> {
        if x.len() != self.dims as usize {
            return Err(IsodataError::PointLength {
                expected: self.dims,
                found: x.len() as u64,
            });
        }
        Ok(self.classify(x))
    }

    /// Within-cluster sum of squares, `Σ_j sizes_j · spread_j²`.
    pub fn sse(&self) -> f64 {
        self.sizes
            .iter()
            .zip(&self.spread)
            .map(|(&n, &s)| f64::from(n) * s * s)
            .sum()
    }
}
