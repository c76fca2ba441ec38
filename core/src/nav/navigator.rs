//! The navigator: a plan and a belief together, driven one sequence at a time. This is the API a
//! robot loop (the simulator, the page's Navigate button, a real robot) calls:
//!
//! ```text
//! let mut nav = Navigator::new(&map, goal, NavSettings::default())?;
//! loop {
//!     let readings = record_one_sequence();          // m snapshots of r sonars, cm
//!     let action = nav.step(&readings)?;              // localise, then choose (an action id)
//!     let turn = nav.turn_deg(action);                // e.g. Some(30)
//!     let executed = turn_with_collision_avoidance(turn);
//!     nav.executed(executed_action_id, avoided)?;     // what collision avoidance did
//! }
//! ```

use super::belief::Belief;
use super::goal::Goal;
use super::history::{HistoryData, HistoryModel, HistoryParams};
use super::plan::{plan, plan_from_returns, Plan, PlanParams, PlannedPath, TrainingRun};
use super::NavError;
use crate::dataset::SequenceMeta;
use crate::learn::Map;
use crate::model::{check_range, BeliefParams, ObservationModel, TransitionModel};
use crate::rng::SimRng;

/// Fills `settings.plan.action_costs` from `turn_cost_per_90_deg` and the map's turns when
/// they are empty.
fn with_turn_costs(map: &Map, mut settings: NavSettings) -> Result<NavSettings, NavError> {
    check_range(
        "turn_cost_per_90_deg",
        settings.turn_cost_per_90_deg,
        0.0,
        f64::MAX,
        "a finite number >= 0",
    )?;
    if settings.plan.action_costs.is_empty() && settings.turn_cost_per_90_deg > 0.0 {
        settings.plan = settings
            .plan
            .with_turn_cost(settings.turn_cost_per_90_deg, |a| {
                map.layout.actions.get(a as usize).and_then(|d| d.turn_deg)
            });
    }
    Ok(settings)
}

/// The requested-turn model of a map's training data (see [`TransitionModel::from_requests`]).
pub fn requested_model(
    map: &Map,
    meta: &[SequenceMeta],
    assignments: &[u32],
    requests: &[u32],
) -> Result<(TransitionModel, Vec<f64>), NavError> {
    if meta.len() != assignments.len() {
        return Err(NavError::LengthMismatch {
            what: "assignments",
            expected: meta.len() as u64,
            found: assignments.len() as u64,
        });
    }
    let actions: Vec<u32> = meta.iter().map(|m| m.action).collect();
    let avoided: Vec<bool> = meta.iter().map(|m| m.avoid).collect();
    let episodes: Vec<u32> = meta.iter().map(|m| m.episode).collect();
    let members: Vec<f64> = map.states.iter().map(|s| f64::from(s.members)).collect();
    Ok(TransitionModel::from_requests(
        assignments,
        &actions,
        &avoided,
        &episodes,
        map.states.len(),
        map.graph.n_actions() as usize,
        requests,
        &members,
    )?)
}

/// How the navigator picks an action from what it believes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolicyKind {
    /// QMDP: minimise the belief-weighted expected sequences to the goal.
    Qmdp,
    /// The policy of the most probable state of the belief.
    MostLikely,
    /// The policy of the state nearest to the latest sequence (no memory, no belief).
    Nearest,
}

impl PolicyKind {
    pub fn name(&self) -> &'static str {
        match self {
            PolicyKind::Qmdp => "qmdp",
            PolicyKind::MostLikely => "most_likely",
            PolicyKind::Nearest => "nearest",
        }
    }
}

/// How the action values are computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Planner {
    /// Value iteration on the map's first-order model ([`plan`]).
    ValueIteration,
    /// One step of policy improvement over the exploration behaviour from the training
    /// trajectories' returns ([`plan_from_returns`]), capped at `horizon` sequences; needs the
    /// training data ([`Navigator::from_training`]), else value iteration is used.
    Returns { horizon: f64 },
}

