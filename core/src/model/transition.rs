//! Transition counts over a map's states ([`TransitionModel`]): the learned graph's counts, the
//! model of requested turns, and the smoothed predictive rows localisation predicts with. See the
//! [module docs](super) for the formulas.

use super::ModelError;
use crate::learn::{Map, TransitionGraph};

/// Transition counts `n(s, a, s')` (possibly fractional, e.g. expected counts from Baum-Welch)
/// over `N` states and the map's actions, with the state frequencies `π` used as the prior of
/// smoothed rows.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionModel {
    n_states: usize,
    n_actions: usize,
    /// `[(s · A + a) · N + s']`.
    counts: Vec<f64>,
    /// `[s · A + a]`.
    totals: Vec<f64>,
    prior: Vec<f64>,
}

impl TransitionModel {
    /// The counts of a map's graph; `π` from the states' member counts.
    pub fn from_map(map: &Map) -> Result<TransitionModel, ModelError> {
        let members: Vec<f64> = map.states.iter().map(|s| f64::from(s.members)).collect();
        Self::from_graph(&map.graph, &members)
    }

    /// The counts of a graph, with `π ∝ prior_weights` (one per state; all zero gives uniform).
    pub fn from_graph(
        graph: &TransitionGraph,
        prior_weights: &[f64],
    ) -> Result<TransitionModel, ModelError> {
        let n = graph.n_states() as usize;
        let a = graph.n_actions() as usize;
        let mut counts = vec![0.0; n * a * n];
        for c in graph.counts() {
            counts[(c.from as usize * a + c.action as usize) * n + c.to as usize] +=
                f64::from(c.count);
        }
        Self::from_dense(n, a, counts, prior_weights)
    }

    /// Dense counts `[(s · A + a) · N + s']` (finite, `>= 0`) with `π ∝ prior_weights`.
    pub fn from_dense(
        n_states: usize,
        n_actions: usize,
        counts: Vec<f64>,
        prior_weights: &[f64],
    ) -> Result<TransitionModel, ModelError> {
        if n_states == 0 {
            return Err(ModelError::Invalid {
                field: "n_states",
                expected: "at least 1",
                found: "0".into(),
            });
        }
        if counts.len() != n_states * n_actions * n_states {
            return Err(ModelError::LengthMismatch {
                what: "transition counts",
                expected: (n_states * n_actions * n_states) as u64,
                found: counts.len() as u64,
            });
        }
        if prior_weights.len() != n_states {
            return Err(ModelError::LengthMismatch {
                what: "state prior",
                expected: n_states as u64,
                found: prior_weights.len() as u64,
            });
        }
        if let Some(bad) = counts.iter().find(|c| !(c.is_finite() && **c >= 0.0)) {
            return Err(ModelError::Invalid {
                field: "transition counts",
                expected: "finite numbers >= 0",
                found: bad.to_string(),
            });
        }
        let totals: Vec<f64> = counts.chunks(n_states).map(|r| r.iter().sum()).collect();
        let prior = normalized_or_uniform(prior_weights);
        Ok(TransitionModel {
            n_states,
            n_actions,
            counts,
            totals,
            prior,
        })
    }

