//! History-split states: the map's states split by where the robot comes from, so that places
//! that look alike but are reached differently can be told apart (perceptual aliasing; a fixed
//! second-order split in the spirit of McCallum's suffix memory, without its utility test).
//!
//! A *split state* is either a **root** `(∅, s)`, the map's state `s` with an unknown history (ids
//! `0..N`, the same as the map's state ids), or a **triple** `(p, e, s)` observed in the training
//! data: a sequence in `p`, the executed turn `e`, then a sequence in `s` (ids `N..`; with
//! [`HistoryParams::with_action`] false the turn is left out and the triple is `(p, s)`). Its
//! observation is that of `s` and its goal weight is `g(s)`.
//!
//! Every row of a triple is shrunk towards its root's row with `κ` pseudo-counts
//! ([`HistoryParams::backoff`]), as in a back-off n-gram model: with `n(z, a, ·)` the counts of
//! the triple `z` whose current state is `s`,
//!
//! `P(o | z, a) = (n(z, a, o) + κ P₁(o | s, a)) / (n(z, a) + κ)`,
//!
//! so a triple seen rarely behaves like its state, and `κ → ∞` gives back the first-order map.
//! - **Planning.** The outcome `o` of requesting `a` is the executed turn `e'` and the next state
//!   `s'`, i.e. the next split state `(s, e', s')`. The root rows `P₁` are the requested-turn
//!   counts of [`TransitionModel::from_requests`] (same weights for avoided transitions, same
//!   `β` "unexplored" mass, which the triples inherit through the back-off). Value iteration as in
//!   [`plan`](super::plan::plan): `V(z) = (1 − g(s)) · min(L, min_a Q(z, a))`.
//! - **Belief.** A belief over split states, predicted with the executed turn `e`: the triple's
//!   executed-turn counts backed off to the first-order predictive row `P_α(s' | s, e)` of the
//!   map's graph; the mass for `s'` goes to the split state `(s, e, s')`, or to the root `s'` when
//!   that triple was never observed. The mixing floor `mix · π` goes to the roots (a robot that
//!   may be lost does not know its history). Correction and avoidance evidence use the current
//!   state's likelihoods. A fresh belief is `π` on the roots.

use super::belief::Belief;
use super::goal::Goal;
use super::plan::{Plan, PlanParams};
use super::NavError;
use crate::model::{check_ids, check_range, BeliefParams, TransitionModel};

/// Settings of the history split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryParams {
    /// `κ`: pseudo-counts of the state's (first-order) row in every triple's row. Default 5.
    pub backoff: f64,
    /// Whether a history is the previous state and the executed turn (`(p, e, s)`, default) or
    /// the previous state alone (`(p, s)`).
    pub with_action: bool,
}

impl Default for HistoryParams {
    fn default() -> Self {
        Self {
            backoff: 5.0,
            with_action: true,
        }
    }
}

/// Per-sequence training data (as for [`TransitionModel::from_requests`]).
#[derive(Debug, Clone, Copy)]
pub struct HistoryData<'a> {
    pub states: &'a [u32],
    /// Executed action ids.
    pub actions: &'a [u32],
    /// Whether avoidance overrode the request.
    pub avoided: &'a [bool],
    pub episodes: &'a [u32],
}

/// Compressed rows: `entries[offsets[r]..offsets[r + 1]]` are `(split state, count)`.
#[derive(Debug, Clone, PartialEq, Default)]
struct Rows {
    offsets: Vec<usize>,
    entries: Vec<(u32, f64)>,
    totals: Vec<f64>,
}

