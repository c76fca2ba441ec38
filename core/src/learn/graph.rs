//! The action-conditioned state-transition graph estimated by maximum likelihood (paper section 5,
//! eq. 3).
//!
//! Sequence `i` (in time order) was classified into state `s_i`, and `a_i` is the action executed
//! after it. Each pair of consecutive sequences of the same episode gives one observation
//! `(s_i, a_i, s_{i+1})`; nothing is counted across an episode boundary. Then
//!
//! ```text
//! Pr(s, a, s') = times(s, a, s') / Σ_t times(s, a, t)            (eq. 3)
//! ```
//!
//! A pair `(s, a)` that was never observed has *no* distribution (`None`, "unknown"), never a
//! uniform row: planning must treat it as unexplored. Counts are kept in `(from, action, to)` order,
//! so everything derived from them is reproducible.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Next states with at least this probability count as peaks of a row (the paper's Fig. 8 shows
/// rows with several).
pub const DEFAULT_PEAK_THRESHOLD: f64 = 0.2;

/// Errors of the graph stage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GraphError {
    /// There must be at least one state and one action.
    #[error("a graph needs at least one state and one action (got {n_states} and {n_actions})")]
    EmptySpace { n_states: u32, n_actions: u32 },
    /// The per-sequence inputs differ in length.
    #[error(
        "{states} states, {actions} actions and {episodes} episode ids: expected equal lengths"
    )]
    LengthMismatch {
        states: u64,
        actions: u64,
        episodes: u64,
    },
    /// More sequences than 32-bit counts can hold.
    #[error("{len} sequences is more than 4294967295")]
    TooManySequences { len: u64 },
    /// A state id out of range (`index`: the sequence, or the count entry when loading).
    #[error("entry {index}: state {state} is out of range (there are {n_states} states)")]
    StateOutOfRange {
        index: u64,
        state: u32,
        n_states: u32,
    },
    /// An action id out of range (`index`: the sequence, or the count entry when loading).
    #[error("entry {index}: action {action} is out of range (there are {n_actions} actions)")]
    ActionOutOfRange {
        index: u64,
        action: u32,
        n_actions: u32,
    },
    /// Loaded counts must be in strictly increasing `(from, action, to)` order.
    #[error("count entry {index} is not after the previous one in (from, action, to) order")]
    UnsortedCounts { index: u64 },
    /// Loaded counts must be positive.
    #[error("count entry {index} is zero")]
    ZeroCount { index: u64 },
    /// Additive smoothing must be finite and non-negative.
    #[error("smoothing {smoothing} must be a finite number >= 0")]
    BadSmoothing { smoothing: f64 },
}

/// One observed transition triple and how often it was seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct TransitionCount {
    /// The state before the action.
    pub from: u32,
    /// The action taken.
    pub action: u32,
    /// The state after it.
    pub to: u32,
    /// How many times, `> 0`.
    pub count: u32,
}

/// An incremental counter of transitions (e.g. while the robot explores); [`finish`](Self::finish)
/// turns it into a [`TransitionGraph`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TransitionCounts {
    n_states: u32,
    n_actions: u32,
    counts: BTreeMap<(u32, u32, u32), u32>,
    transitions: u64,
}

impl TransitionCounts {
    /// An empty counter over `n_states` states and `n_actions` actions (both `>= 1`).
    pub fn new(n_states: u32, n_actions: u32) -> Result<Self, GraphError> {
        if n_states == 0 || n_actions == 0 {
            return Err(GraphError::EmptySpace {
                n_states,
                n_actions,
            });
        }
        Ok(Self {
            n_states,
            n_actions,
            counts: BTreeMap::new(),
            transitions: 0,
        })
    }

    /// Transitions counted so far.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// Counts one observation `(from, action, to)`; errors name the observation's index (the
    /// number counted before it).
    pub fn add(&mut self, from: u32, action: u32, to: u32) -> Result<(), GraphError> {
        let index = self.transitions;
        self.check_state(index, from)?;
        self.check_state(index, to)?;
        self.check_action(index, action)?;
        let slot = self.counts.entry((from, action, to)).or_insert(0);
        *slot = slot.saturating_add(1);
        self.transitions += 1;
        Ok(())
    }

