//! Navigation in the page: the simulated robot goes to a goal on the learned map, one sequence
//! per step, localising with a belief over states (the same [`Navigator`] as `sonarmap
//! navigate`).
//!
//! A goal is a state of the map (success when the latest sequence is classified as that state)
//! or a point of the world (its states are those whose training sequences mostly start within
//! `radius_cm` of it; success when the robot's true position comes within `radius_cm`).

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::{pose_of, trail_of, DatasetHandle, ExploreSettings};
use crate::learn::MapHandle;
use crate::world::{from_plain, lend, to_plain, WorldHandle};
use serde::{Deserialize, Serialize};
use sonarmap_core::dataset::Dataset;
use sonarmap_core::explore::Explorer;
use sonarmap_core::geom::DVec2;
use sonarmap_core::learn::Map;
use sonarmap_core::nav::goal::DEFAULT_GOAL_THRESHOLD;
use sonarmap_core::nav::trial::{navigated_sequence, DEFAULT_TRIAL_SEED};
use sonarmap_core::nav::{Goal, NavSettings, Navigator, TrialParams};
use sonarmap_core::rng::SimRng;
use sonarmap_core::robot::Pose;
use wasm_bindgen::prelude::*;

/// What to go to (a plain JS object: `{state: 12}` or `{point: [x_cm, y_cm]}`, optional
/// `radius_cm`, default 60).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalSpec {
    #[serde(default)]
    state: Option<u32>,
    #[serde(default)]
    point: Option<[f64; 2]>,
    #[serde(default = "default_radius")]
    radius_cm: f64,
}

fn default_radius() -> f64 {
    60.0
}

/// Run options: `{start: [x_cm, y_cm, heading_deg], budget: 100, seed: 1, turn_cost: 6,
/// min_start_distance_cm: 300}` (without `start`, a random free pose at least that far from the
/// goal);
/// `explore` is the page's exploration settings object (sonar model; steps and step length are
/// taken from the dataset the map was learned from).
#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RunSpec {
    start: Option<[f64; 3]>,
    budget: u32,
    seed: u64,
    turn_cost: f64,
    min_start_distance_cm: f64,
    explore: Option<serde_json::Value>,
}