/// Planner, filter and policy settings.
#[derive(Debug, Clone, PartialEq)]
pub struct NavSettings {
    pub plan: PlanParams,
    pub belief: BeliefParams,
    pub policy: PolicyKind,
    /// Default [`Planner::ValueIteration`].
    pub planner: Planner,
    /// Planning cost of a requested turn, sequences per 90° (see
    /// [`PlanParams::action_costs`]; used when those are empty). Default 6: with aliased
    /// states the first-order model cannot see the value of keeping a heading along a corridor,
    /// so a turn must promise to save that much to be taken (chosen among 0, 3, 6, 10 on one set
    /// of trial starts, see `docs/experiments.md`).
    pub turn_cost_per_90_deg: f64,
    /// Softmax temperature (sequences) of the action choice: an action is drawn with
    /// probability ∝ `exp(−(cost − min cost) / τ)`. 0 = always the cheapest (deterministic).
    /// With aliased states a deterministic memoryless policy can cycle forever between places
    /// that look alike (one of them near the goal); a little randomness breaks such cycles.
    pub action_temperature: f64,
    /// Seed of the softmax draws.
    pub seed: u64,
    /// Plan and localise on the map's states split by where the robot comes from
    /// ([`HistoryModel`]); needs the training data ([`Navigator::from_training`]) and value
    /// iteration. Default `None` (the map's own states).
    pub history: Option<HistoryParams>,
    /// Declare arrival, and stop, once the belief's goal mass ([`Navigator::goal_belief`])
    /// reaches this, in (0, 1]; `None`: never declare (the robot stops only on entering the goal,
    /// as before declaring existed). Default [`DEFAULT_DECLARE_THRESHOLD`].
    pub declare_threshold: Option<f64>,
}

/// The goal mass of the belief at which the robot declares arrival: 0.8, fixed by the reasoning
/// below before any declaration was measured.
///
/// - A false declaration is worse than waiting: it ends the trial as a failure (the robot stops
///   outside the goal), while one more sequence costs one sequence of a budget of 100. So the
///   robot should declare only when being at the goal is clearly more likely than not; 0.8 is
///   odds of 4 to 1.
/// - It must be reachable: the filter mixes 1 % of the state frequencies into every prediction
///   ([`BeliefParams::mix`]), so the mass on goal states tops out a little below 1, and states that
///   look alike share the mass among themselves. A threshold of 0.95 or more would be reached
///   only where a goal state is unlike every other state, which aliased maps rarely have.
/// - Goal states are states whose training sequences start mostly (at least half) inside the
///   goal ([`Goal::hardened`]), so even certainty of a goal state is not certainty of being
///   inside; precision below 0.8 is expected, and is what the declared-arrival figures measure.
pub const DEFAULT_DECLARE_THRESHOLD: f64 = 0.8;

impl Default for NavSettings {
    fn default() -> Self {
        Self {
            plan: PlanParams::default(),
            belief: BeliefParams::default(),
            policy: PolicyKind::Qmdp,
            planner: Planner::ValueIteration,
            turn_cost_per_90_deg: 6.0,
            action_temperature: 0.0,
            seed: 0,
            history: None,
            declare_threshold: Some(DEFAULT_DECLARE_THRESHOLD),
        }
    }
}

/// What happened after the latest sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    requested: u32,
    executed: u32,
    avoided: bool,
}

