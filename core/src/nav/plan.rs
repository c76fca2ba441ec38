//! Planning on the learned MDP: value iteration for the expected number of sequences to the goal,
//! the greedy policy, QMDP on a belief, and the most probable path under the policy.
//!
//! `V(s) = (1 − g(s)) · min(L, min_a Q(s, a))`,
//! `Q(s, a) = 1 + Σ_s' n(s, a, s') / (n(s, a) + β) · V(s') + β / (n(s, a) + β) · L`
//!
//! where `g` is the goal weight, `L` the cost of giving up (also what an unexplored outcome costs)
//! and `β` the pseudo-count of the unexplored outcome. Starting from `V = 0` the iteration rises
//! monotonically to the least fixed point, bounded by `L`.

use super::goal::Goal;
use super::NavError;
use crate::model::{check_actions, check_ids, check_range, TransitionModel};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Planner settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanParams {
    /// Action ids the planner may choose (default: the paper's 7 random turns, ids 0..=6 of the
    /// simulator's table: 0, ±30, ±60, ±90°). Ties go to the earlier id in this list.
    pub actions: Vec<u32>,
    /// `β`: pseudo-count of the "unexplored" outcome in every row. Default 1.
    pub unexplored_pseudocount: f64,
    /// `L`: cost (sequences) of giving up, and of an unexplored outcome. Default 100.
    pub give_up_cost: f64,
    /// Stop when no value changes by more than this. Default 1e-9.
    pub tolerance: f64,
    /// At most this many sweeps. Default 100,000.
    pub max_iterations: u32,
    /// Extra cost (sequences) of requesting each of `actions`, on top of the 1 every sequence
    /// costs; empty = none. For example a cost per degree of turn (see
    /// [`PlanParams::with_turn_cost`]): with aliased states, going on straight has a value the
    /// first-order model cannot see (momentum along a corridor), and a turn should be worth its
    /// risk.
    pub action_costs: Vec<f64>,
}

impl PlanParams {
    /// Sets `action_costs` to `cost_per_90_deg · |turn| / 90°`, from each action's turn in
    /// degrees (`turn_deg(action id)`; unknown turns cost nothing).
    #[must_use]
    pub fn with_turn_cost(
        mut self,
        cost_per_90_deg: f64,
        turn_deg: impl Fn(u32) -> Option<f64>,
    ) -> Self {
        self.action_costs = self
            .actions
            .iter()
            .map(|&a| turn_deg(a).map_or(0.0, |d| cost_per_90_deg * d.abs() / 90.0))
            .collect();
        self
    }
}

impl Default for PlanParams {
    fn default() -> Self {
        Self {
            actions: (0..7).collect(),
            unexplored_pseudocount: 1.0,
            give_up_cost: 100.0,
            tolerance: 1e-9,
            max_iterations: 100_000,
            action_costs: Vec::new(),
        }
    }
}

/// A plan: values, action values and the greedy policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    actions: Vec<u32>,
    goal: Vec<f64>,
    value: Vec<f64>,
    /// `[s · actions.len() + j]`.
    q: Vec<f64>,
    policy: Vec<u32>,
    iterations: u32,
    converged: bool,
}

/// Checks the cost parameters of `params`: the unexplored pseudo-count, the give-up cost and
/// the per-action costs (one per action, finite and at least 0, or none).
pub(crate) fn check_costs(params: &PlanParams) -> Result<(), NavError> {
    check_range(
        "unexplored_pseudocount",
        params.unexplored_pseudocount,
        0.0,
        f64::MAX,
        "a finite number >= 0",
    )?;
    check_range(
        "give_up_cost",
        params.give_up_cost,
        1.0,
        f64::MAX,
        "a finite number >= 1",
    )?;
    if !params.action_costs.is_empty() && params.action_costs.len() != params.actions.len() {
        return Err(NavError::LengthMismatch {
            what: "action costs",
            expected: params.actions.len() as u64,
            found: params.action_costs.len() as u64,
        });
    }
    if let Some(c) = params
        .action_costs
        .iter()
        .find(|c| !(c.is_finite() && **c >= 0.0))
    {
        return Err(NavError::Invalid {
            field: "action_costs",
            expected: "finite numbers >= 0",
            found: c.to_string(),
        });
    }
    Ok(())
}

