//! One navigation run, sequence by sequence (what the page animates): the simulated robot goes to
//! a [`GoalArea`] on the learned map, localising with a belief over states (the same
//! [`Navigator`] as `sonarmap navigate`'s trials).
//!
//! A disc or state goal's states come from the training data ([`GoalArea::goal`], hardened at
//! one half). A disc is reached when the robot's true position comes within its radius (checked
//! at the snapshots and turns of the latest sequence), a state when the latest sequence is
//! classified as that state. The run also ends when the robot declares arrival (the belief's goal
//! mass reaches [`NavSettings::declare_threshold`]); [`RunStatus::reached`] then says whether the
//! declaration was right. Without a given start, the run starts by [`StartRule::SingleRun`]:
//! a free pose at least `min_start_distance_cm` from the goal if one of 200 draws is, else the
//! farthest of them.

use super::area::{start_poses, state_centroids, GoalArea, StartRule};
use super::goal::DEFAULT_GOAL_THRESHOLD;
use super::navigator::{NavSettings, Navigator};
use super::trial::{navigated_sequence, TrialParams, DEFAULT_TRIAL_SEED};
use super::NavError;
use crate::dataset::Dataset;
use crate::explore::{ExploreError, ExploreParams, Explorer, RobotConfig};
use crate::geom::DVec2;
use crate::learn::Map;
use crate::robot::Pose;
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::borrow::Borrow;
use std::sync::Arc;
use thiserror::Error;

/// Draws of a start pose before a single run takes the farthest ([`StartRule::SingleRun`]).
pub const START_DRAWS: u32 = 200;

/// A goal state is one with at least this goal weight.
pub const GOAL_THRESHOLD: f64 = DEFAULT_GOAL_THRESHOLD;

/// Settings of a run (every key optional in a settings object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSettings {
    /// `[x_cm, y_cm, heading_deg]`; `None`: drawn away from the goal ([`StartRule::SingleRun`]).
    pub start: Option<[f64; 3]>,
    /// Sequences before the run gives up, 1 to 10,000. Default 100 (the trials' budget).
    pub budget: u32,
    /// Seed of the start draw, the simulator's noise and the navigator. Default 1 (the trials'
    /// seed).
    pub seed: u64,
    /// Extra planning cost of a requested turn, sequences per 90°
    /// ([`NavSettings::turn_cost_per_90_deg`]).
    pub turn_cost: f64,
    /// A drawn start is at least this far from the goal when one of the draws is. Default 300.
    pub min_start_distance_cm: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        let trials = TrialParams::default();
        RunSettings {
            start: None,
            budget: trials.budget,
            seed: DEFAULT_TRIAL_SEED,
            turn_cost: NavSettings::default().turn_cost_per_90_deg,
            min_start_distance_cm: trials.min_start_distance_cm,
        }
    }
}

/// Why a run could not be set up; each message names the stage, as the page shows it.
#[derive(Debug, Error)]
pub enum RunSetupError {
    #[error("navigation options: budget must be 1 to 10000 sequences, found {0}")]
    Budget(u32),
    #[error("navigation options: turn_cost must be a number >= 0, found {0}")]
    TurnCost(f64),
    #[error("navigation options: start must be [x_cm, y_cm, heading_deg] numbers")]
    Start,
    #[error(
        "the map's {assignments} assignments do not match the dataset's {sequences} sequences \
         (learn the map again)"
    )]
    Assignments { assignments: u64, sequences: u64 },
    /// The goal area itself is malformed (a point or radius that is not a number).
    #[error("navigation goal: {0}")]
    GoalArea(NavError),
    /// No training sequence starts at the goal.
    #[error(transparent)]
    NotVisited(NavError),
    /// The goal does not fit the map (a state outside it).
    #[error("goal: {0}")]
    Goal(NavError),
    #[error("planning: {0}")]
    Planning(NavError),
    #[error("navigation robot: {0}")]
    Robot(ExploreError),
    /// A region goal's polygons are not in the world.
    #[error(transparent)]
    Region(NavError),
}

/// The state of a run after a step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStatus {
    pub sequences: u32,
    pub budget: u32,
    pub reached: bool,
    /// The robot declared arrival: the belief's goal mass reached the declare threshold
    /// ([`NavSettings::declare_threshold`]) and it stopped.
    pub declared: bool,
    /// The belief's goal mass ([`Navigator::goal_belief`]).
    pub goal_belief: f64,
    /// The run is over (reached, declared, or the budget is spent).
    pub done: bool,
    /// The most probable state and its probability.
    pub believed_state: u32,
    pub believed_p: f64,
    /// The state the latest sequence is nearest to.
    pub nearest_state: Option<u32>,
    /// Expected sequences to the goal under the current belief.
    pub expected_to_goal: f64,
    /// The last turn asked for and whether avoidance replaced it.
    pub requested_deg: Option<i32>,
    pub executed_deg: Option<i32>,
    pub avoided: bool,
    pub goal_states: Vec<u32>,
    pub bumps: u64,
}