/// A plan plus a belief, stepped once per recorded sequence. Owns copies of what it needs from
/// the map, so it can live as long as the caller likes (for example behind a wasm handle).
///
/// Two transition models: the *executed-turn* counts of the map's graph predict the belief after
/// a turn (the executed turn is known), and the *requested-turn* model
/// ([`TransitionModel::from_requests`], when the training data are given) is what the planner
/// plans with, because collision avoidance is part of what happens when the robot asks for a turn.
#[derive(Debug, Clone)]
pub struct Navigator {
    map: Map,
    executed_model: TransitionModel,
    planning_model: TransitionModel,
    /// `c(s, a)`: chance a request goes through, `[s · A + a]`.
    clear: Option<Vec<f64>>,
    obs: ObservationModel,
    goal: Goal,
    plan: Plan,
    settings: NavSettings,
    belief: Belief,
    pending: Option<Pending>,
    last_scores: Vec<f64>,
    last_nearest: Option<u32>,
    steps: u32,
    rng: SimRng,
    /// With [`NavSettings::history`]: the split states (the plan and the belief are over them).
    history: Option<HistoryModel>,
    /// With a history split, the belief summed over each map state's split states.
    marginal: Vec<f64>,
}

impl Navigator {
    /// A navigator on the map alone: it plans with the executed-turn counts (as if every request
    /// went through) and takes no evidence from avoidance.
    pub fn new(map: &Map, goal: Goal, settings: NavSettings) -> Result<Navigator, NavError> {
        let model = TransitionModel::from_map(map)?;
        Self::with_models(map, model.clone(), model, None, goal, settings)
    }

    /// A navigator that also knows the training data (`meta` of the dataset the map was learned
    /// from and each sequence's state): it plans with the requested-turn model over
    /// `settings.plan.actions` and uses avoidance as evidence.
    pub fn from_training(
        map: &Map,
        meta: &[SequenceMeta],
        assignments: &[u32],
        goal: Goal,
        settings: NavSettings,
    ) -> Result<Navigator, NavError> {
        let settings = with_turn_costs(map, settings)?;
        let executed = TransitionModel::from_map(map)?;
        let (planning, clear) = requested_model(map, meta, assignments, &settings.plan.actions)?;
        let Planner::Returns { horizon } = settings.planner else {
            let Some(history) = settings.history else {
                return Self::with_models(map, executed, planning, Some(clear), goal, settings);
            };
            let actions: Vec<u32> = meta.iter().map(|m| m.action).collect();
            let avoided: Vec<bool> = meta.iter().map(|m| m.avoid).collect();
            let episodes: Vec<u32> = meta.iter().map(|m| m.episode).collect();
            let data = HistoryData {
                states: assignments,
                actions: &actions,
                avoided: &avoided,
                episodes: &episodes,
            };
            let model = HistoryModel::from_training(
                &data,
                map.states.len(),
                planning.n_actions(),
                &settings.plan.actions,
                &clear,
                history,
            )?;
            let first_order = NavSettings {
                history: None,
                ..settings.clone()
            };
            let mut nav =
                Self::with_models(map, executed, planning, Some(clear), goal, first_order)?;
            nav.plan = model.plan(&nav.goal, &nav.settings.plan)?;
            nav.settings.history = Some(history);
            nav.history = Some(model);
            nav.reset();
            return Ok(nav);
        };
        if settings.history.is_some() {
            return Err(NavError::Invalid {
                field: "history",
                expected: "value iteration (the returns planner has no history split)",
                found: "a history split".into(),
            });
        }
        let derived: Vec<bool>;
        let in_goal = match goal.training_inside() {
            Some(flags) if flags.len() == meta.len() => flags,
            _ => {
                derived = assignments
                    .iter()
                    .map(|&s| goal.weights().get(s as usize).is_some_and(|w| *w >= 0.5))
                    .collect();
                &derived
            }
        };
        let actions: Vec<u32> = meta.iter().map(|m| m.action).collect();
        let avoided: Vec<bool> = meta.iter().map(|m| m.avoid).collect();
        let episodes: Vec<u32> = meta.iter().map(|m| m.episode).collect();
        let run = TrainingRun {
            states: assignments,
            actions: &actions,
            avoided: &avoided,
            episodes: &episodes,
            in_goal,
        };
        let plan = plan_from_returns(
            &run,
            map.states.len(),
            planning.n_actions(),
            &settings.plan,
            &clear,
            &goal,
            horizon,
        )?;
        Self::with_plan(map, executed, planning, Some(clear), goal, plan, settings)
    }

