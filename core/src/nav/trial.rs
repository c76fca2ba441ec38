//! Navigation trials in the simulator: random free start poses at least `min_start_distance_cm`
//! from the goal region, then the robot records a sequence, the controller picks the turn, the
//! same sonar-only collision avoidance as in exploration overrides a blocked turn, and so on until
//! the robot's true position is inside a goal polygon (success; checked at every snapshot and
//! after every turn) or the budget of sequences runs out.
//!
//! Every controller sees the same start poses and the same per-trial simulator seeds (common
//! random numbers), so differences between controllers are not differences of luck in the
//! starts.

use super::area::StartRule;
use super::goal::{distance_to_any, inside_any, RegionGoal};
use super::navigator::Navigator;
use super::wall::WallFollower;
use super::NavError;
use crate::explore::{ExploreParams, Explorer, RobotConfig};
use crate::learn::Map;
use crate::model::check_range;
use crate::robot::Pose;
use crate::world::World;
use std::borrow::Borrow;

/// Who chooses the turn after each sequence.
#[derive(Debug, Clone)]
pub enum Controller {
    /// The learned map: plan + belief (see [`Navigator`]); reset at each trial start.
    Map(Box<Navigator>),
    /// Uniformly random turns from the exploration set (exactly the exploration behaviour).
    Random,
    /// Always ask for the same turn (degrees); 0 = go straight until avoidance turns.
    Fixed(i32),
    /// A sonar-only right-hand wall follower ([`WallFollower`]), no map.
    WallFollow(Box<WallFollower>),
    /// A diagnostic upper bound: the same planner on a ground-truth discretisation of the pose
    /// ([`PoseGrid`]), acting on the true cell of each sequence's start. The robot never knows
    /// its pose; this shows what perfect localisation on that grid would give.
    Oracle(Box<OraclePlan>),
}

impl Controller {
    /// Whether the controller declares arrival (a map navigator with a
    /// [`declare_threshold`](super::NavSettings::declare_threshold)); the baselines and the
    /// oracle have no belief and never do.
    pub fn declares(&self) -> bool {
        matches!(self, Controller::Map(nav) if nav.settings().declare_threshold.is_some())
    }
}

/// A ground-truth grid over poses: square cells of `cell_cm` and `heading_bins` heading sectors.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseGrid {
    origin: crate::geom::DVec2,
    cell_cm: f64,
    cols: u32,
    rows: u32,
    heading_bins: u32,
}

impl PoseGrid {
    /// A grid over the world's bounds.
    pub fn new(world: &World, cell_cm: f64, heading_bins: u32) -> Result<PoseGrid, NavError> {
        check_range("cell_cm", cell_cm, 1.0, 1e6, "a number in [1, 1e6]")?;
        if heading_bins == 0 {
            return Err(NavError::Invalid {
                field: "heading_bins",
                expected: "at least 1",
                found: "0".into(),
            });
        }
        let (lo, hi) = world.bounds();
        let cols = (((hi.x - lo.x) / cell_cm).ceil() as u32).max(1);
        let rows = (((hi.y - lo.y) / cell_cm).ceil() as u32).max(1);
        Ok(PoseGrid {
            origin: lo,
            cell_cm,
            cols,
            rows,
            heading_bins,
        })
    }

