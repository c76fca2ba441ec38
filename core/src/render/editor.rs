//! The world editor's picture: a raw world spec (not necessarily valid yet) on a light grid, with
//! a handle on every vertex and the start pose.

use super::draw::{self, Pen};
use super::scene::{self, View};
use super::Pixmap;
use crate::geom::DVec2;
use crate::world::{PointSpec, WorldSpec, DEFAULT_BODY_RADIUS_CM};

/// What is selected in the editor: a wall vertex, an obstacle vertex (polygon `i`, vertex `j`),
/// or the start pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selected {
    WallVertex(usize, usize),
    ObstacleVertex(usize, usize),
    Start,
}

impl Selected {
    /// From the page's `[kind, i, j]` (kind 0 = wall vertex, 1 = obstacle vertex, 2 = start);
    /// `None` for anything else.
    pub fn from_triple(kind: i32, i: i32, j: i32) -> Option<Selected> {
        let (i, j) = (usize::try_from(i).ok(), usize::try_from(j).ok());
        match (kind, i, j) {
            (0, Some(i), Some(j)) => Some(Selected::WallVertex(i, j)),
            (1, Some(i), Some(j)) => Some(Selected::ObstacleVertex(i, j)),
            (2, _, _) => Some(Selected::Start),
            _ => None,
        }
    }
}

/// Draws the editor's picture of `spec` into `pixmap` (cleared first): grid, walls, obstacles,
/// the robot at the start pose, a handle on every vertex (the `selected` one highlighted) and the
/// scale bar.
pub fn draw_spec(pixmap: &mut Pixmap, view: &View, spec: &WorldSpec, selected: Option<Selected>) {
    let pts = |v: &[PointSpec]| {
        v.iter()
            .map(|p| DVec2::new(p.0[0], p.0[1]))
            .collect::<Vec<_>>()
    };
    let walls: Vec<Vec<DVec2>> = spec.walls.iter().map(|w| pts(w)).collect();
    let obstacles: Vec<Vec<DVec2>> = spec.obstacles.iter().map(|o| pts(o)).collect();
    pixmap.fill(tiny_skia::Color::WHITE);
    draw_grid(pixmap, view);
    scene::draw_walls(pixmap, view, &walls, &obstacles);
    let start = DVec2::new(spec.start.x_cm, spec.start.y_cm);
    scene::draw_robot(
        pixmap,
        view,
        (start, spec.start.heading_deg.to_radians()),
        DEFAULT_BODY_RADIUS_CM,
    );
    for (i, poly) in walls.iter().enumerate() {
        for (j, p) in poly.iter().enumerate() {
            handle(
                pixmap,
                view,
                *p,
                selected == Some(Selected::WallVertex(i, j)),
            );
        }
    }
    for (i, poly) in obstacles.iter().enumerate() {
        for (j, p) in poly.iter().enumerate() {
            handle(
                pixmap,
                view,
                *p,
                selected == Some(Selected::ObstacleVertex(i, j)),
            );
        }
    }
    if selected == Some(Selected::Start) {
        handle(pixmap, view, start, true);
    }
    scene::draw_scale_bar(pixmap, view);
}

/// A vertex handle: a small white disc, or a larger red one when selected.
fn handle(pixmap: &mut Pixmap, view: &View, p: DVec2, on: bool) {
    let q = view.world_to_px(p);
    let (fill, r) = if on {
        (draw::RED, 6.0)
    } else {
        ([255, 255, 255, 255], 4.0)
    };
    draw::circle(
        pixmap,
        q.x as f32,
        q.y as f32,
        r,
        Some(fill),
        Some(Pen::solid([40, 40, 40, 255], 1.2)),
    );
}

/// A light grid every metre (every 5 m when metres are under 12 pixels apart).
pub fn draw_grid(pixmap: &mut Pixmap, view: &View) {
    let step_cm = if view.len_px(100.0) >= 12.0 {
        100.0
    } else {
        500.0
    };
    let lo = view.px_to_world(DVec2::new(0.0, f64::from(view.height_px)));
    let hi = view.px_to_world(DVec2::new(f64::from(view.width_px), 0.0));
    let pen = Pen::solid([236, 236, 236, 255], 1.0);
    let mut x = (lo.x / step_cm).floor() * step_cm;
    while x <= hi.x {
        let a = view.world_to_px(DVec2::new(x, lo.y));
        draw::line(
            pixmap,
            a.x as f32,
            0.0,
            a.x as f32,
            view.height_px as f32,
            pen,
        );
        x += step_cm;
    }
    let mut y = (lo.y / step_cm).floor() * step_cm;
    while y <= hi.y {
        let a = view.world_to_px(DVec2::new(lo.x, y));
        draw::line(
            pixmap,
            0.0,
            a.y as f32,
            view.width_px as f32,
            a.y as f32,
            pen,
        );
        y += step_cm;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::parse_spec;

    const SPEC: &str = r#"{"schema_version":1,"name":"t","units":"cm",
        "walls":[[[0,0],[400,0],[400,300],[0,300],[0,0]]],
        "obstacles":[[[150,100],[250,100],[250,200]]],
        "start":{"x_cm":60,"y_cm":60,"heading_deg":0}}"#;

    fn is_red(pixmap: &Pixmap, view: &View, p: DVec2) -> bool {
        let q = view.world_to_px(p);
        let c = pixmap
            .pixel(q.x as u32, q.y as u32)
            .expect("inside")
            .demultiply();
        c.red() > 200 && c.green() < 80 && c.blue() < 80
    }

    #[test]
    fn the_selected_vertex_is_drawn_red_and_the_others_are_not() {
        let spec = parse_spec(SPEC).expect("spec");
        let view = View::fit(DVec2::ZERO, DVec2::new(400.0, 300.0), 400, 300, 16.0);
        let mut pixmap = crate::render::new_pixmap(400, 300, draw::WHITE).expect("pixmap");
        let obstacle = DVec2::new(250.0, 100.0);
        let wall = DVec2::new(400.0, 300.0);
        draw_spec(&mut pixmap, &view, &spec, Selected::from_triple(1, 0, 1));
        assert!(is_red(&pixmap, &view, obstacle));
        assert!(!is_red(&pixmap, &view, wall));
        draw_spec(&mut pixmap, &view, &spec, Selected::from_triple(0, 0, 2));
        assert!(!is_red(&pixmap, &view, obstacle));
        assert!(is_red(&pixmap, &view, wall));
        assert_eq!(Selected::from_triple(0, -1, 0), None);
        assert_eq!(Selected::from_triple(2, 9, 9), Some(Selected::Start));
        assert_eq!(Selected::from_triple(3, 0, 0), None);
    }
}
