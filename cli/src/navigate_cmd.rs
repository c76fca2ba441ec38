//! `sonarmap navigate`: navigation trials on a learned map against a random-turn baseline.
//!
//! Prints `success_rate`, `success_ci95` (Wilson), `mean_sequences` (over the successful trials;
//! `mean_sequences_all` counts a failure as the budget) for the chosen policy (`--policy`, default
//! QMDP), the same for `baseline_random` (uniformly random turns with the same avoidance) and
//! `baseline_straight` (always 0°), every map policy under `policies`, and with `--oracle-cell-cm`
//! the ground-truth-grid oracle. All controllers get the same starts and simulator seeds. With
//! `--history` it also prints `history_split_states`.

use crate::common::{load_dataset, load_world, read_text, write_atomic, ThreadsArgs};
use crate::explore_cmd::SonarArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};
use sonarmap_core::dataset::Dataset;
use sonarmap_core::evaluate::purity::heading_bin;
use sonarmap_core::explore::{ExploreParams, RobotConfig};
use sonarmap_core::learn::Map;
use sonarmap_core::model::BeliefParams;
use sonarmap_core::nav::experiment::{classify_all, compare_navigation, NavComparison, NavTask};
use sonarmap_core::nav::goal::DEFAULT_GOAL_THRESHOLD;
use sonarmap_core::nav::trial::{check_layout, run_trial, DEFAULT_TRIAL_SEED};
use sonarmap_core::nav::{
    Controller, Goal, GoalArea, HistoryParams, NavSettings, Navigator, PlanParams, Planner,
    PolicyKind, RegionGoal, TrialParams, TrialSummary, WallFollower, WallParams,
    DEFAULT_DECLARE_THRESHOLD,
};
use sonarmap_core::world::World;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The planner, filter and policy defaults (clap reads every default below from core).
fn nav() -> NavSettings {
    NavSettings::default()
}

/// History-split defaults.
fn history() -> HistoryParams {
    HistoryParams::default()
}

/// Trial defaults.
fn trials() -> TrialParams {
    TrialParams::default()
}

/// Planner and filter options (defaults documented in core, `sonarmap_core::nav`).
#[derive(Args, Debug, Clone)]
pub struct NavOpts {
    /// Pseudo-count of the "unexplored" outcome in every planner row (β).
    #[arg(long, default_value_t = nav().plan.unexplored_pseudocount)]
    pub unexplored_pseudocount: f64,
    /// Cost (sequences) of giving up and of an unexplored outcome (L).
    #[arg(long, default_value_t = nav().plan.give_up_cost)]
    pub give_up_cost: f64,
    /// Pseudo-counts of the state frequencies in the filter's predictive rows (α).
    #[arg(long, default_value_t = nav().belief.transition_pseudocount)]
    pub transition_pseudocount: f64,
    /// Share of the state frequencies mixed into the belief after each prediction.
    #[arg(long, default_value_t = nav().belief.mix)]
    pub mix: f64,
    /// Observation log-likelihoods are divided by this.
    #[arg(long, default_value_t = nav().belief.temperature)]
    pub temperature: f64,
    /// Floor of a state's σ as a fraction of the median σ.
    #[arg(long, default_value_t = nav().belief.sigma_floor)]
    pub sigma_floor: f64,
    /// Do not use collision avoidance overriding a request as evidence about the state.
    #[arg(long)]
    pub no_avoidance_evidence: bool,
    /// Planner: `value-iteration` on the map's model, or `returns` (one step of policy
    /// improvement over exploration from the training trajectories).
    #[arg(long, default_value = "value-iteration", value_parser = ["value-iteration", "returns"])]
    pub planner: String,
    /// Horizon of the `returns` planner, sequences.
    #[arg(long, default_value_t = 100.0)]
    pub horizon: f64,
    /// Extra planning cost of a requested turn, sequences per 90°.
    #[arg(long, default_value_t = nav().turn_cost_per_90_deg)]
    pub turn_cost: f64,
    /// Softmax temperature of the action choice, sequences (0 = always the cheapest).
    #[arg(long, default_value_t = nav().action_temperature)]
    pub action_temperature: f64,
    /// Goal states are those with at least this fraction of their training sequences in the
    /// region (0 = soft weights: the fraction itself).
    #[arg(long, default_value_t = DEFAULT_GOAL_THRESHOLD)]
    pub goal_threshold: f64,
    /// Split the map's states by where the robot comes from: `off`, `state-turn` (previous state
    /// and executed turn) or `state` (previous state).
    #[arg(long, default_value = "off", value_parser = ["off", "state-turn", "state"])]
    pub history: String,
    /// Pseudo-counts of a state's own row in each history-split row (κ).
    #[arg(long, default_value_t = history().backoff)]
    pub history_backoff: f64,
    /// The robot declares arrival, and stops, when its belief's mass on the goal reaches this
    /// (a value above 1 never declares).
    #[arg(long, default_value_t = DEFAULT_DECLARE_THRESHOLD)]
    pub declare_threshold: f64,
    /// Never declare arrival: a trial ends only on entering the goal or at the budget (the
    /// figures from before declaring existed).
    #[arg(long)]
    pub no_declare: bool,
}

