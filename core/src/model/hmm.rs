//! The map read as a hidden Markov model (states = the map's states, transitions = the learned
//! counts smoothed and mixed as in the navigation belief's prediction ([`BeliefParams`]), emissions = the
//! [`ObservationModel`] Gaussians): held-out likelihoods that do not depend on how many states a
//! clustering has, and Baum-Welch refinement of the transitions (in the spirit of Shatkay &
//! Kaelbling, *Learning topological maps with weak local odometric information*, 1997) as a
//! remedy for transition rows made multi-peaked by misclassified sequences.
//!
//! All densities are of the sequences' PCA scores, so two maps can be compared on them only when
//! they share the PCA (same training data and settings, different clusterings).

use super::{log_sum_exp, BeliefParams, ModelError, ObservationModel, TransitionModel};
use crate::dataset::Dataset;
use crate::learn::{Map, MapError};

/// One episode of a dataset: the scores of its sequences (`T × k`, in the map's score space) and
/// the action executed after each.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    pub scores: Vec<f64>,
    pub actions: Vec<u32>,
}

impl Episode {
    /// Sequences in the episode.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// The episodes of `dataset` for which `keep(episode id)` holds, scored with `map` (consecutive
/// sequences with the same episode id form one episode, in dataset order).
pub fn episodes_of(
    map: &Map,
    dataset: &Dataset,
    keep: impl FnMut(u32) -> bool,
) -> Result<Vec<Episode>, ModelError> {
    Ok(episodes_scored_by(dataset, keep, |readings| {
        map.scores(readings)
    })?)
}

/// [`episodes_of`] with the scores of each sequence's readings from `score` (for a PCA that has
/// no map yet, see [`crate::learn::sequence_scores`]).
pub fn episodes_scored_by(
    dataset: &Dataset,
    mut keep: impl FnMut(u32) -> bool,
    mut score: impl FnMut(&[f64]) -> Result<Vec<f64>, MapError>,
) -> Result<Vec<Episode>, MapError> {
    let mut out: Vec<Episode> = Vec::new();
    let mut current: Option<u32> = None;
    for (i, m) in dataset.meta().iter().enumerate() {
        if !keep(m.episode) {
            current = None;
            continue;
        }
        let x = score(dataset.sequence(i))?;
        match (current, out.last_mut()) {
            (Some(e), Some(last)) if e == m.episode => {
                last.scores.extend_from_slice(&x);
                last.actions.push(m.action);
            }
            _ => out.push(Episode {
                scores: x,
                actions: vec![m.action],
            }),
        }
        current = Some(m.episode);
    }
    Ok(out)
}

/// A summed log-likelihood and what it was summed over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogScore {
    /// Natural-log total.
    pub total_ln: f64,
    /// Terms summed (sequences or transitions).
    pub terms: u64,
}

impl LogScore {
    /// Mean per term (nats); `None` without terms.
    pub fn mean_ln(&self) -> Option<f64> {
        (self.terms > 0).then(|| self.total_ln / self.terms as f64)
    }
}

/// Dense predictive matrices, one `N × N` per action (smoothed and mixed as the belief filter).
fn predictive_matrices(model: &TransitionModel, params: &BeliefParams) -> Vec<Vec<f64>> {
    let n = model.n_states();
    let mix = params.mix;
    (0..model.n_actions())
        .map(|a| {
            let mut m = vec![0.0; n * n];
            for s in 0..n {
                let row = &mut m[s * n..(s + 1) * n];
                model.predictive_row_into(s, a, params.transition_pseudocount, row);
                for (r, pi) in row.iter_mut().zip(model.prior()) {
                    *r = (1.0 - mix) * *r + mix * pi;
                }
            }
            m
        })
        .collect()
}

/// Emission likelihoods of an episode scaled per step: `e[t·N + s] = exp(ℓ_t(s) − m_t)`, and the
/// `m_t`.
fn scaled_emissions(obs: &ObservationModel, ep: &Episode) -> (Vec<f64>, Vec<f64>) {
    let n = obs.n_states();
    let k = obs.dims();
    let t_len = ep.len();
    let mut e = vec![0.0; t_len * n];
    let mut shifts = vec![0.0; t_len];
    for t in 0..t_len {
        let row = &mut e[t * n..(t + 1) * n];
        obs.log_likelihoods_into(&ep.scores[t * k..(t + 1) * k], row);
        let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let m = if m.is_finite() { m } else { 0.0 };
        for v in row.iter_mut() {
            *v = libm::exp(*v - m);
        }
        shifts[t] = m;
    }
    (e, shifts)
}