    /// The model of *requested* turns, from training data recorded under uniformly random
    /// requests among `requests` (action ids) overridden by collision avoidance: what happens when
    /// the robot asks for `a` in state `s`, avoidance included. The data only say which turn was
    /// executed and whether avoidance overrode the request, so:
    ///
    /// - `c(s, a)`, the chance that asking for `a` in `s` goes through, is the number of
    ///   sequences in `s` that executed `a` unavoided over the requests expected for `a`
    ///   (`n(s) / R`), shrunk towards the pooled rate of `a` with one pseudo-request and capped at 1;
    /// - an unavoided transition counts for the row of its executed (= requested) action;
    /// - an avoided transition counts for every request, split in proportion to `1 − c(s, a)`
    ///   (avoidance picks its turn without looking at the request, so its outcome is the same
    ///   whichever blocked request it replaced).
    ///
    /// Returns the model (rows only for `requests`) and `c` as `[s · n_actions + a]` (1 for
    /// actions outside `requests`). `states`, `actions`, `avoided` and `episodes` are per
    /// sequence, as for [`TransitionGraph::from_sequences`].
    #[allow(clippy::too_many_arguments)]
    pub fn from_requests(
        states: &[u32],
        actions: &[u32],
        avoided: &[bool],
        episodes: &[u32],
        n_states: usize,
        n_actions: usize,
        requests: &[u32],
        prior_weights: &[f64],
    ) -> Result<(TransitionModel, Vec<f64>), ModelError> {
        let len = states.len();
        for (what, found) in [
            ("actions", actions.len()),
            ("avoided", avoided.len()),
            ("episodes", episodes.len()),
        ] {
            if found != len {
                return Err(ModelError::LengthMismatch {
                    what,
                    expected: len as u64,
                    found: found as u64,
                });
            }
        }
        super::check_ids(states, n_states, actions, requests, n_actions)?;
        if requests.is_empty() {
            return Err(ModelError::Invalid {
                field: "requests",
                expected: "at least one action",
                found: "none".into(),
            });
        }
        let r = requests.len() as f64;
        let mut visits = vec![0.0; n_states];
        let mut clear_counts = vec![0.0; n_states * n_actions];
        for i in 0..len {
            let s = states[i] as usize;
            visits[s] += 1.0;
            if !avoided[i] {
                clear_counts[s * n_actions + actions[i] as usize] += 1.0;
            }
        }
        let total_visits: f64 = visits.iter().sum();
        let mut clear = vec![1.0; n_states * n_actions];
        for &a in requests {
            let a = a as usize;
            let pooled_clear: f64 = (0..n_states).map(|s| clear_counts[s * n_actions + a]).sum();
            let pooled = if total_visits > 0.0 {
                (pooled_clear * r / total_visits).min(1.0)
            } else {
                1.0
            };
            for s in 0..n_states {
                let expected = visits[s] / r;
                clear[s * n_actions + a] =
                    ((clear_counts[s * n_actions + a] + pooled) / (expected + 1.0)).min(1.0);
            }
        }
        let mut counts = vec![0.0; n_states * n_actions * n_states];
        for i in 0..len.saturating_sub(1) {
            if episodes[i] != episodes[i + 1] {
                continue;
            }
            let (s, t) = (states[i] as usize, states[i + 1] as usize);
            if !avoided[i] {
                if requests.contains(&actions[i]) {
                    counts[(s * n_actions + actions[i] as usize) * n_states + t] += 1.0;
                }
                continue;
            }
            let blocked: Vec<f64> = requests
                .iter()
                .map(|&a| 1.0 - clear[s * n_actions + a as usize])
                .collect();
            let sum: f64 = blocked.iter().sum();
            for (&a, &b) in requests.iter().zip(&blocked) {
                let w = if sum > 0.0 { b / sum } else { 1.0 / r };
                counts[(s * n_actions + a as usize) * n_states + t] += w;
            }
        }
        let model = Self::from_dense(n_states, n_actions, counts, prior_weights)?;
        Ok((model, clear))
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The state frequencies `π` (sum 1).
    pub fn prior(&self) -> &[f64] {
        &self.prior
    }

    /// `n(s, a)`: observations of the pair (0 when out of range).
    pub fn observations(&self, s: usize, a: usize) -> f64 {
        if s < self.n_states && a < self.n_actions {
            self.totals[s * self.n_actions + a]
        } else {
            0.0
        }
    }

    /// `n(s, a, ·)`, one count per next state (empty when out of range).
    pub fn counts_row(&self, s: usize, a: usize) -> &[f64] {
        if s < self.n_states && a < self.n_actions {
            let start = (s * self.n_actions + a) * self.n_states;
            &self.counts[start..start + self.n_states]
        } else {
            &[]
        }
    }

    /// All counts, `[(s · A + a) · N + s']`.
    pub fn dense_counts(&self) -> &[f64] {
        &self.counts
    }

    /// The predictive row used by localisation: `(n(s, a, s') + α π(s')) / (n(s, a) + α)`; for an
    /// unknown pair (or `α` and `n(s, a)` both 0) it is `π`. Writes `N` values into `out`.
    pub fn predictive_row_into(&self, s: usize, a: usize, alpha: f64, out: &mut [f64]) {
        let row = self.counts_row(s, a);
        let total = self.observations(s, a);
        let alpha = if alpha.is_finite() && alpha > 0.0 {
            alpha
        } else {
            0.0
        };
        let denominator = total + alpha;
        if row.is_empty() || denominator <= 0.0 {
            out.copy_from_slice(&self.prior);
            return;
        }
        for ((o, &c), &p) in out.iter_mut().zip(row).zip(&self.prior) {
            *o = (c + alpha * p) / denominator;
        }
    }

    /// The predictive row as a new vector (see [`predictive_row_into`](Self::predictive_row_into)).
    pub fn predictive_row(&self, s: usize, a: usize, alpha: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n_states];
        self.predictive_row_into(s, a, alpha, &mut out);
        out
    }