impl Rows {
    /// From `(row, split state, count)` triples; rows `0..n_rows`, entries merged and sorted.
    fn build(n_rows: usize, mut items: Vec<(usize, u32, f64)>) -> Rows {
        crate::order::sort_by(&mut items, |a, b| a.0.cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut rows = Rows {
            offsets: Vec::with_capacity(n_rows + 1),
            entries: Vec::new(),
            totals: vec![0.0; n_rows],
        };
        let mut k = 0;
        for r in 0..n_rows {
            rows.offsets.push(rows.entries.len());
            while k < items.len() && items[k].0 == r {
                let (_, z, c) = items[k];
                let in_row = rows.entries.len() > rows.offsets[r];
                match rows.entries.last_mut() {
                    Some(last) if in_row && last.0 == z => last.1 += c,
                    _ => rows.entries.push((z, c)),
                }
                rows.totals[r] += c;
                k += 1;
            }
        }
        rows.offsets.push(rows.entries.len());
        rows
    }

    fn row(&self, r: usize) -> &[(u32, f64)] {
        &self.entries[self.offsets[r]..self.offsets[r + 1]]
    }
}

/// The split-state model: planning rows, executed-turn rows and the index of the triples.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryModel {
    params: HistoryParams,
    n_states: usize,
    n_actions: usize,
    /// The plan's requests.
    requests: Vec<u32>,
    /// Current map state of each split state.
    current: Vec<u32>,
    /// `[(p · K + e) · N + s]` → split state id of the triple, `u32::MAX` if never observed
    /// (`K` = `n_actions`, or 1 without the action).
    index: Vec<u32>,
    /// Requested-turn rows `[z · R + j]` (roots: the first-order counts).
    planning: Rows,
    /// Executed-turn rows `[z · A + e]` of the triples (the roots' are empty: they use the map's
    /// first-order model).
    executed: Rows,
}

impl HistoryModel {
    /// From the training sequences; `clear` is `c(s, a)` of [`TransitionModel::from_requests`]
    /// (`[s · n_actions + a]`), `requests` the plan's actions.
    pub fn from_training(
        data: &HistoryData<'_>,
        n_states: usize,
        n_actions: usize,
        requests: &[u32],
        clear: &[f64],
        params: HistoryParams,
    ) -> Result<HistoryModel, NavError> {
        check_range(
            "history backoff",
            params.backoff,
            0.0,
            f64::MAX,
            "a finite number >= 0",
        )?;
        let len = data.states.len();
        for (what, found) in [
            ("actions", data.actions.len()),
            ("avoided", data.avoided.len()),
            ("episodes", data.episodes.len()),
        ] {
            if found != len {
                return Err(NavError::LengthMismatch {
                    what,
                    expected: len as u64,
                    found: found as u64,
                });
            }
        }
        check_ids(data.states, n_states, data.actions, requests, n_actions)?;
        if requests.is_empty() || clear.len() != n_states * n_actions {
            return Err(NavError::LengthMismatch {
                what: "requests and request success probabilities",
                expected: (n_states * n_actions) as u64,
                found: clear.len() as u64,
            });
        }
        let k = if params.with_action { n_actions } else { 1 };
        let key = |p: u32, e: u32, s: u32| -> usize {
            let e = if params.with_action { e as usize } else { 0 };
            (p as usize * k + e) * n_states + s as usize
        };
        let linked = |i: usize| i + 1 < len && data.episodes[i] == data.episodes[i + 1];
        // Triples in key order get the ids N, N + 1, ...
        let mut index = vec![u32::MAX; n_states * k * n_states];
        for i in (0..len).filter(|&i| linked(i)) {
            index[key(data.states[i], data.actions[i], data.states[i + 1])] = 0;
        }
        let mut current: Vec<u32> = (0..n_states as u32).collect();
        for (slot, id) in index.iter_mut().enumerate() {
            if *id == 0 {
                *id = current.len() as u32;
                current.push((slot % n_states) as u32);
            }
        }
        let n_split = current.len();
        let r = requests.len();
        let mut planning_items = Vec::new();
        let mut executed_items = Vec::new();
        for i in (0..len).filter(|&i| linked(i)) {
            let s = data.states[i] as usize;
            let next = index[key(data.states[i], data.actions[i], data.states[i + 1])];
            let context = (i > 0 && linked(i - 1))
                .then(|| index[key(data.states[i - 1], data.actions[i - 1], data.states[i])]);
            if let Some(z) = context {
                executed_items.push((z as usize * n_actions + data.actions[i] as usize, next, 1.0));
            }
            let weights: Vec<(usize, f64)> = if !data.avoided[i] {
                requests
                    .iter()
                    .position(|&a| a == data.actions[i])
                    .map(|j| vec![(j, 1.0)])
                    .unwrap_or_default()
            } else {
                let blocked: Vec<f64> = requests
                    .iter()
                    .map(|&a| 1.0 - clear[s * n_actions + a as usize])
                    .collect();
                let sum: f64 = blocked.iter().sum();
                blocked
                    .iter()
                    .enumerate()
                    .map(|(j, b)| (j, if sum > 0.0 { b / sum } else { 1.0 / r as f64 }))
                    .collect()
            };
            for (j, w) in weights {
                planning_items.push((s * r + j, next, w));
                if let Some(z) = context {
                    planning_items.push((z as usize * r + j, next, w));
                }
            }
        }
        Ok(HistoryModel {
            params,
            n_states,
            n_actions,
            requests: requests.to_vec(),
            current,
            index,
            planning: Rows::build(n_split * r, planning_items),
            executed: Rows::build(n_split * n_actions, executed_items),
        })
    }

