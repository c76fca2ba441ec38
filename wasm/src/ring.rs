//! The robot panel's sonar ring display: the latest scan drawn around the robot with the same
//! tiny-skia scene code as the world view (cones, robot disc), forward pointing up, with range
//! circles and each sonar's reading.

use sonarmap_core::geom::DVec2;
use sonarmap_core::protocol::Hello;
use sonarmap_core::render::draw::{self, Pen};
use sonarmap_core::render::scene::{self, View};
use sonarmap_core::render::text::{self, Anchor};
use sonarmap_core::render::{plot, Pixmap};
use sonarmap_core::world::DEFAULT_BODY_RADIUS_CM;

/// Widest cone drawn for one sonar (HC-SR04 class sensors).
const MAX_BEAM_DEG: f64 = 30.0;

/// Draws the ring display into `pixmap` (cleared first).
pub fn draw_ring(pixmap: &mut Pixmap, hello: Option<&Hello>, scan: &[f64], scans: u64) {
    pixmap.fill(tiny_skia::Color::WHITE);
    let (w, h) = (pixmap.width(), pixmap.height());
    let centre = (w as f32 / 2.0, h as f32 / 2.0);
    let Some(hello) = hello else {
        text::draw_text(
            pixmap,
            "no robot connected",
            centre.0,
            centre.1,
            13.0,
            draw::TEXT_MUTED,
            Anchor::Center,
        );
        return;
    };
    let range = if hello.max_range_cm.is_finite() && hello.max_range_cm > 0.0 {
        hello.max_range_cm
    } else {
        250.0
    };
    let view = View::fit(DVec2::splat(-range), DVec2::splat(range), w, h, 14.0);
    // Range circles with labels up and to the right of the robot.
    let step = plot::nice_step(range, 4);
    let o = view.world_to_px(DVec2::ZERO);
    let mut r = step;
    while r <= range + 1e-9 {
        let rpx = view.len_px(r);
        draw::circle(
            pixmap,
            o.x as f32,
            o.y as f32,
            rpx,
            None,
            Some(Pen::solid([215, 215, 215, 255], 1.0)),
        );
        let d = std::f32::consts::FRAC_1_SQRT_2 * rpx;
        text::draw_text(
            pixmap,
            &format!("{} cm", plot::format_number(r, step)),
            o.x as f32 + d + 2.0,
            o.y as f32 - d - 2.0,
            10.0,
            [150, 150, 150, 255],
            Anchor::BottomLeft,
        );
        r += step;
    }
    // Forward axis.
    let top = view.world_to_px(DVec2::new(0.0, range));
    draw::line(
        pixmap,
        o.x as f32,
        o.y as f32,
        top.x as f32,
        top.y as f32,
        Pen::dashed([200, 200, 200, 255], 1.0),
    );
    let bearings_rad: Vec<f64> = hello.bearings_deg.iter().map(|b| b.to_radians()).collect();
    let n = bearings_rad.len().max(1);
    let beam_rad = (0.9 * 360.0 / n as f64).min(MAX_BEAM_DEG).to_radians();
    let heading = std::f64::consts::FRAC_PI_2;
    if scan.len() == bearings_rad.len() {
        scene::draw_sonar(
            pixmap,
            &view,
            (DVec2::ZERO, heading),
            &bearings_rad,
            scan,
            beam_rad,
            range,
        );
        // Each reading at the tip of its cone (max range = no echo, shown as a dash).
        for (&b, &reading) in bearings_rad.iter().zip(scan) {
            let no_echo = reading >= range - 1e-9;
            let at = if no_echo {
                0.82 * range
            } else {
                reading.max(0.0)
            };
            let dir = DVec2::new((heading + b).cos(), (heading + b).sin());
            let p = view.world_to_px(dir * (at + 0.07 * range).min(range * 0.95));
            let label = if no_echo {
                "–".to_string()
            } else {
                format!("{reading:.0}")
            };
            text::draw_text_halo(
                pixmap,
                &label,
                p.x as f32,
                p.y as f32,
                10.0,
                if no_echo {
                    [150, 150, 150, 255]
                } else {
                    [16, 63, 140, 255]
                },
                [255, 255, 255, 255],
                Anchor::Center,
            );
        }
    }
    scene::draw_robot(
        pixmap,
        &view,
        (DVec2::ZERO, heading),
        DEFAULT_BODY_RADIUS_CM,
    );
    let caption = if scans == 0 {
        "no scan yet".to_string()
    } else {
        format!("{} sonars · scan {scans}", hello.bearings_deg.len())
    };
    text::draw_text(
        pixmap,
        &caption,
        6.0,
        h as f32 - 4.0,
        11.0,
        draw::TEXT_MUTED,
        Anchor::BottomLeft,
    );
}