    /// Number of cells (states).
    pub fn len(&self) -> u32 {
        self.cols * self.rows * self.heading_bins
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell of a pose (positions outside the bounds are clamped in).
    pub fn cell(&self, pose: &Pose) -> u32 {
        let c = ((pose.x_cm - self.origin.x) / self.cell_cm).floor();
        let r = ((pose.y_cm - self.origin.y) / self.cell_cm).floor();
        let c = (c.max(0.0) as u32).min(self.cols - 1);
        let r = (r.max(0.0) as u32).min(self.rows - 1);
        let turn = pose.heading_rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU;
        let h = ((turn * f64::from(self.heading_bins)).floor() as u32).min(self.heading_bins - 1);
        (r * self.cols + c) * self.heading_bins + h
    }
}

/// The oracle's grid and its plan.
#[derive(Debug, Clone)]
pub struct OraclePlan {
    pub grid: PoseGrid,
    pub plan: super::Plan,
}

impl OraclePlan {
    /// Plan on `grid` from training data (`meta` with ground-truth start poses), towards the
    /// cells whose training sequences start in `region` (hardened at `goal_threshold` when
    /// positive, see [`Goal::hardened`](super::Goal::hardened)), with the requested-turn model.
    pub fn from_training(
        world: &World,
        grid: PoseGrid,
        meta: &[crate::dataset::SequenceMeta],
        n_actions: usize,
        region: &RegionGoal,
        goal_threshold: f64,
        params: &super::PlanParams,
    ) -> Result<OraclePlan, NavError> {
        let labels: Vec<u32> = meta
            .iter()
            .map(|m| m.start_pose.map_or(0, |p| grid.cell(&p)))
            .collect();
        let n = grid.len() as usize;
        let actions: Vec<u32> = meta.iter().map(|m| m.action).collect();
        let avoided: Vec<bool> = meta.iter().map(|m| m.avoid).collect();
        let episodes: Vec<u32> = meta.iter().map(|m| m.episode).collect();
        let mut visits = vec![0.0; n];
        for &l in &labels {
            visits[l as usize] += 1.0;
        }
        let (model, _) = crate::model::TransitionModel::from_requests(
            &labels,
            &actions,
            &avoided,
            &episodes,
            n,
            n_actions,
            &params.actions,
            &visits,
        )?;
        let goal = super::Goal::region(world, region, meta, &labels, n as u32)?;
        let goal = if goal_threshold > 0.0 {
            goal.hardened(goal_threshold)
        } else {
            goal
        };
        let plan = super::plan(&model, &goal, params)?;
        Ok(OraclePlan { grid, plan })
    }
}

/// Seed of the trial starts and the simulator noise when none is given (`sonarmap navigate
/// --seed`).
pub const DEFAULT_TRIAL_SEED: u64 = 1;

/// Trial settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialParams {
    /// Number of trials. Default 50.
    pub trials: u32,
    /// Sequences per trial before it counts as a failure. Default 100.
    pub budget: u32,
    /// Start positions are at least this far (cm) from every goal polygon. Default 300.
    pub min_start_distance_cm: f64,
    /// Draws of a free point before giving up on a start. Default 10,000.
    pub max_start_attempts: u32,
}

impl Default for TrialParams {
    fn default() -> Self {
        Self {
            trials: 50,
            budget: 100,
            min_start_distance_cm: 300.0,
            max_start_attempts: 10_000,
        }
    }
}

pub use super::area::TrialStart;

/// What happened in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    pub start: Pose,
    /// The robot entered the goal (at a snapshot or after a turn).
    pub success: bool,
    /// Sequences recorded until the goal was entered (or until the robot stopped: the budget
    /// or a declaration).
    pub sequences: u32,
    /// The robot declared arrival and stopped (controllers that [declare](Controller::declares)).
    pub declared: Option<Declaration>,
    /// Sequences whose turn collision avoidance replaced.
    pub avoidances: u32,
    /// Where the robot ended.
    pub end: Pose,
    /// Step by step, when asked for (see [`run_trial`]).
    pub trace: Vec<TraceStep>,
    /// Body-centre positions at every snapshot and after every turn, when traced.
    pub trail: Vec<crate::geom::DVec2>,
}

/// A declared arrival: the belief's goal mass reached the threshold after a sequence, and the
/// robot stopped there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Declaration {
    /// Sequences recorded until the declaration.
    pub sequences: u32,
    /// The goal mass of the belief then ([`Navigator::goal_belief`]).
    pub goal_belief: f64,
    /// Whether the robot's true position where it stopped is inside a goal polygon.
    pub inside: bool,
}

/// One sequence of a traced trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceStep {
    /// True pose at the sequence's first snapshot.
    pub start: Pose,
    /// Ground-truth region label there.
    pub region: Option<String>,
    /// The action the controller asked for (`None` for random turns).
    pub chosen: Option<u32>,
    /// The action executed (after collision avoidance).
    pub executed: u32,
    /// The state nearest the sequence, the belief's most likely state and its probability, and
    /// the belief-weighted expected sequences to the goal (map controllers only).
    pub nearest: Option<u32>,
    pub most_likely: Option<u32>,
    pub most_likely_p: Option<f64>,
    pub expected_to_goal: Option<f64>,
}