    /// Fraction of rows with at least `min_total` observations whose largest-but-one next-state
    /// probability is at least `peak_threshold` (two or more peaks), and the count-weighted mean
    /// row entropy in bits, over those rows. For integer counts and `min_total = 1` this is the
    /// graph's `multi_peak_fraction_at` and `mean_entropy_bits`; it also works for expected counts.
    pub fn aliasing_stats(&self, peak_threshold: f64, min_total: f64) -> (f64, f64) {
        let (mut rows, mut multi, mut weight, mut weighted_entropy) = (0u64, 0u64, 0.0, 0.0);
        for (row, &total) in self.counts.chunks(self.n_states).zip(&self.totals) {
            if total < min_total || total <= 0.0 {
                continue;
            }
            rows += 1;
            let mut peaks = 0;
            let mut h = 0.0;
            for &c in row {
                if c > 0.0 {
                    let p = c / total;
                    h -= p * libm::log2(p);
                    if p >= peak_threshold {
                        peaks += 1;
                    }
                }
            }
            if peaks >= 2 {
                multi += 1;
            }
            weight += total;
            weighted_entropy += total * h.max(0.0);
        }
        let fraction = if rows == 0 {
            0.0
        } else {
            multi as f64 / rows as f64
        };
        let entropy = if weight > 0.0 {
            weighted_entropy / weight
        } else {
            0.0
        };
        (fraction, entropy)
    }
}

/// `w / Σ w`, or uniform when the weights are not a usable distribution.
pub(crate) fn normalized_or_uniform(w: &[f64]) -> Vec<f64> {
    let ok = w.iter().all(|v| v.is_finite() && *v >= 0.0);
    let sum: f64 = if ok { w.iter().sum() } else { 0.0 };
    if sum > 0.0 {
        w.iter().map(|v| v / sum).collect()
    } else {
        vec![1.0 / w.len().max(1) as f64; w.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predictive_rows_shrink_towards_the_prior_and_unknown_rows_are_the_prior() {
        // 2 states, 1 action: n(0,0,·) = [3, 1], row (1, 0) unknown; π = [0.75, 0.25].
        let m = TransitionModel::from_dense(2, 1, vec![3.0, 1.0, 0.0, 0.0], &[3.0, 1.0])
            .expect("model");
        assert_eq!(m.prior(), &[0.75, 0.25]);
        assert_eq!(m.predictive_row(0, 0, 0.0), vec![0.75, 0.25]);
        // (3 + 1·0.75) / 5, (1 + 0.25) / 5
        let r = m.predictive_row(0, 0, 1.0);
        assert!((r[0] - 0.75).abs() < 1e-15 && (r[1] - 0.25).abs() < 1e-15);
        assert_eq!(m.predictive_row(1, 0, 1.0), vec![0.75, 0.25]);
        assert_eq!(m.observations(1, 0), 0.0);
        assert!(TransitionModel::from_dense(2, 1, vec![1.0; 3], &[1.0, 1.0]).is_err());
        assert!(TransitionModel::from_dense(2, 1, vec![-1.0; 4], &[1.0, 1.0]).is_err());
    }

    #[test]
    fn aliasing_stats_match_the_graph_on_integer_counts() {
        let states = [0, 1, 0, 2, 0, 1, 1, 0];
        let actions = [0, 0, 0, 0, 0, 0, 0, 0];
        let episodes = [0, 0, 1, 1, 2, 2, 3, 3];
        let g = TransitionGraph::from_sequences(&states, &actions, &episodes, 3, 1).expect("g");
        let m = TransitionModel::from_graph(&g, &[1.0, 1.0, 1.0]).expect("m");
        let (frac, h) = m.aliasing_stats(0.2, 1.0);
        assert!((frac - g.multi_peak_fraction_at(0.2)).abs() < 1e-15);
        assert!((h - g.mean_entropy_bits()).abs() < 1e-12);
    }

    #[test]
    fn requested_turns_share_avoided_transitions_by_how_often_each_request_is_blocked() {
        // One state (0) with 4 visits under requests {0, 1}: two unavoided turns of 0 (to 0),
        // two avoided ones (executed 1, to state 1). Expected requests of each: 2. Pooled clear
        // rate of 0: 2·2/4 = 1 (capped), of 1: 0. c(0,0) = min(1, (2 + 1)/(2 + 1)) = 1,
        // c(0,1) = (0 + 0)/(2 + 1) = 0: both avoided transitions go to the row of request 1.
        let states = [0, 0, 0, 1, 0, 1];
        let actions = [0, 0, 1, 0, 1, 0];
        let avoided = [false, false, true, false, true, false];
        let episodes = [0; 6];
        let (m, clear) = TransitionModel::from_requests(
            &states,
            &actions,
            &avoided,
            &episodes,
            2,
            2,
            &[0, 1],
            &[1.0, 1.0],
        )
        .expect("model");
        assert_eq!(clear[0], 1.0);
        assert_eq!(clear[1], 0.0);
        // transitions: (0,0)->0, (0,0)->0, (0,avoid)->1, (1,0)->0, (0,avoid)->1
        assert_eq!(m.counts_row(0, 0), &[2.0, 0.0]);
        assert_eq!(m.counts_row(0, 1), &[0.0, 2.0]);
        assert_eq!(m.counts_row(1, 0), &[1.0, 0.0]);
    }
}
