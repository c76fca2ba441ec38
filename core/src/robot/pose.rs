//! Robot pose in the world frame: position in cm, heading in radians counter-clockwise from +x.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A pose in the world frame (`x_cm`, `y_cm`, `heading_rad` counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub x_cm: f64,
    pub y_cm: f64,
    pub heading_rad: f64,
}

impl Pose {
    pub fn new(x_cm: f64, y_cm: f64, heading_rad: f64) -> Self {
        Self {
            x_cm,
            y_cm,
            heading_rad,
        }
    }

    /// The position as a vector (cm, world frame).
    pub fn position(&self) -> DVec2 {
        DVec2::new(self.x_cm, self.y_cm)
    }

    /// The unit vector the robot faces (world frame), computed with `libm`.
    pub fn forward(&self) -> DVec2 {
        DVec2::new(libm::cos(self.heading_rad), libm::sin(self.heading_rad))
    }

    /// Heading in degrees, normalised to `(-180, 180]`.
    pub fn heading_deg(&self) -> f64 {
        normalize_angle_rad(self.heading_rad).to_degrees()
    }

    /// A point given in the robot frame (x forward, y left), expressed in the world frame.
    pub fn to_world(&self, p_in_robot: DVec2) -> DVec2 {
        let (s, c) = (libm::sin(self.heading_rad), libm::cos(self.heading_rad));
        DVec2::new(
            self.x_cm + c * p_in_robot.x - s * p_in_robot.y,
            self.y_cm + s * p_in_robot.x + c * p_in_robot.y,
        )
    }
}

/// An angle wrapped into `(-pi, pi]`.
pub fn normalize_angle_rad(a: f64) -> f64 {
    use std::f64::consts::PI;
    let shifted = a + PI;
    // fmod(x, y) is exact, so where its result is known it is computed directly (the behaviour
    // normalises hundreds of angles per sequence, nearly all within one turn of the range):
    // it is x itself for |x| < y, and x - y for y <= x < 2y (exactly representable by
    // Sterbenz's lemma, so the subtraction is exact too).
    let tau = 2.0 * PI;
    let mut x = if shifted > -tau && shifted < tau {
        shifted
    } else if (tau..2.0 * tau).contains(&shifted) {
        shifted - tau
    } else {
        libm::fmod(shifted, tau)
    };
    if x < 0.0 {
        x += 2.0 * PI;
    }
    let r = x - PI;
    if r <= -PI {
        r + 2.0 * PI
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::Strategy;

    #[test]
    fn normalizes_angles_into_half_open_interval() {
        use std::f64::consts::PI;
        assert!((normalize_angle_rad(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle_rad(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle_rad(0.5) - 0.5).abs() < 1e-12);
        assert!((normalize_angle_rad(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
    }

    /// The definition: `fmod` always.
    fn normalize_reference(a: f64) -> f64 {
        use std::f64::consts::PI;
        let mut x = libm::fmod(a + PI, 2.0 * PI);
        if x < 0.0 {
            x += 2.0 * PI;
        }
        let r = x - PI;
        if r <= -PI {
            r + 2.0 * PI
        } else {
            r
        }
    }

    proptest::proptest! {
        #[test]
        fn normalize_equals_the_fmod_definition(
            a in proptest::prop_oneof![
                -20.0..20.0f64,
                -1e6..1e6f64,
                (-8i32..=8).prop_map(|k| k as f64 * std::f64::consts::PI),
                (-8i32..=8, -3i32..=3).prop_map(|(k, u)| {
                    let x = k as f64 * std::f64::consts::PI;
                    f64::from_bits((x.to_bits() as i64 + u as i64) as u64)
                }),
                proptest::prelude::Just(f64::NAN),
                proptest::prelude::Just(f64::INFINITY),
            ],
        ) {
            let (got, want) = (normalize_angle_rad(a), normalize_reference(a));
            proptest::prop_assert!(got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()), "{} {} {}", a, got, want);
        }
    }

    #[test]
    fn robot_frame_to_world_frame() {
        let p = Pose::new(10.0, 20.0, std::f64::consts::FRAC_PI_2);
        let w = p.to_world(DVec2::new(5.0, 0.0));
        assert!((w.x - 10.0).abs() < 1e-12 && (w.y - 25.0).abs() < 1e-12);
    }
}
