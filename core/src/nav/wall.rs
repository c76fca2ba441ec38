//! The wall-following baseline: a sonar-only right-hand wall follower, the classic way to find a
//! place without a map. Like the random and straight baselines it sees only the readings of the
//! sequence just recorded and asks for one of the paper's turns (0, ±30, ±60, ±90°); the same
//! collision avoidance as in exploration overrides a blocked request ([`Controller::WallFollow`]
//! in [`run_trial`](super::trial::run_trial)).
//!
//! After each sequence it looks at the sensors on its right (bearings within 45° of −90°) and in
//! front (within 30° of 0°), each reading taken from the body centre (reading plus the sensor's
//! offset on the rim), and decides, in this order:
//!
//! 1. **The right side opened** (a wall was heard on the right during the sequence, nothing is
//!    at its last snapshot): turn right, −90° (the right-hand rule: follow the wall round a
//!    corner or into an opening).
//! 2. **Blocked ahead** (a front sensor hears something within `blocked_cm` inside the width of
//!    the body's path): turn left, +90°, which puts the wall ahead on the right. In a dead end
//!    the request is the same and avoidance turns further.
//! 3. **No wall on the right** during the whole sequence: straight on, until a wall is met
//!    ahead (then rule 2 puts it on the right).
//! 4. **A wall on the right**: keep it at `target_cm`. The right distance at the first and last
//!    snapshots gives the angle to the wall (`sin φ = Δd / travel`); the turn chosen among 0,
//!    ±30, ±60° is the one whose predicted distance after the next sequence's travel,
//!    `d + travel · sin(φ + turn)`, is nearest the target, with a penalty of
//!    `heading_penalty_cm` per radian of the new angle to the wall so the robot runs along the
//!    wall rather than zigzagging (ties go to the smaller turn).
//!
//! [`Controller::WallFollow`]: super::trial::Controller::WallFollow

use super::NavError;
use crate::robot::sonar::SonarRing;

/// The wall follower's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct WallParams {
    /// Distance kept between the body centre and the wall on the right, cm. Default 50: the
    /// body (20 cm) and the avoidance margin (8 cm) take 28 cm, and a 150 cm corridor (the
    /// loop's) leaves 100 cm on the left.
    pub target_cm: f64,
    /// The right side is open when no right sensor hears anything within this of the centre,
    /// cm. Default 120: past a corner the robot has run up to one sequence (60 cm) beyond the
    /// target before it turns, and the new wall must still count as a wall.
    pub open_cm: f64,
    /// The way ahead is blocked when a front sensor hears something within this of the centre
    /// inside the path's half-width, cm. Default 100: the next sequence's 60 cm, the body and
    /// margin (28 cm) and a little.
    pub blocked_cm: f64,
    /// Half the width of the path ahead that counts as blocked, cm. Default 30 (body and
    /// margin): an echo farther to the side (a wall's end at a right opening) does not block.
    pub path_half_width_cm: f64,
    /// Penalty (cm of distance error) per radian of angle to the wall after the turn. Default
    /// 10: a 30° angle (0.52 rad) is worth about 5 cm of distance.
    pub heading_penalty_cm: f64,
}

impl Default for WallParams {
    fn default() -> Self {
        WallParams {
            target_cm: 50.0,
            open_cm: 120.0,
            blocked_cm: 100.0,
            path_half_width_cm: 30.0,
            heading_penalty_cm: 10.0,
        }
    }
}

/// The turns the wall follower asks for, degrees (counter-clockwise, the paper's set).
pub const WALL_TURNS_DEG: [i32; 7] = [0, 30, -30, 60, -60, 90, -90];

/// A right-hand wall follower for one ring and sequence layout (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct WallFollower {
    params: WallParams,
    /// Sensors on the right: (index, |sin bearing|, offset cm).
    right: Vec<(usize, f64, f64)>,
    /// Sensors in front: (index, sin bearing, cos bearing, offset cm).
    front: Vec<(usize, f64, f64, f64)>,
    sensors: usize,
    /// Travel of one sequence, cm: `(steps − 1) · step_cm`.
    travel_cm: f64,
}

