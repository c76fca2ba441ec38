//! `sonarmap explore`.

use crate::common::{load_world, write_atomic, Progress};
use anyhow::Result;
use clap::Args;
use serde_json::json;
use sonarmap_core::explore::metrics::{reference_cells, Coverage, ReferenceSpec, TurnStats};
use sonarmap_core::explore::{AvoidParams, Avoidance, ExploreParams, Explorer, RobotConfig};
use std::path::PathBuf;
use std::time::Instant;

/// Sonar model options (every parameter of the physical model; defaults documented in core).
#[derive(Args, Debug, Clone)]
pub struct SonarArgs {
    /// Full beam width of each sonar, degrees.
    #[arg(long, default_value_t = 30.0)]
    pub beam_width_deg: f64,
    /// Rays sampled across each beam.
    #[arg(long, default_value_t = 7)]
    pub rays_per_beam: u32,
    /// Maximum range, cm (readings with no echo report this).
    #[arg(long, default_value_t = 250.0)]
    pub max_range_cm: f64,
    /// Critical incidence angle, degrees: surfaces faced beyond it reflect the pulse away.
    #[arg(long, default_value_t = 20.0)]
    pub critical_angle_deg: f64,
    /// Model one-bounce multipath echoes (longer false ranges).
    #[arg(long)]
    pub multipath: bool,
    /// Range noise: constant part of the standard deviation, cm.
    #[arg(long, default_value_t = 1.0)]
    pub noise_const_cm: f64,
    /// Range noise: proportional part of the standard deviation (fraction of the range).
    #[arg(long, default_value_t = 0.01)]
    pub noise_proportional: f64,
    /// Probability that a reading drops out (reports max range).
    #[arg(long, default_value_t = 0.002)]
    pub dropout: f64,
}

impl SonarArgs {
    pub fn apply(&self, config: &mut RobotConfig) {
        let s = &mut config.sonar;
        s.beam_width_deg = self.beam_width_deg;
        s.rays_per_beam = self.rays_per_beam;
        s.max_range_cm = self.max_range_cm;
        s.critical_angle_deg = self.critical_angle_deg;
        s.multipath = self.multipath;
        s.noise_const_cm = self.noise_const_cm;
        s.noise_proportional = self.noise_proportional;
        s.dropout_probability = self.dropout;
    }
}

/// Exploration options shared by `explore` and `run`.
#[derive(Args, Debug, Clone)]
pub struct ExploreOpts {
    /// World file (JSON, see worlds/README.md).
    #[arg(long)]
    pub world: PathBuf,
    /// Number of sequences to record.
    #[arg(long, default_value_t = 3000)]
    pub sequences: u32,
    /// Seed: one seed reproduces the run bit for bit.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Snapshots per sequence (m).
    #[arg(long, default_value_t = 4)]
    pub steps: u32,
    /// Distance between snapshots, cm.
    #[arg(long, default_value_t = 20.0)]
    pub step_cm: f64,
    /// Episodes (each after the first starts at a random free pose).
    #[arg(long, default_value_t = 1)]
    pub episodes: u32,
    /// What collision avoidance tests paths against: `sonar` (what the robot heard) or `exact`
    /// (the true walls; a simulator-only yardstick).
    #[arg(long, default_value = "sonar", value_parser = parse_avoidance)]
    pub avoidance: Avoidance,
    /// Collision avoidance: clearance kept between the body and any surface, cm.
    #[arg(long, default_value_t = AvoidParams::default().margin_cm)]
    pub avoid_margin_cm: f64,
    /// Collision avoidance: how far a heard surface is assumed to go on beyond the echo's cone,
    /// at each end, cm.
    #[arg(long, default_value_t = AvoidParams::default().extension_cm)]
    pub avoid_extension_cm: f64,
    #[command(flatten)]
    pub sonar: SonarArgs,
}

impl ExploreOpts {
    /// The collision avoidance settings of these options.
    pub fn avoid_params(&self) -> AvoidParams {
        AvoidParams {
            margin_cm: self.avoid_margin_cm,
            extension_cm: self.avoid_extension_cm,
            ..AvoidParams::default()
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
    let mut config = RobotConfig::default();
    opts.sonar.apply(&mut config);
    let params = ExploreParams {
        sequences: opts.sequences,
        steps: opts.steps,
        step_cm: opts.step_cm,
        episodes: opts.episodes,
        avoidance: opts.avoidance,
        avoid: opts.avoid_params(),
        ..ExploreParams::default()
    };
    let start = Instant::now();
    let mut explorer = Explorer::new(&world, config, params, opts.seed)?;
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
        let mut config = RobotConfig::default();
        args.opts.sonar.apply(&mut config);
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