    /// A navigator from explicit models over the map's states (for example counts refined by
    /// [`baum_welch`](crate::model::baum_welch)); `clear` as returned by
    /// [`TransitionModel::from_requests`].
    pub fn with_models(
        map: &Map,
        executed_model: TransitionModel,
        planning_model: TransitionModel,
        clear: Option<Vec<f64>>,
        goal: Goal,
        settings: NavSettings,
    ) -> Result<Navigator, NavError> {
        let settings = with_turn_costs(map, settings)?;
        if settings.history.is_some() {
            return Err(NavError::Invalid {
                field: "history",
                expected: "none here (a history split needs Navigator::from_training)",
                found: "a history split".into(),
            });
        }
        settings.belief.check()?;
        check_range(
            "action_temperature",
            settings.action_temperature,
            0.0,
            f64::MAX,
            "a finite number >= 0",
        )?;
        let n = map.states.len();
        for found in [
            executed_model.n_states(),
            planning_model.n_states(),
            goal.n_states(),
        ] {
            if found != n {
                return Err(NavError::LengthMismatch {
                    what: "states of the models and the goal",
                    expected: n as u64,
                    found: found as u64,
                });
            }
        }
        if let Some(c) = &clear {
            if c.len() != n * planning_model.n_actions() {
                return Err(NavError::LengthMismatch {
                    what: "request success probabilities",
                    expected: (n * planning_model.n_actions()) as u64,
                    found: c.len() as u64,
                });
            }
        }
        for &a in &settings.plan.actions {
            let known = map
                .layout
                .actions
                .get(a as usize)
                .is_some_and(|d| d.turn_deg.is_some());
            if !known {
                return Err(NavError::ActionOutOfRange {
                    action: a,
                    n_actions: map.layout.actions.len() as u32,
                });
            }
        }
        let plan = plan(&planning_model, &goal, &settings.plan)?;
        Self::with_plan(
            map,
            executed_model,
            planning_model,
            clear,
            goal,
            plan,
            settings,
        )
    }

    /// A navigator with a plan made elsewhere (its actions must be in the map's table).
    pub fn with_plan(
        map: &Map,
        executed_model: TransitionModel,
        planning_model: TransitionModel,
        clear: Option<Vec<f64>>,
        goal: Goal,
        plan: Plan,
        settings: NavSettings,
    ) -> Result<Navigator, NavError> {
        if let Some(t) = settings.declare_threshold {
            if !(t > 0.0 && t <= 1.0) {
                return Err(NavError::Invalid {
                    field: "declare_threshold",
                    expected: "a number in (0, 1], or none to never declare",
                    found: t.to_string(),
                });
            }
        }
        let obs = ObservationModel::from_map(map, settings.belief.sigma_floor)?;
        let belief = Belief::new(executed_model.prior());
        let rng = SimRng::seed_from_u64(settings.seed);
        Ok(Navigator {
            rng,
            map: map.clone(),
            executed_model,
            planning_model,
            clear,
            obs,
            goal,
            plan,
            settings,
            belief,
            pending: None,
            last_scores: Vec::new(),
            last_nearest: None,
            steps: 0,
            history: None,
            marginal: Vec::new(),
        })
    }

    /// Forget the belief and the last action (a new trial, or the robot was carried away). The
    /// softmax stream goes on (reseed with [`reseed`](Self::reseed) for a fixed stream per trial).
    pub fn reset(&mut self) {
        self.belief = match &self.history {
            Some(h) => h.initial_belief(self.executed_model.prior()),
            None => Belief::new(self.executed_model.prior()),
        };
        if let Some(h) = &self.history {
            self.marginal = h.marginal(self.belief.probabilities());
        }
        self.pending = None;
        self.last_scores.clear();
        self.last_nearest = None;
        self.steps = 0;
    }