/// `ln p`, and `-inf` for a probability that is not positive.
fn ln_or_neg_inf(p: f64) -> f64 {
    if p > 0.0 {
        libm::log(p)
    } else {
        f64::NEG_INFINITY
    }
}

fn check_episode(
    model: &TransitionModel,
    obs: &ObservationModel,
    ep: &Episode,
) -> Result<(), ModelError> {
    if model.n_states() != obs.n_states() {
        return Err(ModelError::LengthMismatch {
            what: "observation model states",
            expected: model.n_states() as u64,
            found: obs.n_states() as u64,
        });
    }
    if ep.scores.len() != ep.actions.len() * obs.dims() {
        return Err(ModelError::LengthMismatch {
            what: "episode scores",
            expected: (ep.actions.len() * obs.dims()) as u64,
            found: ep.scores.len() as u64,
        });
    }
    super::check_actions(&ep.actions, model.n_actions())?;
    Ok(())
}

/// Forward pass of one episode: scaled `α̂_t` (`T × N`, each row sums to 1) and the log-likelihood.
fn forward(
    matrices: &[Vec<f64>],
    prior: &[f64],
    e: &[f64],
    shifts: &[f64],
    actions: &[u32],
) -> (Vec<f64>, Vec<f64>, f64) {
    let n = prior.len();
    let t_len = actions.len();
    let mut alpha = vec![0.0; t_len * n];
    let mut scale = vec![0.0; t_len];
    let mut ll = 0.0;
    for t in 0..t_len {
        let (done, rest) = alpha.split_at_mut(t * n);
        let row = &mut rest[..n];
        if t == 0 {
            row.copy_from_slice(prior);
        } else {
            let p = &matrices[actions[t - 1] as usize];
            let prev = &done[(t - 1) * n..];
            for (s, &a) in prev.iter().enumerate() {
                if a == 0.0 {
                    continue;
                }
                for (r, &q) in row.iter_mut().zip(&p[s * n..(s + 1) * n]) {
                    *r += a * q;
                }
            }
        }
        let mut c = 0.0;
        for (r, &em) in row.iter_mut().zip(&e[t * n..(t + 1) * n]) {
            *r *= em;
            c += *r;
        }
        if c <= 0.0 || !c.is_finite() {
            // Impossible under the model (cannot happen with mix > 0): restart from the prior.
            row.copy_from_slice(prior);
            c = 1e-300;
        } else {
            for r in row.iter_mut() {
                *r /= c;
            }
        }
        scale[t] = c;
        ll += libm::log(c) + shifts[t];
    }
    (alpha, scale, ll)
}

/// `ln p(x_1..T | a_1..T-1)` of every episode under the map read as an HMM (initial state
/// distribution `π`), summed; `terms` counts sequences.
pub fn forward_log_likelihood(
    model: &TransitionModel,
    obs: &ObservationModel,
    params: &BeliefParams,
    episodes: &[Episode],
) -> Result<LogScore, ModelError> {
    let matrices = predictive_matrices(model, params);
    let mut score = LogScore {
        total_ln: 0.0,
        terms: 0,
    };
    for ep in episodes.iter().filter(|e| !e.is_empty()) {
        check_episode(model, obs, ep)?;
        let (e, shifts) = scaled_emissions(obs, ep);
        let (_, _, ll) = forward(&matrices, model.prior(), &e, &shifts, &ep.actions);
        score.total_ln += ll;
        score.terms += ep.len() as u64;
    }
    Ok(score)
}

/// One-step predictive log-density of the held-out transitions:
/// `Σ ln Σ_s' P_α(s' | ŝ_t, a_t) N(x_{t+1}; c_s', σ_s'²)` with `ŝ_t` the state nearest `x_t`
/// (what the map predicts about the next sequence from the current one alone); `terms` counts
/// transitions. This is the criterion `--isodata auto` maximises.
pub fn one_step_log_density(
    model: &TransitionModel,
    obs: &ObservationModel,
    alpha: f64,
    episodes: &[Episode],
) -> Result<LogScore, ModelError> {
    let n = model.n_states();
    let k = obs.dims();
    let mut row = vec![0.0; n];
    let mut ll = vec![0.0; n];
    let mut score = LogScore {
        total_ln: 0.0,
        terms: 0,
    };
    for ep in episodes {
        check_episode(model, obs, ep)?;
        for t in 0..ep.len().saturating_sub(1) {
            let s = obs.nearest(&ep.scores[t * k..(t + 1) * k]);
            model.predictive_row_into(s, ep.actions[t] as usize, alpha, &mut row);
            obs.log_likelihoods_into(&ep.scores[(t + 1) * k..(t + 2) * k], &mut ll);
            for (l, p) in ll.iter_mut().zip(&row) {
                *l += ln_or_neg_inf(*p);
            }
            score.total_ln += log_sum_exp(&ll);
            score.terms += 1;
        }
    }
    Ok(score)
}