    /// Split states (roots and triples).
    pub fn n_split(&self) -> usize {
        self.current.len()
    }

    /// The map state of each split state.
    pub fn current(&self) -> &[u32] {
        &self.current
    }

    pub fn params(&self) -> &HistoryParams {
        &self.params
    }

    /// The split state id of `(p, e, s)` (of `(p, s)` without the action), if observed.
    pub fn triple(&self, p: u32, e: u32, s: u32) -> Option<u32> {
        let (p, e, s) = (p as usize, e as usize, s as usize);
        if p >= self.n_states || s >= self.n_states || e >= self.n_actions {
            return None;
        }
        let (k, e) = if self.params.with_action {
            (self.n_actions, e)
        } else {
            (1, 0)
        };
        let id = self.index[(p * k + e) * self.n_states + s];
        (id != u32::MAX).then_some(id)
    }

    /// `(split state, count)` entries of the planning row of `z` under the `j`-th request, and its total.
    pub fn planning_row(&self, z: usize, j: usize) -> (&[(u32, f64)], f64) {
        let r = z * self.requests.len() + j;
        (self.planning.row(r), self.planning.totals[r])
    }

    /// The goal weights of the split states, `g(current state)`.
    pub fn goal_weights(&self, goal: &Goal) -> Vec<f64> {
        let g = goal.weights();
        self.current.iter().map(|&s| g[s as usize]).collect()
    }

    /// Per-state values (likelihoods, log-likelihoods) repeated for every split state.
    pub fn expand(&self, per_state: &[f64]) -> Vec<f64> {
        self.current
            .iter()
            .map(|&s| per_state[s as usize])
            .collect()
    }

    /// The belief over the map's states: the sum over each state's split states.
    pub fn marginal(&self, belief: &[f64]) -> Vec<f64> {
        let mut m = vec![0.0; self.n_states];
        for (&s, &b) in self.current.iter().zip(belief) {
            m[s as usize] += b;
        }
        m
    }

    /// A fresh belief: `prior` (the map's state frequencies) on the roots.
    pub fn initial_belief(&self, prior: &[f64]) -> Belief {
        let mut p = vec![0.0; self.n_split()];
        p[..self.n_states].copy_from_slice(prior);
        Belief::new(&p)
    }

