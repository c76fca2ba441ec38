//! Power Wheeled Steering (differential drive): two independently driven wheels a wheel base
//! apart. The macro-actions *move d cm* and *turn θ* are wheel commands underneath, and noise is
//! applied per wheel, so a noisy straight move curves a little and a noisy turn also drifts.

use super::pose::{normalize_angle_rad, Pose};
use crate::geom::SegmentIndex;
use crate::rng::SimRng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Drive parameters (all public, defaults documented on each field).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DriveModel {
    /// Distance between the wheels, cm. Default 30.
    pub wheel_base_cm: f64,
    /// Standard deviation of each wheel's travel as a fraction of the commanded travel.
    /// Default 0.01 (1 %).
    pub wheel_noise_fraction: f64,
    /// Length of the chords used to sweep an arc against walls, cm. Default 5.
    pub sweep_step_cm: f64,
}

impl Default for DriveModel {
    fn default() -> Self {
        Self {
            wheel_base_cm: 30.0,
            wheel_noise_fraction: 0.01,
            sweep_step_cm: 5.0,
        }
    }
}

/// Bad drive parameters.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DriveError {
    #[error("drive {field}: expected {expected}, found {found}")]
    Invalid {
        field: &'static str,
        expected: &'static str,
        found: f64,
    },
}

/// What a motion actually did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionOutcome {
    pub pose: Pose,
    /// Distance travelled by the body centre, cm.
    pub travelled_cm: f64,
    /// Whether the body touched a wall (the motion stopped at contact).
    pub bumped: bool,
}

/// Exact pose after the left and right wheels travel `d_left_cm` and `d_right_cm`, with the
/// wheel speeds constant during the motion (a circular arc, or a straight line when equal).
pub fn integrate_wheels(pose: &Pose, d_left_cm: f64, d_right_cm: f64, wheel_base_cm: f64) -> Pose {
    let d = 0.5 * (d_left_cm + d_right_cm);
    let dtheta = (d_right_cm - d_left_cm) / wheel_base_cm;
    let th = pose.heading_rad;
    if dtheta.abs() < 1e-12 {
        return Pose::new(
            pose.x_cm + d * libm::cos(th),
            pose.y_cm + d * libm::sin(th),
            th,
        );
    }
    let radius = d / dtheta;
    let th2 = th + dtheta;
    Pose::new(
        pose.x_cm + radius * (libm::sin(th2) - libm::sin(th)),
        pose.y_cm - radius * (libm::cos(th2) - libm::cos(th)),
        normalize_angle_rad(th2),
    )
}