/// Value iteration on `model` towards `goal`.
pub fn plan(model: &TransitionModel, goal: &Goal, params: &PlanParams) -> Result<Plan, NavError> {
    let n = model.n_states();
    if goal.n_states() != n {
        return Err(NavError::LengthMismatch {
            what: "goal weights",
            expected: n as u64,
            found: goal.n_states() as u64,
        });
    }
    if params.actions.is_empty() {
        return Err(NavError::Invalid {
            field: "plan actions",
            expected: "at least one action",
            found: "none".into(),
        });
    }
    check_actions(&params.actions, model.n_actions())?;
    check_costs(params)?;
    let extra = |j: usize| params.action_costs.get(j).copied().unwrap_or(0.0);
    let big_l = params.give_up_cost;
    let beta = params.unexplored_pseudocount;
    let na = params.actions.len();
    // Sparse rows: (next state, probability) and the unexplored mass.
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::with_capacity(n * na);
    for s in 0..n {
        for &a in &params.actions {
            let a = a as usize;
            let total = model.observations(s, a);
            let denominator = total + beta;
            if denominator <= 0.0 {
                rows.push((Vec::new(), 1.0));
                continue;
            }
            let next: Vec<(usize, f64)> = model
                .counts_row(s, a)
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0.0)
                .map(|(t, c)| (t, c / denominator))
                .collect();
            rows.push((next, beta / denominator));
        }
    }
    let g = goal.weights();
    let mut value = vec![0.0; n];
    let mut q = vec![0.0; n * na];
    let mut iterations = 0;
    let mut converged = false;
    while iterations < params.max_iterations {
        iterations += 1;
        let mut change: f64 = 0.0;
        let mut next_value = vec![0.0; n];
        for s in 0..n {
            let mut best = big_l;
            for j in 0..na {
                let (next, lost) = &rows[s * na + j];
                let mut qsa = 1.0 + extra(j) + lost * big_l;
                for &(t, p) in next {
                    qsa += p * value[t];
                }
                q[s * na + j] = qsa;
                best = best.min(qsa);
            }
            next_value[s] = (1.0 - g[s]) * best;
            change = change.max((next_value[s] - value[s]).abs());
        }
        value = next_value;
        if change <= params.tolerance {
            converged = true;
            break;
        }
    }
    let policy = (0..n)
        .map(|s| params.actions[argmin(&q[s * na..(s + 1) * na])])
        .collect();
    Ok(Plan {
        actions: params.actions.clone(),
        goal: g.to_vec(),
        value,
        q,
        policy,
        iterations,
        converged,
    })
}

/// Inputs of [`plan_from_returns`], one value per training sequence.
#[derive(Debug, Clone, Copy)]
pub struct TrainingRun<'a> {
    pub states: &'a [u32],
    /// Executed action ids.
    pub actions: &'a [u32],
    /// Whether avoidance overrode the request.
    pub avoided: &'a [bool],
    pub episodes: &'a [u32],
    /// Whether the sequence starts inside the goal region.
    pub in_goal: &'a [bool],
}

