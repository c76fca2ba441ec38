//! The settings of the Bayes filter over a map's states: the smoothing and mixing of the
//! predictive rows and the tempering of the observations. The HMM densities ([`super::hmm`]) and
//! the navigation belief share them.

use super::ModelError;

/// Filter settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefParams {
    /// `α`: pseudo-counts of the state frequencies added to every predictive row. Default 1.
    pub transition_pseudocount: f64,
    /// After each prediction, mix this much of the state frequencies in (a floor against a belief
    /// that has ruled out the true state). Default 0.01.
    pub mix: f64,
    /// Observation log-likelihoods are divided by this (> 1 flattens them: successive
    /// sequences are not independent given the state). Default 1.
    pub temperature: f64,
    /// Floor of each state's `σ`, as a fraction of the median `σ`. Default 0.5.
    pub sigma_floor: f64,
    /// Whether collision avoidance overriding (or not) a requested turn is evidence about the
    /// state: `P(overridden | s, a) = 1 − c(s, a)` (needs the request model, see
    /// [`TransitionModel::from_requests`](super::TransitionModel::from_requests)). Default true.
    pub avoidance_evidence: bool,
}

impl Default for BeliefParams {
    fn default() -> Self {
        Self {
            transition_pseudocount: 1.0,
            mix: 0.01,
            temperature: 1.0,
            sigma_floor: super::DEFAULT_SIGMA_FLOOR,
            avoidance_evidence: true,
        }
    }
}

impl BeliefParams {
    /// Checks every field.
    pub fn check(&self) -> Result<(), ModelError> {
        super::check_range(
            "transition_pseudocount",
            self.transition_pseudocount,
            0.0,
            f64::MAX,
            "a finite number >= 0",
        )?;
        super::check_range("mix", self.mix, 0.0, 1.0, "a number in [0, 1]")?;
        super::check_range(
            "temperature",
            self.temperature,
            1e-6,
            f64::MAX,
            "a finite number > 0",
        )?;
        super::check_range(
            "sigma_floor",
            self.sigma_floor,
            0.0,
            1.0,
            "a number in [0, 1]",
        )
    }
}