impl WallFollower {
    /// A wall follower for `ring` and sequences of `steps` snapshots `step_cm` apart.
    pub fn new(
        ring: &SonarRing,
        steps: u32,
        step_cm: f64,
        params: WallParams,
    ) -> Result<WallFollower, NavError> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(NavError::Invalid {
                    field,
                    expected: "a finite number > 0",
                    found: v.to_string(),
                })
            }
        };
        positive("target_cm", params.target_cm)?;
        positive("open_cm", params.open_cm)?;
        positive("blocked_cm", params.blocked_cm)?;
        positive("path_half_width_cm", params.path_half_width_cm)?;
        positive("step_cm", step_cm)?;
        if !(params.heading_penalty_cm.is_finite() && params.heading_penalty_cm >= 0.0) {
            return Err(NavError::Invalid {
                field: "heading_penalty_cm",
                expected: "a finite number >= 0",
                found: params.heading_penalty_cm.to_string(),
            });
        }
        if steps < 2 {
            return Err(NavError::Invalid {
                field: "steps",
                expected: "at least 2 snapshots per sequence (the follower needs the travel)",
                found: steps.to_string(),
            });
        }
        let mut right = Vec::new();
        let mut front = Vec::new();
        for (i, m) in ring.mounts.iter().enumerate() {
            let b = libm::remainder(m.bearing_rad, std::f64::consts::TAU);
            let deg = b.to_degrees();
            if (-135.0 - 1e-9..=-45.0 + 1e-9).contains(&deg) {
                right.push((i, libm::fabs(libm::sin(b)), m.offset_cm));
            }
            if deg.abs() <= 30.0 + 1e-9 {
                front.push((i, libm::sin(b), libm::cos(b), m.offset_cm));
            }
        }
        if right.is_empty() || front.is_empty() {
            return Err(NavError::Invalid {
                field: "ring",
                expected: "sensors on the right (-135° to -45°) and in front (-30° to 30°)",
                found: format!("{:?}", ring.bearings_deg()),
            });
        }
        Ok(WallFollower {
            params,
            right,
            front,
            sensors: ring.len(),
            travel_cm: f64::from(steps - 1) * step_cm,
        })
    }

    pub fn params(&self) -> &WallParams {
        &self.params
    }

    /// Distance from the centre to the nearest surface on the right in one snapshot (the
    /// readings' projections across the heading), cm; infinite when nothing is heard within
    /// `open_cm`.
    pub fn right_distance_cm(&self, snapshot: &[f64]) -> f64 {
        self.right
            .iter()
            .filter_map(|&(i, sin, offset)| snapshot.get(i).map(|r| (r + offset) * sin))
            .filter(|d| *d < self.params.open_cm)
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance ahead (along the heading) of the nearest echo in the path's width, cm;
    /// infinite when there is none.
    pub fn ahead_distance_cm(&self, snapshot: &[f64]) -> f64 {
        self.front
            .iter()
            .filter_map(|&(i, sin, cos, offset)| {
                let r = snapshot.get(i)? + offset;
                (libm::fabs(r * sin) <= self.params.path_half_width_cm).then_some(r * cos)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The turn (degrees, counter-clockwise, one of [`WALL_TURNS_DEG`]) after a sequence with
    /// these readings (snapshot-major, cm, as the simulator and a robot record them).
    pub fn choose(&self, readings_cm: &[f64]) -> i32 {
        let snapshots: Vec<&[f64]> = readings_cm.chunks(self.sensors.max(1)).collect();
        let (Some(first), Some(last)) = (snapshots.first(), snapshots.last()) else {
            return 0;
        };
        let right: Vec<f64> = snapshots
            .iter()
            .map(|s| self.right_distance_cm(s))
            .collect();
        let d_last = right[right.len() - 1];
        let heard_right = right.iter().any(|d| d.is_finite());
        if heard_right && !d_last.is_finite() {
            return -90;
        }
        if self.ahead_distance_cm(last) < self.params.blocked_cm {
            return 90;
        }
        if !heard_right {
            return 0;
        }
        let d_first = self.right_distance_cm(first);
        let phi = if d_first.is_finite() && snapshots.len() > 1 {
            libm::asin(((d_last - d_first) / self.travel_cm).clamp(-1.0, 1.0))
        } else {
            0.0
        };
        let mut best = (f64::INFINITY, 0);
        for turn in [0, 30, -30, 60, -60] {
            let after = phi + f64::from(turn).to_radians();
            let predicted = d_last + self.travel_cm * libm::sin(after);
            let cost = libm::fabs(predicted - self.params.target_cm)
                + self.params.heading_penalty_cm * libm::fabs(after);
            if cost < best.0 - 1e-9 {
                best = (cost, turn);
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::{ExploreParams, RobotConfig};
    use crate::nav::goal::RegionGoal;
    use crate::nav::trial::{run_trials_each, start_poses, Controller};
    use crate::world::World;

    const MAX: f64 = 250.0;

    fn follower() -> WallFollower {
        let config = RobotConfig::default();
        WallFollower::new(&config.ring, 4, 20.0, WallParams::default()).expect("follower")
    }

    /// Four snapshots of the default ring (sensor i at 30·i°, 20 cm out); `at(snapshot,
    /// bearing_deg)` gives a reading measured from the body centre (None: no echo).
    fn scans(at: impl Fn(usize, i32) -> Option<f64>) -> Vec<f64> {
        let mut v = Vec::new();
        for k in 0..4 {
            for i in 0..12 {
                let bearing = if i <= 6 { 30 * i } else { 30 * i - 360 };
                v.push(at(k, bearing).map_or(MAX, |d| d - 20.0));
            }
        }
        v
    }

    /// A straight wall on the right at `d(k)` cm from the centre at snapshot `k`, parallel to
    /// the heading (only the −90° sensor faces it; the sonar is specular).
    fn right_wall(d: impl Fn(usize) -> f64) -> impl Fn(usize, i32) -> Option<f64> {
        move |k, b| (b == -90).then(|| d(k))
    }

    #[test]
    fn keeps_a_parallel_wall_at_the_target_distance() {
        let f = follower();
        assert_eq!(f.choose(&scans(right_wall(|_| 50.0))), 0, "at the target");
        assert_eq!(f.choose(&scans(right_wall(|_| 58.0))), 0, "8 cm off: go on");
        assert_eq!(
            f.choose(&scans(right_wall(|_| 85.0))),
            -30,
            "far: towards it"
        );
        assert_eq!(
            f.choose(&scans(right_wall(|_| 30.0))),
            30,
            "close: away from it"
        );
        // Closing in on the wall at about 19° (70 -> 50 cm over 60 cm): level out.
        let closing = scans(right_wall(|k| 70.0 - 20.0 / 3.0 * k as f64));
        assert_eq!(f.choose(&closing), 30);
        // Drifting away at about 19° (50 -> 70 cm): turn back towards it.
        let drifting = scans(right_wall(|k| 50.0 + 20.0 / 3.0 * k as f64));
        assert_eq!(f.choose(&drifting), -30);
        assert_eq!(
            f.right_distance_cm(&scans(right_wall(|_| 50.0))[..12]),
            50.0
        );
    }

    #[test]
    fn turns_right_when_the_right_side_opens_and_left_when_blocked() {
        let f = follower();
        // The wall on the right ends after the second snapshot: follow it round (right-hand rule).
        let opening = scans(right_wall(|k| if k < 2 { 50.0 } else { MAX + 20.0 }));
        assert_eq!(f.choose(&opening), -90);
        // Wall ahead at 70 cm, wall on the right: an inside corner, turn left.
        let corner = scans(|_, b| match b {
            0 => Some(70.0),
            -90 => Some(50.0),
            _ => None,
        });
        assert_eq!(f.choose(&corner), 90);
        // A dead end (walls ahead, left and right): left, and avoidance turns further.
        let dead_end = scans(|_, b| match b {
            0 => Some(60.0),
            90 | -90 => Some(50.0),
            _ => None,
        });
        assert_eq!(f.choose(&dead_end), 90);
        // Open right and blocked ahead: the right-hand rule takes the opening.
        let both = scans(|k, b| match b {
            0 => Some(70.0),
            -90 if k == 0 => Some(50.0),
            _ => None,
        });
        assert_eq!(f.choose(&both), -90);
        // A wall's end seen ahead-right, beside the path (at -30°, 100 cm: 50 cm to the side),
        // does not block.
        let beside = scans(|_, b| match b {
            -30 => Some(100.0),
            -90 => Some(50.0),
            _ => None,
        });
        assert_eq!(f.choose(&beside), 0);
        // Nothing heard: straight on until a wall is met.
        assert_eq!(f.choose(&scans(|_, _| None)), 0);
        // Nothing on the right, a wall ahead: left, putting it on the right.
        assert_eq!(f.choose(&scans(|_, b| (b == 0).then_some(80.0))), 90);
    }

    #[test]
    fn refuses_bad_settings() {
        let ring = RobotConfig::default().ring;
        let bad = |p: WallParams| WallFollower::new(&ring, 4, 20.0, p).is_err();
        assert!(bad(WallParams {
            target_cm: 0.0,
            ..WallParams::default()
        }));
        assert!(bad(WallParams {
            heading_penalty_cm: f64::NAN,
            ..WallParams::default()
        }));
        assert!(WallFollower::new(&ring, 1, 20.0, WallParams::default()).is_err());
        let front_only = crate::robot::sonar::SonarRing::uniform_deg(1, 0.0, 30.0, 20.0);
        assert!(WallFollower::new(&front_only, 4, 20.0, WallParams::default()).is_err());
    }

    /// On the loop (a 150 cm ring corridor round a block) the wall follower goes round, and with
    /// a budget of 30 sequences reaches corner #0 far more often than random turns from the same
    /// 60 starts (seed 11; measured 39 against 27), with far fewer avoidance turns (151 against
    /// 865): it runs along the wall instead of bouncing off it.
    #[test]
    fn follows_the_loop_to_a_corner_more_often_than_random_turns() {
        let world = World::from_json(include_str!("../../../worlds/loop.json")).expect("world");
        let config = RobotConfig::default();
        let region = RegionGoal::parse("corner#0").expect("goal");
        let params = ExploreParams {
            sequences: 30,
            episodes: 1,
            ..ExploreParams::default()
        };
        let starts = start_poses(&world, &region, 60, 300.0, 10_000, 11).expect("starts");
        let wall = WallFollower::new(&config.ring, 4, 20.0, WallParams::default()).expect("wall");
        let controllers = [Controller::Random, Controller::WallFollow(Box::new(wall))];
        let s = run_trials_each(&world, &config, &params, &region, &starts, &controllers)
            .expect("trials");
        let (random, wall) = (s[0].successes, s[1].successes);
        assert!(
            wall >= 35 && wall >= random + 6,
            "wall {wall}, random {random} of 60"
        );
        let avoided =
            |s: &crate::nav::TrialSummary| -> u32 { s.outcomes.iter().map(|o| o.avoidances).sum() };
        let (random, wall) = (avoided(&s[0]), avoided(&s[1]));
        assert!(
            3 * wall < random,
            "avoidances: wall {wall}, random {random}"
        );
    }
}
