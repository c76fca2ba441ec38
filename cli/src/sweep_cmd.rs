//! `sonarmap sweep`: the experiments of `docs/experiments.md` (the paper's open questions and the
//! navigation claim), written as `results.json` and PNG plots into one folder.
//!
//! Every run explores with several episodes and holds out every fifth episode *before* anything
//! is tuned or learned; maps are learned on the rest.

use crate::common::{load_world, write_atomic, Progress, ThreadsArgs};
use crate::navigate_cmd::summary_json;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};
use sonarmap_core::dataset::Dataset;
use sonarmap_core::evaluate::auto::{learn_auto, AutoIsodata};
use sonarmap_core::evaluate::heldout::{
    heldout_densities, heldout_next_state, split_by_episode, Split,
};
use sonarmap_core::explore::{AvoidParams, ExploreParams, Explorer, RobotConfig};
use sonarmap_core::learn::graph::LogLikelihood;
use sonarmap_core::learn::isodata::IsodataParams;
use sonarmap_core::learn::{learn, LearnSettings, Learned, Map};
use sonarmap_core::model::hmm::{baum_welch, episodes_of};
use sonarmap_core::model::{BeliefParams, ObservationModel, TransitionModel};
use sonarmap_core::nav::experiment::{
    classify_all, compare_navigation, map_controller, region_goal, NavComparison, NavTask,
};
use sonarmap_core::nav::navigator::requested_model;
use sonarmap_core::nav::trial::{OraclePlan, PoseGrid};
use sonarmap_core::nav::{
    Controller, NavSettings, Navigator, PolicyKind, RegionGoal, TrialParams, WallFollower,
    WallParams,
};
use sonarmap_core::par;
use sonarmap_core::robot::SonarModel;
use sonarmap_core::world::World;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use plots::{plot_aliasing, plot_isodata, plot_navigation, plot_noise, plot_states, plot_steps};

/// Every experiment, in the order of `docs/experiments.md`.
const EXPERIMENTS: [&str; 6] = [
    "steps",
    "isodata",
    "aliasing",
    "navigation",
    "noise",
    "states",
];

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Output folder: results.json and the plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Comma-separated experiments: steps, isodata, aliasing, navigation, noise, states.
    #[arg(long, default_value = "steps,isodata,aliasing,navigation,noise,states")]
    pub experiments: String,
    /// A reduced run (fewer sequences, trials and candidates) that finishes in seconds.
    #[arg(long)]
    pub quick: bool,
    /// Folder of the bundled worlds.
    #[arg(long, default_value = "worlds")]
    pub worlds: PathBuf,
    /// Seed of exploration (trial starts use seed + 1000).
    #[arg(long, default_value_t = sonarmap_core::DEFAULT_SEED)]
    pub seed: u64,
    /// Sequences explored per world (default 6000; quick 1500).
    #[arg(long)]
    pub sequences: Option<u32>,
    /// Episodes per exploration (default 30; quick 10); every fifth is held out.
    #[arg(long)]
    pub episodes: Option<u32>,
    /// Navigation trials per controller (default 50, noise experiment 200; quick 10).
    #[arg(long)]
    pub trials: Option<u32>,
    /// Sequences explored per world for the navigation and noise experiments (default 20000;
    /// quick 1500).
    #[arg(long)]
    pub nav_sequences: Option<u32>,
    #[command(flatten)]
    pub threads: ThreadsArgs,
}

/// The navigation goal of each bundled world: a dead end or junction where one can be reached
/// (office's dead ends are behind its rooms: even the oracle reaches them in under a third of the
/// trials), else a corner (lab and loop have no dead end or junction; `#i` picks one corner so
/// starts can be 3 m away).
const TASKS: [(&str, &str); 4] = [
    ("corridors", "dead-end"),
    ("office", "T-junction"),
    ("loop", "corner#0"),
    ("lab", "corner#3"),
];

/// Steps per sequence of the isodata, aliasing and navigation experiments (see the steps
/// experiment: with m = 4 the avoidance reverses the robot before most junctions).
const NAV_STEPS: u32 = 3;

/// Steps per sequence of the noise and states experiments: the paper's m = 4 (explore's default).
const PAPER_STEPS: u32 = 4;

/// The worlds of the states experiment: the bundled ones and the unseen ones (paths under
/// `--worlds`, without `.json`).
const STATE_WORLDS: [&str; 7] = [
    "corridors",
    "office",
    "loop",
    "lab",
    "unseen/unseen-grid",
    "unseen/unseen-long",
    "unseen/unseen-rooms",
];

/// Training sequences of the states experiment's maps.
const STATE_COUNTS: [u32; 4] = [300, 1000, 3000, 10000];

/// Sequences per episode in the states experiment's exploration.
const STATE_EPISODE_LENGTH: u32 = 250;