/// A navigation run (see the module docs). Its simulated robot holds the world as `W`
/// (see [`Explorer`]).
#[derive(Debug)]
pub struct NavRun<W: Borrow<World> = Arc<World>> {
    explorer: Explorer<W>,
    nav: Navigator,
    area: GoalArea,
    goal_states: Vec<u32>,
    budget: u32,
    sequences: u32,
    reached: bool,
    declared: bool,
    requested_deg: Option<i32>,
    executed_deg: Option<i32>,
    avoided: bool,
    n_states: u32,
    /// Mean start position of each state's training sequences (NaN when unknown).
    centroids: Vec<DVec2>,
}

impl<W: Borrow<World>> NavRun<W> {
    /// Sets up a run on `world` with `map` and the `assignments` of its training `data`, towards
    /// `area`, with the robot `config` (its sequences laid out as `data`'s).
    pub fn new(
        world: W,
        map: &Map,
        data: &Dataset,
        assignments: &[u32],
        area: GoalArea,
        config: RobotConfig,
        settings: &RunSettings,
    ) -> Result<NavRun<W>, RunSetupError> {
        if settings.budget == 0 || settings.budget > 10_000 {
            return Err(RunSetupError::Budget(settings.budget));
        }
        if !(settings.turn_cost.is_finite() && settings.turn_cost >= 0.0) {
            return Err(RunSetupError::TurnCost(settings.turn_cost));
        }
        if assignments.len() != data.len() {
            return Err(RunSetupError::Assignments {
                assignments: assignments.len() as u64,
                sequences: data.len() as u64,
            });
        }
        let n_states = map.states.len() as u32;
        let centroids = state_centroids(n_states, data, assignments);
        let goal = area
            .goal(
                world.borrow(),
                data.meta(),
                assignments,
                n_states,
                GOAL_THRESHOLD,
            )
            .map_err(|e| match e {
                NavError::BadGoalPoint | NavError::BadGoalRadius { .. } => {
                    RunSetupError::GoalArea(e)
                }
                NavError::DiscNotVisited { .. } | NavError::GoalNotVisited { .. } => {
                    RunSetupError::NotVisited(e)
                }
                e => RunSetupError::Goal(e),
            })?;
        let goal_states = goal.states_at_least(GOAL_THRESHOLD);
        let nav_settings = NavSettings {
            turn_cost_per_90_deg: settings.turn_cost,
            seed: settings.seed,
            ..NavSettings::default()
        };
        let nav = Navigator::from_training(map, data.meta(), assignments, goal, nav_settings)
            .map_err(RunSetupError::Planning)?;
        let params = ExploreParams {
            sequences: settings.budget,
            steps: data.steps,
            step_cm: data.step_cm,
            episodes: 1,
            ..ExploreParams::default()
        };
        let mut explorer =
            Explorer::new(world, config, params, settings.seed).map_err(RunSetupError::Robot)?;
        let start = match settings.start {
            Some([x, y, h]) => {
                if !(x.is_finite() && y.is_finite() && h.is_finite()) {
                    return Err(RunSetupError::Start);
                }
                Pose::new(x, y, h.to_radians())
            }
            None => Self::draw_start(explorer.world(), &area, &goal_states, &centroids, settings)?,
        };
        explorer.set_pose(start);
        let reached = area
            .contains(explorer.world(), explorer.pose().position())
            .map_err(RunSetupError::Region)?
            .unwrap_or(false);
        Ok(NavRun {
            explorer,
            nav,
            area,
            goal_states,
            budget: settings.budget,
            sequences: 0,
            reached,
            declared: false,
            requested_deg: None,
            executed_deg: None,
            avoided: false,
            n_states,
            centroids,
        })
    }

    /// A start away from the goal (from the goal states' training positions for a state goal).
    fn draw_start(
        world: &World,
        area: &GoalArea,
        goal_states: &[u32],
        centroids: &[DVec2],
        settings: &RunSettings,
    ) -> Result<Pose, RunSetupError> {
        let points: Vec<DVec2> = goal_states
            .iter()
            .filter_map(|&g| centroids.get(g as usize).copied())
            .filter(|c| c.is_finite())
            .collect();
        let rule = StartRule::SingleRun {
            min_distance_cm: settings.min_start_distance_cm,
            draws: START_DRAWS,
        };
        let distance = area
            .distance_to(world, &points)
            .map_err(RunSetupError::Region)?;
        let starts =
            start_poses(world, distance, 1, rule, settings.seed).map_err(RunSetupError::Region)?;
        Ok(starts.first().map_or(world.start, |s| s.pose))
    }

