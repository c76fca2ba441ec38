//! `--isodata auto`: ISODATA's parameters chosen by held-out predictive likelihood of the
//! transitions (the paper's section 7 asks for "a consistent criterion").
//!
//! ## The criterion
//! The sequences are split by episode into a fitting part and a validation part (3 : 1, every
//! fourth episode validates; with fewer than 4 episodes, the sequences are cut into 8
//! contiguous blocks that act as episodes). PCA is fitted once on the fitting part; each candidate
//! clustering of its scores gives a map, and the candidate is scored by the mean over the
//! validation transitions `(x_t, a_t, x_{t+1})` of
//!
//! `ln Σ_s' P(s' | ŝ_t, a_t) · N(x_{t+1}; c_s', σ_s'² I)`
//!
//! (see [`one_step_log_density`]): the density the map predicts for the next sequence's scores
//! from the current sequence's nearest state and the action, with the same smoothed transitions
//! (`α = 1` pseudo-count of the state frequencies) and per-state Gaussians (`σ = spread/√k`,
//! floored at half the median) as the robot's localisation. It is measured in the one score space
//! all candidates share, so it compares clusterings with different numbers of states (the
//! next-*state* likelihood does not: one state predicts itself perfectly). Too few states predict
//! a broad blur; too many have transition rows estimated from a handful of visits, which the
//! validation episodes punish. The candidate with the highest mean wins (ties: the earlier one);
//! the map is then learned on all the data with it.
//!
//! The candidates are a grid over `K` (desired clusters) and `θ_N` (fewest members a state may
//! keep), the two parameters that decide how many states ISODATA ends with and how well each is
//! supported by data; the others keep the values of the base settings.

use super::heldout::split_by_episode;
use crate::dataset::Dataset;
use crate::learn::isodata::{self, IsodataError, IsodataParams};
use crate::learn::{
    learn, sequence_scores, LearnSettings, Learned, MapError, PcaModel, TransitionGraph,
};
use crate::model::{
    episodes_scored_by, marginal_log_density, one_step_log_density, Episode, ModelError,
    ObservationModel, TransitionModel, DEFAULT_SIGMA_FLOOR,
};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors of the automatic choice.
#[derive(Debug, Error)]
pub enum AutoError {
    #[error("{0}")]
    Map(#[from] MapError),
    #[error("ISODATA: {0}")]
    Isodata(#[from] IsodataError),
    #[error("evaluating a candidate: {0}")]
    Model(#[from] ModelError),
    #[error("automatic ISODATA needs at least {needed} sequences, found {found}")]
    TooSmall { needed: u32, found: u32 },
    #[error("no candidate parameters")]
    NoCandidates,
}

/// What the candidates are ranked by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Criterion {
    /// The held-out one-step predictive log-density of the next sequence.
    Density,
    /// That density minus the static-mixture density of the same sequences: what the
    /// transitions add (nats per transition).
    Gain,
}

/// Settings of the automatic choice.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoIsodata {
    /// Desired cluster counts `K` tried. Default 10, 20, 40, 80, 160, 320, 640.
    pub desired_clusters: Vec<u32>,
    /// Fewest members per state `θ_N` tried. Default 4, 8, 16, 32.
    pub min_members: Vec<u32>,
    /// Every `validation_every`-th episode (index `validation_every − 1`, `2·validation_every − 1`,
    /// ...) validates. Default 4.
    pub validation_every: u32,
    /// With fewer than `validation_every` episodes, the sequences are cut into this many
    /// contiguous blocks that act as episodes. Default 8.
    pub blocks: u32,
    /// Pseudo-counts of the state frequencies in the predictive rows. Default 1.
    pub transition_pseudocount: f64,
    /// Floor of σ as a fraction of the median σ. Default 0.5.
    pub sigma_floor: f64,
    pub criterion: Criterion,
}

impl Default for AutoIsodata {
    fn default() -> Self {
        Self {
            desired_clusters: vec![10, 20, 40, 80, 160, 320, 640],
            min_members: vec![4, 8, 16, 32],
            validation_every: 4,
            blocks: 8,
            transition_pseudocount: 1.0,
            sigma_floor: DEFAULT_SIGMA_FLOOR,
            criterion: Criterion::Density,
        }
    }
}

impl AutoIsodata {
    /// A smaller grid (K 10, 40, 160; θ_N 8, 32) for tests and quick runs.
    pub fn quick() -> Self {
        Self {
            desired_clusters: vec![10, 40, 160],
            min_members: vec![8, 32],
            ..Self::default()
        }
    }
}

/// One candidate's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateScore {
    pub desired_clusters: u32,
    pub min_members: u32,
    /// States of the clustering on the fitting part.
    pub states: u32,
    /// Mean validation log-density per transition (nats); `None` without validation transitions.
    pub validation_ln: Option<f64>,
    /// The same next sequences under the map as a static mixture (no transitions), nats.
    pub validation_marginal_ln: Option<f64>,
}