/// The outcomes of a set of trials and their summary (serialized without the outcomes).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrialSummary {
    pub trials: u32,
    pub successes: u32,
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate.
    pub success_ci95: (f64, f64),
    /// Mean sequences to the goal over the successful trials (`None` without any).
    pub mean_sequences: Option<f64>,
    /// Mean sequences over all trials, a failure counting as the budget.
    pub mean_sequences_all: f64,
    /// Declared arrivals, for a controller that declares (absent from the JSON otherwise).
    #[serde(flatten)]
    pub declaration: Option<DeclarationSummary>,
    #[serde(skip)]
    pub outcomes: Vec<TrialOutcome>,
}

/// How often a controller declared arrival, and how often it was right.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeclarationSummary {
    /// Trials in which the robot declared arrival (and stopped).
    pub declared: u32,
    /// Of those, the ones where it stopped inside the goal.
    pub declared_inside: u32,
    /// `declared / trials`.
    pub declared_rate: f64,
    /// `declared_inside / declared`; `None` (null) when it never declared.
    pub declared_precision: Option<f64>,
}

/// The Wilson score interval for `successes` out of `n` at normal quantile `z` (1.96 for 95 %).
/// `(0, 1)` for `n = 0`.
pub fn wilson_interval(successes: u32, n: u32, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = f64::from(n);
    let p = f64::from(successes) / n_f;
    let z2 = z * z;
    let denominator = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denominator;
    let half = z / denominator * libm::sqrt(p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f));
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The exploration settings a robot navigating with `map` must use: the map's steps per sequence
/// and step length, default avoidance, `budget` sequences, one episode.
pub fn explore_params_for(map: &Map, budget: u32) -> ExploreParams {
    ExploreParams {
        sequences: budget,
        steps: map.layout.steps,
        step_cm: map.layout.step_cm,
        episodes: 1,
        ..ExploreParams::default()
    }
}

/// Checks that the robot's ring and range match the map's layout.
pub fn check_layout(map: &Map, config: &RobotConfig) -> Result<(), NavError> {
    let bearings = config.ring.bearings_deg();
    if bearings.len() != map.layout.bearings_deg.len()
        || bearings
            .iter()
            .zip(&map.layout.bearings_deg)
            .any(|(a, b)| (a - b).abs() > 1e-6)
    {
        return Err(NavError::LayoutMismatch {
            what: "sensor bearings",
            expected: format!("{:?}", map.layout.bearings_deg),
            found: format!("{bearings:?}"),
        });
    }
    if (config.sonar.max_range_cm - map.layout.max_range_cm).abs() > 1e-9 {
        return Err(NavError::LayoutMismatch {
            what: "max range (cm)",
            expected: map.layout.max_range_cm.to_string(),
            found: config.sonar.max_range_cm.to_string(),
        });
    }
    Ok(())
}

/// `n` start poses (uniform free positions at least `min_distance_cm` from every goal polygon,
/// uniform headings) with their simulator seeds, all from `seed` ([`StartRule::Trials`]).
pub fn start_poses(
    world: &World,
    region: &RegionGoal,
    n: u32,
    min_distance_cm: f64,
    max_attempts: u32,
    seed: u64,
) -> Result<Vec<TrialStart>, NavError> {
    let polygons = region.polygons(world)?;
    let rule = StartRule::Trials {
        min_distance_cm,
        max_attempts,
    };
    super::area::start_poses(world, |p| distance_to_any(&polygons, p), n, rule, seed)
}