    /// Counts every same-episode pair of consecutive sequences (see the module docs); returns how
    /// many transitions were added. Atomic: on an error (which names the sequence) nothing is added.
    /// The action of the last sequence of an episode is not used and not checked.
    pub fn add_sequences(
        &mut self,
        states: &[u32],
        actions: &[u32],
        episodes: &[u32],
    ) -> Result<u64, GraphError> {
        check_lengths(states, actions, episodes)?;
        for (i, &s) in states.iter().enumerate() {
            self.check_state(i as u64, s)?;
        }
        for i in transition_indices(episodes) {
            self.check_action(i as u64, actions[i])?;
        }
        let mut added = 0;
        for i in transition_indices(episodes) {
            let slot = self
                .counts
                .entry((states[i], actions[i], states[i + 1]))
                .or_insert(0);
            *slot = slot.saturating_add(1);
            added += 1;
        }
        self.transitions += added;
        Ok(added)
    }

    /// The graph of the counts so far.
    pub fn finish(&self) -> TransitionGraph {
        let counts = self
            .counts
            .iter()
            .map(|(&(from, action, to), &count)| TransitionCount {
                from,
                action,
                to,
                count,
            })
            .collect();
        TransitionGraph::from_sorted(self.n_states, self.n_actions, counts)
    }

    fn check_state(&self, index: u64, state: u32) -> Result<(), GraphError> {
        if state < self.n_states {
            Ok(())
        } else {
            Err(GraphError::StateOutOfRange {
                index,
                state,
                n_states: self.n_states,
            })
        }
    }

    fn check_action(&self, index: u64, action: u32) -> Result<(), GraphError> {
        if action < self.n_actions {
            Ok(())
        } else {
            Err(GraphError::ActionOutOfRange {
                index,
                action,
                n_actions: self.n_actions,
            })
        }
    }
}

/// One observed `(from, action)` row: where its counts are and their total.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RowIndex {
    from: u32,
    action: u32,
    start: usize,
    end: usize,
    total: u64,
}

/// The shape of a graph in files: the space and the sorted counts.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraphFile {
    n_states: u32,
    n_actions: u32,
    counts: Vec<TransitionCount>,
}

/// Summary of one observed row `(from, action)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowStats {
    /// The state.
    pub from: u32,
    /// The action.
    pub action: u32,
    /// Observations of this pair.
    pub total: u64,
    /// Distinct next states observed.
    pub successors: u32,
    /// Entropy of the MLE distribution, in bits.
    pub entropy_bits: f64,
    /// Next states with probability at least the peak threshold.
    pub peaks: u32,
}

/// Held-out log-likelihood of transitions under a graph ([`TransitionGraph::log_likelihood`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogLikelihood {
    /// Transitions scored.
    pub transitions: u64,
    /// Of which from a pair `(s, a)` never observed in training; each is scored `1/N` (the
    /// smoothed estimate of an empty row).
    pub unknown_rows: u64,
    /// Of which have probability 0 (an observed row that never led there, without smoothing); each
    /// makes `total_ln` minus infinity.
    pub zero_probability: u64,
    /// Σ ln Pr over the transitions.
    pub total_ln: f64,
}

impl LogLikelihood {
    /// Mean log-likelihood per transition, `None` without transitions.
    pub fn mean_ln(&self) -> Option<f64> {
        (self.transitions > 0).then(|| self.total_ln / self.transitions as f64)
    }
}

/// Counts of action-conditioned transitions between states, with the MLE probabilities of eq. (3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "GraphFile", into = "GraphFile")]
pub struct TransitionGraph {
    n_states: u32,
    n_actions: u32,
    /// Sorted by `(from, action, to)`, counts `> 0`.
    counts: Vec<TransitionCount>,
    /// Sorted by `(from, action)`; derived from `counts`.
    rows: Vec<RowIndex>,
}

impl From<TransitionGraph> for GraphFile {
    fn from(g: TransitionGraph) -> Self {
        GraphFile {
            n_states: g.n_states,
            n_actions: g.n_actions,
            counts: g.counts,
        }
    }
}

impl TryFrom<GraphFile> for TransitionGraph {
    type Error = GraphError;

    fn try_from(file: GraphFile) -> Result<Self, Self::Error> {
        TransitionGraph::from_counts(file.n_states, file.n_actions, file.counts)
    }
}