/// Checks that every per-sequence input of `run` has one value per sequence, that `clear` and
/// `goal` fit the states, and that the ids are in range.
fn check_run(
    run: &TrainingRun<'_>,
    n_states: usize,
    n_actions: usize,
    requests: &[u32],
    clear: &[f64],
    goal: &Goal,
) -> Result<(), NavError> {
    let len = run.states.len();
    for (what, found) in [
        ("actions", run.actions.len()),
        ("avoided", run.avoided.len()),
        ("episodes", run.episodes.len()),
        ("in_goal", run.in_goal.len()),
    ] {
        if found != len {
            return Err(NavError::LengthMismatch {
                what,
                expected: len as u64,
                found: found as u64,
            });
        }
    }
    if clear.len() != n_states * n_actions || goal.n_states() != n_states {
        return Err(NavError::LengthMismatch {
            what: "request success probabilities or goal",
            expected: (n_states * n_actions) as u64,
            found: clear.len() as u64,
        });
    }
    Ok(check_ids(
        run.states,
        n_states,
        run.actions,
        requests,
        n_actions,
    )?)
}

/// The return of every sequence of `run`: sequences until the training robot next started one in
/// the goal region, capped at `horizon` (`0` inside it); `None` where the episode ends first,
/// unless at least `horizon` sequences of it remain (censored to `horizon`).
fn returns_to_goal(run: &TrainingRun<'_>, horizon: f64) -> Vec<Option<f64>> {
    let len = run.states.len();
    // Returns, backwards through each episode: steps to the next goal start.
    let mut ret: Vec<Option<f64>> = vec![None; len];
    let mut next: Option<f64> = None;
    for i in (0..len).rev() {
        if i + 1 >= len || run.episodes[i + 1] != run.episodes[i] {
            next = None; // episode end: unknown until proven otherwise
        }
        let r = if run.in_goal[i] {
            Some(0.0)
        } else {
            next.map(|n| (n + 1.0).min(horizon))
        };
        // Censoring: an unknown return becomes `horizon` once `horizon` steps are known to pass.
        ret[i] = r;
        next = r;
    }
    // Unknown at the episode tail, except where at least `horizon` steps remain.
    let mut remaining = 0.0;
    for i in (0..len).rev() {
        if i + 1 >= len || run.episodes[i + 1] != run.episodes[i] {
            remaining = 0.0;
        } else {
            remaining += 1.0;
        }
        if ret[i].is_none() && remaining >= horizon {
            ret[i] = Some(horizon);
        }
    }
    ret
}

/// Per `(state, request)` (`[s · requests.len() + j]`): the weighted sum of `1 + return of the
/// next sequence` over the transitions that count for the request, and the summed weights (an
/// avoided transition is shared among the requests by how often each is blocked, `1 − clear`).
fn request_returns(
    run: &TrainingRun<'_>,
    ret: &[Option<f64>],
    requests: &[u32],
    clear: &[f64],
    n_states: usize,
    n_actions: usize,
) -> (Vec<f64>, Vec<f64>) {
    let len = run.states.len();
    let na = requests.len();
    let mut sum = vec![0.0; n_states * na];
    let mut weight = vec![0.0; n_states * na];
    for i in 0..len.saturating_sub(1) {
        if run.episodes[i] != run.episodes[i + 1] {
            continue;
        }
        let Some(r) = ret[i + 1] else { continue };
        let s = run.states[i] as usize;
        let q = 1.0 + r;
        if !run.avoided[i] {
            if let Some(j) = requests.iter().position(|&a| a == run.actions[i]) {
                sum[s * na + j] += q;
                weight[s * na + j] += 1.0;
            }
            continue;
        }
        let blocked: Vec<f64> = requests
            .iter()
            .map(|&a| 1.0 - clear[s * n_actions + a as usize])
            .collect();
        let total: f64 = blocked.iter().sum();
        for (j, b) in blocked.iter().enumerate() {
            let w = if total > 0.0 {
                b / total
            } else {
                1.0 / na as f64
            };
            sum[s * na + j] += w * q;
            weight[s * na + j] += w;
        }
    }
    (sum, weight)
}