/// One sequence driven by `nav`: the robot records a sequence, the navigator updates its belief
/// and asks for a turn, avoidance may override it, and the navigator is told what was executed.
/// Returns the new sequence's index in the explorer's dataset and the action the navigator chose,
/// or `None` when the explorer has recorded all its sequences.
pub fn navigated_sequence<W: Borrow<World>>(
    explorer: &mut Explorer<W>,
    nav: &mut Navigator,
) -> Result<Option<(usize, u32)>, NavError> {
    let mut chosen = 0;
    let mut failure = None;
    let index = explorer.step_sequence_with(|readings| match nav.step(readings) {
        Ok(a) => {
            chosen = a;
            if nav.declares_arrival() {
                0 // it stops here: no turn asked for (avoidance may still turn in place)
            } else {
                nav.turn_deg(a).unwrap_or(0)
            }
        }
        Err(e) => {
            failure = Some(e);
            0
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let Some(i) = index else { return Ok(None) };
    if let Some(meta) = explorer.dataset().meta().get(i) {
        nav.executed(meta.action, meta.avoid)?;
    }
    Ok(Some((i, chosen)))
}

/// One trial from `start`: until the robot enters the goal, or the budget is spent. A controller
/// that [declares](Controller::declares) goes on after entering until it declares arrival (or the
/// budget): it stops where it declares, so a declaration before entering ends the trial as a
/// failure. Success and its sequences are those of entering either way.
///
/// With `trace`, the outcome lists every sequence ([`TraceStep`]).
pub fn run_trial(
    world: &World,
    config: &RobotConfig,
    params: &ExploreParams,
    region: &RegionGoal,
    start: &TrialStart,
    controller: &mut Controller,
    trace: bool,
) -> Result<TrialOutcome, NavError> {
    let polygons = region.polygons(world)?;
    let mut explorer = Explorer::new(world, config.clone(), params.clone(), start.seed)?;
    explorer.set_pose(start.pose);
    if let Controller::Map(nav) = controller {
        nav.reset();
        nav.reseed(start.seed ^ 0x5eed_0fa1_1ac7);
    }
    let declares = controller.declares();
    let mut checked = 0;
    let mut success = inside_any(&polygons, start.pose.position());
    let mut entered_at = 0;
    let mut declared = None;
    let mut sequences = 0;
    let mut steps = Vec::new();
    while (declares || !success) && declared.is_none() {
        let mut chosen = None;
        let index = match controller {
            Controller::Random => explorer.step_sequence(),
            Controller::Fixed(turn) => {
                let turn = *turn;
                explorer.step_sequence_with(|_| turn)
            }
            Controller::WallFollow(wall) => explorer.step_sequence_with(|r| wall.choose(r)),
            Controller::Oracle(oracle) => {
                let cell = oracle.grid.cell(&explorer.pose()) as usize;
                let a = oracle.plan.policy().get(cell).copied().unwrap_or(0);
                let turn = explorer
                    .dataset()
                    .actions
                    .get(a as usize)
                    .and_then(|d| d.turn_deg)
                    .map_or(0, |d| libm::round(d) as i32);
                explorer.step_sequence_with(|_| turn)
            }
            Controller::Map(nav) => navigated_sequence(&mut explorer, nav)?.map(|(i, a)| {
                chosen = Some(a);
                i
            }),
        };
        let Some(i) = index else { break };
        sequences += 1;
        if trace {
            if let Some(meta) = explorer.dataset().meta().get(i) {
                let nav = match controller {
                    Controller::Map(nav) => Some(nav),
                    _ => None,
                };
                steps.push(TraceStep {
                    start: meta.start_pose.unwrap_or(start.pose),
                    region: meta.region.clone(),
                    chosen,
                    executed: meta.action,
                    nearest: nav.as_ref().and_then(|n| n.nearest_state()),
                    most_likely: nav.as_ref().map(|n| n.most_likely_state()),
                    most_likely_p: nav
                        .as_ref()
                        .map(|n| n.belief()[n.most_likely_state() as usize]),
                    expected_to_goal: nav.as_ref().map(|n| n.expected_sequences_to_goal()),
                });
            }
        }
        let trail = explorer.trail();
        if !success {
            success = trail[checked..]
                .iter()
                .any(|p| p.is_finite() && inside_any(&polygons, *p));
            entered_at = sequences;
        }
        checked = trail.len();
        if let Controller::Map(nav) = controller {
            if nav.declares_arrival() {
                declared = Some(Declaration {
                    sequences,
                    goal_belief: nav.goal_belief(),
                    inside: inside_any(&polygons, explorer.pose().position()),
                });
            }
        }
    }
    let avoidances = explorer.dataset().meta().iter().filter(|m| m.avoid).count() as u32;
    Ok(TrialOutcome {
        start: start.pose,
        success,
        sequences: if success { entered_at } else { sequences },
        declared,
        avoidances,
        end: explorer.pose(),
        trace: steps,
        trail: if trace {
            explorer.trail().to_vec()
        } else {
            Vec::new()
        },
    })
}

/// Trials from `starts` with one controller (see [`run_trials_each`]).
pub fn run_trials(
    world: &World,
    config: &RobotConfig,
    params: &ExploreParams,
    region: &RegionGoal,
    starts: &[TrialStart],
    controller: &Controller,
) -> Result<TrialSummary, NavError> {
    let mut all = run_trials_each(
        world,
        config,
        params,
        region,
        starts,
        std::slice::from_ref(controller),
    )?;
    Ok(all.swap_remove(0))
}

/// Trials from every start of `starts` with every controller of `controllers`: one summary per
/// controller, in order.
///
/// Each (controller, start) pair is one task of [`crate::par::map_init`]: the trial runs on a
/// copy of its controller, which [`run_trial`] resets and reseeds from the start's seed, so a
/// trial depends on nothing but its controller and its start, and the summaries are the same on
/// any number of threads. The first error (in controller, then start order) is returned.
pub fn run_trials_each(
    world: &World,
    config: &RobotConfig,
    params: &ExploreParams,
    region: &RegionGoal,
    starts: &[TrialStart],
    controllers: &[Controller],
) -> Result<Vec<TrialSummary>, NavError> {
    let tasks: Vec<(usize, &TrialStart)> = (0..controllers.len())
        .flat_map(|c| starts.iter().map(move |s| (c, s)))
        .collect();
    // A thread's copies of the controllers, made when it first needs each.
    let copies = || -> Vec<Option<Controller>> { vec![None; controllers.len()] };
    let outcomes = crate::par::map_init(tasks, copies, |copies, (c, start)| {
        let controller = copies[c].get_or_insert_with(|| controllers[c].clone());
        run_trial(world, config, params, region, start, controller, false)
    });
    let mut outcomes = outcomes.into_iter();
    let mut summaries = Vec::with_capacity(controllers.len());
    for controller in controllers {
        let mine = outcomes
            .by_ref()
            .take(starts.len())
            .collect::<Result<Vec<_>, _>>()?;
        summaries.push(summarize(mine, params.sequences, controller.declares()));
    }
    Ok(summaries)
}

/// Counts, rates and the Wilson interval of a list of outcomes, and with `declares` their
/// declared arrivals.
pub fn summarize(outcomes: Vec<TrialOutcome>, budget: u32, declares: bool) -> TrialSummary {
    let trials = outcomes.len() as u32;
    let successes = outcomes.iter().filter(|o| o.success).count() as u32;
    let success_rate = if trials == 0 {
        0.0
    } else {
        f64::from(successes) / f64::from(trials)
    };
    let mean_sequences = (successes > 0).then(|| {
        outcomes
            .iter()
            .filter(|o| o.success)
            .map(|o| f64::from(o.sequences))
            .sum::<f64>()
            / f64::from(successes)
    });
    let mean_sequences_all = if trials == 0 {
        0.0
    } else {
        outcomes
            .iter()
            .map(|o| f64::from(if o.success { o.sequences } else { budget }))
            .sum::<f64>()
            / f64::from(trials)
    };
    let declaration = declares.then(|| {
        let declared = outcomes.iter().filter(|o| o.declared.is_some()).count() as u32;
        let declared_inside = outcomes
            .iter()
            .filter(|o| o.declared.is_some_and(|d| d.inside))
            .count() as u32;
        DeclarationSummary {
            declared,
            declared_inside,
            declared_rate: if trials == 0 {
                0.0
            } else {
                f64::from(declared) / f64::from(trials)
            },
            declared_precision: (declared > 0)
                .then(|| f64::from(declared_inside) / f64::from(declared)),
        }
    });
    TrialSummary {
        trials,
        successes,
        success_rate,
        success_ci95: wilson_interval(successes, trials, 1.96),
        mean_sequences,
        mean_sequences_all,
        declaration,
        outcomes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_by_hand() {
        // 8 of 10: centre (0.8 + 0.19208) / 1.38416, half 1.96/1.38416 · √(0.016 + 0.009604)
        let (lo, hi) = wilson_interval(8, 10, 1.96);
        assert!((lo - 0.4902).abs() < 1e-4, "{lo}");
        assert!((hi - 0.9433).abs() < 1e-4, "{hi}");
        let (lo, hi) = wilson_interval(0, 50, 1.96);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.0714).abs() < 1e-4, "{hi}");
        assert_eq!(wilson_interval(0, 0, 1.96), (0.0, 1.0));
    }
}
