//! `sonarmap explore`.

use crate::common::{load_world, write_atomic, Progress};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use sonarmap_core::explore::metrics::{reference_cells, Coverage, ReferenceSpec, TurnStats};
use sonarmap_core::explore::{AvoidParams, Avoidance, ExploreParams, Explorer, RobotConfig};
use sonarmap_core::robot::SonarModel;
use sonarmap_core::DEFAULT_SEED;
use std::path::PathBuf;
use std::time::Instant;

/// The sonar model's defaults (clap reads every default below from core).
fn sonar() -> SonarModel {
    SonarModel::default()
}

/// The exploration defaults.
fn explore_defaults() -> ExploreParams {
    ExploreParams::default()
}

/// Sonar model options (every parameter of the physical model; defaults documented in core).
#[derive(Args, Debug, Clone)]
pub struct SonarArgs {
    /// Full beam width of each sonar, degrees.
    #[arg(long, default_value_t = sonar().beam_width_deg)]
    pub beam_width_deg: f64,
    /// Rays sampled across each beam.
    #[arg(long, default_value_t = sonar().rays_per_beam)]
    pub rays_per_beam: u32,
    /// Maximum range, cm (readings with no echo report this).
    #[arg(long, default_value_t = sonar().max_range_cm)]
    pub max_range_cm: f64,
    /// Minimum range, cm (nearer echoes read this).
    #[arg(long, default_value_t = sonar().min_range_cm)]
    pub min_range_cm: f64,
    /// Critical incidence angle, degrees: surfaces faced beyond it reflect the pulse away.
    #[arg(long, default_value_t = sonar().critical_angle_deg)]
    pub critical_angle_deg: f64,
    /// Model one-bounce multipath echoes (longer false ranges).
    #[arg(long)]
    pub multipath: bool,
    /// Range noise: constant part of the standard deviation, cm.
    #[arg(long, default_value_t = sonar().noise_const_cm)]
    pub noise_const_cm: f64,
    /// Range noise: proportional part of the standard deviation (fraction of the range).
    #[arg(long, default_value_t = sonar().noise_proportional)]
    pub noise_proportional: f64,
    /// Probability that a reading drops out (reports max range).
    #[arg(long, default_value_t = sonar().dropout_probability)]
    pub dropout: f64,
    /// Wall ends and corners inside the beam echo up to this range, cm (0 = no edge echoes).
    #[arg(long, default_value_t = sonar().edge_echo_range_cm)]
    pub edge_echo_range_cm: f64,
}

impl SonarArgs {
    pub fn apply(&self, config: &mut RobotConfig) {
        let s = &mut config.sonar;
        s.beam_width_deg = self.beam_width_deg;
        s.rays_per_beam = self.rays_per_beam;
        s.max_range_cm = self.max_range_cm;
        s.min_range_cm = self.min_range_cm;
        s.critical_angle_deg = self.critical_angle_deg;
        s.multipath = self.multipath;
        s.noise_const_cm = self.noise_const_cm;
        s.noise_proportional = self.noise_proportional;
        s.dropout_probability = self.dropout;
        s.edge_echo_range_cm = self.edge_echo_range_cm;
    }
}

/// Exploration options shared by `explore` and `run`.
#[derive(Args, Debug, Clone)]
pub struct ExploreOpts {
    /// World file (JSON, see worlds/README.md).
    #[arg(long)]
    pub world: PathBuf,
    /// Number of sequences to record.
    #[arg(long, default_value_t = explore_defaults().sequences)]
    pub sequences: u32,
    /// Seed: one seed reproduces the run bit for bit.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Snapshots per sequence (m).
    #[arg(long, default_value_t = explore_defaults().steps)]
    pub steps: u32,
    /// Distance between snapshots, cm.
    #[arg(long, default_value_t = explore_defaults().step_cm)]
    pub step_cm: f64,
    /// Episodes (each after the first starts at a random free pose).
    #[arg(long, default_value_t = explore_defaults().episodes)]
    pub episodes: u32,
    /// What collision avoidance tests paths against: `sonar` (what the robot heard) or `exact`
    /// (the true walls; a simulator-only yardstick).
    #[arg(long, default_value = explore_defaults().avoidance.name(), value_parser = parse_avoidance)]
    pub avoidance: Avoidance,
    /// Collision avoidance: clearance kept between the body and any surface, cm.
    #[arg(long, default_value_t = explore_defaults().avoid.margin_cm)]
    pub avoid_margin_cm: f64,
    /// Collision avoidance: how far a heard surface is assumed to go on beyond the echo's cone,
    /// at each end, cm.
    #[arg(long, default_value_t = explore_defaults().avoid.extension_cm)]
    pub avoid_extension_cm: f64,
    /// Collision avoidance: largest distance an echo's arc reaches across the sensor axis, cm.
    #[arg(long, default_value_t = explore_defaults().avoid.arc_spread_cm)]
    pub avoid_arc_spread_cm: f64,
    #[command(flatten)]
    pub sonar: SonarArgs,
}

