//! Navigation on the learned map: goals, planning on the learned MDP, localisation with a belief
//! over states, and navigation trials in the simulator (the paper's claim that the map is
//! "directly usable for navigation", measured).
//!
//! ```text
//! Map (states + TransitionGraph) ─> model::TransitionModel ─┐
//! goal::Goal (a state, states, or a labelled region) ───────┴─ plan::plan ─> Plan (V, Q, policy)
//! sequence readings ─ Map::scores ─ model::ObservationModel ─> belief::Belief (predict, correct)
//! navigator::Navigator = Plan + Belief: one call per sequence, returns the action to take
//! area::GoalArea (region, disc, state) ─> Goal; area::start_poses: starts away from the goal
//! trial::run_trials: start poses ≥ 3 m from the goal, the robot drives until it is inside
//! run::NavRun: one run the page animates, sequence by sequence
//! wall::WallFollower: the right-hand wall-following baseline (sonar only, no map)
//! ```
//!
//! ## The model the robot plans and localises with
//! - **Transitions.** Two sets of counts over the map's states. The *executed-turn* counts
//!   `n(s, e, s')` of the map's graph (a sequence in `s`, the turn `e` actually executed, the next
//!   sequence in `s'`) predict the belief, since the robot knows what it executed. The
//!   *requested-turn* counts
//!   ([`TransitionModel::from_requests`](crate::model::TransitionModel::from_requests), from the
//!   training data) are what the planner plans with: the robot can only ask for a turn, and
//!   collision avoidance may override it. Planning adds one virtual outcome, *unexplored*, with
//!   `β` pseudo-counts per row
//!   (`P(unexplored | s, a) = β / (n(s, a) + β)`); an unexplored outcome costs as much as giving up
//!   (`give_up_cost`, default the budget of 100 sequences). So a pair never tried is not assumed
//!   safe, and a pair tried once is trusted less than one tried 50 times. Localisation predicts
//!   with rows smoothed towards the state frequencies (`(n(s, a, s') + α π(s')) / (n(s, a) + α)`;
//!   an unknown row predicts `π`), and weighs the belief by whether avoidance overrode the
//!   request (`P(overridden | s, a)` from the same training data).
//! - **Observations.** The likelihood of a sequence with scores `x` in state `s` is an isotropic
//!   Gaussian around the state's centre with `σ_s = spread_s / √k` (the clustering's RMS distance
//!   of the members to the centre, shared out over the `k` score dimensions), floored at a
//!   fraction of the median `σ` so a tight little cluster does not swallow the belief.
//! - **Goal.** A weight `g(s) ∈ [0, 1]` per state: the probability that being in state `s` means
//!   being at the goal (1 for goal states; for a region, the fraction of the state's training
//!   sequences that start inside it, usually [hardened](Goal::hardened) to the states with at
//!   least half).
//! - **Value.** Expected sequences to the goal, `V(s) = (1 − g(s)) · min(L, min_a Q(s, a))` with
//!   `Q(s, a) = 1 + c(a) + Σ_s' P(s' | s, a) V(s') + P(unexplored | s, a) · L` (value iteration),
//!   where `c(a)` is a cost per degree of requested turn ([`NavSettings::turn_cost_per_90_deg`],
//!   default 6 sequences per 90°; see `docs/experiments.md` for why aliased states need it).
//! - **History split** (opt-in, [`NavSettings::history`]): plan and localise on the map's states
//!   split by the previous state and turn, backed off to the map's own rows
//!   ([`history`]; against perceptual aliasing).
//! - **Acting.** QMDP: the action minimising `Σ_s b(s) (1 − g(s)) Q(s, a)` for the belief `b`;
//!   or, for comparison, the policy of the most likely or the single nearest state.
//!
//! Measured in `docs/experiments.md` (`sonarmap navigate`, `sonarmap sweep`).

pub mod area;
pub mod belief;
pub mod experiment;
pub mod goal;
pub mod history;
pub mod navigator;
pub mod plan;
pub mod run;
pub mod trial;
pub mod wall;

