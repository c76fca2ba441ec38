//! `sonarmap robot`'s driver (wall clock, a byte transport) against core's virtual robot in a
//! bundled world: the handshake, a scan, an explore run written as a dataset, and a robot that
//! never answers.
use super::*;
use sonarmap_core::dataset::Dataset;
use sonarmap_core::explore::RobotConfig;
use sonarmap_core::protocol::{
    encode_command_as, Framing, HostCommand, SimBody, VirtualRobot, VirtualRobotConfig,
};
use sonarmap_core::world::World;
use std::collections::VecDeque;

/// The virtual robot behind a byte transport, on the wall clock.
struct Virtual {
    robot: VirtualRobot<SimBody>,
    start: Instant,
    pending: VecDeque<u8>,
    /// Whether the robot answers at all.
    answers: bool,
    /// A `STOP` from elsewhere reaches the robot right after the host's STEP number `n` (from 1).
    stop_step: Option<u32>,
    steps_seen: u32,
}

impl Virtual {
    fn new(speed: f64, answers: bool) -> Virtual {
        let world =
            World::from_json(include_str!("../../../worlds/corridors.json")).expect("world");
        let d = VirtualRobotConfig::default();
        let config = VirtualRobotConfig {
            step_speed_cm_s: d.step_speed_cm_s * speed,
            turn_speed_deg_s: d.turn_speed_deg_s * speed,
            ..d
        };
        let mut robot = VirtualRobot::new(SimBody::new(world, RobotConfig::default(), 3), config);
        robot.open(0);
        Virtual {
            robot,
            start: Instant::now(),
            pending: VecDeque::new(),
            answers,
            stop_step: None,
            steps_seen: 0,
        }
    }

    fn clock(&self) -> u64 {
        self.start.elapsed().as_millis() as u64
    }
}

impl Transport for Virtual {
    fn read_some(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let now = self.clock();
        self.robot.tick(now);
        let out = self.robot.take_output();
        if self.answers {
            self.pending.extend(out);
        }
        let n = buf.len().min(self.pending.len());
        for (b, p) in buf.iter_mut().zip(self.pending.drain(..n)) {
            *b = p;
        }
        Ok(n)
    }

    fn write_all_bytes(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let now = self.clock();
        self.robot.receive(now, bytes);
        self.steps_seen += bytes.windows(5).filter(|w| w == b"$STEP").count() as u32;
        if self.stop_step.is_some_and(|n| n <= self.steps_seen) {
            self.stop_step = None;
            // In the version the robot speaks now.
            let framing = Framing::of_version(self.robot.version()).unwrap_or_default();
            let stop = encode_command_as(framing, &HostCommand::Stop { seq: 60_000 });
            self.robot.receive(now, stop.as_bytes());
        }
        Ok(())
    }
}

#[test]
fn hello_and_scan_print_the_robot_and_its_readings() {
    let mut link = Link::new(Virtual::new(1.0, true));
    let hello: serde_json::Value =
        serde_json::from_str(&command(&mut link, &RobotAction::Hello).expect("hello"))
            .expect("json");
    assert_eq!(hello["sonars"], 12);
    assert_eq!(
        hello["version"], 2,
        "the host asks for version 2 and the robot agrees"
    );
    assert_eq!(hello["max_range_cm"], 250.0);
    let scan: serde_json::Value =
        serde_json::from_str(&command(&mut link, &RobotAction::Scan).expect("scan")).expect("json");
    let ranges = scan["ranges_cm"].as_array().expect("ranges");
    assert_eq!(ranges.len(), 12);
    assert!(ranges
        .iter()
        .all(|r| (0.0..=250.0).contains(&r.as_f64().expect("number"))));
    // The corridor's walls are within range of some sonar.
    assert!(
        ranges.iter().any(|r| r.as_f64().expect("number") < 200.0),
        "{scan}"
    );
    assert_eq!(scan["bearings_deg"][11], 330.0);
}

#[test]
fn explore_writes_the_recorded_sequences_as_a_dataset() {
    let dir = std::env::temp_dir().join(format!("sonarmap-robot-test-{}", std::process::id()));
    let out = dir.join("robot.csv");
    let mut link = Link::new(Virtual::new(20.0, true));
    let args = RobotExploreArgs {
        sequences: 4,
        steps: 3,
        step_cm: 20.0,
        seed: 7,
        out: out.clone(),
    };
    let json: serde_json::Value =
        serde_json::from_str(&command(&mut link, &RobotAction::Explore(args)).expect("explore"))
            .expect("json");
    assert_eq!(json["sequences"], 4);
    assert_eq!(json["commands_timed_out"], 0);
    assert_eq!(json["motions_cut_short"], 0);
    assert_eq!(json["sequences_dropped"], 0);
    let d = Dataset::from_csv(&std::fs::read_to_string(&out).expect("csv")).expect("dataset");
    assert_eq!((d.len(), d.steps, d.sensors()), (4, 3, 12));
    assert!(
        d.source.starts_with("robot sonarmap-virtual firmware"),
        "{}",
        d.source
    );
    assert!(d.meta().iter().all(|m| m.start_pose.is_none()));
    // One run from episode 0; a sequence after one ended early starts the next episode. Which
    // sequences end early depends on the wall clock (how the virtual robot's moves are sliced),
    // so only the order is fixed.
    let episodes: Vec<u32> = d.meta().iter().map(|m| m.episode).collect();
    assert_eq!(episodes[0], 0, "{episodes:?}");
    assert!(
        episodes
            .windows(2)
            .all(|w| w[1] == w[0] || w[1] == w[0] + 1),
        "{episodes:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn explore_counts_a_motion_cut_short_and_the_sequence_it_dropped() {
    let dir = std::env::temp_dir().join(format!("sonarmap-robot-cut-{}", std::process::id()));
    let out = dir.join("robot.csv");
    let mut robot = Virtual::new(20.0, true);
    robot.stop_step = Some(3);
    let mut link = Link::new(robot);
    let args = RobotExploreArgs {
        sequences: 4,
        steps: 3,
        step_cm: 20.0,
        seed: 7,
        out: out.clone(),
    };
    let json: serde_json::Value =
        serde_json::from_str(&command(&mut link, &RobotAction::Explore(args)).expect("explore"))
            .expect("json");
    assert_eq!(json["sequences"], 4);
    assert_eq!(json["motions_cut_short"], 1);
    assert_eq!(json["sequences_dropped"], 1);
    let d = Dataset::from_csv(&std::fs::read_to_string(&out).expect("csv")).expect("dataset");
    assert_eq!(d.len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_robot_that_never_answers_is_reported_after_info() {
    let mut link = Link::new(Virtual::new(1.0, false));
    let e = command(&mut link, &RobotAction::Hello).expect_err("silence");
    let e = format!("{e:#}");
    assert!(e.contains("No HELLO from the robot"), "{e}");
}
