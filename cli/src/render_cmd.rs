//! `sonarmap render`: the world, the robot, its sonar beams and the trajectories of a dataset.

use crate::common::{load_dataset, load_world, write_atomic};
use anyhow::{bail, Result};
use clap::Args;
use serde_json::json;
use sonarmap_core::explore::RobotConfig;
use sonarmap_core::render::encode_png;
use sonarmap_core::render::world_view::{
    coverage_cells, dataset_trail, draw_world, fit_world, RobotOverlay, WorldOverlay,
};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// World file (JSON).
    #[arg(long)]
    pub world: PathBuf,
    /// A dataset whose trajectories (ground-truth start poses) are drawn.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1000)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
    /// Draw the labelled ground-truth regions.
    #[arg(long)]
    pub regions: bool,
    /// Shade the 50 cm cells holding a sequence start of `--data` (the coverage overlay).
    #[arg(long, requires = "data")]
    pub coverage: bool,
}

pub fn run(a: RenderArgs) -> Result<String> {
    if !(16..=8192).contains(&a.width) || !(16..=8192).contains(&a.height) {
        bail!(
            "--width/--height: expected 16 to 8192 pixels, found {}x{}",
            a.width,
            a.height
        );
    }
    let world = load_world(&a.world)?;
    let config = RobotConfig::default();
    let dataset = a.data.as_deref().map(load_dataset).transpose()?;
    let trail = dataset.as_ref().map(dataset_trail).unwrap_or_default();
    let cells = match &dataset {
        Some(d) if a.coverage => coverage_cells(d),
        _ => Vec::new(),
    };
    // The robot: at the last sequence's start with that sequence's last snapshot readings, or at
    // the world's start with a noiseless scan.
    let (pose, readings, bearings) = match dataset
        .as_ref()
        .and_then(|d| d.meta().last().and_then(|m| m.start_pose).map(|p| (d, p)))
    {
        Some((d, p)) => {
            let i = d.len() - 1;
            let r = d.sensors();
            let seq = d.sequence(i);
            let last = seq[seq.len() - r..].to_vec();
            let f = p.forward() * ((d.steps - 1) as f64 * d.step_cm);
            let pose = sonarmap_core::robot::Pose::new(p.x_cm + f.x, p.y_cm + f.y, p.heading_rad);
            let bearings = d.bearings_deg.iter().map(|b| b.to_radians()).collect();
            (pose, last, bearings)
        }
        None => {
            let mut scan = vec![0.0; config.ring.len()];
            config
                .sonar
                .scan_noiseless(&config.ring, world.index(), &world.start, &mut scan);
            let bearings = config.ring.mounts.iter().map(|m| m.bearing_rad).collect();
            (world.start, scan, bearings)
        }
    };
    let bearings: Vec<f64> = bearings;
    let view = fit_world(&world, a.width, a.height);
    let overlay = WorldOverlay {
        trail: &trail,
        trail_colors: None,
        robot: Some(RobotOverlay {
            pose,
            radius_cm: config.body_radius_cm,
            bearings_rad: &bearings,
            readings_cm: &readings,
            beam_width_rad: config.sonar.beam_width_deg.to_radians(),
            max_range_cm: dataset
                .as_ref()
                .map(|d| d.max_range_cm)
                .unwrap_or(config.sonar.max_range_cm),
        }),
        regions: a.regions,
        coverage: &cells,
    };
    let pixmap = draw_world(&world, &view, &overlay)?;
    write_atomic(&a.out, &encode_png(&pixmap)?)?;
    Ok(
        json!({"out": a.out.display().to_string(), "width": a.width, "height": a.height,
              "sequences": dataset.as_ref().map(|d| d.len()).unwrap_or(0)})
        .to_string(),
    )
}
