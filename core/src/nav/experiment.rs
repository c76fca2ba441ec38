//! Building blocks of the navigation experiments in `docs/experiments.md` (`sonarmap sweep`,
//! `sonarmap navigate`): every sequence classified, and navigation comparisons on one set of
//! trial starts (the held-out splits and likelihoods are in `crate::evaluate`).

use super::goal::{Goal, RegionGoal};
use super::navigator::{NavSettings, Navigator};
use super::trial::{
    check_layout, explore_params_for, run_trials_each, start_poses, Controller, TrialParams,
    TrialStart, TrialSummary,
};
use super::NavError;
use crate::dataset::Dataset;
use crate::explore::{AvoidParams, ExploreParams, RobotConfig};
use crate::learn::Map;
use crate::world::World;

/// The nearest state of every sequence.
pub fn classify_all(map: &Map, dataset: &Dataset) -> Result<Vec<u32>, NavError> {
    (0..dataset.len())
        .map(|i| map.classify(dataset.sequence(i)).map_err(NavError::from))
        .collect()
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
/// starts (every trial of every controller a task of its own, see
/// [`run_trials_each`](super::trial::run_trials_each)).
pub fn compare_navigation(
    task: &NavTask<'_>,
    map: &Map,
    controllers: Vec<(String, Controller)>,
) -> Result<NavComparison, NavError> {
    check_layout(map, task.config)?;
    let starts = task.starts()?;
    let explore = task.explore_params(map);
    let (names, controllers): (Vec<String>, Vec<Controller>) = controllers
        .into_iter()
        .chain(std::iter::once(("random".to_string(), Controller::Random)))
        .unzip();
    let summaries = run_trials_each(
        task.world,
        task.config,
        &explore,
        &task.region,
        &starts,
        &controllers,
    )?;
    Ok(NavComparison {
        controllers: names.into_iter().zip(summaries).collect(),
    })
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
