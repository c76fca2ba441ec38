//! Per-state Gaussian observation likelihoods of a sequence's scores ([`ObservationModel`]). See
//! the [module docs](super) for the formulas.

use super::ModelError;
use crate::learn::Map;

/// Default floor of a state's `σ`, as a fraction of the median `σ` over the states.
pub const DEFAULT_SIGMA_FLOOR: f64 = 0.5;

/// Isotropic Gaussian likelihoods of a sequence's scores, one per state.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationModel {
    k: usize,
    /// `N × k`, row-major.
    centres: Vec<f64>,
    sigma: Vec<f64>,
}

impl ObservationModel {
    /// From a map's states: `σ_s = max(spread_s / √k, floor · median_s(spread_s / √k))`.
    pub fn from_map(map: &Map, sigma_floor: f64) -> Result<ObservationModel, ModelError> {
        let k = map.pca.kept();
        let centres: Vec<f64> = map
            .states
            .iter()
            .flat_map(|s| s.centre.iter().copied())
            .collect();
        let spreads: Vec<f64> = map.states.iter().map(|s| s.spread).collect();
        Self::new(k, centres, &spreads, sigma_floor)
    }

    /// From explicit centres (`N × k`) and spreads (RMS distance to the centre, one per state).
    pub fn new(
        k: usize,
        centres: Vec<f64>,
        spreads: &[f64],
        sigma_floor: f64,
    ) -> Result<ObservationModel, ModelError> {
        super::check_range("sigma_floor", sigma_floor, 0.0, 1.0, "a number in [0, 1]")?;
        if k == 0 || spreads.is_empty() || centres.len() != k * spreads.len() {
            return Err(ModelError::LengthMismatch {
                what: "state centres",
                expected: (k * spreads.len()) as u64,
                found: centres.len() as u64,
            });
        }
        if centres.iter().chain(spreads).any(|v| !v.is_finite()) {
            return Err(ModelError::Invalid {
                field: "state centres and spreads",
                expected: "finite numbers",
                found: "a NaN or infinity".into(),
            });
        }
        let root_k = (k as f64).sqrt();
        let raw: Vec<f64> = spreads.iter().map(|s| s.max(0.0) / root_k).collect();
        let mut sorted = raw.clone();
        crate::order::sort_by(&mut sorted, f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        // Never zero: a state of identical members would give an infinite density.
        let floor = (sigma_floor * median).max(1e-6);
        let sigma = raw.iter().map(|s| s.max(floor)).collect();
        Ok(ObservationModel { k, centres, sigma })
    }

    pub fn n_states(&self) -> usize {
        self.sigma.len()
    }

    /// Score dimensions `k`.
    pub fn dims(&self) -> usize {
        self.k
    }

    /// `σ` per state.
    pub fn sigma(&self) -> &[f64] {
        &self.sigma
    }

    /// `ln N(x; c_s, σ_s² I)` for every state, into `out` (`N` values). `x` has `k` values.
    pub fn log_likelihoods_into(&self, x: &[f64], out: &mut [f64]) {
        let half_k_ln_2pi = 0.5 * self.k as f64 * libm::log(2.0 * std::f64::consts::PI);
        for ((o, c), &sigma) in out
            .iter_mut()
            .zip(self.centres.chunks(self.k))
            .zip(&self.sigma)
        {
            let d2: f64 = c.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            *o = -0.5 * d2 / (sigma * sigma) - self.k as f64 * libm::log(sigma) - half_k_ln_2pi;
        }
    }

    /// `ln N(x; c_s, σ_s² I)` for every state.
    pub fn log_likelihoods(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_states()];
        self.log_likelihoods_into(x, &mut out);
        out
    }

    /// The state with the nearest centre (plain Euclidean distance, as the map's `classify`;
    /// lowest id on ties).
    pub fn nearest(&self, x: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, c) in self.centres.chunks(self.k).enumerate() {
            let d2: f64 = c.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            if d2 < best.0 {
                best = (d2, i);
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_log_likelihood_by_hand() {
        // k = 2; state 0 at (0, 0) with spread √2 (σ = 1); state 1 at (3, 4), spread 2√2 (σ = 2).
        let obs = ObservationModel::new(
            2,
            vec![0.0, 0.0, 3.0, 4.0],
            &[2f64.sqrt(), 2.0 * 2f64.sqrt()],
            0.0,
        )
        .expect("model");
        let ll = obs.log_likelihoods(&[0.0, 0.0]);
        let c = (2.0 * std::f64::consts::PI).ln();
        assert!((ll[0] - (-c)).abs() < 1e-12);
        assert!((ll[1] - (-25.0 / 8.0 - 2.0 * 2f64.ln() - c)).abs() < 1e-12);
        assert_eq!(obs.nearest(&[2.0, 3.0]), 1);
        // The floor lifts a tiny spread to half the median σ.
        let floored =
            ObservationModel::new(1, vec![0.0, 1.0, 2.0], &[0.01, 1.0, 2.0], 0.5).expect("model");
        assert_eq!(floored.sigma(), &[0.5, 1.0, 2.0]);
    }
}