/// One step of policy improvement over the exploration behaviour, from its observed returns:
/// `Q(s, a)` = the mean over training transitions from `s` under request `a` of
/// `1 + C(next sequence)`, where `C(i)` is the number of sequences from `i` until the training
/// robot next started a sequence in the goal region, capped at `horizon` (`0` inside it). A
/// transition counts for request `a` with the weights of
/// [`TransitionModel::from_requests`] (`clear` from there). Sequences whose episode ends before
/// the goal and before `horizon` have an unknown return and are left out. Unlike value
/// iteration on the map's first-order model, these returns come from whole trajectories, so
/// states that look alike in different places cannot chain into shortcuts that do not exist.
/// Pairs without data cost `horizon + 1`. `goal` weights the states as in [`plan`]; the
/// `actions` and `action_costs` of `params` are used (the rest is for value iteration).
pub fn plan_from_returns(
    run: &TrainingRun<'_>,
    n_states: usize,
    n_actions: usize,
    params: &PlanParams,
    clear: &[f64],
    goal: &Goal,
    horizon: f64,
) -> Result<Plan, NavError> {
    let requests = &params.actions[..];
    check_run(run, n_states, n_actions, requests, clear, goal)?;
    check_range("horizon", horizon, 1.0, f64::MAX, "a finite number >= 1")?;
    let extra = |j: usize| params.action_costs.get(j).copied().unwrap_or(0.0);
    let ret = returns_to_goal(run, horizon);
    let na = requests.len();
    let (sum, weight) = request_returns(run, &ret, requests, clear, n_states, n_actions);
    let q: Vec<f64> = sum
        .iter()
        .zip(&weight)
        .enumerate()
        .map(|(i, (s, w))| extra(i % na) + if *w > 0.0 { s / w } else { horizon + 1.0 })
        .collect();
    let g = goal.weights();
    let mut value = vec![0.0; n_states];
    let mut policy = vec![0; n_states];
    for s in 0..n_states {
        let row = &q[s * na..(s + 1) * na];
        let j = argmin(row);
        policy[s] = requests[j];
        value[s] = (1.0 - g[s]) * row[j].min(horizon);
    }
    Ok(Plan {
        actions: requests.to_vec(),
        goal: g.to_vec(),
        value,
        q,
        policy,
        iterations: 1,
        converged: true,
    })
}

/// Index of the smallest value (the first on ties within 1e-12).
fn argmin(v: &[f64]) -> usize {
    let mut best = 0;
    for (j, &x) in v.iter().enumerate() {
        if x < v[best] - 1e-12 {
            best = j;
        }
    }
    best
}

/// A most probable path under the policy.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPath {
    /// States from the start to the goal state, inclusive.
    pub states: Vec<u32>,
    /// The policy's action at each state but the last.
    pub actions: Vec<u32>,
    /// Product of the transition probabilities along the path.
    pub probability: f64,
}

impl Plan {
    /// A plan from its values and action values over any set of states (`q` as
    /// `[s · actions.len() + j]`); the policy is the cheapest action of each state.
    pub(crate) fn from_parts(
        actions: Vec<u32>,
        goal: Vec<f64>,
        value: Vec<f64>,
        q: Vec<f64>,
        (iterations, converged): (u32, bool),
    ) -> Plan {
        let na = actions.len();
        let policy = (0..value.len())
            .map(|s| actions[argmin(&q[s * na..(s + 1) * na])])
            .collect();
        Plan {
            actions,
            goal,
            value,
            q,
            policy,
            iterations,
            converged,
        }
    }

    /// The action ids the plan chooses among.
    pub fn actions(&self) -> &[u32] {
        &self.actions
    }

    /// Expected sequences to the goal from each state (`L` = hopeless).
    pub fn values(&self) -> &[f64] {
        &self.value
    }

