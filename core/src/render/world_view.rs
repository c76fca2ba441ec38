//! The world picture shared by `sonarmap render` and the browser: world, regions, trajectory
//! (optionally coloured by state), the robot and its sonar cones with the current readings.

use super::scene::{self, View};
use super::{new_pixmap, RenderError, Rgba};
use crate::dataset::Dataset;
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

/// A trail through the sequences of a dataset: each sequence's snapshot positions (start pose and
/// `step_cm` along its heading), with a break between episodes.
pub fn dataset_trail(dataset: &Dataset) -> Vec<DVec2> {
    let mut out = Vec::with_capacity(dataset.len() * dataset.steps as usize + 8);
    let mut episode = None;
    for m in dataset.meta() {
        let Some(p) = m.start_pose else { continue };
        if episode.is_some() && episode != Some(m.episode) {
            out.push(DVec2::NAN);
        }
        episode = Some(m.episode);
        let f = p.forward();
        for k in 0..dataset.steps {
            out.push(p.position() + f * (k as f64 * dataset.step_cm));
        }
    }
    out
}