impl NavOpts {
    pub fn settings(&self, policy: PolicyKind) -> NavSettings {
        NavSettings {
            plan: PlanParams {
                unexplored_pseudocount: self.unexplored_pseudocount,
                give_up_cost: self.give_up_cost,
                ..PlanParams::default()
            },
            turn_cost_per_90_deg: self.turn_cost,
            belief: BeliefParams {
                transition_pseudocount: self.transition_pseudocount,
                mix: self.mix,
                temperature: self.temperature,
                sigma_floor: self.sigma_floor,
                avoidance_evidence: !self.no_avoidance_evidence,
            },
            policy,
            planner: if self.planner == "returns" {
                Planner::Returns {
                    horizon: self.horizon,
                }
            } else {
                Planner::ValueIteration
            },
            action_temperature: self.action_temperature,
            history: match self.history.as_str() {
                "state-turn" => Some(HistoryParams {
                    backoff: self.history_backoff,
                    with_action: true,
                }),
                "state" => Some(HistoryParams {
                    backoff: self.history_backoff,
                    with_action: false,
                }),
                _ => None,
            },
            declare_threshold: (!self.no_declare && self.declare_threshold <= 1.0)
                .then_some(self.declare_threshold),
            ..nav()
        }
    }

    /// Checks the option values that clap leaves as strings.
    pub fn check(&self) -> Result<()> {
        if !matches!(self.history.as_str(), "off" | "state-turn" | "state") {
            bail!(
                "--history: expected off, state-turn or state, found {:?}",
                self.history
            );
        }
        Ok(())
    }
}

#[derive(Args, Debug)]
pub struct NavigateArgs {
    /// World file (JSON).
    #[arg(long)]
    pub world: PathBuf,
    /// The learned map (JSON).
    #[arg(long)]
    pub map: PathBuf,
    /// The dataset the map was learned from (gives where each state's sequences start). Default:
    /// data.csv beside the map (what `sonarmap run` writes).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Goal: every region with this label, or `LABEL#i` for the i-th (0-based, file order).
    #[arg(long)]
    pub goal_region: String,
    /// Number of trials.
    #[arg(long, default_value_t = trials().trials)]
    pub trials: u32,
    /// Seed of the start poses and the simulator noise.
    #[arg(long, default_value_t = DEFAULT_TRIAL_SEED)]
    pub seed: u64,
    /// Sequences per trial before it counts as a failure.
    #[arg(long, default_value_t = trials().budget)]
    pub budget: u32,
    /// Starts are at least this far from every goal polygon, cm.
    #[arg(long, default_value_t = trials().min_start_distance_cm)]
    pub min_start_cm: f64,
    /// The map's policy: qmdp (belief), most-likely (belief's top state) or nearest (no belief).
    #[arg(long, default_value = nav().policy.name())]
    pub policy: String,
    /// Also write the plan and step-by-step traces of the first trials (JSON) here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Trials traced with `--trace`.
    #[arg(long, default_value_t = 5)]
    pub trace_trials: u32,
    /// Also run the diagnostic oracle: the same planner on a ground-truth grid of cells this
    /// size (cm) × 12 headings, acting on the true cell (0 = off).
    #[arg(long, default_value_t = 0.0)]
    pub oracle_cell_cm: f64,
    /// Plan with the map's executed-turn counts (as if every request went through) instead of
    /// the requested-turn model of the training data.
    #[arg(long)]
    pub executed_model: bool,
    #[command(flatten)]
    pub nav: NavOpts,
    #[command(flatten)]
    pub sonar: SonarArgs,
    #[command(flatten)]
    pub threads: ThreadsArgs,
}