impl TransitionGraph {
    /// Counts the transitions of per-sequence `states`, `actions` and `episodes` (see the module
    /// docs).
    pub fn from_sequences(
        states: &[u32],
        actions: &[u32],
        episodes: &[u32],
        n_states: u32,
        n_actions: u32,
    ) -> Result<Self, GraphError> {
        let mut counts = TransitionCounts::new(n_states, n_actions)?;
        counts.add_sequences(states, actions, episodes)?;
        Ok(counts.finish())
    }

    /// A graph from explicit counts, which must be in strictly increasing `(from, action, to)`
    /// order, positive and in range (what a map file holds).
    pub fn from_counts(
        n_states: u32,
        n_actions: u32,
        counts: Vec<TransitionCount>,
    ) -> Result<Self, GraphError> {
        let checker = TransitionCounts::new(n_states, n_actions)?;
        let mut previous: Option<(u32, u32, u32)> = None;
        for (index, c) in counts.iter().enumerate() {
            let index = index as u64;
            checker.check_state(index, c.from)?;
            checker.check_action(index, c.action)?;
            checker.check_state(index, c.to)?;
            if c.count == 0 {
                return Err(GraphError::ZeroCount { index });
            }
            let key = (c.from, c.action, c.to);
            if previous.is_some_and(|p| p >= key) {
                return Err(GraphError::UnsortedCounts { index });
            }
            previous = Some(key);
        }
        Ok(Self::from_sorted(n_states, n_actions, counts))
    }

    fn from_sorted(n_states: u32, n_actions: u32, counts: Vec<TransitionCount>) -> Self {
        let mut rows: Vec<RowIndex> = Vec::new();
        for (i, c) in counts.iter().enumerate() {
            match rows.last_mut() {
                Some(r) if r.from == c.from && r.action == c.action => {
                    r.end = i + 1;
                    r.total += u64::from(c.count);
                }
                _ => rows.push(RowIndex {
                    from: c.from,
                    action: c.action,
                    start: i,
                    end: i + 1,
                    total: u64::from(c.count),
                }),
            }
        }
        Self {
            n_states,
            n_actions,
            counts,
            rows,
        }
    }

