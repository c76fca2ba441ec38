//! The probabilistic model of a learned map, which choosing ISODATA's parameters
//! (`evaluate::auto`) and navigating (`nav`) both stand on:
//!
//! - [`transition`]: transition counts `n(s, a, s')` over the map's states ([`TransitionModel`]),
//!   from the learned graph or from the requested turns of the training data, and the smoothed
//!   predictive rows `(n(s, a, s') + α π(s')) / (n(s, a) + α)`;
//! - [`observation`]: per-state isotropic Gaussians over the sequences' PCA scores
//!   ([`ObservationModel`], `σ_s = spread_s / √k`, floored at a fraction of the median);
//! - [`filter`]: the settings of the Bayes filter over states ([`BeliefParams`]);
//! - [`hmm`]: the map read as a hidden Markov model: the episodes of a dataset in score space,
//!   held-out densities and Baum-Welch refinement of the transitions.
//!
//! This layer imports only from below it (the dataset and the learned map); the formulas and how
//! navigation uses them are in the `nav` module docs.

pub mod filter;
pub mod hmm;
pub mod observation;
pub mod transition;

pub use filter::BeliefParams;
pub use hmm::{
    baum_welch, episodes_of, episodes_scored_by, forward_log_likelihood, marginal_log_density,
    one_step_log_density, BaumWelchReport, Episode, LogScore,
};
pub use observation::{ObservationModel, DEFAULT_SIGMA_FLOOR};
pub use transition::TransitionModel;

pub(crate) use transition::normalized_or_uniform;

use crate::learn::MapError;
use thiserror::Error;

/// Errors of building and evaluating the model (navigation's errors of the same names have the
/// same messages; these convert into them).
#[derive(Debug, Error)]
pub enum ModelError {
    /// A state id outside the model.
    #[error("state {state} is not in the map ({n_states} states)")]
    StateOutOfRange { state: u32, n_states: u32 },
    /// An action id outside the map's action table.
    #[error("action {action} is not in the map's action table ({n_actions} actions)")]
    ActionOutOfRange { action: u32, n_actions: u32 },
    /// Inputs of different lengths.
    #[error("{what}: {found} values for {expected} sequences")]
    LengthMismatch {
        what: &'static str,
        expected: u64,
        found: u64,
    },
    /// A parameter outside its range.
    #[error("{field}: expected {expected}, found {found}")]
    Invalid {
        field: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error(transparent)]
    Map(#[from] MapError),
}

/// Checks that `value` is finite and within `[lo, hi]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ModelError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ModelError::Invalid {
            field,
            expected,
            found: value.to_string(),
        })
    }
}

/// Checks that every state id is below `n_states` and every action id (of `actions`, then of
/// `requests`) below `n_actions`: the first one out of range is the error.
pub(crate) fn check_ids(
    states: &[u32],
    n_states: usize,
    actions: &[u32],
    requests: &[u32],
    n_actions: usize,
) -> Result<(), ModelError> {
    if let Some(&s) = states.iter().find(|&&s| s as usize >= n_states) {
        return Err(ModelError::StateOutOfRange {
            state: s,
            n_states: n_states as u32,
        });
    }
    check_actions(actions.iter().chain(requests), n_actions)
}

/// Checks that every action id is below `n_actions`: the first one out of range is the error.
pub(crate) fn check_actions<'a>(
    actions: impl IntoIterator<Item = &'a u32>,
    n_actions: usize,
) -> Result<(), ModelError> {
    match actions.into_iter().find(|&&a| a as usize >= n_actions) {
        Some(&a) => Err(ModelError::ActionOutOfRange {
            action: a,
            n_actions: n_actions as u32,
        }),
        None => Ok(()),
    }
}

/// `ln Σ exp(v)`, stable; `-inf` for an empty slice or all `-inf`.
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + libm::log(v.iter().map(|x| libm::exp(x - m)).sum::<f64>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_out_of_range_are_named() {
        assert!(check_ids(&[0, 2], 3, &[1], &[0, 6], 7).is_ok());
        assert!(matches!(
            check_ids(&[0, 3, 4], 3, &[1], &[0], 7),
            Err(ModelError::StateOutOfRange {
                state: 3,
                n_states: 3
            })
        ));
        // Executed actions first, then the requests.
        assert!(matches!(
            check_ids(&[0], 3, &[1, 2], &[0, 7], 7),
            Err(ModelError::ActionOutOfRange {
                action: 7,
                n_actions: 7
            })
        ));
    }

    #[test]
    fn log_sum_exp_is_stable() {
        assert!((log_sum_exp(&[1000.0, 1000.0]) - (1000.0 + 2f64.ln())).abs() < 1e-9);
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
    }
}
