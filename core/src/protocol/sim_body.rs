//! The simulator as a [`RobotBody`]: what the "Virtual robot (demo)" port in the page and the
//! browser tests talk to, through the same wire protocol as a real robot.

use super::virtual_robot::{BodyLayout, Moved, RobotBody};
use crate::explore::RobotConfig;
use crate::rng::SimRng;
use crate::robot::{normalize_angle_rad, Pose};
use crate::world::World;

/// A simulated robot in a world: the same sonar model and noisy PWS drive as exploration.
#[derive(Debug, Clone)]
pub struct SimBody {
    world: World,
    config: RobotConfig,
    pose: Pose,
    rng: SimRng,
}

impl SimBody {
    /// A body at the world's start pose.
    pub fn new(world: World, config: RobotConfig, seed: u64) -> SimBody {
        let pose = world.start;
        SimBody {
            world,
            config,
            pose,
            rng: SimRng::seed_from_u64(seed),
        }
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    fn wheels(&mut self, command: (f64, f64)) -> Moved {
        let noisy = self.config.drive.noisy(command, &mut self.rng);
        let out = self.config.drive.execute(
            &self.pose,
            noisy,
            self.world.index(),
            self.config.body_radius_cm,
        );
        let sign = if command.0 + command.1 < 0.0 {
            -1.0
        } else {
            1.0
        };
        let turned = normalize_angle_rad(out.pose.heading_rad - self.pose.heading_rad);
        self.pose = out.pose;
        Moved {
            distance_cm: sign * out.travelled_cm,
            angle_deg: turned.to_degrees(),
            bumped: out.bumped,
        }
    }
}

impl RobotBody for SimBody {
    fn layout(&self) -> BodyLayout {
        BodyLayout {
            bearings_deg: self.config.ring.bearings_deg(),
            max_range_cm: self.config.sonar.max_range_cm,
            wheel_base_cm: self.config.drive.wheel_base_cm,
        }
    }

    fn scan(&mut self, ranges_cm: &mut [f64]) {
        let n = self.config.ring.len().min(ranges_cm.len());
        self.config.sonar.scan(
            &self.config.ring,
            self.world.index(),
            &self.pose,
            &mut self.rng,
            &mut ranges_cm[..n],
        );
    }

    fn step(&mut self, distance_cm: f64) -> Moved {
        let cmd = self.config.drive.move_command(distance_cm);
        self.wheels(cmd)
    }

    fn turn(&mut self, angle_deg: f64) -> Moved {
        let cmd = self.config.drive.turn_command(angle_deg.to_radians());
        self.wheels(cmd)
    }

    fn drive(&mut self, left_cm_s: f64, right_cm_s: f64, dt_s: f64) -> Moved {
        self.wheels((left_cm_s * dt_s, right_cm_s * dt_s))
    }

    fn pose(&self) -> Pose {
        self.pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{
        encode_command, HostCommand, RobotDecoder, RobotMessage, VirtualRobot, VirtualRobotConfig,
    };

    const ROOM: &str = r#"{"schema_version":1,"name":"r","units":"cm",
      "walls":[[[0,0],[400,0],[400,300],[0,300],[0,0]]],
      "start":{"x_cm":100,"y_cm":150,"heading_deg":0}}"#;

    #[test]
    fn the_simulator_speaks_the_protocol() {
        let world = World::from_json(ROOM).expect("valid");
        let body = SimBody::new(world, RobotConfig::default(), 1);
        let mut robot = VirtualRobot::new(
            body,
            VirtualRobotConfig {
                step_speed_cm_s: f64::INFINITY,
                turn_speed_deg_s: f64::INFINITY,
                ..VirtualRobotConfig::default()
            },
        );
        robot.open(0);
        let mut dec = RobotDecoder::new();
        let mut msgs: Vec<RobotMessage> = Vec::new();
        let mut pump = |robot: &mut VirtualRobot<SimBody>, msgs: &mut Vec<RobotMessage>| {
            msgs.extend(
                dec.push(&robot.take_output())
                    .into_iter()
                    .filter_map(Result::ok),
            );
        };
        pump(&mut robot, &mut msgs);
        assert!(matches!(msgs.first(), Some(RobotMessage::Hello(h)) if h.bearings_deg.len() == 12));
        let step = encode_command(&HostCommand::Step {
            seq: 1,
            distance_cm: 20.0,
        });
        robot.receive(10, step.as_bytes());
        robot.tick(20);
        pump(&mut robot, &mut msgs);
        let done = msgs
            .iter()
            .find_map(|m| match m {
                RobotMessage::Done(d) => Some(d.clone()),
                _ => None,
            })
            .expect("a DONE for the step");
        assert!((done.distance_cm - 20.0).abs() < 1.0, "{done:?}");
        assert!(!done.bumped());
        assert!((robot.body().pose().x_cm - 120.0).abs() < 1.0);
        let scan = encode_command(&HostCommand::Scan { seq: 2 });
        robot.receive(30, scan.as_bytes());
        robot.tick(40);
        pump(&mut robot, &mut msgs);
        let s = msgs
            .iter()
            .find_map(|m| match m {
                RobotMessage::Scan(s) => Some(s.clone()),
                _ => None,
            })
            .expect("a SONAR reply");
        // Facing the east wall 280 cm away from the sensor... beyond 250: max range; the wall
        // behind (120 cm from the centre) is heard by the rear sensor.
        assert_eq!(s.ranges_cm.len(), 12);
        assert!((s.ranges_cm[6] - 100.0).abs() < 5.0, "{:?}", s.ranges_cm);
    }
}