impl ExploreOpts {
    /// The collision avoidance settings of these options.
    pub fn avoid_params(&self) -> AvoidParams {
        AvoidParams {
            margin_cm: self.avoid_margin_cm,
            extension_cm: self.avoid_extension_cm,
            arc_spread_cm: self.avoid_arc_spread_cm,
            ..explore_defaults().avoid
        }
    }

    /// The robot: core's default with the sonar flags.
    pub fn config(&self) -> RobotConfig {
        let mut config = RobotConfig::default();
        self.sonar.apply(&mut config);
        config
    }

    /// The exploration settings: core's default with the flags.
    pub fn params(&self) -> ExploreParams {
        ExploreParams {
            sequences: self.sequences,
            steps: self.steps,
            step_cm: self.step_cm,
            episodes: self.episodes,
            avoidance: self.avoidance,
            avoid: self.avoid_params(),
            ..explore_defaults()
        }
    }
}

fn parse_avoidance(s: &str) -> Result<Avoidance, String> {
    match s {
        "sonar" => Ok(Avoidance::Sonar),
        "exact" => Ok(Avoidance::Exact),
        other => Err(format!("expected `sonar` or `exact`, found `{other}`")),
    }
}

#[derive(Args, Debug)]
pub struct ExploreArgs {
    #[command(flatten)]
    pub opts: ExploreOpts,
    /// Output dataset (CSV, see docs/formats.md).
    #[arg(long)]
    pub out: PathBuf,
    /// Also report coverage: the share of the world's reference cells (50 cm cells with at
    /// least 5 sequence starts in a 200-episode, 20,000-sequence random-start run, seed 7, same
    /// steps and sonar, sonar avoidance) holding a sequence start. Runs that reference exploration too.
    #[arg(long)]
    pub coverage: bool,
}

/// Explore and return the dataset with the summary JSON.
pub fn explore(opts: &ExploreOpts) -> Result<(sonarmap_core::dataset::Dataset, serde_json::Value)> {
    let world = load_world(&opts.world)?;
    let start = Instant::now();
    let mut explorer = Explorer::new(&world, opts.config(), opts.params(), opts.seed)?;
    let mut progress = Progress::new("explore");
    explorer.run(|done, total| progress.update(done as u64, total as u64));
    let seconds = start.elapsed().as_secs_f64();
    let stats = explorer.stats();
    let turns = TurnStats::of(explorer.dataset());
    let summary = json!({
        "sequences": stats.sequences,
        "snapshots": stats.snapshots,
        "avoidances": stats.avoidances,
        "bumps": stats.bumps,
        "ended_early": stats.ended_early,
        "avoidance": opts.avoidance.name(),
        "override_share": turns.override_share,
        "reversal_share": turns.reversal_share,
        "outside_paper_share": turns.outside_paper_share,
        "action_counts": turns.action_counts,
        "seconds": seconds,
    });
    Ok((explorer.into_dataset(), summary))
}

pub fn run(args: ExploreArgs) -> Result<String> {
    let (dataset, mut summary) = explore(&args.opts)?;
    if args.coverage {
        let world = load_world(&args.opts.world)?;
        let config = args.opts.config();
        let params = ExploreParams {
            steps: args.opts.steps,
            step_cm: args.opts.step_cm,
            avoid: args.opts.avoid_params(),
            ..ExploreParams::default()
        };
        let reference = reference_cells(&world, &config, &params, &ReferenceSpec::default())?;
        summary["coverage"] = serde_json::to_value(Coverage::of(&dataset, &reference))?;
    }
    write_atomic(&args.out, dataset.to_csv().as_bytes())?;
    Ok(summary.to_string())
}