pub fn parse_policy(s: &str) -> Result<PolicyKind> {
    Ok(match s {
        "qmdp" => PolicyKind::Qmdp,
        "most-likely" | "most_likely" => PolicyKind::MostLikely,
        "nearest" => PolicyKind::Nearest,
        _ => bail!("--policy: expected qmdp, most-likely or nearest, found {s:?}"),
    })
}

/// The JSON of a trial summary.
pub fn summary_json(s: &TrialSummary) -> Value {
    serde_json::to_value(s).unwrap_or(Value::Null)
}

pub fn run(a: NavigateArgs) -> Result<String> {
    a.nav.check()?;
    let world = load_world(&a.world)?;
    let (map, dataset, assignments) = load_map_and_data(&a)?;
    let region = RegionGoal::parse(&a.goal_region)?;
    let goal = GoalArea::Region(region.clone()).goal(
        &world,
        dataset.meta(),
        &assignments,
        map.states.len() as u32,
        a.nav.goal_threshold,
    )?;
    let mut config = RobotConfig::default();
    a.sonar.apply(&mut config);
    check_layout(&map, &config)?;
    let task = NavTask {
        world: &world,
        config: &config,
        avoid: ExploreParams::default().avoid,
        region,
        trials: TrialParams {
            trials: a.trials,
            budget: a.budget,
            min_start_distance_cm: a.min_start_cm,
            ..TrialParams::default()
        },
        seed: a.seed,
    };
    let chosen = parse_policy(&a.policy)?;
    let make_nav = |policy| -> Result<Navigator> {
        let settings = a.nav.settings(policy);
        Ok(if a.executed_model {
            Navigator::new(&map, goal.clone(), settings)?
        } else {
            Navigator::from_training(&map, dataset.meta(), &assignments, goal.clone(), settings)?
        })
    };
    let mut controllers = Vec::new();
    for policy in POLICIES {
        let nav = make_nav(policy)?;
        controllers.push((policy.name().to_string(), Controller::Map(Box::new(nav))));
    }
    controllers.push((STRAIGHT.to_string(), Controller::Fixed(0)));
    let wall = WallFollower::new(
        &config.ring,
        map.layout.steps,
        map.layout.step_cm,
        WallParams::default(),
    )?;
    controllers.push((WALL.to_string(), Controller::WallFollow(Box::new(wall))));
    if a.oracle_cell_cm > 0.0 {
        controllers.push((
            ORACLE.to_string(),
            oracle(&a, &world, &map, &dataset, chosen)?,
        ));
    }
    // Every trial of every controller is a task of its own (`sonarmap_core::par`).
    let comparison = a
        .threads
        .install(|| Ok(compare_navigation(&task, &map, controllers)?))?;
    if let Some(path) = &a.trace {
        let nav = make_nav(chosen)?;
        let t = trace_json(
            &task,
            &map,
            &dataset,
            &assignments,
            &goal,
            &nav,
            a.trace_trials,
            path.parent(),
        )?;
        write_atomic(path, serde_json::to_string_pretty(&t)?.as_bytes())?;
    }
    let mut out = comparison_json(&a, chosen, &comparison, &task.region, &goal, &map)?;
    if let (true, Some(obj)) = (a.nav.history != "off", out.as_object_mut()) {
        let nav = make_nav(chosen)?;
        let split = nav.history().map_or(0, |h| h.n_split());
        obj.insert("history_split_states".into(), json!(split));
    }
    Ok(out.to_string())
}