    /// Number of states, `N`.
    pub fn n_states(&self) -> u32 {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> u32 {
        self.n_actions
    }

    /// The counts, sorted by `(from, action, to)`.
    pub fn counts(&self) -> &[TransitionCount] {
        &self.counts
    }

    /// Total transitions counted.
    pub fn transitions(&self) -> u64 {
        self.rows.iter().map(|r| r.total).sum()
    }

    fn find_row(&self, s: u32, a: u32) -> Option<&RowIndex> {
        self.rows
            .binary_search_by(|r| (r.from, r.action).cmp(&(s, a)))
            .ok()
            .and_then(|i| self.rows.get(i))
    }

    fn row_counts(&self, row: &RowIndex) -> &[TransitionCount] {
        &self.counts[row.start..row.end]
    }

    /// The observed `(from, action)` pairs, in order.
    pub fn observed_rows(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.rows.iter().map(|r| (r.from, r.action))
    }

    /// Observations of `(s, a)` (0 when never observed).
    pub fn observations(&self, s: u32, a: u32) -> u64 {
        self.find_row(s, a).map_or(0, |r| r.total)
    }

    /// `times(s, a, s_next)`.
    pub fn count(&self, s: u32, a: u32, s_next: u32) -> u32 {
        self.find_row(s, a)
            .and_then(|r| {
                let row = self.row_counts(r);
                row.binary_search_by(|c| c.to.cmp(&s_next))
                    .ok()
                    .map(|i| row[i].count)
            })
            .unwrap_or(0)
    }

    /// `Pr(s, a, s_next)` by eq. (3); with `smoothing = α > 0`, `(count + α) / (total + α N)`.
    /// `None` when `(s, a)` was never observed (unknown) or an id is out of range. A smoothing that
    /// is negative or not finite is treated as 0.
    pub fn probability(&self, s: u32, a: u32, s_next: u32, smoothing: f64) -> Option<f64> {
        if s_next >= self.n_states {
            return None;
        }
        let row = self.find_row(s, a)?;
        let alpha = clean_smoothing(smoothing);
        let count = f64::from(self.count(s, a, s_next));
        Some((count + alpha) / (row.total as f64 + alpha * f64::from(self.n_states)))
    }

    /// The MLE distribution of `(s, a)`: the observed next states and their probabilities, in
    /// state order (they sum to 1). `None` when never observed.
    pub fn row(&self, s: u32, a: u32) -> Option<Vec<(u32, f64)>> {
        let row = self.find_row(s, a)?;
        let total = row.total as f64;
        Some(
            self.row_counts(row)
                .iter()
                .map(|c| (c.to, f64::from(c.count) / total))
                .collect(),
        )
    }

    /// The smoothed distribution of `(s, a)` over all `N` states (index = next state). `None` when
    /// never observed.
    pub fn row_smoothed(&self, s: u32, a: u32, smoothing: f64) -> Option<Vec<f64>> {
        let row = self.find_row(s, a)?;
        let alpha = clean_smoothing(smoothing);
        let denominator = row.total as f64 + alpha * f64::from(self.n_states);
        let mut out = vec![alpha / denominator; self.n_states as usize];
        for c in self.row_counts(row) {
            if let Some(slot) = out.get_mut(c.to as usize) {
                *slot = (f64::from(c.count) + alpha) / denominator;
            }
        }
        Some(out)
    }

    /// Entropy and peaks of `(s, a)`'s MLE distribution; `None` when never observed.
    pub fn row_stats(&self, s: u32, a: u32, peak_threshold: f64) -> Option<RowStats> {
        self.find_row(s, a)
            .map(|r| self.stats_of(r, peak_threshold))
    }

    /// [`RowStats`] of every observed row, in `(from, action)` order.
    pub fn all_row_stats(&self, peak_threshold: f64) -> Vec<RowStats> {
        self.rows
            .iter()
            .map(|r| self.stats_of(r, peak_threshold))
            .collect()
    }

    fn stats_of(&self, row: &RowIndex, peak_threshold: f64) -> RowStats {
        let total = row.total as f64;
        let mut entropy = 0.0;
        let mut peaks = 0u32;
        let counts = self.row_counts(row);
        for c in counts {
            let p = f64::from(c.count) / total;
            entropy -= p * libm::log2(p);
            if p >= peak_threshold {
                peaks += 1;
            }
        }
        RowStats {
            from: row.from,
            action: row.action,
            total: row.total,
            successors: u32::try_from(counts.len()).unwrap_or(u32::MAX),
            // -0.0 for a certain row reads oddly in reports.
            entropy_bits: entropy.max(0.0),
            peaks,
        }
    }

    /// Mean entropy (bits) of the observed rows, weighted by their observation counts (so it is the
    /// conditional entropy of the next state given the observed state-action pair). 0 for a graph
    /// without transitions.
    pub fn mean_entropy_bits(&self) -> f64 {
        let total = self.transitions();
        if total == 0 {
            return 0.0;
        }
        let weighted: f64 = self
            .rows
            .iter()
            .map(|r| r.total as f64 * self.stats_of(r, DEFAULT_PEAK_THRESHOLD).entropy_bits)
            .sum();
        weighted / total as f64
    }

    /// Fraction of observed rows with two or more peaks at [`DEFAULT_PEAK_THRESHOLD`].
    pub fn multi_peak_fraction(&self) -> f64 {
        self.multi_peak_fraction_at(DEFAULT_PEAK_THRESHOLD)
    }

    /// Fraction of observed rows (each row counts once) with two or more next states of probability
    /// at least `peak_threshold`; 0 without rows.
    pub fn multi_peak_fraction_at(&self, peak_threshold: f64) -> f64 {
        if self.rows.is_empty() {
            return 0.0;
        }
        let multi = self
            .rows
            .iter()
            .filter(|r| self.stats_of(r, peak_threshold).peaks >= 2)
            .count();
        multi as f64 / self.rows.len() as f64
    }

    /// Log-likelihood of held-out sequences (same layout as [`from_sequences`](Self::from_sequences))
    /// under this graph with additive `smoothing` (finite, `>= 0`). Transitions from unknown pairs
    /// are scored `1/N` and counted in `unknown_rows`.
    pub fn log_likelihood(
        &self,
        states: &[u32],
        actions: &[u32],
        episodes: &[u32],
        smoothing: f64,
    ) -> Result<LogLikelihood, GraphError> {
        if !(smoothing.is_finite() && smoothing >= 0.0) {
            return Err(GraphError::BadSmoothing { smoothing });
        }
        check_lengths(states, actions, episodes)?;
        let checker = TransitionCounts::new(self.n_states, self.n_actions)?;
        for (i, &s) in states.iter().enumerate() {
            checker.check_state(i as u64, s)?;
        }
        let mut result = LogLikelihood {
            transitions: 0,
            unknown_rows: 0,
            zero_probability: 0,
            total_ln: 0.0,
        };
        let uniform = 1.0 / f64::from(self.n_states);
        for i in transition_indices(episodes) {
            checker.check_action(i as u64, actions[i])?;
            let p = match self.probability(states[i], actions[i], states[i + 1], smoothing) {
                Some(p) => p,
                None => {
                    result.unknown_rows += 1;
                    uniform
                }
            };
            if p == 0.0 {
                result.zero_probability += 1;
            }
            result.total_ln += libm::log(p);
            result.transitions += 1;
        }
        Ok(result)
    }
}

fn clean_smoothing(smoothing: f64) -> f64 {
    if smoothing.is_finite() && smoothing > 0.0 {
        smoothing
    } else {
        0.0
    }
}

fn check_lengths(states: &[u32], actions: &[u32], episodes: &[u32]) -> Result<(), GraphError> {
    if states.len() != actions.len() || states.len() != episodes.len() {
        return Err(GraphError::LengthMismatch {
            states: states.len() as u64,
            actions: actions.len() as u64,
            episodes: episodes.len() as u64,
        });
    }
    if u32::try_from(states.len()).is_err() {
        return Err(GraphError::TooManySequences {
            len: states.len() as u64,
        });
    }
    Ok(())
}

/// Indices `i` such that sequences `i` and `i + 1` belong to the same episode.
fn transition_indices(episodes: &[u32]) -> impl Iterator<Item = usize> + '_ {
    episodes
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] == w[1])
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    //! Pins down: eq. (3) by hand, unknown rows as `None`, episode boundaries, entropy and peaks by
    //! hand, smoothing, held-out likelihood with unknown rows, validation, serde, and (proptest)
    //! every known row summing to 1.
    use super::*;
    use proptest::prelude::*;

    /// States 0 1 0 1 | 0 2 (episode boundary after index 3), all with action 0 except index 2.
    fn small() -> TransitionGraph {
        let states = [0, 1, 0, 1, 0, 2];
        let actions = [0, 0, 1, 0, 0, 0];
        let episodes = [7, 7, 7, 7, 8, 8];
        TransitionGraph::from_sequences(&states, &actions, &episodes, 3, 2).expect("graph")
    }

    #[test]
    fn counts_follow_equation_3_and_respect_episode_boundaries() {
        let g = small();
        // Transitions: (0,0,1) (1,0,0) (0,1,1) | (0,0,2); the 1 -> 0 across episodes is not counted.
        assert_eq!(g.transitions(), 4);
        assert_eq!(g.count(0, 0, 1), 1);
        assert_eq!(g.count(0, 0, 2), 1);
        assert_eq!(g.count(1, 0, 0), 1);
        assert_eq!(g.count(0, 1, 1), 1);
        assert_eq!(g.observations(1, 0), 1);
        assert_eq!(g.probability(0, 0, 1, 0.0), Some(0.5));
        assert_eq!(g.probability(0, 0, 0, 0.0), Some(0.0));
        assert_eq!(g.row(0, 0), Some(vec![(1, 0.5), (2, 0.5)]));
        let keys: Vec<_> = g
            .counts()
            .iter()
            .map(|c| (c.from, c.action, c.to))
            .collect();
        assert_eq!(keys, vec![(0, 0, 1), (0, 0, 2), (0, 1, 1), (1, 0, 0)]);
    }

    #[test]
    fn unknown_rows_are_none_not_uniform() {
        let g = small();
        assert_eq!(g.probability(2, 0, 0, 0.0), None);
        assert_eq!(g.probability(1, 1, 0, 1.0), None);
        assert_eq!(g.row(2, 1), None);
        assert_eq!(g.row_smoothed(2, 1, 1.0), None);
        assert_eq!(g.row_stats(2, 0, 0.2), None);
        assert_eq!(g.probability(0, 0, 9, 0.0), None);
        assert_eq!(g.observations(2, 0), 0);
    }

    #[test]
    fn smoothing_is_additive_over_all_states() {
        let g = small();
        // (count + α) / (total + α N) with total 2, N 3, α 1.
        assert_eq!(g.probability(0, 0, 1, 1.0), Some(2.0 / 5.0));
        assert_eq!(g.probability(0, 0, 0, 1.0), Some(1.0 / 5.0));
        assert_eq!(g.row_smoothed(0, 0, 1.0), Some(vec![0.2, 0.4, 0.4]));
        assert_eq!(g.probability(0, 0, 0, -3.0), Some(0.0));
    }

    #[test]
    fn entropy_and_peaks_by_hand() {
        // Row (0, 0): next states 1, 1, 2, 3 -> probabilities 1/2, 1/4, 1/4: H = 1.5 bits.
        let states = [0, 1, 0, 1, 0, 2, 0, 3];
        let actions = [0, 0, 0, 0, 0, 0, 0, 0];
        let episodes = [0, 0, 1, 1, 2, 2, 3, 3];
        let g = TransitionGraph::from_sequences(&states, &actions, &episodes, 4, 1).expect("graph");
        let stats = g.row_stats(0, 0, 0.2).expect("observed");
        assert_eq!(stats.total, 4);
        assert_eq!(stats.successors, 3);
        assert!((stats.entropy_bits - 1.5).abs() < 1e-15);
        assert_eq!(stats.peaks, 3);
        assert_eq!(g.row_stats(0, 0, 0.3).map(|s| s.peaks), Some(1));
        assert!((g.mean_entropy_bits() - 1.5).abs() < 1e-15);
        assert_eq!(g.multi_peak_fraction(), 1.0);
        assert_eq!(g.multi_peak_fraction_at(0.3), 0.0);
        // A certain row has entropy 0 and one peak; the mean is count-weighted.
        let g = small();
        assert_eq!(
            g.row_stats(1, 0, 0.2).map(|s| (s.entropy_bits, s.peaks)),
            Some((0.0, 1))
        );
        // Rows: (0,0) 2 obs, H=1; (0,1) 1 obs, H=0; (1,0) 1 obs, H=0 -> (2·1)/4.
        assert!((g.mean_entropy_bits() - 0.5).abs() < 1e-15);
        assert!((g.multi_peak_fraction() - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn held_out_log_likelihood_counts_unknown_rows() {
        let g = small();
        let states = [0, 1, 2, 0, 0];
        let actions = [0, 0, 1, 0, 0];
        let episodes = [1, 1, 1, 1, 2];
        // (0,0,1): 0.5; (1,0,2): observed row, count 0; (2,1,0): unknown -> 1/3; (0,0,0) boundary.
        let ll = g
            .log_likelihood(&states, &actions, &episodes, 0.0)
            .expect("ll");
        assert_eq!(
            (ll.transitions, ll.unknown_rows, ll.zero_probability),
            (3, 1, 1)
        );
        assert_eq!(ll.total_ln, f64::NEG_INFINITY);
        let ll = g
            .log_likelihood(&states, &actions, &episodes, 1.0)
            .expect("ll");
        assert_eq!(ll.zero_probability, 0);
        let expected = (2.0f64 / 5.0).ln() + (1.0f64 / 4.0).ln() + (1.0f64 / 3.0).ln();
        assert!((ll.total_ln - expected).abs() < 1e-12);
        assert!((ll.mean_ln().expect("some") - expected / 3.0).abs() < 1e-12);
        assert!(matches!(
            g.log_likelihood(&states, &actions, &episodes, f64::NAN),
            Err(GraphError::BadSmoothing { .. })
        ));
        let none = g.log_likelihood(&[0], &[0], &[0], 0.0).expect("ll");
        assert_eq!(none.mean_ln(), None);
    }

    #[test]
    fn bad_input_is_rejected_and_nothing_counted() {
        assert!(matches!(
            TransitionGraph::from_sequences(&[0, 1], &[0], &[0, 0], 2, 1),
            Err(GraphError::LengthMismatch { .. })
        ));
        assert_eq!(
            TransitionGraph::from_sequences(&[0, 5], &[0, 0], &[0, 0], 2, 1),
            Err(GraphError::StateOutOfRange {
                index: 1,
                state: 5,
                n_states: 2
            })
        );
        assert_eq!(
            TransitionGraph::from_sequences(&[0, 1], &[3, 9], &[0, 0], 2, 1),
            Err(GraphError::ActionOutOfRange {
                index: 0,
                action: 3,
                n_actions: 1
            })
        );
        // The last action of an episode is not used, so it is not checked.
        assert!(TransitionGraph::from_sequences(&[0, 1], &[0, 9], &[0, 0], 2, 1).is_ok());
        assert!(matches!(
            TransitionCounts::new(0, 1),
            Err(GraphError::EmptySpace { .. })
        ));
        let mut counts = TransitionCounts::new(2, 1).expect("counts");
        counts.add(0, 0, 1).expect("add");
        assert!(counts
            .add_sequences(&[0, 1, 7], &[0, 0, 0], &[0, 0, 0])
            .is_err());
        assert_eq!(counts.transitions(), 1);
        assert_eq!(counts.finish().transitions(), 1);
        assert!(counts.add(0, 1, 0).is_err());
    }

    #[test]
    fn serde_round_trips_and_validates() {
        let g = small();
        let json = serde_json::to_string(&g).expect("serialize");
        assert!(
            json.starts_with(r#"{"n_states":3,"n_actions":2,"counts":[{"from":0"#),
            "{json}"
        );
        let back: TransitionGraph = serde_json::from_str(&json).expect("parse");
        assert_eq!(back, g);
        let unsorted = r#"{"n_states":2,"n_actions":1,"counts":[
            {"from":1,"action":0,"to":0,"count":1},{"from":0,"action":0,"to":1,"count":2}]}"#;
        let err = serde_json::from_str::<TransitionGraph>(unsorted).expect_err("unsorted");
        assert!(err.to_string().contains("entry 1"), "{err}");
        let zero =
            r#"{"n_states":2,"n_actions":1,"counts":[{"from":1,"action":0,"to":0,"count":0}]}"#;
        assert!(serde_json::from_str::<TransitionGraph>(zero).is_err());
        let range =
            r#"{"n_states":2,"n_actions":1,"counts":[{"from":1,"action":0,"to":2,"count":1}]}"#;
        assert!(serde_json::from_str::<TransitionGraph>(range).is_err());
    }

    proptest! {
        #[test]
        fn prop_known_rows_sum_to_one(
            seq in proptest::collection::vec((0u32..6, 0u32..3, 0u32..3), 0..200),
            alpha in 0.0f64..3.0,
        ) {
            let states: Vec<u32> = seq.iter().map(|t| t.0).collect();
            let actions: Vec<u32> = seq.iter().map(|t| t.1).collect();
            let mut episode = 0;
            let episodes: Vec<u32> = seq.iter().map(|t| { if t.2 == 0 { episode += 1; } episode }).collect();
            let g = TransitionGraph::from_sequences(&states, &actions, &episodes, 6, 3).expect("graph");
            let expected: u64 = episodes.windows(2).filter(|w| w[0] == w[1]).count() as u64;
            prop_assert_eq!(g.transitions(), expected);
            for s in 0..6 {
                for a in 0..3 {
                    match g.row(s, a) {
                        Some(row) => {
                            let sum: f64 = row.iter().map(|r| r.1).sum();
                            prop_assert!((sum - 1.0).abs() < 1e-12);
                            let smooth: f64 = (0..6).map(|t| g.probability(s, a, t, alpha).unwrap_or(f64::NAN)).sum();
                            prop_assert!((smooth - 1.0).abs() < 1e-12);
                            let dense: f64 = g.row_smoothed(s, a, alpha).unwrap_or_default().iter().sum();
                            prop_assert!((dense - 1.0).abs() < 1e-12);
                        }
                        None => {
                            prop_assert_eq!(g.observations(s, a), 0);
                            prop_assert_eq!(g.probability(s, a, 0, alpha), None);
                        }
                    }
                }
            }
        }
    }
}