    /// `Q(s, actions[j])`.
    pub fn q(&self, s: usize, j: usize) -> f64 {
        self.q
            .get(s * self.actions.len() + j)
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    /// The greedy action id at each state.
    pub fn policy(&self) -> &[u32] {
        &self.policy
    }

    /// Value-iteration sweeps run, and whether they converged.
    pub fn iterations(&self) -> (u32, bool) {
        (self.iterations, self.converged)
    }

    /// QMDP: the action id minimising `Σ_s b(s) (1 − g(s)) Q(s, a)`.
    pub fn qmdp_action(&self, belief: &[f64]) -> u32 {
        self.actions[argmin(&self.qmdp_costs(belief))]
    }

    /// `Σ_s b(s) (1 − g(s)) Q(s, a)` for each of [`actions`](Self::actions), normalised by
    /// `Σ_s b(s) (1 − g(s))` (so the costs are in sequences even when much of the belief sits on
    /// goal states).
    pub fn qmdp_costs(&self, belief: &[f64]) -> Vec<f64> {
        let na = self.actions.len();
        let mut expected = vec![0.0; na];
        let mut weight = 0.0;
        for (s, &b) in belief.iter().enumerate().take(self.value.len()) {
            if b <= 0.0 {
                continue;
            }
            let w = b * (1.0 - self.goal[s]);
            weight += w;
            for (j, e) in expected.iter_mut().enumerate() {
                *e += w * self.q[s * na + j];
            }
        }
        if weight > 0.0 {
            for e in &mut expected {
                *e /= weight;
            }
        }
        expected
    }

    /// `Q(s, a)` for each of [`actions`](Self::actions) (empty for an unknown state).
    pub fn state_costs(&self, s: usize) -> Vec<f64> {
        let na = self.actions.len();
        self.q
            .get(s * na..(s + 1) * na)
            .map(<[f64]>::to_vec)
            .unwrap_or_default()
    }

    /// The index (into [`actions`](Self::actions)) of the cheapest cost, first on ties.
    pub fn cheapest(costs: &[f64]) -> usize {
        argmin(costs)
    }

    /// The most probable state path from `start` to a state of goal weight at least
    /// `goal_threshold`, following the policy's action at each state (Dijkstra on `−ln P`, with
    /// the planner's rows `n(s, a, s') / n(s, a)`). `None` if no such state is reachable.
    pub fn most_probable_path(
        &self,
        model: &TransitionModel,
        start: u32,
        goal_threshold: f64,
    ) -> Option<PlannedPath> {
        let n = self.value.len();
        let start = start as usize;
        if start >= n {
            return None;
        }
        let is_goal = |s: usize| self.goal[s] >= goal_threshold && self.goal[s] > 0.0;
        let mut cost = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        cost[start] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(HeapItem(0.0, start));
        let mut reached = None;
        while let Some(HeapItem(c, s)) = heap.pop() {
            if c > cost[s] {
                continue;
            }
            if is_goal(s) {
                reached = Some(s);
                break;
            }
            let a = self.policy[s] as usize;
            let total = model.observations(s, a);
            if total <= 0.0 {
                continue;
            }
            for (t, &count) in model.counts_row(s, a).iter().enumerate() {
                if count <= 0.0 {
                    continue;
                }
                let nc = c - libm::log(count / total);
                if nc < cost[t] {
                    cost[t] = nc;
                    parent[t] = s;
                    heap.push(HeapItem(nc, t));
                }
            }
        }
        let end = reached?;
        let mut states = vec![end as u32];
        let mut s = end;
        while s != start {
            s = parent[s];
            states.push(s as u32);
        }
        states.reverse();
        let actions = states[..states.len() - 1]
            .iter()
            .map(|&s| self.policy[s as usize])
            .collect();
        Some(PlannedPath {
            states,
            actions,
            probability: libm::exp(-cost[end]),
        })
    }
}

/// Min-heap entry on cost (ties: lower state first).
#[derive(Debug, PartialEq)]
struct HeapItem(f64, usize);

impl Eq for HeapItem {}

impl Ord for HeapItem {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl PartialOrd for HeapItem {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