    /// Value iteration over the split states (see the [module docs](self)); `params` as for
    /// [`plan`](super::plan::plan) (its `actions` must be the requests the model was built with).
    pub fn plan(&self, goal: &Goal, params: &PlanParams) -> Result<Plan, NavError> {
        if goal.n_states() != self.n_states {
            return Err(NavError::LengthMismatch {
                what: "goal weights",
                expected: self.n_states as u64,
                found: goal.n_states() as u64,
            });
        }
        if params.actions != self.requests {
            return Err(NavError::Invalid {
                field: "plan actions",
                expected: "the requests of the history model",
                found: format!("{:?}", params.actions),
            });
        }
        super::plan::check_costs(params)?;
        let extra = |j: usize| params.action_costs.get(j).copied().unwrap_or(0.0);
        let (big_l, beta, kappa) = (
            params.give_up_cost,
            params.unexplored_pseudocount,
            self.params.backoff,
        );
        let (n, z_count, na) = (self.n_states, self.n_split(), self.requests.len());
        let g = self.goal_weights(goal);
        let mut value = vec![0.0; z_count];
        let mut q = vec![0.0; z_count * na];
        let mut root = vec![0.0; n * na];
        let (mut iterations, mut converged) = (0, false);
        while iterations < params.max_iterations {
            iterations += 1;
            // The first-order part: R(s, j) = Σ_o n₁(s, j, o) V(o) + β L, over n₁(s, j) + β.
            for (i, r) in root.iter_mut().enumerate() {
                let (row, total) = (self.planning.row(i), self.planning.totals[i]);
                *r = if total + beta > 0.0 {
                    let sum: f64 = row.iter().map(|&(t, c)| c * value[t as usize]).sum();
                    (sum + beta * big_l) / (total + beta)
                } else {
                    big_l
                };
            }
            let mut change: f64 = 0.0;
            let mut next_value = vec![0.0; z_count];
            for z in 0..z_count {
                let s = self.current[z] as usize;
                let mut best = big_l;
                for j in 0..na {
                    let first = root[s * na + j];
                    let tail = if z < n {
                        first
                    } else {
                        let (row, total) = self.planning_row(z, j);
                        if total + kappa > 0.0 {
                            let sum: f64 = row.iter().map(|&(t, c)| c * value[t as usize]).sum();
                            (sum + kappa * first) / (total + kappa)
                        } else {
                            first
                        }
                    };
                    let qzj = 1.0 + extra(j) + tail;
                    q[z * na + j] = qzj;
                    best = best.min(qzj);
                }
                next_value[z] = (1.0 - g[z]) * best;
                change = change.max((next_value[z] - value[z]).abs());
            }
            value = next_value;
            if change <= params.tolerance {
                converged = true;
                break;
            }
        }
        Ok(Plan::from_parts(
            self.requests.clone(),
            g,
            value,
            q,
            (iterations, converged),
        ))
    }

    /// Prediction of a belief over split states after executing `action` (see the
    /// [module docs](self)); `executed` is the map's first-order executed-turn model.
    pub fn predict(
        &self,
        belief: &mut Belief,
        executed: &TransitionModel,
        action: u32,
        params: &BeliefParams,
    ) {
        let (n, a) = (self.n_states, action as usize);
        let kappa = self.params.backoff;
        let p = belief.probabilities();
        let mut out = vec![0.0; self.n_split()];
        // Mass predicted with the first-order row of each state.
        let mut carry = vec![0.0; n];
        for (z, &b) in p.iter().enumerate() {
            if b <= 0.0 {
                continue;
            }
            let s = self.current[z] as usize;
            if z < n || a >= self.n_actions {
                carry[s] += b;
                continue;
            }
            let r = z * self.n_actions + a;
            let (row, total) = (self.executed.row(r), self.executed.totals[r]);
            if total + kappa <= 0.0 {
                carry[s] += b;
                continue;
            }
            for &(t, c) in row {
                out[t as usize] += b * c / (total + kappa);
            }
            carry[s] += b * kappa / (total + kappa);
        }
        let mut row = vec![0.0; n];
        for (s, &c) in carry.iter().enumerate() {
            if c <= 0.0 {
                continue;
            }
            executed.predictive_row_into(s, a, params.transition_pseudocount, &mut row);
            for (t, &pt) in row.iter().enumerate() {
                let z = self
                    .triple(s as u32, action, t as u32)
                    .map_or(t, |z| z as usize);
                out[z] += c * pt;
            }
        }
        let mix = params.mix;
        for o in out.iter_mut() {
            *o *= 1.0 - mix;
        }
        for (o, pi) in out.iter_mut().zip(executed.prior()) {
            *o += mix * pi;
        }
        *belief = Belief::new(&out);
    }
}

#[cfg(test)]
mod tests;