/// What the automatic choice did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutoReport {
    pub candidates: Vec<CandidateScore>,
    /// Index of the winner in `candidates`.
    pub chosen: u32,
    pub fit_sequences: u32,
    pub validation_sequences: u32,
    pub validation_transitions: u64,
    /// Whether contiguous blocks stood in for episodes.
    pub blocks_as_episodes: bool,
}

impl AutoReport {
    /// The winning candidate.
    pub fn winner(&self) -> Option<&CandidateScore> {
        self.candidates.get(self.chosen as usize)
    }
}

/// A copy of `dataset` whose episode ids are the keys it is split by: the rank of its own episode
/// id, or its contiguous block when there are fewer than `every` distinct episodes (then no
/// transition is counted across a block boundary). The second value says whether blocks stood
/// in for episodes.
fn split_keys(dataset: &Dataset, every: u32, blocks: u32) -> (Dataset, bool) {
    let mut ids: Vec<u32> = dataset.meta().iter().map(|m| m.episode).collect();
    crate::order::sort(&mut ids);
    ids.dedup();
    if ids.len() as u32 >= every.max(2) {
        // Rank of the episode id, so ids need not be consecutive.
        let keyed =
            dataset.relabel_episodes(|_, m| ids.binary_search(&m.episode).unwrap_or(0) as u32);
        return (keyed, false);
    }
    let n = dataset.len().max(1) as u64;
    let b = u64::from(blocks.max(every).max(2));
    (
        dataset.relabel_episodes(|i, _| (i as u64 * b / n) as u32),
        true,
    )
}

/// Scores every candidate on a validation split of `dataset` and returns the settings with the
/// winner's ISODATA parameters (the other settings as in `base`).
pub fn choose_isodata(
    dataset: &Dataset,
    base: &LearnSettings,
    auto: &AutoIsodata,
) -> Result<(LearnSettings, AutoReport), AutoError> {
    if dataset.len() < 16 {
        return Err(AutoError::TooSmall {
            needed: 16,
            found: dataset.len() as u32,
        });
    }
    if auto.desired_clusters.is_empty() || auto.min_members.is_empty() {
        return Err(AutoError::NoCandidates);
    }
    let every = auto.validation_every.max(2);
    let (keyed, blocks_as_episodes) = split_keys(dataset, every, auto.blocks);
    let split = split_by_episode(&keyed, every);
    let (fit, validation) = (split.train, split.test);
    if fit.is_empty() || validation.is_empty() {
        return Err(AutoError::TooSmall {
            needed: 16,
            found: dataset.len() as u32,
        });
    }
    let pca = PcaModel::fit(fit.readings(), fit.dims(), base.normalize, base.selection)
        .map_err(MapError::from)?;
    let k = pca.kept();
    let score = |readings: &[f64]| sequence_scores(&pca, base.whiten, readings);
    let fit_episodes = episodes_scored_by(&fit, |_| true, score)?;
    let fit_scores: Vec<f64> = fit_episodes
        .iter()
        .flat_map(|e| e.scores.iter().copied())
        .collect();
    let validation_episodes = episodes_scored_by(&validation, |_| true, score)?;
    let (actions, episodes) = fit.actions_and_episodes();
    let grid: Vec<(u32, u32)> = auto
        .desired_clusters
        .iter()
        .flat_map(|&kk| auto.min_members.iter().map(move |&m| (kk, m)))
        .collect();
    // Every candidate is a task of its own (`crate::par`); the winner is picked afterwards in
    // grid order, so it does not depend on which finished first.
    let inputs = CandidateInputs {
        base,
        auto,
        k,
        fit_scores: &fit_scores,
        actions: &actions,
        episodes: &episodes,
        n_actions: fit.actions.len() as u32,
        validation: &validation_episodes,
    };
    let scored = crate::par::try_map(grid, |(kk, min_members)| {
        score_candidate(&inputs, kk, min_members)
    })?;
    let mut candidates = Vec::with_capacity(scored.len());
    let mut best: Option<(f64, usize)> = None;
    let mut transitions = 0;
    for (candidate, mean, terms) in scored {
        transitions = terms;
        if let Some(m) = mean.filter(|m| m.is_finite()) {
            if best.is_none_or(|(b, _)| m > b) {
                best = Some((m, candidates.len()));
            }
        }
        candidates.push(candidate);
    }
    let chosen = best.map_or(0, |b| b.1);
    let winner = &candidates[chosen];
    let settings = LearnSettings {
        isodata: base
            .isodata
            .desired_clusters(winner.desired_clusters)
            .min_members(winner.min_members),
        ..base.clone()
    };
    let report = AutoReport {
        chosen: chosen as u32,
        fit_sequences: fit.len() as u32,
        validation_sequences: validation.len() as u32,
        validation_transitions: transitions,
        blocks_as_episodes,
        candidates,
    };
    Ok((settings, report))
}