struct Config {
    sequences: u32,
    episodes: u32,
    trials: u32,
    budget: u32,
    steps: Vec<u32>,
    step_worlds: Vec<&'static str>,
    worlds: Vec<(&'static str, &'static str)>,
    auto: AutoIsodata,
    bw_iterations: u32,
    seed: u64,
    dir: PathBuf,
    nav_sequences: u32,
    noise_trials: u32,
    state_worlds: Vec<&'static str>,
    state_counts: Vec<u32>,
}

impl Config {
    fn new(a: &SweepArgs) -> Config {
        let q = a.quick;
        Config {
            sequences: a.sequences.unwrap_or(if q { 1500 } else { 6000 }),
            episodes: a.episodes.unwrap_or(if q { 10 } else { 30 }),
            trials: a.trials.unwrap_or(if q { 10 } else { 50 }),
            budget: 100,
            steps: if q {
                vec![1, 2, 4, 6]
            } else {
                (1..=8).collect()
            },
            step_worlds: if q {
                vec!["loop"]
            } else {
                vec!["corridors", "loop"]
            },
            worlds: if q {
                TASKS[..1].iter().chain(&TASKS[2..3]).copied().collect()
            } else {
                TASKS.to_vec()
            },
            auto: if q {
                AutoIsodata::quick()
            } else {
                AutoIsodata::default()
            },
            bw_iterations: if q { 3 } else { 10 },
            seed: a.seed,
            dir: a.worlds.clone(),
            nav_sequences: a.nav_sequences.unwrap_or(if q { 1500 } else { 20000 }),
            noise_trials: a.trials.unwrap_or(if q { 10 } else { 200 }),
            state_worlds: if q {
                vec![STATE_WORLDS[0], STATE_WORLDS[4]]
            } else {
                STATE_WORLDS.to_vec()
            },
            state_counts: if q {
                vec![STATE_COUNTS[0], STATE_COUNTS[2]]
            } else {
                STATE_COUNTS.to_vec()
            },
        }
    }

    /// Episodes of the navigation and noise experiments' explorations (one per 333 sequences).
    fn nav_episodes(&self) -> u32 {
        (self.nav_sequences / 333).max(self.episodes)
    }

    fn world(&self, name: &str) -> Result<World> {
        load_world(&self.dir.join(format!("{name}.json")))
    }

    /// Explore `world` with `steps` per sequence and `avoid`, then split by episode.
    fn data(&self, world: &World, steps: u32, avoid: &AvoidParams) -> Result<(Split, u64)> {
        let config = RobotConfig::default();
        self.data_n(world, &config, steps, avoid, self.sequences, self.episodes)
    }

    /// [`data`](Self::data) with another size and robot.
    fn data_n(
        &self,
        world: &World,
        config: &RobotConfig,
        steps: u32,
        avoid: &AvoidParams,
        sequences: u32,
        episodes: u32,
    ) -> Result<(Split, u64)> {
        let params = ExploreParams {
            sequences,
            steps,
            episodes,
            avoid: avoid.clone(),
            ..ExploreParams::default()
        };
        let mut e = Explorer::new(world, config.clone(), params, self.seed)?;
        e.run(|_, _| {});
        let bumps = e.stats().bumps;
        Ok((split_by_episode(&e.into_dataset(), 5), bumps))
    }

    fn task<'a>(
        &self,
        world: &'a World,
        config: &'a RobotConfig,
        goal: &str,
        avoid: &AvoidParams,
        budget: u32,
    ) -> Result<NavTask<'a>> {
        Ok(NavTask {
            world,
            config,
            avoid: avoid.clone(),
            region: RegionGoal::parse(goal)?,
            trials: TrialParams {
                trials: self.trials,
                budget,
                ..TrialParams::default()
            },
            seed: self.seed + 1000,
        })
    }
}

fn comparison(c: &NavComparison) -> Value {
    Value::Object(
        c.controllers
            .iter()
            .map(|(n, s)| (n.clone(), summary_json(s)))
            .collect(),
    )
}

fn rate(c: &NavComparison, name: &str) -> f64 {
    c.get(name).map_or(f64::NAN, |s| s.success_rate)
}

fn ci(c: &NavComparison, name: &str) -> (f64, f64) {
    c.get(name).map_or((f64::NAN, f64::NAN), |s| s.success_ci95)
}