/// The map policies `navigate` compares.
const POLICIES: [PolicyKind; 3] = [
    PolicyKind::Qmdp,
    PolicyKind::Nearest,
    PolicyKind::MostLikely,
];

/// The map (`--map`), its training data (`--data`, default `data.csv` beside the map) and the
/// state of every training sequence.
fn load_map_and_data(a: &NavigateArgs) -> Result<(Map, Dataset, Vec<u32>)> {
    let map = Map::from_json(&read_text(&a.map)?).with_context(|| a.map.display().to_string())?;
    let data_path = match &a.data {
        Some(p) => p.clone(),
        None => a
            .map
            .parent()
            .map(|d| d.join("data.csv"))
            .unwrap_or_else(|| PathBuf::from("data.csv")),
    };
    let dataset = load_dataset(&data_path)
        .with_context(|| "the goal region needs the map's training data (--data)")?;
    let assignments = classify_all(&map, &dataset)
        .with_context(|| format!("classifying {} with the map", data_path.display()))?;
    Ok((map, dataset, assignments))
}

/// What `navigate` prints: the chosen policy's summary, the baselines, every map policy and the
/// goal.
fn comparison_json(
    a: &NavigateArgs,
    chosen: PolicyKind,
    comparison: &NavComparison,
    region: &RegionGoal,
    goal: &Goal,
    map: &Map,
) -> Result<Value> {
    let summary = |name: &str| comparison.get(name).context("no result of a controller");
    let main = summary(chosen.name())?;
    let random = summary("random")?;
    let mut out = summary_json(main);
    let goal_states = goal.states_at_least(DEFAULT_GOAL_THRESHOLD);
    if let Some(obj) = out.as_object_mut() {
        obj.insert("policy".into(), json!(chosen.name()));
        obj.insert("baseline_random".into(), summary_json(random));
        obj.insert("baseline_straight".into(), summary_json(summary(STRAIGHT)?));
        obj.insert("baseline_wall".into(), summary_json(summary(WALL)?));
        if let Some(o) = comparison.get(ORACLE) {
            obj.insert("oracle_grid".into(), summary_json(o));
        }
        obj.insert(
            "improvement_pp".into(),
            json!(100.0 * (main.success_rate - random.success_rate)),
        );
        let mut results = serde_json::Map::new();
        for policy in POLICIES {
            results.insert(policy.name().into(), summary_json(summary(policy.name())?));
        }
        obj.insert("policies".into(), Value::Object(results));
        obj.insert("goal".into(), json!(region.to_string()));
        obj.insert("goal_states".into(), json!(goal_states));
        obj.insert("goal_max_weight".into(), json!(goal.max_weight()));
        obj.insert("budget".into(), json!(a.budget));
        obj.insert("min_start_cm".into(), json!(a.min_start_cm));
        obj.insert("states".into(), json!(map.states.len()));
    }
    Ok(out)
}

/// Names of the baselines in the comparison.
const STRAIGHT: &str = "straight";
const WALL: &str = "wall";
const ORACLE: &str = "oracle_grid";