/// The held-out next sequences of [`one_step_log_density`] scored without the transitions:
/// `Σ ln Σ_s' π(s') N(x_{t+1}; c_s', σ_s'²)` over the same transitions (the map as a static
/// mixture). The difference to [`one_step_log_density`] is what the transitions add.
pub fn marginal_log_density(
    model: &TransitionModel,
    obs: &ObservationModel,
    episodes: &[Episode],
) -> Result<LogScore, ModelError> {
    let k = obs.dims();
    let n = model.n_states();
    let ln_prior: Vec<f64> = model.prior().iter().map(|p| ln_or_neg_inf(*p)).collect();
    let mut ll = vec![0.0; n];
    let mut score = LogScore {
        total_ln: 0.0,
        terms: 0,
    };
    for ep in episodes {
        check_episode(model, obs, ep)?;
        for t in 1..ep.len() {
            obs.log_likelihoods_into(&ep.scores[t * k..(t + 1) * k], &mut ll);
            for (l, p) in ll.iter_mut().zip(&ln_prior) {
                *l += p;
            }
            score.total_ln += log_sum_exp(&ll);
            score.terms += 1;
        }
    }
    Ok(score)
}

/// What Baum-Welch did.
#[derive(Debug, Clone, PartialEq)]
pub struct BaumWelchReport {
    /// Training log-likelihood (forward, nats) before each iteration and after the last.
    pub log_likelihood: Vec<f64>,
}