pub fn run(a: SweepArgs) -> Result<String> {
    let start = Instant::now();
    let cfg = Config::new(&a);
    let wanted: Vec<&str> = a.experiments.split(',').map(str::trim).collect();
    for w in &wanted {
        if !EXPERIMENTS.contains(w) {
            bail!(
                "--experiments: unknown experiment {w:?} ({})",
                EXPERIMENTS.join(", ")
            );
        }
    }
    let mut results = serde_json::Map::new();
    results.insert(
        "config".into(),
        json!({"sequences": cfg.sequences, "episodes": cfg.episodes, "held_out": "every 5th episode",
               "trials": cfg.trials, "budget": cfg.budget, "seed": cfg.seed, "quick": a.quick}),
    );
    let mut written = Vec::new();
    // The experiments are independent tasks (and so are the runs inside each, see `par`); their
    // results are gathered in the order asked for.
    let progress = Mutex::new(Progress::new("sweep"));
    let done = AtomicU64::new(0);
    let total = wanted.len() as u64;
    let outputs = a.threads.install(|| {
        par::try_map(wanted.clone(), |exp| {
            let out = match exp {
                "steps" => steps_experiment(&cfg),
                "isodata" => isodata_experiment(&cfg),
                "aliasing" => aliasing_experiment(&cfg),
                "noise" => noise_experiment(&cfg),
                "states" => states_experiment(&cfg),
                _ => navigation_experiment(&cfg),
            }?;
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Ok(mut p) = progress.lock() {
                p.update(finished, total);
            }
            Ok::<_, anyhow::Error>(out)
        })
    })?;
    for (exp, (value, png)) in wanted.iter().zip(outputs) {
        let path = a.out.join(format!("{exp}.png"));
        write_atomic(&path, &png)?;
        written.push(path.display().to_string());
        results.insert((*exp).to_string(), value);
    }
    let results = Value::Object(results);
    let path = a.out.join("results.json");
    write_atomic(&path, serde_json::to_string_pretty(&results)?.as_bytes())?;
    written.push(path.display().to_string());
    Ok(json!({"out": a.out.display().to_string(), "files": written,
              "seconds": start.elapsed().as_secs_f64()})
    .to_string())
}

/// The default settings of the map controller, without declaring arrival: the sweep measures
/// entering the goal, as its figures in `docs/experiments.md` always have (`sonarmap navigate`
/// reports declarations).
fn nav_settings() -> NavSettings {
    NavSettings {
        declare_threshold: None,
        ..NavSettings::default()
    }
}

/// Region goal threshold used throughout (`sonarmap navigate`'s default).
const GOAL_THRESHOLD: f64 = sonarmap_core::nav::goal::DEFAULT_GOAL_THRESHOLD;

fn learn_default(train: &Dataset) -> Result<Learned> {
    learn(train, &LearnSettings::default()).context("learn")
}

/// The map controller and the random baseline on one task.
fn map_vs_random(task: &NavTask<'_>, map: &Map, train: &Dataset) -> Result<NavComparison> {
    let assignments = classify_all(map, train)?;
    let goal = region_goal(task, map, train, &assignments, GOAL_THRESHOLD)?;
    let c = map_controller(map, train, &assignments, goal, nav_settings())?;
    Ok(compare_navigation(task, map, vec![("map".into(), c)])?)
}

// ---------------------------------------------------------------------------------------------
// (a) steps per sequence

fn steps_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let worlds = cfg
        .step_worlds
        .iter()
        .map(|&name| {
            let goal = TASKS
                .iter()
                .find(|t| t.0 == name)
                .map_or("dead-end", |t| t.1);
            Ok((name, goal, cfg.world(name)?))
        })
        .collect::<Result<Vec<_>>>()?;
    // One task per (world, m).
    let tasks: Vec<(usize, u32)> = (0..worlds.len())
        .flat_map(|w| cfg.steps.iter().map(move |&m| (w, m)))
        .collect();
    let rows = par::try_map(tasks, |(w, m)| {
        let (_, goal, world) = &worlds[w];
        steps_row(cfg, world, goal, m)
    })?;
    let mut rows = rows.into_iter();
    let mut per_world = serde_json::Map::new();
    let mut series = Vec::new();
    for (name, goal, _) in &worlds {
        let rows: Vec<Value> = rows.by_ref().take(cfg.steps.len()).collect();
        series.push((*name, rows.clone()));
        per_world.insert(name.to_string(), json!({"goal": goal, "rows": rows}));
    }
    let png = plot_steps(&series)?;
    Ok((Value::Object(per_world), png))
}

/// The steps experiment's row of `world` at `m` steps per sequence.
fn steps_row(cfg: &Config, world: &World, goal: &str, m: u32) -> Result<Value> {
    let config = RobotConfig::default();
    let (split, _) = cfg.data(world, m, &AvoidParams::default())?;
    let learned = learn_default(&split.train)?;
    let map = &learned.map;
    let ll = heldout_next_state(map, &split.test, 1.0)?;
    let n = map.states.len() as f64;
    let mean = ll.mean_ln();
    // The same budget of travel (60 m) for every m; m = 1 never moves.
    let nav = if m >= 2 {
        let budget = (3 * cfg.budget).div_ceil(m - 1);
        let task = cfg.task(world, &config, goal, &AvoidParams::default(), budget)?;
        match map_vs_random(&task, map, &split.train) {
            Ok(c) => Some((budget, c)),
            // Short sequences explore too little to ever start in a small goal region.
            Err(e) if e.to_string().contains("no training sequence starts there") => None,
            Err(e) => return Err(e),
        }
    } else {
        None
    };
    let mut row = map_fields(map, split.train.len(), &ll);
    row.extend([
        ("steps".into(), json!(m)),
        (
            "heldout_perplexity_per_state".into(),
            json!(mean.map(|m| (-m).exp() / n)),
        ),
        ("budget".into(), json!(nav.as_ref().map(|n| n.0))),
        (
            "navigation".into(),
            json!(nav.as_ref().map(|n| comparison(&n.1))),
        ),
    ]);
    Ok(Value::Object(row))
}

