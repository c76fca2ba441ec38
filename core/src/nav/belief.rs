//! Localisation: a belief over the map's states, predicted through the learned transitions after
//! each executed action and corrected with the observation likelihood of each new sequence
//! (a discrete Bayes filter, i.e. the forward pass of the map read as an HMM).

use crate::model::{log_sum_exp, normalized_or_uniform, BeliefParams, TransitionModel};

/// A probability distribution over states.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    p: Vec<f64>,
}

impl Belief {
    /// The given distribution, normalised (uniform if it sums to 0 or is not finite).
    pub fn new(p: &[f64]) -> Belief {
        Belief {
            p: normalized_or_uniform(p),
        }
    }

    /// The uniform belief over `n` states.
    pub fn uniform(n: usize) -> Belief {
        Belief {
            p: vec![1.0 / n.max(1) as f64; n],
        }
    }

    pub fn probabilities(&self) -> &[f64] {
        &self.p
    }

    /// The most probable state (lowest id on ties).
    pub fn most_likely(&self) -> u32 {
        let mut best = 0;
        for (i, &x) in self.p.iter().enumerate() {
            if x > self.p[best] {
                best = i;
            }
        }
        best as u32
    }

    /// Entropy in bits.
    pub fn entropy_bits(&self) -> f64 {
        -self
            .p
            .iter()
            .filter(|x| **x > 0.0)
            .map(|x| x * libm::log2(*x))
            .sum::<f64>()
    }

    /// Prediction after executing `action`:
    /// `b'(s') = (1 − mix) Σ_s b(s) P_α(s' | s, a) + mix · π(s')`.
    pub fn predict(&mut self, model: &TransitionModel, action: u32, params: &BeliefParams) {
        let n = model.n_states();
        let mut out = vec![0.0; n];
        let mut row = vec![0.0; n];
        for (s, &b) in self.p.iter().enumerate() {
            if b <= 0.0 {
                continue;
            }
            model.predictive_row_into(s, action as usize, params.transition_pseudocount, &mut row);
            for (o, r) in out.iter_mut().zip(&row) {
                *o += b * r;
            }
        }
        let mix = params.mix;
        for (o, pi) in out.iter_mut().zip(model.prior()) {
            *o = (1.0 - mix) * *o + mix * pi;
        }
        self.p = normalized_or_uniform(&out);
    }

    /// Multiplies by a likelihood per state (probabilities, `>= 0`) and renormalises; a
    /// likelihood that is zero wherever the belief is not leaves the belief unchanged.
    pub fn weigh(&mut self, likelihood: &[f64]) {
        let w: Vec<f64> = self
            .p
            .iter()
            .zip(likelihood)
            .map(|(b, l)| b * l.max(0.0))
            .collect();
        let sum: f64 = w.iter().sum();
        if sum > 0.0 && sum.is_finite() {
            self.p = w.iter().map(|x| x / sum).collect();
        }
    }

    /// Correction with observation log-likelihoods (one per state), tempered:
    /// `b(s) ∝ b(s) · exp(ℓ(s) / temperature)`. Returns `ln Σ_s b(s) exp(ℓ(s) / T)` (the log
    /// evidence, before normalising). If the evidence is zero everywhere the belief becomes the
    /// likelihood alone.
    pub fn correct(&mut self, log_likelihoods: &[f64], temperature: f64) -> f64 {
        let t = if temperature.is_finite() && temperature > 0.0 {
            temperature
        } else {
            1.0
        };
        let mut logs: Vec<f64> = self
            .p
            .iter()
            .zip(log_likelihoods)
            .map(|(b, l)| {
                if *b > 0.0 {
                    libm::log(*b) + l / t
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        let mut evidence = log_sum_exp(&logs);
        if !evidence.is_finite() {
            logs = log_likelihoods.iter().map(|l| l / t).collect();
            evidence = log_sum_exp(&logs);
            if !evidence.is_finite() {
                *self = Belief::uniform(self.p.len());
                return evidence;
            }
        }
        self.p = logs.iter().map(|l| libm::exp(l - evidence)).collect();
        evidence
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_state_update_by_hand() {
        // Two states, one action. Counts: from 0 -> [1, 3], from 1 -> [2, 2]; π = [0.5, 0.5].
        let m = TransitionModel::from_dense(2, 1, vec![1.0, 3.0, 2.0, 2.0], &[1.0, 1.0])
            .expect("model");
        let params = BeliefParams {
            transition_pseudocount: 0.0,
            mix: 0.0,
            ..BeliefParams::default()
        };
        let mut b = Belief::new(&[0.8, 0.2]);
        b.predict(&m, 0, &params);
        // 0.8·[0.25, 0.75] + 0.2·[0.5, 0.5] = [0.3, 0.7]
        assert!((b.probabilities()[0] - 0.3).abs() < 1e-15);
        assert!((b.probabilities()[1] - 0.7).abs() < 1e-15);
        // Likelihoods 0.6 and 0.1: posterior [0.18, 0.07] / 0.25 = [0.72, 0.28]; evidence 0.25.
        let evidence = b.correct(&[0.6f64.ln(), 0.1f64.ln()], 1.0);
        assert!((b.probabilities()[0] - 0.72).abs() < 1e-12);
        assert!((b.probabilities()[1] - 0.28).abs() < 1e-12);
        assert!((evidence - 0.25f64.ln()).abs() < 1e-12);
        assert_eq!(b.most_likely(), 0);
        // Temperature 2 uses √likelihood: [0.3·√0.6, 0.7·√0.1] normalised.
        let mut c = Belief::new(&[0.3, 0.7]);
        c.correct(&[0.6f64.ln(), 0.1f64.ln()], 2.0);
        let (x, y) = (0.3 * 0.6f64.sqrt(), 0.7 * 0.1f64.sqrt());
        assert!((c.probabilities()[0] - x / (x + y)).abs() < 1e-12);
    }

    #[test]
    fn mixing_and_smoothing_keep_every_state_possible() {
        let m = TransitionModel::from_dense(2, 1, vec![0.0, 4.0, 0.0, 4.0], &[1.0, 3.0])
            .expect("model");
        let mut b = Belief::new(&[1.0, 0.0]);
        let params = BeliefParams {
            transition_pseudocount: 0.0,
            mix: 0.1,
            ..BeliefParams::default()
        };
        b.predict(&m, 0, &params);
        // 0.9·[0, 1] + 0.1·[0.25, 0.75]
        assert!((b.probabilities()[0] - 0.025).abs() < 1e-15);
        // A belief that ruled everything out falls back on the likelihood.
        let mut z = Belief::new(&[1.0, 0.0]);
        z.correct(&[f64::NEG_INFINITY, 0.0], 1.0);
        assert_eq!(z.probabilities(), &[0.0, 1.0]);
        assert!((Belief::uniform(4).entropy_bits() - 2.0).abs() < 1e-15);
    }
}
