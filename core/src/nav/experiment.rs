//! Building blocks of the experiments in `docs/experiments.md` (`sonarmap sweep`): held-out
//! splits by episode, held-out likelihoods, and navigation comparisons on one set of trial starts.

use super::goal::{Goal, RegionGoal};
use super::hmm::{episodes_of, forward_log_likelihood, one_step_log_density, LogScore};
use super::model::{ObservationModel, TransitionModel};
use super::navigator::{NavSettings, Navigator};
use super::trial::{
    check_layout, explore_params_for, run_trials, start_poses, Controller, TrialParams, TrialStart,
    TrialSummary,
};
use super::NavError;
use crate::dataset::Dataset;
use crate::explore::{AvoidParams, ExploreParams, RobotConfig};
use crate::learn::{LogLikelihood, Map};
use crate::world::World;

/// Training and held-out sequences.
#[derive(Debug, Clone)]
pub struct Split {
    pub train: Dataset,
    pub test: Dataset,
}

/// Episodes `every − 1`, `2·every − 1`, ... (by episode id) are held out; the rest train.
pub fn split_by_episode(dataset: &Dataset, every: u32) -> Split {
    let every = every.max(2);
    Split {
        train: dataset.filter(|_, m| m.episode % every != every - 1),
        test: dataset.filter(|_, m| m.episode % every == every - 1),
    }
}

/// The nearest state of every sequence.
pub fn classify_all(map: &Map, dataset: &Dataset) -> Result<Vec<u32>, NavError> {
    (0..dataset.len())
        .map(|i| map.classify(dataset.sequence(i)).map_err(NavError::from))
        .collect()
}

/// Held-out next-state log-likelihood: `dataset` classified with `map`, its transitions scored
/// by the map's graph with additive `smoothing` (unknown rows score `1/N`).
pub fn heldout_next_state(
    map: &Map,
    dataset: &Dataset,
    smoothing: f64,
) -> Result<LogLikelihood, NavError> {
    let states = classify_all(map, dataset)?;
    let (actions, episodes) = dataset.actions_and_episodes();
    map.graph
        .log_likelihood(&states, &actions, &episodes, smoothing)
        .map_err(|e| NavError::Map(e.into()))
}

/// Held-out likelihoods of the next sequence's scores: the HMM forward log-likelihood (nats per
/// sequence) and the one-step predictive density (nats per transition), with `model`'s
/// transitions and the map's Gaussians (`settings` of the filter).
pub fn heldout_densities(
    map: &Map,
    model: &TransitionModel,
    dataset: &Dataset,
    settings: &super::BeliefParams,
) -> Result<(LogScore, LogScore), NavError> {
    let obs = ObservationModel::from_map(map, settings.sigma_floor)?;
    let episodes = episodes_of(map, dataset, |_| true)?;
    let forward = forward_log_likelihood(model, &obs, settings, &episodes)?;
    let one_step = one_step_log_density(model, &obs, settings.transition_pseudocount, &episodes)?;
    Ok((forward, one_step))
}

/// A navigation task: where, which goal, how many trials.
#[derive(Debug, Clone)]
pub struct NavTask<'a> {
    pub world: &'a World,
    pub config: &'a RobotConfig,
    /// Avoidance settings (must be those the map's training data were recorded with).
    pub avoid: AvoidParams,
    pub region: RegionGoal,
    pub trials: TrialParams,
    pub seed: u64,
}

impl NavTask<'_> {
    /// The task's trial starts (every controller gets the same).
    pub fn starts(&self) -> Result<Vec<TrialStart>, NavError> {
        start_poses(
            self.world,
            &self.region,
            self.trials.trials,
            self.trials.min_start_distance_cm,
            self.trials.max_start_attempts,
            self.seed,
        )
    }

    /// The exploration settings of the task's robot navigating with `map`.
    pub fn explore_params(&self, map: &Map) -> ExploreParams {
        let mut explore = explore_params_for(map, self.trials.budget);
        explore.avoid = self.avoid.clone();
        explore
    }
}

/// Success of several controllers on the same starts.
#[derive(Debug, Clone)]
pub struct NavComparison {
    pub controllers: Vec<(String, TrialSummary)>,
}

impl NavComparison {
    /// The summary of a controller by name.
    pub fn get(&self, name: &str) -> Option<&TrialSummary> {
        self.controllers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s)
    }
}

/// The region goal of `task` on `map` from its training data (hardened at `goal_threshold` when
/// positive).
pub fn region_goal(
    task: &NavTask<'_>,
    map: &Map,
    train: &Dataset,
    assignments: &[u32],
    goal_threshold: f64,
) -> Result<Goal, NavError> {
    let goal = Goal::region(
        task.world,
        &task.region,
        train.meta(),
        assignments,
        map.states.len() as u32,
    )?;
    Ok(if goal_threshold > 0.0 {
        goal.hardened(goal_threshold)
    } else {
        goal
    })
}

/// Runs every `(name, controller)` of `controllers` and the random-turn baseline on one set of
/// starts.
pub fn compare_navigation(
    task: &NavTask<'_>,
    map: &Map,
    controllers: Vec<(String, Controller)>,
) -> Result<NavComparison, NavError> {
    check_layout(map, task.config)?;
    let starts = task.starts()?;
    let explore = task.explore_params(map);
    let mut out = Vec::new();
    for (name, mut c) in controllers
        .into_iter()
        .chain(std::iter::once(("random".to_string(), Controller::Random)))
    {
        let s = run_trials(
            task.world,
            task.config,
            &explore,
            &task.region,
            &starts,
            &mut c,
        )?;
        out.push((name, s));
    }
    Ok(NavComparison { controllers: out })
}

/// The default map controller: a [`Navigator`] from the training data.
pub fn map_controller(
    map: &Map,
    train: &Dataset,
    assignments: &[u32],
    goal: Goal,
    settings: NavSettings,
) -> Result<Controller, NavError> {
    Ok(Controller::Map(Box::new(Navigator::from_training(
        map,
        train.meta(),
        assignments,
        goal,
        settings,
    )?)))
}