/// What every row of a learned map reports: its size, its training set and the held-out
/// next-state log-likelihood of `ll` (JSON objects are written with sorted keys, so a row's
/// fields may come in any order).
fn map_fields(
    map: &Map,
    train_sequences: usize,
    ll: &LogLikelihood,
) -> serde_json::Map<String, Value> {
    let mean = ll.mean_ln();
    serde_json::Map::from_iter([
        ("components".to_string(), json!(map.pca.kept())),
        ("cumulative".into(), json!(map.pca.cumulative_kept())),
        ("states".into(), json!(map.states.len())),
        ("train_sequences".into(), json!(train_sequences)),
        ("heldout_transitions".into(), json!(ll.transitions)),
        ("heldout_unknown_rows".into(), json!(ll.unknown_rows)),
        ("heldout_next_state_ln".into(), json!(mean)),
        ("heldout_perplexity".into(), json!(mean.map(|m| (-m).exp()))),
    ])
}

// ---------------------------------------------------------------------------------------------
// (b) ISODATA parameters by held-out predictive likelihood

/// The isodata experiment's results on one world: its JSON, the (one-step, forward, success)
/// bars of the defaults and the automatic choice, and the candidates' (states, validation ln).
struct IsodataWorld {
    row: Value,
    metrics: Vec<(f64, f64, f64)>,
    candidates: Vec<(f64, f64)>,
    winner: Option<f64>,
}

fn isodata_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let per = par::try_map(cfg.worlds.clone(), |(name, goal)| {
        isodata_world(cfg, name, goal)
    })?;
    let mut out = serde_json::Map::new();
    let mut bars = Vec::new();
    let mut candidates_plot = Vec::new();
    for (&(name, _), w) in cfg.worlds.iter().zip(per) {
        bars.push((name, w.metrics));
        candidates_plot.push((name, w.candidates, w.winner));
        out.insert(name.to_string(), w.row);
    }
    let png = plot_isodata(&candidates_plot, &bars)?;
    Ok((Value::Object(out), png))
}

fn isodata_world(cfg: &Config, name: &str, goal: &str) -> Result<IsodataWorld> {
    let config = RobotConfig::default();
    let world = cfg.world(name)?;
    let (split, _) = cfg.data(&world, NAV_STEPS, &AvoidParams::default())?;
    let manual = learn_default(&split.train)?;
    let (auto, report) =
        learn_auto(&split.train, &LearnSettings::default(), &cfg.auto).context("isodata auto")?;
    let task = cfg.task(&world, &config, goal, &AvoidParams::default(), cfg.budget)?;
    let mut row = serde_json::Map::new();
    let mut metrics = Vec::new();
    for (label, learned) in [("defaults", &manual), ("auto", &auto)] {
        let map = &learned.map;
        let model = TransitionModel::from_map(map)?;
        let (forward, one_step) =
            heldout_densities(map, &model, &split.test, &BeliefParams::default())?;
        let next = heldout_next_state(map, &split.test, 1.0)?;
        let nav = map_vs_random(&task, map, &split.train)?;
        metrics.push((
            one_step.mean_ln().unwrap_or(f64::NAN),
            forward.mean_ln().unwrap_or(f64::NAN),
            rate(&nav, "map"),
        ));
        row.insert(
            label.into(),
            json!({
                "states": map.states.len(),
                "desired_clusters": map.settings.isodata.check().map(|p| p.desired_clusters()).ok(),
                "min_members": map.settings.isodata.check().map(|p| p.min_members()).ok(),
                "test_one_step_ln_per_transition": one_step.mean_ln(),
                "test_forward_ln_per_sequence": forward.mean_ln(),
                "test_next_state_ln": next.mean_ln(),
                "navigation": comparison(&nav),
            }),
        );
    }
    row.insert("validation".into(), serde_json::to_value(&report)?);
    Ok(IsodataWorld {
        row: Value::Object(row),
        metrics,
        candidates: report
            .candidates
            .iter()
            .filter_map(|c| c.validation_ln.map(|v| (f64::from(c.states), v)))
            .collect(),
        winner: report.winner().map(|w| f64::from(w.states)),
    })
}

// ---------------------------------------------------------------------------------------------
// (c) perceptual aliasing: multi-peaked rows, and Baum-Welch refinement

/// One world's bar of the aliasing plot: multi-peaked fractions, forward ln and success rates.
type AliasBar<'a> = (&'a str, [f64; 2], [f64; 2], [f64; 3]);