/// The diagnostic oracle: the chosen policy's planner on a ground-truth grid of
/// `--oracle-cell-cm` cells × 12 headings.
fn oracle(
    a: &NavigateArgs,
    world: &World,
    map: &Map,
    dataset: &Dataset,
    chosen: PolicyKind,
) -> Result<Controller> {
    use sonarmap_core::nav::trial::{OraclePlan, PoseGrid};
    let grid = PoseGrid::new(world, a.oracle_cell_cm, 12)?;
    let plan = OraclePlan::from_training(
        world,
        grid,
        dataset.meta(),
        dataset.actions.len(),
        &RegionGoal::parse(&a.goal_region)?,
        a.nav.goal_threshold,
        &a.nav
            .settings(chosen)
            .plan
            .with_turn_cost(a.nav.turn_cost, |x| {
                map.layout.actions.get(x as usize).and_then(|d| d.turn_deg)
            }),
    )?;
    Ok(Controller::Oracle(Box::new(plan)))
}

/// The plan per state (value, policy, goal weight, where its training sequences start) and traces
/// of the first trials with the map and with random turns.
#[allow(clippy::too_many_arguments)]
fn trace_json(
    task: &NavTask<'_>,
    map: &Map,
    dataset: &Dataset,
    assignments: &[u32],
    goal: &Goal,
    nav: &Navigator,
    n: u32,
    png_dir: Option<&std::path::Path>,
) -> Result<Value> {
    let (world, config, region) = (task.world, task.config, &task.region);
    let starts = task.starts()?;
    let explore = task.explore_params(map);
    let mut states = Vec::new();
    for (s, st) in map.states.iter().enumerate() {
        let mut labels: BTreeMap<String, u32> = BTreeMap::new();
        let mut headings: BTreeMap<u32, u32> = BTreeMap::new();
        for (m, &a) in dataset.meta().iter().zip(assignments) {
            if a as usize == s {
                *labels
                    .entry(m.region.clone().unwrap_or_default())
                    .or_default() += 1;
                if let Some(p) = m.start_pose {
                    *headings.entry(heading_bin(p.heading_rad) * 30).or_default() += 1;
                }
            }
        }
        states.push(json!({
            "state": s, "members": st.members, "spread": st.spread,
            "sigma": nav.observation_model().sigma()[s],
            "goal_weight": goal.weights()[s], "value": nav.plan().values()[s],
            "policy_turn_deg": nav.turn_deg(nav.plan().policy()[s]),
            "q": nav.plan().state_costs(s),
            "n": nav.plan().actions().iter().map(|&a| nav.planning_model().observations(s, a as usize)).collect::<Vec<f64>>(),
            "regions": labels, "headings_deg": headings,
        }));
    }
    let mut traces = Vec::new();
    for start in starts.iter().take(n as usize) {
        let mut per = serde_json::Map::new();
        for (name, mut controller) in [
            ("map", Controller::Map(Box::new(nav.clone()))),
            ("random", Controller::Random),
        ] {
            let o = run_trial(
                world,
                config,
                &explore,
                region,
                start,
                &mut controller,
                true,
            )?;
            if let Some(dir) = png_dir {
                use sonarmap_core::render::world_view::{draw_world, fit_world, WorldOverlay};
                let view = fit_world(world, 800, 640);
                let overlay = WorldOverlay {
                    trail: &o.trail,
                    regions: true,
                    ..WorldOverlay::default()
                };
                let png = sonarmap_core::render::encode_png(&draw_world(world, &view, &overlay)?)?;
                write_atomic(&dir.join(format!("trial{}_{name}.png", traces.len())), &png)?;
            }
            let steps: Vec<Value> = o
                .trace
                .iter()
                .map(|t| {
                    json!({
                        "x": t.start.x_cm.round(), "y": t.start.y_cm.round(),
                        "heading_deg": t.start.heading_deg().round(),
                        "region": t.region, "chosen": t.chosen.and_then(|a| nav.turn_deg(a)),
                        "executed": nav.turn_deg(t.executed), "nearest": t.nearest,
                        "most_likely": t.most_likely, "p": t.most_likely_p,
                        "expected_to_goal": t.expected_to_goal,
                    })
                })
                .collect();
            per.insert(
                name.into(),
                json!({"success": o.success, "sequences": o.sequences, "steps": steps}),
            );
        }
        traces.push(Value::Object(per));
    }
    Ok(json!({"states": states, "traces": traces}))
}
