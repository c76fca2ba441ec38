//! The virtual transport: a [`HostSession`] and a [`VirtualRobot`] over a [`SimBody`] taking
//! turns on a simulated clock, so moves take simulated time (the page's "Virtual robot (demo)"
//! port and the tests' robot).

use super::HostSession;
use crate::explore::RobotConfig;
use crate::protocol::{SimBody, VirtualRobot, VirtualRobotConfig};
use crate::robot::{SonarError, SonarModel};
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Options of a virtual robot (every key optional in a settings object).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VirtualRobotOptions {
    /// Seed of the body's sonar and wheel noise. Default 1.
    pub seed: u64,
    /// How many times faster than the default 20 cm/s and 90 °/s it moves (a value that is not
    /// a positive number means 1; at most 1000). Default 1.
    pub speed: f64,
    /// The sonar model (default: the simulator's default).
    pub sonar: Option<SonarModel>,
}

impl Default for VirtualRobotOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            speed: 1.0,
            sonar: None,
        }
    }
}

impl VirtualRobotOptions {
    /// The robot, closed, at the start pose of `world`.
    pub fn build(&self, world: World) -> Result<VirtualRobot<SimBody>, SonarError> {
        let mut config = RobotConfig::default();
        if let Some(sonar) = &self.sonar {
            sonar.validate()?;
            config.sonar = sonar.clone();
        }
        let speed = if self.speed.is_finite() && self.speed > 0.0 {
            self.speed.min(1000.0)
        } else {
            1.0
        };
        let defaults = VirtualRobotConfig::default();
        let robot_config = VirtualRobotConfig {
            name: "sonarmap-virtual".into(),
            step_speed_cm_s: defaults.step_speed_cm_s * speed,
            turn_speed_deg_s: defaults.turn_speed_deg_s * speed,
            ..defaults
        };
        let body = SimBody::new(world, config, self.seed);
        Ok(VirtualRobot::new(body, robot_config))
    }
}

/// Milliseconds as the robot's clock (never negative).
pub fn clock_ms(now_ms: f64) -> u64 {
    if now_ms.is_finite() && now_ms > 0.0 {
        now_ms as u64
    } else {
        0
    }
}

/// One host/robot exchange at `t_ms` (a few rounds, so a reply and the next command need not
/// wait for the next exchange each).
pub fn exchange(session: &mut HostSession, robot: &mut VirtualRobot<SimBody>, t_ms: f64) {
    for _ in 0..4 {
        robot.tick(clock_ms(t_ms));
        let bytes = robot.take_output();
        if !bytes.is_empty() {
            session.receive(t_ms, &bytes);
        }
        session.poll(t_ms);
        let out = session.take_output();
        if out.is_empty() && bytes.is_empty() {
            break;
        }
        if !out.is_empty() {
            robot.receive(clock_ms(t_ms), &out);
        }
    }
}

/// Brings host and robot from `from_ms` to `now_ms` in [`exchange`]s at most `slice_ms` apart,
/// so a late timer (a background tab) does not starve the robot of keepalives; more than
/// `max_catch_up_ms` behind, the clock jumps to `now_ms − max_catch_up_ms` first.
pub fn catch_up(
    session: &mut HostSession,
    robot: &mut VirtualRobot<SimBody>,
    from_ms: f64,
    now_ms: f64,
    slice_ms: f64,
    max_catch_up_ms: f64,
) {
    let mut t = if now_ms - from_ms > max_catch_up_ms {
        now_ms - max_catch_up_ms
    } else {
        from_ms
    };
    loop {
        t = (t + slice_ms).min(now_ms);
        exchange(session, robot, t);
        if t >= now_ms {
            break;
        }
    }
}