fn aliasing_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let per = par::try_map(cfg.worlds.clone(), |(name, goal)| {
        aliasing_world(cfg, name, goal)
    })?;
    let mut out = serde_json::Map::new();
    let mut bars = Vec::new();
    for (&(name, _), (row, bar)) in cfg.worlds.iter().zip(per) {
        bars.push(bar);
        out.insert(name.to_string(), row);
    }
    let png = plot_aliasing(&bars)?;
    Ok((Value::Object(out), png))
}

fn aliasing_world<'a>(cfg: &Config, name: &'a str, goal: &str) -> Result<(Value, AliasBar<'a>)> {
    let config = RobotConfig::default();
    let params = BeliefParams::default();
    let world = cfg.world(name)?;
    let (split, _) = cfg.data(&world, NAV_STEPS, &AvoidParams::default())?;
    let learned = learn_default(&split.train)?;
    let map = &learned.map;
    let plain = TransitionModel::from_map(map)?;
    let obs = ObservationModel::from_map(map, params.sigma_floor)?;
    let episodes = episodes_of(map, &split.train, |_| true)?;
    let (refined, report) = baum_welch(&plain, &obs, &params, &episodes, cfg.bw_iterations)?;
    let (plain_fwd, plain_one) = heldout_densities(map, &plain, &split.test, &params)?;
    let (bw_fwd, bw_one) = heldout_densities(map, &refined, &split.test, &params)?;
    let (plain_multi, plain_h) = plain.aliasing_stats(0.2, 1.0);
    let (bw_multi, bw_h) = refined.aliasing_stats(0.2, 1.0);
    let assignments = classify_all(map, &split.train)?;
    let task = cfg.task(&world, &config, goal, &AvoidParams::default(), cfg.budget)?;
    let goal_w = region_goal(&task, map, &split.train, &assignments, GOAL_THRESHOLD)?;
    let (_, clear) = requested_model(
        map,
        split.train.meta(),
        &assignments,
        &nav_settings().plan.actions,
    )?;
    let make = |model: &TransitionModel| -> Result<Controller> {
        Ok(Controller::Map(Box::new(Navigator::with_models(
            map,
            model.clone(),
            model.clone(),
            Some(clear.clone()),
            goal_w.clone(),
            nav_settings(),
        )?)))
    };
    let default = map_controller(
        map,
        &split.train,
        &assignments,
        goal_w.clone(),
        nav_settings(),
    )?;
    let nav = compare_navigation(
        &task,
        map,
        vec![
            ("plain".into(), make(&plain)?),
            ("baum_welch".into(), make(&refined)?),
            ("default".into(), default),
        ],
    )?;
    let bar = (
        name,
        [plain_multi, bw_multi],
        [
            plain_fwd.mean_ln().unwrap_or(f64::NAN),
            bw_fwd.mean_ln().unwrap_or(f64::NAN),
        ],
        [
            rate(&nav, "plain"),
            rate(&nav, "baum_welch"),
            rate(&nav, "random"),
        ],
    );
    let row = json!({
        "states": map.states.len(),
        "rows_observed": map.graph.observed_rows().count(),
        "plain": {"multi_peak_fraction": plain_multi, "mean_entropy_bits": plain_h,
                  "graph_multi_peak_fraction": map.graph.multi_peak_fraction(),
                  "test_forward_ln_per_sequence": plain_fwd.mean_ln(),
                  "test_one_step_ln_per_transition": plain_one.mean_ln()},
        "baum_welch": {"iterations": cfg.bw_iterations,
                       "train_ln": report.log_likelihood,
                       "multi_peak_fraction": bw_multi, "mean_entropy_bits": bw_h,
                       "test_forward_ln_per_sequence": bw_fwd.mean_ln(),
                       "test_one_step_ln_per_transition": bw_one.mean_ln()},
        "navigation": comparison(&nav),
    });
    Ok((row, bar))
}

// ---------------------------------------------------------------------------------------------
// (e) robustness to sensor noise

/// One sonar setting of the noise experiment: its key in `results.json`, its plot label and the
/// sonar.
struct NoiseSetting {
    key: &'static str,
    label: &'static str,
    sonar: SonarModel,
}

/// The noise experiment's settings: one factor at a time around the default sonar, then all the
/// worst levels together.
fn noise_settings() -> Vec<NoiseSetting> {
    let with = |key, label, change: &dyn Fn(&mut SonarModel)| {
        let mut sonar = SonarModel::default();
        change(&mut sonar);
        NoiseSetting { key, label, sonar }
    };
    vec![
        with("defaults", "defaults", &|_| {}),
        with("constant_5cm", "5 cm", &|s| s.noise_const_cm = 5.0),
        with("constant_10cm", "10 cm", &|s| s.noise_const_cm = 10.0),
        with("proportional_5pc", "5 %", &|s| s.noise_proportional = 0.05),
        with("proportional_10pc", "10 %", &|s| {
            s.noise_proportional = 0.10
        }),
        with("dropout_0", "drop 0", &|s| s.dropout_probability = 0.0),
        with("dropout_5pc", "drop 5 %", &|s| s.dropout_probability = 0.05),
        with("multipath", "multipath", &|s| s.multipath = true),
        with("all_worst", "all worst", &|s| {
            s.noise_const_cm = 10.0;
            s.noise_proportional = 0.10;
            s.dropout_probability = 0.05;
            s.multipath = true;
        }),
    ]
}