impl DriveModel {
    /// Check the parameters.
    pub fn validate(&self) -> Result<(), DriveError> {
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DriveError::Invalid {
                    field,
                    expected: "a finite positive number",
                    found: v,
                })
            }
        };
        positive("wheel_base_cm", self.wheel_base_cm)?;
        positive("sweep_step_cm", self.sweep_step_cm)?;
        if !(self.wheel_noise_fraction.is_finite()
            && (0.0..0.5).contains(&self.wheel_noise_fraction))
        {
            return Err(DriveError::Invalid {
                field: "wheel_noise_fraction",
                expected: "a number in [0, 0.5)",
                found: self.wheel_noise_fraction,
            });
        }
        Ok(())
    }

    /// Wheel travels (left, right) for a straight move of `dist_cm`.
    pub fn move_command(&self, dist_cm: f64) -> (f64, f64) {
        (dist_cm, dist_cm)
    }

    /// Wheel travels (left, right) for a turn in place by `angle_rad` (positive = left).
    pub fn turn_command(&self, angle_rad: f64) -> (f64, f64) {
        let s = 0.5 * self.wheel_base_cm * angle_rad;
        (-s, s)
    }

    /// The commanded wheel travels with per-wheel multiplicative noise.
    pub fn noisy(&self, (l, r): (f64, f64), rng: &mut SimRng) -> (f64, f64) {
        let f = self.wheel_noise_fraction;
        (
            l * (1.0 + rng.gaussian(0.0, f)),
            r * (1.0 + rng.gaussian(0.0, f)),
        )
    }

    /// Execute wheel travels from `pose`, sweeping the round body of `radius_cm` along the arc and
    /// stopping its travel at first contact with a wall (a bump; the rotation of the piece of arc
    /// being swept still completes).
    pub fn execute(
        &self,
        pose: &Pose,
        (d_left, d_right): (f64, f64),
        index: &SegmentIndex,
        radius_cm: f64,
    ) -> MotionOutcome {
        let centre_travel = 0.5 * (d_left + d_right);
        let pieces = ((centre_travel.abs() / self.sweep_step_cm).ceil() as usize).max(1);
        let mut current = *pose;
        let mut travelled = 0.0;
        for i in 1..=pieces {
            let f = i as f64 / pieces as f64;
            let target = integrate_wheels(pose, d_left * f, d_right * f, self.wheel_base_cm);
            let chord = target.position() - current.position();
            let len = chord.length();
            if len < 1e-12 {
                current = target;
                continue;
            }
            let dir = chord / len;
            let free = index.sweep_circle(current.position(), dir, len, radius_cm);
            if free < len {
                // Stop the travel at contact, a hair short so the body never overlaps the wall.
                // Turning a round body about its centre cannot move it into the wall, so this
                // piece's rotation still completes (the wheels slip); the rest is dropped. (A
                // turn in place whose noise drifts the centre into a touching wall thus still
                // turns.)
                let ok = (free - 1e-6).max(0.0);
                let p = current.position() + dir * ok;
                return MotionOutcome {
                    pose: Pose::new(p.x, p.y, target.heading_rad),
                    travelled_cm: travelled + ok,
                    bumped: true,
                };
            }
            travelled += len;
            current = target;
        }
        MotionOutcome {
            pose: current,
            travelled_cm: travelled,
            bumped: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{DVec2, Segment};
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: &Pose, b: &Pose) -> bool {
        (a.x_cm - b.x_cm).abs() < 1e-9
            && (a.y_cm - b.y_cm).abs() < 1e-9
            && normalize_angle_rad(a.heading_rad - b.heading_rad).abs() < 1e-9
    }

    #[test]
    fn straight_move_and_turn_in_place() {
        let p = Pose::new(10.0, 20.0, FRAC_PI_2);
        let m = DriveModel::default();
        let (l, r) = m.move_command(30.0);
        assert!(close(
            &integrate_wheels(&p, l, r, 30.0),
            &Pose::new(10.0, 50.0, FRAC_PI_2)
        ));
        let (l, r) = m.turn_command(FRAC_PI_2);
        assert!(close(
            &integrate_wheels(&p, l, r, 30.0),
            &Pose::new(10.0, 20.0, PI)
        ));
    }

    #[test]
    fn quarter_circle_arc_matches_closed_form() {
        // Robot at origin facing +x turns left on a circle of radius R about (0, R):
        // after a quarter circle it is at (R, R) facing +y.
        let (b, big_r) = (30.0, 100.0);
        let quarter = FRAC_PI_2;
        let d_left = (big_r - b / 2.0) * quarter;
        let d_right = (big_r + b / 2.0) * quarter;
        let end = integrate_wheels(&Pose::new(0.0, 0.0, 0.0), d_left, d_right, b);
        assert!(close(&end, &Pose::new(big_r, big_r, FRAC_PI_2)), "{end:?}");
        // A full circle returns to the start.
        let full = integrate_wheels(&Pose::new(5.0, 5.0, 1.0), d_left * 4.0, d_right * 4.0, b);
        assert!(close(&full, &Pose::new(5.0, 5.0, 1.0)), "{full:?}");
        // Right turn (clockwise): centre at (0, -R).
        let end = integrate_wheels(&Pose::new(0.0, 0.0, 0.0), d_right, d_left, b);
        assert!(
            close(&end, &Pose::new(big_r, -big_r, -FRAC_PI_2)),
            "{end:?}"
        );
    }

    #[test]
    fn noise_is_per_wheel_and_seeded() {
        let m = DriveModel::default();
        let mut a = SimRng::seed_from_u64(1);
        let mut b = SimRng::seed_from_u64(1);
        let na = m.noisy((20.0, 20.0), &mut a);
        assert_eq!(na, m.noisy((20.0, 20.0), &mut b));
        assert_ne!(na.0, na.1, "the two wheels get independent noise");
        let end = integrate_wheels(&Pose::new(0.0, 0.0, 0.0), na.0, na.1, m.wheel_base_cm);
        assert!(end.heading_rad.abs() > 0.0, "unequal wheels curve the path");
    }

    /// A wall along x = 100 from y = -50 to 50.
    fn wall_at_x100() -> SegmentIndex {
        SegmentIndex::new(vec![Segment {
            a: DVec2::new(100.0, -50.0),
            b: DVec2::new(100.0, 50.0),
        }])
    }

    #[test]
    fn motion_stops_at_a_wall_and_counts_a_bump() {
        let index = wall_at_x100();
        let m = DriveModel::default();
        let out = m.execute(&Pose::new(0.0, 0.0, 0.0), (200.0, 200.0), &index, 20.0);
        assert!(out.bumped);
        assert!((out.pose.x_cm - 80.0).abs() < 1e-3, "{out:?}");
        assert!((out.travelled_cm - 80.0).abs() < 1e-3);
        let out = m.execute(&Pose::new(0.0, 0.0, 0.0), (40.0, 40.0), &index, 20.0);
        assert!(!out.bumped && (out.pose.x_cm - 40.0).abs() < 1e-9);
    }

    #[test]
    fn a_turn_in_place_touching_a_wall_still_turns() {
        let index = wall_at_x100();
        let m = DriveModel::default();
        // Touching the wall (body edge 1e-6 cm from it); unequal wheels drift the centre
        // towards it while turning left by 90°.
        let start = Pose::new(80.0 - 1e-6, 0.0, 0.0);
        let (l, r) = m.turn_command(FRAC_PI_2);
        let out = m.execute(&start, (l * 0.9, r * 1.1), &index, 20.0);
        assert!(out.bumped, "the drift touches the wall: {out:?}");
        assert!(
            out.pose.x_cm < 80.0,
            "no overlap with the wall at x = 100: {out:?}"
        );
        let turned = normalize_angle_rad(out.pose.heading_rad - start.heading_rad);
        let expected = integrate_wheels(&start, l * 0.9, r * 1.1, m.wheel_base_cm).heading_rad;
        assert!((turned - expected).abs() < 1e-12, "{turned} vs {expected}");
        assert!((turned - FRAC_PI_2).abs() < 0.2, "{turned}");
    }
}