    /// Records one sequence, updates the belief, takes the planned turn (avoidance may override
    /// it). Returns false when the run was already over.
    pub fn step(&mut self) -> Result<bool, NavError> {
        if self.is_done() {
            return Ok(false);
        }
        let Some((i, chosen)) = navigated_sequence(&mut self.explorer, &mut self.nav)? else {
            self.sequences = self.budget;
            return Ok(false);
        };
        self.sequences += 1;
        let meta = self.explorer.dataset().meta()[i].clone();
        self.requested_deg = self.nav.turn_deg(chosen);
        self.executed_deg = self
            .explorer
            .dataset()
            .actions
            .get(meta.action as usize)
            .and_then(|d| d.turn_deg)
            .map(|d| libm::round(d) as i32);
        self.avoided = meta.avoid;
        self.declared = self.nav.declares_arrival();
        self.reached = match self.area {
            GoalArea::State(s) => self.nav.nearest_state() == Some(s),
            _ => {
                let recent = self.explorer.params().steps as usize + 1;
                let mut reached = false;
                for q in self.explorer.trail().iter().rev().take(recent) {
                    if self.area.contains(self.explorer.world(), *q)? == Some(true) {
                        reached = true;
                        break;
                    }
                }
                reached
            }
        };
        Ok(true)
    }

    /// Whether the goal was reached, arrival declared or the budget spent.
    pub fn is_done(&self) -> bool {
        self.reached || self.declared || self.sequences >= self.budget
    }

    /// The run's status.
    pub fn status(&self) -> RunStatus {
        let believed = self.nav.most_likely_state();
        RunStatus {
            sequences: self.sequences,
            budget: self.budget,
            reached: self.reached,
            declared: self.declared,
            goal_belief: self.nav.goal_belief(),
            done: self.is_done(),
            believed_state: believed,
            believed_p: self
                .nav
                .belief()
                .get(believed as usize)
                .copied()
                .unwrap_or(0.0),
            nearest_state: self.nav.nearest_state(),
            expected_to_goal: self.nav.expected_sequences_to_goal(),
            requested_deg: self.requested_deg,
            executed_deg: self.executed_deg,
            avoided: self.avoided,
            goal_states: self.goal_states.clone(),
            bumps: self.explorer.stats().bumps,
        }
    }

    /// The belief over states.
    pub fn belief(&self) -> &[f64] {
        self.nav.belief()
    }

    /// Each state's mean training start position (NaN when unknown): where to draw the belief.
    pub fn centroids(&self) -> &[DVec2] {
        &self.centroids
    }

    pub fn area(&self) -> &GoalArea {
        &self.area
    }

    /// The simulated robot.
    pub fn explorer(&self) -> &Explorer<W> {
        &self.explorer
    }

    /// The number of states of the map.
    pub fn n_states(&self) -> u32 {
        self.n_states
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::{learn, LearnSettings};

    #[test]
    fn a_run_goes_sequence_by_sequence_reproducibly_and_refuses_bad_settings() {
        let world =
            World::from_json(include_str!("../../../worlds/corridors.json")).expect("world");
        let params = ExploreParams {
            sequences: 600,
            steps: 3,
            ..ExploreParams::default()
        };
        let mut explorer =
            Explorer::new(&world, RobotConfig::default(), params, 7).expect("explorer");
        explorer.run(|_, _| ());
        let data = explorer.dataset().clone();
        let learned = learn(&data, &LearnSettings::default()).expect("learn");
        let (map, assignments) = (&learned.map, &learned.assignments);
        let area = GoalArea::State(0);
        let settings = RunSettings {
            budget: 20,
            ..RunSettings::default()
        };
        let run = |area: GoalArea, settings: &RunSettings| {
            NavRun::new(
                &world,
                map,
                &data,
                assignments,
                area,
                RobotConfig::default(),
                settings,
            )
        };
        let mut a = run(area.clone(), &settings).expect("run");
        let mut steps = 0;
        while a.step().expect("step") {
            steps += 1;
        }
        let status = a.status();
        assert!(status.done);
        assert_eq!(status.sequences, steps);
        assert!(status.reached || steps == 20, "{status:?}");
        assert_eq!(status.goal_states, vec![0]);
        assert_eq!(a.centroids().len(), map.states.len());
        let mut b = run(area.clone(), &settings).expect("run");
        while b.step().expect("step") {}
        assert_eq!(b.status(), status, "the same seed gives the same run");
        assert_eq!(b.explorer().trail(), a.explorer().trail());
        let bad = RunSettings {
            budget: 0,
            ..RunSettings::default()
        };
        assert!(matches!(
            run(area.clone(), &bad),
            Err(RunSetupError::Budget(0))
        ));
        let nowhere = GoalArea::Disc {
            centre: DVec2::new(-5000.0, -5000.0),
            radius_cm: 60.0,
        };
        let e = run(nowhere, &settings).expect_err("nobody went there");
        assert!(
            e.to_string()
                .starts_with("no training sequence starts within 60 cm"),
            "{e}"
        );
        assert!(matches!(
            run(GoalArea::State(10_000), &settings),
            Err(RunSetupError::Goal(NavError::StateOutOfRange { .. }))
        ));
    }
}