/// One (world, setting) cell of the noise plot: components, states, held-out next-state ln and
/// the navigation comparison (map, oracle_1m, random).
type NoiseCell = ([f64; 3], NavComparison);

fn noise_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let episodes = cfg.nav_episodes();
    let settings = noise_settings();
    let worlds = cfg
        .worlds
        .iter()
        .map(|&(name, goal)| Ok((name, goal, cfg.world(name)?)))
        .collect::<Result<Vec<_>>>()?;
    // One task per (world, setting).
    let tasks: Vec<(usize, usize)> = (0..worlds.len())
        .flat_map(|w| (0..settings.len()).map(move |s| (w, s)))
        .collect();
    let cells = par::try_map(tasks, |(w, s)| {
        let (_, goal, world) = &worlds[w];
        noise_row(cfg, world, goal, episodes, &settings[s])
    })?;
    let mut cells = cells.into_iter();
    let mut out = serde_json::Map::new();
    let mut plot = Vec::new();
    for (name, goal, _) in &worlds {
        let (rows, bars): (Vec<Value>, Vec<NoiseCell>) =
            cells.by_ref().take(settings.len()).unzip();
        plot.push((*name, bars));
        out.insert(name.to_string(), json!({"goal": goal, "rows": rows}));
    }
    let labels: Vec<&str> = settings.iter().map(|s| s.label).collect();
    let png = plot_noise(&labels, &plot)?;
    let settings_json: Vec<Value> = settings
        .iter()
        .map(|s| {
            json!({"key": s.key, "noise_const_cm": s.sonar.noise_const_cm,
                   "noise_proportional": s.sonar.noise_proportional,
                   "dropout_probability": s.sonar.dropout_probability,
                   "multipath": s.sonar.multipath})
        })
        .collect();
    Ok((
        json!({"steps": PAPER_STEPS, "sequences": cfg.nav_sequences, "episodes": episodes,
               "trials": cfg.noise_trials, "budget": cfg.budget, "settings": settings_json,
               "worlds": Value::Object(out)}),
        png,
    ))
}

/// The noise experiment on one world with one sonar setting: explore, learn, score the held-out
/// episodes and navigate, all with that sonar.
fn noise_row(
    cfg: &Config,
    world: &World,
    goal: &str,
    episodes: u32,
    setting: &NoiseSetting,
) -> Result<(Value, NoiseCell)> {
    let config = RobotConfig {
        sonar: setting.sonar.clone(),
        ..RobotConfig::default()
    };
    let avoid = AvoidParams::default();
    let (split, bumps) = cfg.data_n(
        world,
        &config,
        PAPER_STEPS,
        &avoid,
        cfg.nav_sequences,
        episodes,
    )?;
    let learned = learn_default(&split.train)?;
    let map = &learned.map;
    let ll = heldout_next_state(map, &split.test, 1.0)?;
    let assignments = classify_all(map, &split.train)?;
    let mut task = cfg.task(world, &config, goal, &avoid, cfg.budget)?;
    task.trials.trials = cfg.noise_trials;
    let hard = region_goal(&task, map, &split.train, &assignments, GOAL_THRESHOLD)?;
    let controllers = vec![
        (
            "map".to_string(),
            map_controller(map, &split.train, &assignments, hard, nav_settings())?,
        ),
        (
            "oracle_1m".to_string(),
            oracle_controller(world, map, &split.train, &task)?,
        ),
    ];
    let nav = compare_navigation(&task, map, controllers)?;
    let mean = ll.mean_ln();
    let avoided = split.train.meta().iter().filter(|m| m.avoid).count() as f64
        / split.train.len().max(1) as f64;
    let mut row = map_fields(map, split.train.len(), &ll);
    row.extend([
        ("setting".into(), json!(setting.key)),
        ("exploration_bumps".into(), json!(bumps)),
        ("exploration_avoided_fraction".into(), json!(avoided)),
        ("navigation".into(), comparison(&nav)),
    ]);
    let row = Value::Object(row);
    let metrics = [
        map.pca.kept() as f64,
        map.states.len() as f64,
        mean.unwrap_or(f64::NAN),
    ];
    Ok((row, (metrics, nav)))
}

// ---------------------------------------------------------------------------------------------
// (f) where the state count comes from: states against sequences and world

/// The ISODATA parameters of the states experiment's second series for `n` training sequences:
/// `K` and `θ_N` scaled with the data from the defaults at 3000 (θ_S, θ_C fixed).
fn scaled_isodata(n: u32) -> IsodataParams {
    use sonarmap_core::learn::isodata::defaults::{DESIRED_CLUSTERS, MIN_MEMBERS};
    let scale = |v: u32| ((f64::from(v) * f64::from(n) / 3000.0).round() as u32).max(1);
    IsodataParams::default()
        .desired_clusters(scale(DESIRED_CLUSTERS))
        .min_members(scale(MIN_MEMBERS))
}

