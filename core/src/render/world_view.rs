//! The world picture shared by `sonarmap render` and the browser: world, regions, trajectory
//! (optionally coloured by state), the robot and its sonar cones with the current readings.

use super::scene::{self, View};
use super::{new_pixmap, RenderError, Rgba};
use crate::dataset::Dataset;
use crate::explore::metrics::{starts_per_cell, Cell, COVERAGE_CELL_CM};
use crate::explore::RobotConfig;
use crate::geom::DVec2;
use crate::robot::Pose;
use crate::world::World;
use tiny_skia::Pixmap;

/// What to draw on top of the world.
#[derive(Debug, Clone, Default)]
pub struct WorldOverlay<'a> {
    /// Body-centre trail (NaN points break the line).
    pub trail: &'a [DVec2],
    /// Colour of each trail segment (e.g. by state), if any.
    pub trail_colors: Option<&'a [Rgba]>,
    /// The robot, with its sonar bearings (robot frame, rad) and latest readings (cm).
    pub robot: Option<RobotOverlay<'a>>,
    /// Draw the labelled regions.
    pub regions: bool,
    /// Coverage cells to shade (see [`crate::explore::metrics`]): e.g. the cells holding a
    /// sequence start, from [`coverage_cells`].
    pub coverage: &'a [Cell],
}

/// The robot on the picture.
#[derive(Debug, Clone)]
pub struct RobotOverlay<'a> {
    pub pose: Pose,
    pub radius_cm: f64,
    pub bearings_rad: &'a [f64],
    pub readings_cm: &'a [f64],
    pub beam_width_rad: f64,
    pub max_range_cm: f64,
}

/// The view that fits the whole world into `width × height` pixels.
pub fn fit_world(world: &World, width_px: u32, height_px: u32) -> View {
    let (lo, hi) = world.bounds();
    View::fit(lo, hi, width_px, height_px, 16.0)
}

/// Draw the world and the overlay into a new pixmap.
pub fn draw_world(
    world: &World,
    view: &View,
    overlay: &WorldOverlay<'_>,
) -> Result<Pixmap, RenderError> {
    let mut pixmap = new_pixmap(view.width_px, view.height_px, [255, 255, 255, 255])?;
    draw_world_into(&mut pixmap, world, view, overlay);
    Ok(pixmap)
}

/// Draw the world and the overlay into an existing pixmap (cleared first).
pub fn draw_world_into(
    pixmap: &mut Pixmap,
    world: &World,
    view: &View,
    overlay: &WorldOverlay<'_>,
) {
    pixmap.fill(tiny_skia::Color::WHITE);
    if overlay.regions {
        let regions: Vec<(String, Vec<DVec2>)> = world
            .regions
            .iter()
            .map(|r| (r.label.clone(), r.polygon.clone()))
            .collect();
        scene::draw_regions(pixmap, view, &regions);
    }
    if !overlay.coverage.is_empty() {
        scene::draw_cells(pixmap, view, overlay.coverage, COVERAGE_CELL_CM);
    }
    scene::draw_walls(pixmap, view, &world.walls, &world.obstacles);
    if !overlay.trail.is_empty() {
        scene::draw_trajectory(pixmap, view, overlay.trail, overlay.trail_colors);
    }
    if let Some(r) = &overlay.robot {
        scene::draw_sonar(
            pixmap,
            view,
            (r.pose.position(), r.pose.heading_rad),
            r.bearings_rad,
            r.readings_cm,
            r.beam_width_rad,
            r.max_range_cm,
        );
        scene::draw_robot(
            pixmap,
            view,
            (r.pose.position(), r.pose.heading_rad),
            r.radius_cm,
        );
    }
    scene::draw_scale_bar(pixmap, view);
}

/// The coverage cells a dataset visits: those holding at least one sequence start.
pub fn coverage_cells(dataset: &Dataset) -> Vec<Cell> {
    starts_per_cell(dataset).into_keys().collect()
}

/// A trail through the sequences of a dataset: each sequence's snapshot positions (start pose and
/// `step_cm` along its heading), with a break between episodes.
pub fn dataset_trail(dataset: &Dataset) -> Vec<DVec2> {
    dataset_trail_colored(dataset, |_| [0, 0, 0, 0]).0
}

/// [`dataset_trail`] with a colour for every point: `color_of(i)` for the points of sequence `i`
/// (and for the break before it).
pub fn dataset_trail_colored(
    dataset: &Dataset,
    color_of: impl Fn(usize) -> Rgba,
) -> (Vec<DVec2>, Vec<Rgba>) {
    let mut points = Vec::with_capacity(dataset.len() * dataset.steps as usize + 8);
    let mut colors = Vec::with_capacity(points.capacity());
    let mut episode = None;
    for (i, m) in dataset.meta().iter().enumerate() {
        let Some(p) = m.start_pose else { continue };
        let color = color_of(i);
        if episode.is_some() && episode != Some(m.episode) {
            points.push(DVec2::NAN);
            colors.push(color);
        }
        episode = Some(m.episode);
        let f = p.forward();
        for k in 0..dataset.steps {
            points.push(p.position() + f * (f64::from(k) * dataset.step_cm));
            colors.push(color);
        }
    }
    (points, colors)
}

/// A dataset's trail coloured by the state of each sequence (`assignments`, one per sequence, in
/// the [`scene::state_palette`] of `n_states`); `None` when the assignments are not this
/// dataset's.
pub fn dataset_trail_by_state(
    dataset: &Dataset,
    assignments: &[u32],
    n_states: usize,
) -> Option<(Vec<DVec2>, Vec<Rgba>)> {
    if assignments.len() != dataset.len() {
        return None;
    }
    let palette = scene::state_palette(n_states);
    Some(dataset_trail_colored(dataset, |i| {
        palette
            .get(assignments[i] as usize)
            .copied()
            .unwrap_or(UNASSIGNED_TRAIL)
    }))
}

/// The trail colour of a sequence whose state has no palette entry.
pub const UNASSIGNED_TRAIL: Rgba = [31, 119, 180, 220];

/// A robot to draw, owning its values (what a view keeps between frames).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPicture {
    pub pose: Pose,
    pub readings_cm: Vec<f64>,
    pub bearings_rad: Vec<f64>,
    pub beam_width_rad: f64,
    pub max_range_cm: f64,
    pub radius_cm: f64,
}

impl RobotPicture {
    /// The robot of `config` at `pose` with `readings_cm`.
    pub fn of_config(pose: Pose, readings_cm: Vec<f64>, config: &RobotConfig) -> Self {
        RobotPicture {
            pose,
            readings_cm,
            bearings_rad: config.ring.mounts.iter().map(|m| m.bearing_rad).collect(),
            beam_width_rad: config.sonar.beam_width_deg.to_radians(),
            max_range_cm: config.sonar.max_range_cm,
            radius_cm: config.body_radius_cm,
        }
    }

    /// The robot of `config` at `pose` in `world` with a noiseless scan.
    pub fn scanning(world: &World, pose: Pose, config: &RobotConfig) -> Self {
        let mut scan = vec![0.0; config.ring.len()];
        config
            .sonar
            .scan_noiseless(&config.ring, world.index(), &pose, &mut scan);
        Self::of_config(pose, scan, config)
    }

    /// The overlay that draws it.
    pub fn overlay(&self) -> RobotOverlay<'_> {
        RobotOverlay {
            pose: self.pose,
            radius_cm: self.radius_cm,
            bearings_rad: &self.bearings_rad,
            readings_cm: &self.readings_cm,
            beam_width_rad: self.beam_width_rad,
            max_range_cm: self.max_range_cm,
        }
    }
}