/// Baum-Welch (EM) on the transition counts only: the emissions stay the map's states, the
/// initial distribution stays `π`. Each iteration replaces the counts by the expected counts
/// `Σ_t P(s_t = s, s_{t+1} = s' | x, a)` over the training episodes (MAP with the same
/// `α`-smoothing and mixing as the filter). Starts from `model`.
pub fn baum_welch(
    model: &TransitionModel,
    obs: &ObservationModel,
    params: &BeliefParams,
    episodes: &[Episode],
    iterations: u32,
) -> Result<(TransitionModel, BaumWelchReport), ModelError> {
    params.check()?;
    for ep in episodes {
        check_episode(model, obs, ep)?;
    }
    let n = model.n_states();
    let na = model.n_actions();
    let emissions: Vec<(Vec<f64>, Vec<f64>)> = episodes
        .iter()
        .map(|ep| scaled_emissions(obs, ep))
        .collect();
    let mut current = model.clone();
    let mut report = BaumWelchReport {
        log_likelihood: Vec::new(),
    };
    for iteration in 0..=iterations {
        let matrices = predictive_matrices(&current, params);
        let mut expected = vec![0.0; n * na * n];
        let mut total_ll = 0.0;
        for (ep, (e, shifts)) in episodes.iter().zip(&emissions) {
            if ep.is_empty() {
                continue;
            }
            let (alpha, scale, ll) = forward(&matrices, current.prior(), e, shifts, &ep.actions);
            total_ll += ll;
            if iteration == iterations {
                continue;
            }
            // Backward pass, scaled by the forward constants.
            let t_len = ep.len();
            let mut beta_next = vec![1.0; n];
            let mut tmp = vec![0.0; n];
            for t in (0..t_len - 1).rev() {
                let a = ep.actions[t] as usize;
                let p = &matrices[a];
                let e_next = &e[(t + 1) * n..(t + 2) * n];
                for (w, (&em, &b)) in tmp.iter_mut().zip(e_next.iter().zip(&beta_next)) {
                    *w = em * b;
                }
                let c = scale[t + 1];
                let alpha_t = &alpha[t * n..(t + 1) * n];
                let block = &mut expected[a * n..];
                let mut beta_t = vec![0.0; n];
                for s in 0..n {
                    let prow = &p[s * n..(s + 1) * n];
                    let mut acc = 0.0;
                    let at = alpha_t[s] / c;
                    for (s2, (&q, &w)) in prow.iter().zip(&tmp).enumerate() {
                        let x = q * w;
                        acc += x;
                        if at > 0.0 {
                            // ξ_t(s, s') = α̂_t(s) P(s'|s,a) e_{t+1}(s') β̂_{t+1}(s') / c_{t+1}
                            block[s * na * n + s2] += at * x;
                        }
                    }
                    beta_t[s] = acc / c;
                }
                beta_next = beta_t;
            }
        }
        report.log_likelihood.push(total_ll);
        if iteration == iterations {
            break;
        }
        // `expected` was indexed [(s·A + a)·N + s'] through the block offset a·N.
        current = TransitionModel::from_dense(n, na, expected, current.prior())?;
    }
    Ok((current, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two well separated states in 1-D, a deterministic alternation 0 1 0 1 under action 0.
    fn setup() -> (TransitionModel, ObservationModel, Vec<Episode>) {
        let model =
            TransitionModel::from_dense(2, 1, vec![1.0, 3.0, 3.0, 1.0], &[1.0, 1.0]).expect("m");
        let obs = ObservationModel::new(1, vec![0.0, 10.0], &[1.0, 1.0], 0.0).expect("o");
        let ep = Episode {
            scores: vec![0.1, 9.9, -0.2, 10.1, 0.0, 10.0],
            actions: vec![0; 6],
        };
        (model, obs, vec![ep])
    }

    #[test]
    fn forward_likelihood_matches_brute_force_on_two_steps() {
        let (model, obs, _) = setup();
        let params = BeliefParams {
            transition_pseudocount: 0.0,
            mix: 0.0,
            ..BeliefParams::default()
        };
        let ep = Episode {
            scores: vec![0.3, 9.0],
            actions: vec![0, 0],
        };
        let ll =
            forward_log_likelihood(&model, &obs, &params, std::slice::from_ref(&ep)).expect("ll");
        let l1 = obs.log_likelihoods(&[0.3]);
        let l2 = obs.log_likelihoods(&[9.0]);
        let p = [[0.25, 0.75], [0.75, 0.25]];
        let mut brute = 0.0;
        for s in 0..2 {
            for t in 0..2 {
                brute += 0.5 * l1[s].exp() * p[s][t] * l2[t].exp();
            }
        }
        assert!(
            (ll.total_ln - brute.ln()).abs() < 1e-10,
            "{} {}",
            ll.total_ln,
            brute.ln()
        );
        assert_eq!(ll.terms, 2);
    }

    #[test]
    fn baum_welch_sharpens_a_deterministic_alternation_and_raises_the_likelihood() {
        let (model, obs, episodes) = setup();
        let params = BeliefParams {
            transition_pseudocount: 0.1,
            mix: 0.0,
            ..BeliefParams::default()
        };
        let (refined, report) = baum_welch(&model, &obs, &params, &episodes, 5).expect("bw");
        // Expected counts: 5 transitions, all alternating.
        let row0 = refined.counts_row(0, 0);
        assert!(row0[1] > 2.9 && row0[0] < 1e-6, "{row0:?}");
        let total: f64 = refined.dense_counts().iter().sum();
        assert!((total - 5.0).abs() < 1e-9, "{total}");
        let lls = &report.log_likelihood;
        assert_eq!(lls.len(), 6);
        assert!(lls.windows(2).all(|w| w[1] >= w[0] - 1e-9), "{lls:?}");
        assert!(lls[5] > lls[0]);
    }

    #[test]
    fn one_step_density_uses_the_nearest_state() {
        let (model, obs, episodes) = setup();
        let score = one_step_log_density(&model, &obs, 0.0, &episodes).expect("score");
        assert_eq!(score.terms, 5);
        // First transition: from state 0 (x = 0.1), P = [0.25, 0.75], next x = 9.9.
        let ll = obs.log_likelihoods(&[9.9]);
        let first = (0.25 * ll[0].exp() + 0.75 * ll[1].exp()).ln();
        assert!(score.total_ln < 0.0 && first < 0.0);
        let single = one_step_log_density(
            &model,
            &obs,
            0.0,
            &[Episode {
                scores: vec![0.1, 9.9],
                actions: vec![0, 0],
            }],
        )
        .expect("score");
        assert!((single.total_ln - first).abs() < 1e-12);
    }
}