impl Default for RunSpec {
    fn default() -> Self {
        let trials = TrialParams::default();
        RunSpec {
            start: None,
            budget: trials.budget,
            seed: DEFAULT_TRIAL_SEED,
            turn_cost: NavSettings::default().turn_cost_per_90_deg,
            min_start_distance_cm: trials.min_start_distance_cm,
            explore: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    State(u32),
    Point(DVec2, f64),
}

/// The state of a run after a step, for the page.
#[derive(Serialize)]
struct Status {
    sequences: u32,
    budget: u32,
    reached: bool,
    /// The run is over (reached, or the budget is spent).
    done: bool,
    /// The most probable state and its probability.
    believed_state: u32,
    believed_p: f64,
    /// The state the latest sequence is nearest to.
    nearest_state: Option<u32>,
    /// Expected sequences to the goal under the current belief.
    expected_to_goal: f64,
    /// The last turn asked for and whether avoidance replaced it.
    requested_deg: Option<i32>,
    executed_deg: Option<i32>,
    avoided: bool,
    goal_states: Vec<u32>,
    bumps: u64,
}

/// A navigation run (`NavRun` in JS).
#[wasm_bindgen(js_name = NavRun)]
#[derive(Debug)]
pub struct NavRunHandle {
    explorer: Explorer<'static>,
    nav: Navigator,
    map: Map,
    target: Target,
    goal_states: Vec<u32>,
    budget: u32,
    sequences: u32,
    reached: bool,
    requested_deg: Option<i32>,
    executed_deg: Option<i32>,
    avoided: bool,
    /// Mean start position of each state's training sequences (NaN when unknown).
    centroids: Vec<DVec2>,
}

/// Each state's training sequences' start positions: `(sum, count)` per state.
fn state_positions(map: &Map, dataset: &Dataset, assignments: &[u32]) -> Vec<(DVec2, u32)> {
    let mut acc = vec![(DVec2::ZERO, 0u32); map.states.len()];
    for (m, &s) in dataset.meta().iter().zip(assignments) {
        if let (Some(p), Some(slot)) = (m.start_pose, acc.get_mut(s as usize)) {
            slot.0 += p.position();
            slot.1 += 1;
        }
    }
    acc
}

#[wasm_bindgen(js_class = NavRun)]
impl NavRunHandle {
    /// Set up a run on `world` with `map` (which must carry the assignments of `dataset`, the
    /// data it was learned from), towards `goal`, with `options` (see the module docs). Throws,
    /// naming what is wrong: no assignments, a goal no training sequence reached, a bad option.
    #[wasm_bindgen(constructor)]
    pub fn new(
        world: &WorldHandle,
        map: &MapHandle,
        dataset: &DatasetHandle,
        goal: JsValue,
        options: JsValue,
    ) -> JsResult<NavRunHandle> {
        let goal: GoalSpec = from_plain(&goal, "navigation goal")?;
        let run: RunSpec = if options.is_undefined() || options.is_null() {
            RunSpec::default()
        } else {
            from_plain(&options, "navigation options")?
        };
        if run.budget == 0 || run.budget > 10_000 {
            return Err(invalid(format!(
                "navigation options: budget must be 1 to 10000 sequences, found {}",
                run.budget
            )));
        }
        if !(run.turn_cost.is_finite() && run.turn_cost >= 0.0) {
            return Err(invalid(format!(
                "navigation options: turn_cost must be a number >= 0, found {}",
                run.turn_cost
            )));
        }
        let m = &map.map;
        let data = &dataset.dataset;
        let assignments = map.assignments.as_deref().ok_or_else(|| {
            invalid(
                "navigation needs the map learned from the current dataset (learn the map again)",
            )
        })?;
        if assignments.len() != data.len() {
            return Err(invalid(format!(
                "the map's {} assignments do not match the dataset's {} sequences (learn the map again)",
                assignments.len(),
                data.len()
            )));
        }
        let n_states = m.states.len() as u32;
        let positions = state_positions(m, data, assignments);
        let centroids: Vec<DVec2> = positions
            .iter()
            .map(|&(sum, n)| if n == 0 { DVec2::NAN } else { sum / n as f64 })
            .collect();
        let (target, core_goal) = match (goal.state, goal.point) {
            (Some(s), None) => (Target::State(s), Goal::state(n_states, s).js("goal")?),
            (None, Some([x, y])) => {
                if !(x.is_finite() && y.is_finite()) {
                    return Err(invalid(
                        "navigation goal: point must be two finite numbers (cm)",
                    ));
                }
                if !(goal.radius_cm.is_finite() && goal.radius_cm > 0.0) {
                    return Err(invalid(format!(
                        "navigation goal: radius_cm must be a positive number, found {}",
                        goal.radius_cm
                    )));
                }
                let p = DVec2::new(x, y);
                let mut inside = vec![0u32; n_states as usize];
                let mut total = vec![0u32; n_states as usize];
                for (meta, &s) in data.meta().iter().zip(assignments) {
                    let Some(start) = meta.start_pose else {
                        continue;
                    };
                    if let Some(t) = total.get_mut(s as usize) {
                        *t += 1;
                        if start.position().distance(p) <= goal.radius_cm {
                            inside[s as usize] += 1;
                        }
                    }
                }
                let weights: Vec<f64> = inside
                    .iter()
                    .zip(&total)
                    .map(|(&i, &t)| {
                        if t == 0 {
                            0.0
                        } else {
                            f64::from(i) / f64::from(t)
                        }
                    })
                    .collect();
                if !weights.iter().any(|&w| w > 0.0) {
                    return Err(invalid(format!(
                        "no training sequence starts within {} cm of ({x:.0}, {y:.0}): pick a place the robot explored",
                        goal.radius_cm
                    )));
                }
                let g = Goal::from_weights(weights)
                    .js("goal")?
                    .hardened(DEFAULT_GOAL_THRESHOLD);
                (Target::Point(p, goal.radius_cm), g)
            }
            _ => {
                return Err(invalid(
                    "navigation goal: give exactly one of {state: id} or {point: [x, y]}",
                ))
            }
        };
        let goal_states = core_goal.states_at_least(DEFAULT_GOAL_THRESHOLD);
        let settings = NavSettings {
            turn_cost_per_90_deg: run.turn_cost,
            seed: run.seed,
            ..NavSettings::default()
        };
        let nav = Navigator::from_training(m, data.meta(), assignments, core_goal, settings)
            .js("planning")?;
        // The robot as in the page's exploration settings, with the dataset's sequence layout.
        let mut explore: ExploreSettings = match &run.explore {
            Some(v) => serde_json::from_value(v.clone())
                .map_err(|e| invalid(format!("navigation options: explore: {e}")))?,
            None => ExploreSettings::default(),
        };
        explore.steps = data.steps;
        explore.step_cm = data.step_cm;
        explore.sequences = run.budget;
        explore.episodes = 1;
        explore.seed = run.seed;
        let (config, params) = explore.split();
        let mut explorer =
            Explorer::new(lend(&world.world), config, params, run.seed).js("navigation robot")?;
        let start = match run.start {
            Some([x, y, h]) => {
                if !(x.is_finite() && y.is_finite() && h.is_finite()) {
                    return Err(invalid(
                        "navigation options: start must be [x_cm, y_cm, heading_deg] numbers",
                    ));
                }
                Pose::new(x, y, h.to_radians())
            }
            None => {
                // Like `sonarmap navigate`'s trials: a random free pose at least
                // `min_start_distance_cm` from the goal (the farthest of 200 draws otherwise).
                let goal_points: Vec<DVec2> = match target {
                    Target::Point(p, _) => vec![p],
                    Target::State(_) => goal_states
                        .iter()
                        .filter_map(|&g| centroids.get(g as usize).copied())
                        .filter(|c| c.is_finite())
                        .collect(),
                };
                let mut rng = SimRng::seed_from_u64(run.seed ^ 0x57a7_7105);
                let mut best: Option<(f64, DVec2)> = None;
                for _ in 0..200 {
                    let clearance = world.world.body_radius_cm()
                        + sonarmap_core::explore::AvoidParams::default().margin_cm;
                    let Some(p) = sonarmap_core::explore::sample_clear_point(
                        &world.world,
                        &mut rng,
                        clearance,
                    ) else {
                        break;
                    };
                    let d = goal_points
                        .iter()
                        .map(|g| g.distance(p))
                        .fold(f64::INFINITY, f64::min);
                    if best.is_none_or(|(bd, _)| d > bd) {
                        best = Some((d, p));
                    }
                    if d >= run.min_start_distance_cm {
                        break;
                    }
                }
                let p = best.map_or(world.world.start.position(), |(_, p)| p);
                let heading = rng.uniform_range(-std::f64::consts::PI, std::f64::consts::PI);
                Pose::new(p.x, p.y, heading)
            }
        };
        explorer.set_pose(start);
        let reached =
            matches!(target, Target::Point(p, r) if explorer.pose().position().distance(p) <= r);
        Ok(NavRunHandle {
            explorer,
            nav,
            map: m.clone(),
            target,
            goal_states,
            budget: run.budget,
            sequences: 0,
            reached,
            requested_deg: None,
            executed_deg: None,
            avoided: false,
            centroids,
        })
    }

    /// Record one sequence, update the belief, take the planned turn (avoidance may override it).
    /// Returns false when the run was already over.
    pub fn step(&mut self) -> JsResult<bool> {
        if self.is_done() {
            return Ok(false);
        }
        let step = navigated_sequence(&mut self.explorer, &mut self.nav)
            .map_err(|e| invalid(format!("navigation: {e}")))?;
        let Some((i, chosen)) = step else {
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
            .map(|d| d.round() as i32);
        self.avoided = meta.avoid;
        self.reached = match self.target {
            Target::Point(p, r) => self
                .explorer
                .trail()
                .iter()
                .rev()
                .take(self.explorer.params().steps as usize + 1)
                .any(|q| q.distance(p) <= r),
            Target::State(s) => self.nav.nearest_state() == Some(s),
        };
        Ok(true)
    }

    /// Whether the goal was reached or the budget spent.
    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.is_done()
    }

    /// The run's status (see the fields in the source: sequences, reached, believed state, ...).
    pub fn status(&self) -> JsResult<JsValue> {
        let belief = self.nav.belief();
        let believed = self.nav.most_likely_state();
        to_plain(&Status {
            sequences: self.sequences,
            budget: self.budget,
            reached: self.reached,
            done: self.is_done(),
            believed_state: believed,
            believed_p: belief.get(believed as usize).copied().unwrap_or(0.0),
            nearest_state: self.nav.nearest_state(),
            expected_to_goal: self.nav.expected_sequences_to_goal(),
            requested_deg: self.requested_deg,
            executed_deg: self.executed_deg,
            avoided: self.avoided,
            goal_states: self.goal_states.clone(),
            bumps: self.explorer.stats().bumps,
        })
    }

    /// The belief over states.
    pub fn belief(&self) -> Vec<f64> {
        self.nav.belief().to_vec()
    }

    /// Each state's mean training start position `[x0, y0, x1, y1, ...]` (NaN when unknown):
    /// where the page draws the belief.
    pub fn centroids(&self) -> Vec<f64> {
        self.centroids.iter().flat_map(|p| [p.x, p.y]).collect()
    }

    /// The goal point and radius `[x, y, r]`, or empty for a state goal.
    #[wasm_bindgen(js_name = goalPoint)]
    pub fn goal_point(&self) -> Vec<f64> {
        match self.target {
            Target::Point(p, r) => vec![p.x, p.y, r],
            Target::State(_) => Vec::new(),
        }
    }

    /// `[x_cm, y_cm, heading_deg]`.
    pub fn pose(&self) -> Vec<f64> {
        pose_of(&self.explorer)
    }

    /// The latest scan, cm per sensor.
    #[wasm_bindgen(js_name = lastScan)]
    pub fn last_scan(&self) -> Vec<f64> {
        self.explorer.last_scan().to_vec()
    }

    /// The path so far as `[x0, y0, x1, y1, ...]`.
    pub fn trail(&self) -> Vec<f64> {
        trail_of(&self.explorer)
    }

    /// The number of states of the map.
    #[wasm_bindgen(getter)]
    pub fn states(&self) -> u32 {
        self.map.states.len() as u32
    }
}

impl NavRunHandle {
    fn is_done(&self) -> bool {
        self.reached || self.sequences >= self.budget
    }

    pub(crate) fn inner(&self) -> &Explorer<'static> {
        &self.explorer
    }
}