/// A world's name in the states experiment's output (its file name).
fn world_label(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

fn states_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let most = cfg.state_counts.iter().copied().max().unwrap_or(0);
    // Enough that the four fifths of the episodes kept for training hold `most` sequences (early
    // ended sequences start new episodes, so the held-out share varies a little).
    let explored = most * 7 / 5;
    let episodes = (explored / STATE_EPISODE_LENGTH).max(5);
    let splits = par::try_map(cfg.state_worlds.clone(), |name| {
        let world = cfg.world(name)?;
        let config = RobotConfig::default();
        let (split, _) = cfg.data_n(
            &world,
            &config,
            PAPER_STEPS,
            &AvoidParams::default(),
            explored,
            episodes,
        )?;
        Ok::<_, anyhow::Error>(split)
    })?;
    // One task per (world, sequences, series).
    let tasks: Vec<(usize, u32, bool)> = (0..splits.len())
        .flat_map(|w| {
            cfg.state_counts
                .iter()
                .flat_map(move |&n| [(w, n, false), (w, n, true)])
        })
        .collect();
    let cells = par::try_map(tasks, |(w, n, scaled)| states_cell(&splits[w], n, scaled))?;
    let mut cells = cells.into_iter();
    let mut out = serde_json::Map::new();
    let mut plot = Vec::new();
    for (&path, split) in cfg.state_worlds.iter().zip(&splits) {
        let mut rows = Vec::new();
        let mut points = Vec::new();
        for &n in &cfg.state_counts {
            let (fixed, scaled) = (
                cells.next().context("states cell")?,
                cells.next().context("states cell")?,
            );
            points.push((
                f64::from(n),
                fixed["components"].as_f64().unwrap_or(f64::NAN),
                fixed["states"].as_f64().unwrap_or(f64::NAN),
                scaled["states"].as_f64().unwrap_or(f64::NAN),
            ));
            rows.push(json!({"sequences": n, "components": fixed["components"],
                             "cumulative": fixed["cumulative"],
                             "fixed": fixed, "scaled": scaled}));
        }
        plot.push((world_label(path), points));
        out.insert(
            world_label(path).to_string(),
            json!({"train_sequences": split.train.len(), "held_out_sequences": split.test.len(),
                   "rows": rows}),
        );
    }
    let png = plot_states(&plot)?;
    Ok((
        json!({"steps": PAPER_STEPS, "explored_sequences": explored, "episodes": episodes,
               "counts": cfg.state_counts,
               "scaled": "K = 60 n / 3000, theta_N = 8 n / 3000 (rounded, at least 1); theta_S, theta_C fixed",
               "worlds": Value::Object(out)}),
        png,
    ))
}

/// One map of the states experiment: the first `n` training sequences of `split`, the default
/// ISODATA parameters or (`scaled`) those of [`scaled_isodata`].
fn states_cell(split: &Split, n: u32, scaled: bool) -> Result<Value> {
    let train = split.train.filter(|i, _| i < n as usize);
    if train.len() < n as usize {
        bail!(
            "states: {} training sequences, {n} wanted",
            split.train.len()
        );
    }
    let settings = LearnSettings {
        isodata: if scaled {
            scaled_isodata(n)
        } else {
            IsodataParams::default()
        },
        ..LearnSettings::default()
    };
    let learned = learn(&train, &settings).context("learn")?;
    let map = &learned.map;
    let ll = heldout_next_state(map, &split.test, 1.0)?;
    let params = settings.isodata.check()?;
    Ok(json!({
        "components": map.pca.kept(),
        "cumulative": map.pca.cumulative_kept(),
        "states": map.states.len(),
        "sequences_per_state": f64::from(n) / map.states.len().max(1) as f64,
        "desired_clusters": params.desired_clusters(),
        "min_members": params.min_members(),
        "heldout_next_state_ln": ll.mean_ln(),
    }))
}

// ---------------------------------------------------------------------------------------------
// navigation on every world, with ablations and the oracle

fn navigation_experiment(cfg: &Config) -> Result<(Value, Vec<u8>)> {
    let episodes = cfg.nav_episodes();
    let steps_list = [NAV_STEPS, 4];
    // One task per (steps, world).
    let tasks: Vec<(u32, &str, &str)> = steps_list
        .iter()
        .flat_map(|&steps| cfg.worlds.iter().map(move |&(n, g)| (steps, n, g)))
        .collect();
    let per = par::try_map(tasks, |(steps, name, goal)| {
        navigation_world(cfg, steps, episodes, name, goal)
    })?;
    let mut per = per.into_iter();
    let mut out = serde_json::Map::new();
    let mut bars = Vec::new();
    for steps in steps_list {
        let mut worlds = serde_json::Map::new();
        for (&(name, _), (row, nav)) in cfg.worlds.iter().zip(per.by_ref()) {
            bars.push((format!("{name} m={steps}"), nav));
            worlds.insert(name.to_string(), row);
        }
        out.insert(
            format!("m{steps}"),
            json!({"steps": steps, "sequences": cfg.nav_sequences, "episodes": episodes,
                   "worlds": Value::Object(worlds)}),
        );
    }
    let png = plot_navigation(&bars)?;
    Ok((Value::Object(out), png))
}

