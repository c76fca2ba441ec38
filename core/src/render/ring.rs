//! The robot panel's sonar ring display: the latest scan drawn around the robot with the same
//! scene code as the world view (cones, robot disc), forward pointing up, with range circles and
//! each sonar's reading.

use super::draw::{self, Pen};
use super::scene::{self, View};
use super::text::{self, Anchor};
use super::{plot, Pixmap};
use crate::geom::DVec2;
use crate::protocol::Hello;
use crate::world::DEFAULT_BODY_RADIUS_CM;

/// Widest cone drawn for one sonar (HC-SR04 class sensors).
const MAX_BEAM_DEG: f64 = 30.0;

/// What the ring display says about the link: whether a robot is connected, has announced
/// itself and has scanned (the caption under the ring, or the centre text before a `HELLO`).
pub fn ring_caption(connected: bool, hello: Option<&Hello>, scans: u64) -> String {
    match (connected, hello, scans) {
        (false, None, _) => "no robot connected".into(),
        (false, Some(_), 0) => "not connected".into(),
        (false, Some(h), n) => format!(
            "not connected · last scan {n} of {} sonars",
            h.bearings_deg.len()
        ),
        (true, None, _) => "connected, waiting for the robot's HELLO".into(),
        (true, Some(_), 0) => "connected, no scan yet".into(),
        (true, Some(h), n) => format!("{} sonars · scan {n}", h.bearings_deg.len()),
    }
}

/// Draws the ring display into `pixmap` (cleared first): the latest scan around the robot once
/// it has sent its `HELLO`, and [`ring_caption`] for what is known about the link.
pub fn draw_ring(
    pixmap: &mut Pixmap,
    connected: bool,
    hello: Option<&Hello>,
    scan: &[f64],
    scans: u64,
) {
    pixmap.fill(tiny_skia::Color::WHITE);
    let (w, h) = (pixmap.width(), pixmap.height());
    let centre = (w as f32 / 2.0, h as f32 / 2.0);
    let caption = ring_caption(connected, hello, scans);
    let Some(hello) = hello else {
        text::draw_text(
            pixmap,
            &caption,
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
    draw_range_circles(pixmap, &view, range);
    let bearings_rad: Vec<f64> = hello.bearings_deg.iter().map(|b| b.to_radians()).collect();
    if scan.len() == bearings_rad.len() {
        draw_scan(pixmap, &view, &bearings_rad, scan, range);
    }
    scene::draw_robot(
        pixmap,
        &view,
        (DVec2::ZERO, FORWARD_RAD),
        DEFAULT_BODY_RADIUS_CM,
    );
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

/// The robot's forward direction on the display: up.
const FORWARD_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// Range circles with labels up and to the right of the robot, and the forward axis.
fn draw_range_circles(pixmap: &mut Pixmap, view: &View, range: f64) {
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
    let top = view.world_to_px(DVec2::new(0.0, range));
    draw::line(
        pixmap,
        o.x as f32,
        o.y as f32,
        top.x as f32,
        top.y as f32,
        Pen::dashed([200, 200, 200, 255], 1.0),
    );
}

/// The sonar cones of `scan` and each reading at the tip of its cone (max range = no echo,
/// shown as a dash).
fn draw_scan(pixmap: &mut Pixmap, view: &View, bearings_rad: &[f64], scan: &[f64], range: f64) {
    let n = bearings_rad.len().max(1);
    let beam_rad = (0.9 * 360.0 / n as f64).min(MAX_BEAM_DEG).to_radians();
    let heading = FORWARD_RAD;
    scene::draw_sonar(
        pixmap,
        view,
        (DVec2::ZERO, heading),
        bearings_rad,
        scan,
        beam_rad,
        range,
    );
    for (&b, &reading) in bearings_rad.iter().zip(scan) {
        let no_echo = reading >= range - 1e-9;
        let at = if no_echo {
            0.82 * range
        } else {
            reading.max(0.0)
        };
        let dir = DVec2::new(libm::cos(heading + b), libm::sin(heading + b));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn hello() -> Hello {
        Hello {
            version: 1,
            bearings_deg: (0..12).map(|i| f64::from(i) * 30.0).collect(),
            max_range_cm: 250.0,
            wheel_base_cm: 30.0,
            name: "t".into(),
            firmware: "f".into(),
        }
    }

    /// Pixels close to the colour of the echo labels.
    fn label_pixels(pixmap: &Pixmap) -> usize {
        pixmap
            .pixels()
            .iter()
            .filter(|p| p.blue() > 110 && p.red() < 60 && p.green() < 100)
            .count()
    }

    #[test]
    fn echoes_are_labelled_and_a_scan_of_the_wrong_length_is_not_drawn() {
        let mut pixmap = crate::render::new_pixmap(300, 300, draw::WHITE).expect("pixmap");
        draw_ring(&mut pixmap, false, None, &[], 0);
        assert_eq!(label_pixels(&pixmap), 0);
        let h = hello();
        draw_ring(&mut pixmap, true, Some(&h), &[100.0; 12], 1);
        let with_echoes = label_pixels(&pixmap);
        assert!(with_echoes > 50, "{with_echoes} label pixels");
        // No echo anywhere: dashes in grey, no blue labels.
        draw_ring(&mut pixmap, true, Some(&h), &[250.0; 12], 2);
        assert_eq!(label_pixels(&pixmap), 0);
        draw_ring(&mut pixmap, true, Some(&h), &[100.0; 11], 3);
        assert_eq!(label_pixels(&pixmap), 0);
    }

    #[test]
    fn the_caption_says_what_is_known_about_the_link() {
        let h = hello();
        assert_eq!(ring_caption(false, None, 0), "no robot connected");
        assert_eq!(
            ring_caption(true, None, 0),
            "connected, waiting for the robot's HELLO"
        );
        assert_eq!(ring_caption(true, Some(&h), 0), "connected, no scan yet");
        assert_eq!(ring_caption(true, Some(&h), 3), "12 sonars · scan 3");
        assert_eq!(
            ring_caption(false, Some(&h), 3),
            "not connected · last scan 3 of 12 sonars"
        );
        // Connected before the first scan is drawn differently from not connected.
        let mut before = crate::render::new_pixmap(200, 200, draw::WHITE).expect("pixmap");
        let mut after = before.clone();
        draw_ring(&mut before, false, None, &[], 0);
        draw_ring(&mut after, true, None, &[], 0);
        assert_ne!(before.data(), after.data());
    }
}