    /// Restart the softmax draws from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = SimRng::seed_from_u64(seed);
    }

    /// Localise with a new sequence (readings in cm, snapshot-major, `r · m` values): weigh the
    /// belief by whether avoidance overrode the last request, predict with the turn executed
    /// since the previous sequence, then correct with this one.
    pub fn observe(&mut self, readings_cm: &[f64]) -> Result<(), NavError> {
        let x = self.map.scores(readings_cm)?;
        if let Some(p) = self.pending.take() {
            if let (Some(clear), true) = (&self.clear, self.settings.belief.avoidance_evidence) {
                let na = self.planning_model.n_actions();
                let a = p.requested as usize;
                let likelihood: Vec<f64> = (0..self.map.states.len())
                    .map(|s| {
                        let c = clear[s * na + a].clamp(0.02, 0.98);
                        if p.avoided {
                            1.0 - c
                        } else {
                            c
                        }
                    })
                    .collect();
                match &self.history {
                    Some(h) => self.belief.weigh(&h.expand(&likelihood)),
                    None => self.belief.weigh(&likelihood),
                }
            }
            match &self.history {
                Some(h) => h.predict(
                    &mut self.belief,
                    &self.executed_model,
                    p.executed,
                    &self.settings.belief,
                ),
                None => {
                    self.belief
                        .predict(&self.executed_model, p.executed, &self.settings.belief)
                }
            }
        }
        let mut ll = self.obs.log_likelihoods(&x);
        if let Some(h) = &self.history {
            ll = h.expand(&ll);
        }
        self.belief.correct(&ll, self.settings.belief.temperature);
        if let Some(h) = &self.history {
            self.marginal = h.marginal(self.belief.probabilities());
        }
        self.last_nearest = Some(self.obs.nearest(&x) as u32);
        self.last_scores = x;
        self.steps += 1;
        Ok(())
    }

    /// The expected sequences to the goal of each of the plan's actions, as the policy sees
    /// them now (QMDP: belief-weighted; otherwise `Q` of the chosen state).
    pub fn action_costs(&self) -> Vec<f64> {
        match self.settings.policy {
            PolicyKind::Qmdp => self.plan.qmdp_costs(self.belief.probabilities()),
            PolicyKind::MostLikely => self.plan.state_costs(self.belief.most_likely() as usize),
            PolicyKind::Nearest => {
                let s = self
                    .last_nearest
                    .unwrap_or_else(|| self.belief.most_likely());
                self.plan.state_costs(s as usize)
            }
        }
    }

    /// The action id the policy chooses now (after [`observe`](Self::observe)): the cheapest,
    /// or a softmax draw when `action_temperature > 0`.
    pub fn choose(&mut self) -> u32 {
        let costs = self.action_costs();
        let actions = self.plan.actions();
        let tau = self.settings.action_temperature;
        let j = if tau > 0.0 {
            let best = costs.iter().copied().fold(f64::INFINITY, f64::min);
            let weights: Vec<f64> = costs.iter().map(|c| libm::exp(-(c - best) / tau)).collect();
            let total: f64 = weights.iter().sum();
            let mut u = self.rng.uniform() * total;
            let mut pick = weights.len().saturating_sub(1);
            for (i, w) in weights.iter().enumerate() {
                if u < *w {
                    pick = i;
                    break;
                }
                u -= w;
            }
            pick
        } else {
            Plan::cheapest(&costs)
        };
        actions.get(j).copied().unwrap_or(0)
    }

    /// [`observe`](Self::observe) then [`choose`](Self::choose); the chosen action is assumed
    /// executed as requested unless [`executed`](Self::executed) says otherwise before the next
    /// step.
    pub fn step(&mut self, readings_cm: &[f64]) -> Result<u32, NavError> {
        self.observe(readings_cm)?;
        let a = self.choose();
        self.pending = Some(Pending {
            requested: a,
            executed: a,
            avoided: false,
        });
        Ok(a)
    }

    /// The action actually executed after the latest sequence, and whether collision avoidance
    /// replaced the requested one.
    pub fn executed(&mut self, action: u32, avoided: bool) -> Result<(), NavError> {
        if action as usize >= self.executed_model.n_actions() {
            return Err(NavError::ActionOutOfRange {
                action,
                n_actions: self.executed_model.n_actions() as u32,
            });
        }
        let requested = self.pending.map_or(action, |p| p.requested);
        self.pending = Some(Pending {
            requested,
            executed: action,
            avoided,
        });
        Ok(())
    }

    /// The turn (degrees, counter-clockwise) of an action id, from the map's action table.
    pub fn turn_deg(&self, action: u32) -> Option<i32> {
        self.map
            .layout
            .actions
            .get(action as usize)
            .and_then(|d| d.turn_deg)
            .map(|d| libm::round(d) as i32)
    }

    /// The current belief over states (with a history split: summed over each state's split
    /// states).
    pub fn belief(&self) -> &[f64] {
        if self.history.is_some() {
            &self.marginal
        } else {
            self.belief.probabilities()
        }
    }

    /// The belief's mass on the goal, `Σ_s b(s) g(s)` over the map's states (the mass on the goal
    /// states for a hardened goal).
    pub fn goal_belief(&self) -> f64 {
        self.belief()
            .iter()
            .zip(self.goal.weights())
            .map(|(b, g)| b * g)
            .sum()
    }

    /// Whether the robot declares arrival now: it has observed a sequence since the last reset
    /// and the goal mass of its belief has reached [`NavSettings::declare_threshold`].
    pub fn declares_arrival(&self) -> bool {
        self.steps > 0
            && self
                .settings
                .declare_threshold
                .is_some_and(|t| self.goal_belief() >= t)
    }

    /// The most probable state of the belief (of [`belief`](Self::belief)).
    pub fn most_likely_state(&self) -> u32 {
        if self.history.is_some() {
            Belief::new(&self.marginal).most_likely()
        } else {
            self.belief.most_likely()
        }
    }

    /// With a history split, the split states the plan and the belief are over.
    pub fn history(&self) -> Option<&HistoryModel> {
        self.history.as_ref()
    }

    /// The state nearest the latest sequence, if any was observed.
    pub fn nearest_state(&self) -> Option<u32> {
        self.last_nearest
    }

    /// The belief-weighted expected sequences to the goal, `Σ_s b(s) V(s)` (over split states
    /// with a history split).
    pub fn expected_sequences_to_goal(&self) -> f64 {
        self.belief
            .probabilities()
            .iter()
            .zip(self.plan.values())
            .map(|(b, v)| b * v)
            .sum()
    }

    /// The most probable path from the most probable state to a state of goal weight at least
    /// half the largest (with a history split, under the policy of the states' roots, i.e. with
    /// an unknown history).
    pub fn planned_path(&self) -> Option<PlannedPath> {
        self.plan.most_probable_path(
            &self.planning_model,
            self.most_likely_state(),
            0.5 * self.goal.max_weight(),
        )
    }

    /// Sequences observed since the start or the last reset.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    pub fn goal(&self) -> &Goal {
        &self.goal
    }

    /// The executed-turn model (belief prediction).
    pub fn executed_model(&self) -> &TransitionModel {
        &self.executed_model
    }

    /// The model the plan was made on.
    pub fn planning_model(&self) -> &TransitionModel {
        &self.planning_model
    }

    pub fn observation_model(&self) -> &ObservationModel {
        &self.obs
    }

    pub fn settings(&self) -> &NavSettings {
        &self.settings
    }

    /// The latest sequence's scores.
    pub fn last_scores(&self) -> &[f64] {
        &self.last_scores
    }
}