/// What every candidate of [`choose_isodata`] is scored on.
struct CandidateInputs<'a> {
    base: &'a LearnSettings,
    auto: &'a AutoIsodata,
    /// PCA components kept.
    k: usize,
    fit_scores: &'a [f64],
    actions: &'a [u32],
    episodes: &'a [u32],
    n_actions: u32,
    validation: &'a [Episode],
}

/// One candidate of the grid: its score, its criterion value and the validation transitions.
fn score_candidate(
    inputs: &CandidateInputs<'_>,
    kk: u32,
    min_members: u32,
) -> Result<(CandidateScore, Option<f64>, u64), AutoError> {
    let params = inputs
        .base
        .isodata
        .desired_clusters(kk)
        .min_members(min_members);
    let checked = params.check()?;
    let clustering = isodata::fit(inputs.fit_scores, inputs.k, &checked)?;
    let n = clustering.len();
    let graph = TransitionGraph::from_sequences(
        &clustering.assignments,
        inputs.actions,
        inputs.episodes,
        n as u32,
        inputs.n_actions,
    )
    .map_err(MapError::from)?;
    let members: Vec<f64> = clustering.sizes.iter().map(|&s| f64::from(s)).collect();
    let model = TransitionModel::from_graph(&graph, &members)?;
    let centres: Vec<f64> = clustering.centres.iter().flatten().copied().collect();
    let obs = ObservationModel::new(
        inputs.k,
        centres,
        &clustering.spread,
        inputs.auto.sigma_floor,
    )?;
    let score = one_step_log_density(
        &model,
        &obs,
        inputs.auto.transition_pseudocount,
        inputs.validation,
    )?;
    let marginal = marginal_log_density(&model, &obs, inputs.validation)?;
    let mean = match inputs.auto.criterion {
        Criterion::Density => score.mean_ln(),
        Criterion::Gain => score.mean_ln().zip(marginal.mean_ln()).map(|(c, m)| c - m),
    };
    let candidate = CandidateScore {
        desired_clusters: kk,
        min_members,
        states: n as u32,
        validation_ln: score.mean_ln(),
        validation_marginal_ln: marginal.mean_ln(),
    };
    Ok((candidate, mean, score.terms))
}

/// [`choose_isodata`], then [`learn`] on all of `dataset` with the winner.
pub fn learn_auto(
    dataset: &Dataset,
    base: &LearnSettings,
    auto: &AutoIsodata,
) -> Result<(Learned, AutoReport), AutoError> {
    let (settings, report) = choose_isodata(dataset, base, auto)?;
    Ok((learn(dataset, &settings)?, report))
}

/// The ISODATA parameters of a candidate on top of `base` (for callers that re-run one).
pub fn candidate_params(base: &IsodataParams, c: &CandidateScore) -> IsodataParams {
    base.desired_clusters(c.desired_clusters)
        .min_members(c.min_members)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{turn_action_table, SequenceMeta};

    fn with_episodes(episodes: &[u32]) -> Dataset {
        let mut d = Dataset::new(vec![0.0], 1, 20.0, 250.0, turn_action_table(), "t");
        for &episode in episodes {
            let meta = SequenceMeta {
                episode,
                action: 0,
                avoid: false,
                start_pose: None,
                region: None,
            };
            d.push(&[1.0], meta).expect("valid");
        }
        d
    }

    fn episodes(d: &Dataset) -> Vec<u32> {
        d.meta().iter().map(|m| m.episode).collect()
    }

    #[test]
    fn split_keys_rank_sparse_episode_ids_and_cut_few_episodes_into_blocks() {
        let (keyed, blocks) = split_keys(&with_episodes(&[5, 5, 8, 20, 20, 30, 31]), 4, 8);
        assert!(!blocks);
        assert_eq!(episodes(&keyed), vec![0, 0, 1, 2, 2, 3, 4]);
        // Rank 3 (every fourth) validates.
        let split = split_by_episode(&keyed, 4);
        assert_eq!((split.train.len(), split.test.len()), (6, 1));
        // Two episodes, 8 sequences, 8 blocks: one block per sequence.
        let (keyed, blocks) = split_keys(&with_episodes(&[0, 0, 0, 0, 1, 1, 1, 1]), 4, 8);
        assert!(blocks);
        assert_eq!(episodes(&keyed), (0..8).collect::<Vec<u32>>());
    }
}