/// The navigation experiment on one world at `steps` per sequence: its JSON and the comparison.
fn navigation_world(
    cfg: &Config,
    steps: u32,
    episodes: u32,
    name: &str,
    goal: &str,
) -> Result<(Value, NavComparison)> {
    let config = RobotConfig::default();
    let avoid = AvoidParams::default();
    let world = cfg.world(name)?;
    let (split, bumps) = cfg.data_n(&world, &config, steps, &avoid, cfg.nav_sequences, episodes)?;
    let learned = learn_default(&split.train)?;
    let map = &learned.map;
    let assignments = classify_all(map, &split.train)?;
    let task = cfg.task(&world, &config, goal, &avoid, cfg.budget)?;
    let controllers = nav_controllers(&world, map, &split.train, &assignments, &task)?;
    let nav = compare_navigation(&task, map, controllers)?;
    let avoided = split.train.meta().iter().filter(|m| m.avoid).count() as f64
        / split.train.len().max(1) as f64;
    let row = json!({"goal": goal, "states": map.states.len(), "exploration_bumps": bumps,
                     "exploration_avoided_fraction": avoided,
                     "controllers": comparison(&nav)});
    Ok((row, nav))
}

/// The controllers of the navigation experiment on `map` (learned from `train`): QMDP and
/// nearest-state with the hard goal, QMDP without turn costs, with the soft goal and with the
/// executed-turn model, always straight, and the 1 m ground-truth oracle.
fn nav_controllers(
    world: &World,
    map: &Map,
    train: &Dataset,
    assignments: &[u32],
    task: &NavTask<'_>,
) -> Result<Vec<(String, Controller)>> {
    let hard = region_goal(task, map, train, assignments, GOAL_THRESHOLD)?;
    let soft = region_goal(task, map, train, assignments, 0.0)?;
    let with = |policy: PolicyKind, turn_cost: f64| NavSettings {
        policy,
        turn_cost_per_90_deg: turn_cost,
        ..nav_settings()
    };
    let base = nav_settings().turn_cost_per_90_deg;
    let mut controllers = vec![
        (
            "qmdp".to_string(),
            map_controller(
                map,
                train,
                assignments,
                hard.clone(),
                with(PolicyKind::Qmdp, base),
            )?,
        ),
        (
            "nearest".to_string(),
            map_controller(
                map,
                train,
                assignments,
                hard.clone(),
                with(PolicyKind::Nearest, base),
            )?,
        ),
        (
            "qmdp_no_turn_cost".to_string(),
            map_controller(
                map,
                train,
                assignments,
                hard.clone(),
                with(PolicyKind::Qmdp, 0.0),
            )?,
        ),
        (
            "qmdp_soft_goal".to_string(),
            map_controller(map, train, assignments, soft, with(PolicyKind::Qmdp, base))?,
        ),
        (
            "qmdp_executed_model".to_string(),
            Controller::Map(Box::new(Navigator::new(
                map,
                hard.clone(),
                with(PolicyKind::Qmdp, base),
            )?)),
        ),
        ("straight".to_string(), Controller::Fixed(0)),
        (
            "wall".to_string(),
            Controller::WallFollow(Box::new(WallFollower::new(
                &task.config.ring,
                map.layout.steps,
                map.layout.step_cm,
                WallParams::default(),
            )?)),
        ),
    ];
    controllers.push((
        "oracle_1m".to_string(),
        oracle_controller(world, map, train, task)?,
    ));
    Ok(controllers)
}

/// The oracle: the map controller's planner (default turn cost) on the ground-truth grid of
/// 1 m x 30 deg cells, estimated from `train`, acting on the robot's true cell.
fn oracle_controller(
    world: &World,
    map: &Map,
    train: &Dataset,
    task: &NavTask<'_>,
) -> Result<Controller> {
    let base = nav_settings().turn_cost_per_90_deg;
    let plan_params = nav_settings().plan.with_turn_cost(base, |x| {
        map.layout.actions.get(x as usize).and_then(|d| d.turn_deg)
    });
    let oracle = OraclePlan::from_training(
        world,
        PoseGrid::new(world, 100.0, 12)?,
        train.meta(),
        train.actions.len(),
        &task.region,
        GOAL_THRESHOLD,
        &plan_params,
    )?;
    Ok(Controller::Oracle(Box::new(oracle)))
}

mod plots;
#[cfg(test)]
mod tests;