pub use area::{GoalArea, StartRule, TrialStart};
pub use belief::Belief;
pub use goal::{Goal, RegionGoal};
pub use history::{HistoryModel, HistoryParams};
pub use navigator::{NavSettings, Navigator, Planner, PolicyKind, DEFAULT_DECLARE_THRESHOLD};
pub use plan::{plan, plan_from_returns, Plan, PlanParams, PlannedPath, TrainingRun};
pub use trial::{
    run_trials, wilson_interval, Controller, Declaration, DeclarationSummary, TrialOutcome,
    TrialParams, TrialSummary,
};
pub use wall::{WallFollower, WallParams};

use crate::explore::ExploreError;
use crate::learn::MapError;
use crate::model::ModelError;
use thiserror::Error;

/// Errors of planning, localisation and navigation trials.
#[derive(Debug, Error)]
pub enum NavError {
    /// A state id outside the map.
    #[error("state {state} is not in the map ({n_states} states)")]
    StateOutOfRange { state: u32, n_states: u32 },
    /// An action id outside the map's action table.
    #[error("action {action} is not in the map's action table ({n_actions} actions)")]
    ActionOutOfRange { action: u32, n_actions: u32 },
    /// A goal without any state (or all weights zero).
    #[error("the goal has no state")]
    EmptyGoal,
    /// No region of the world has the label.
    #[error("goal region {label:?}: the world has no region with that label (it has: {known})")]
    UnknownRegion { label: String, known: String },
    /// `LABEL#i` with `i` past the regions of that label.
    #[error("goal region {label:?}#{index}: the world has only {count} regions with that label")]
    RegionIndex {
        label: String,
        index: u32,
        count: u32,
    },
    /// A goal region spec that does not parse.
    #[error("goal region {spec:?}: expected LABEL or LABEL#INDEX")]
    BadRegionSpec { spec: String },
    /// No training sequence starts inside the goal region.
    #[error("goal region {label:?}: no training sequence starts there, so no state leads to it")]
    GoalNotVisited { label: String },
    /// Per-sequence inputs of different lengths.
    #[error("{what}: {found} values for {expected} sequences")]
    LengthMismatch {
        what: &'static str,
        expected: u64,
        found: u64,
    },
    /// The map and the robot or data disagree on the layout.
    #[error("the map expects {what} {expected}, found {found}")]
    LayoutMismatch {
        what: &'static str,
        expected: String,
        found: String,
    },
    /// A parameter outside its range.
    #[error("{field}: expected {expected}, found {found}")]
    Invalid {
        field: &'static str,
        expected: &'static str,
        found: String,
    },
    /// Rejection sampling of start poses failed.
    #[error(
        "no free start position at least {min_distance_cm} cm from the goal in {attempts} draws"
    )]
    NoStartPose { min_distance_cm: f64, attempts: u32 },
    /// A disc goal around a point that is not two finite numbers.
    #[error("point must be two finite numbers (cm)")]
    BadGoalPoint,
    /// A disc goal of a radius that is not a positive number.
    #[error("radius_cm must be a positive number, found {radius_cm}")]
    BadGoalRadius { radius_cm: f64 },
    /// No training sequence starts within the disc goal.
    #[error(
        "no training sequence starts within {radius_cm} cm of ({x:.0}, {y:.0}): pick a place the \
         robot explored"
    )]
    DiscNotVisited { x: f64, y: f64, radius_cm: f64 },
    #[error(transparent)]
    Map(#[from] MapError),
    #[error(transparent)]
    Explore(#[from] ExploreError),
}

impl From<ModelError> for NavError {
    /// The model's errors are navigation's errors of the same name (same message).
    fn from(e: ModelError) -> NavError {
        match e {
            ModelError::StateOutOfRange { state, n_states } => {
                NavError::StateOutOfRange { state, n_states }
            }
            ModelError::ActionOutOfRange { action, n_actions } => {
                NavError::ActionOutOfRange { action, n_actions }
            }
            ModelError::LengthMismatch {
                what,
                expected,
                found,
            } => NavError::LengthMismatch {
                what,
                expected,
                found,
            },
            ModelError::Invalid {
                field,
                expected,
                found,
            } => NavError::Invalid {
                field,
                expected,
                found,
            },
            ModelError::Map(e) => NavError::Map(e),
        }
    }
}
