//! The reference firmware (`firmware/sonarmap_robot`) in simavr, on simulated time
//! (`firmware/sim/uart_session.c`), with its motor driver's inputs traced:
//! - under a 4 s flood of bad-checksum lines the watchdog still stops a drive within 1.1 s of
//!   the last host command, and a 20 cm `STEP` moves at most 22 cm and reports what it did;
//! - on a link that echoes the robot's own lines back, those lines neither feed the watchdog nor
//!   get an answer (no echo storm);
//! - the table of host lines `core/tests/data/host_lines.json` gets the answers it lists, as from
//!   the codec and the virtual robot (`core/tests/protocol.rs`);
//! - asked with `VERSION`, it speaks protocol version 2 (CRC-16 lines) exactly as the virtual
//!   robot does, and a version 1 command brings it back to version 1.
//!
//! Motion is measured from the driver's inputs: each wheel turns at its PWM duty / 255 times the
//! sketch's `MAX_WHEEL_SPEED_CM_S`. Needs the tools `firmware/check.sh` installs; without them each
//! test prints a `SKIPPED:` line (see `common/firmware.rs`).

#[path = "common/firmware.rs"]
mod firmware;
#[path = "common/host_lines.rs"]
mod host_lines;

use firmware::{available, session, sketch_define, MotorSample, Session};
use sonarmap_core::protocol::{
    frame, frame_as, MotionEnd, RobotDecoder, RobotMessage, VirtualRobot, VirtualRobotConfig,
};

/// A host line for the script.
fn host(body: &str) -> String {
    frame(body).trim_end().to_owned()
}

fn messages(s: &Session) -> Vec<RobotMessage> {
    RobotDecoder::new()
        .push(&s.capture)
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("the firmware sent a bad line: {e}")))
        .collect()
}

/// When both wheels stopped for good (ms), if they did.
fn stopped_ms(motors: &[MotorSample]) -> Option<f64> {
    let last = motors.last()?;
    if last.left != 0 || last.right != 0 {
        return None;
    }
    let i = motors.iter().rposition(|m| m.left != 0 || m.right != 0)?;
    Some(motors[i + 1].us as f64 / 1000.0)
}

/// When a wheel first turned (ms).
fn started_ms(motors: &[MotorSample]) -> Option<f64> {
    motors
        .iter()
        .find(|m| m.left != 0 || m.right != 0)
        .map(|m| m.us as f64 / 1000.0)
}

/// Distance driven along the heading (cm): the mean of both wheels' travel.
fn distance_cm(motors: &[MotorSample]) -> f64 {
    let cm_s_per_duty = sketch_define("MAX_WHEEL_SPEED_CM_S") / 255.0;
    motors
        .windows(2)
        .map(|w| {
            let dt_s = (w[1].us - w[0].us) as f64 / 1e6;
            0.5 * f64::from(w[0].left + w[0].right) * cm_s_per_duty * dt_s
        })
        .sum()
}

fn done(messages: &[RobotMessage], seq: u16) -> sonarmap_core::protocol::Done {
    messages
        .iter()
        .find_map(|m| match m {
            RobotMessage::Done(d) if d.seq == seq => Some(d.clone()),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no DONE for seq {seq}"))
}

fn errors(messages: &[RobotMessage]) -> usize {
    messages
        .iter()
        .filter(|m| matches!(m, RobotMessage::Error(_)))
        .count()
}

/// The last host command of the watchdog tests goes out at this time (ms).
const LAST_COMMAND_MS: f64 = 500.0;

#[test]
fn a_flood_of_bad_lines_does_not_keep_a_drive_going() {
    if !available("a_flood_of_bad_lines_does_not_keep_a_drive_going") {
        return;
    }
    let script = format!(
        "300 {}\n500 {}\n600-4600 $PING,3*00\n",
        host("PING,1"),
        host("DRIVE,2,10,10")
    );
    let s = session("flood_drive", &script, 6000);
    let m = messages(&s);
    // The flood did arrive and was answered (one ERR per line it could read).
    assert!(errors(&m) > 500, "{} errors", errors(&m));
    let started = started_ms(&s.motors).expect("the drive started");
    assert!((LAST_COMMAND_MS..LAST_COMMAND_MS + 10.0).contains(&started));
    let stopped = stopped_ms(&s.motors).expect("the motors stopped");
    assert!(
        (LAST_COMMAND_MS + 1000.0..=LAST_COMMAND_MS + 1100.0).contains(&stopped),
        "the motors stopped {:.0} ms after the last host command",
        stopped - LAST_COMMAND_MS
    );
    assert_eq!(done(&m, 2).end, MotionEnd::Watchdog);
}

#[test]
fn a_step_under_a_flood_moves_at_most_its_distance_plus_2_cm() {
    if !available("a_step_under_a_flood_moves_at_most_its_distance_plus_2_cm") {
        return;
    }
    let mut script = format!("300 {}\n500 {}\n", host("PING,1"), host("STEP,2,20"));
    for (i, t) in (700..4600).step_by(250).enumerate() {
        script.push_str(&format!("{t} {}\n", host(&format!("KEEP,{}", 10 + i))));
    }
    script.push_str("600-4600 $PING,3*00\n");
    let s = session("flood_step", &script, 6000);
    let m = messages(&s);
    assert!(errors(&m) > 500, "{} errors", errors(&m));
    let driven = distance_cm(&s.motors);
    assert!(
        driven <= 22.0,
        "a 20 cm STEP drove {driven:.1} cm under a flood"
    );
    let d = done(&m, 2);
    assert_eq!(d.end, MotionEnd::Completed, "{d:?}");
    assert!(driven >= 19.0, "{driven:.1} cm");
    assert!(
        (d.distance_cm - driven).abs() <= 1.0,
        "DONE says {} cm, the wheels drove {driven:.1} cm",
        d.distance_cm
    );
    assert!(stopped_ms(&s.motors).is_some());
}

#[test]
fn the_robots_own_lines_echoed_back_neither_feed_the_watchdog_nor_get_an_answer() {
    if !available("the_robots_own_lines_echoed_back_neither_feed_the_watchdog_nor_get_an_answer") {
        return;
    }
    let script = format!(
        "300-6000 !echo\n350 {}\n500 {}\n",
        host("STREAM,1,5"),
        host("DRIVE,2,10,10")
    );
    let s = session("echo", &script, 6000);
    let m = messages(&s);
    let stopped = stopped_ms(&s.motors).expect("the motors stopped");
    assert!(
        (LAST_COMMAND_MS + 1000.0..=LAST_COMMAND_MS + 1100.0).contains(&stopped),
        "the motors stopped {:.0} ms after the last host command",
        stopped - LAST_COMMAND_MS
    );
    assert_eq!(done(&m, 2).end, MotionEnd::Watchdog);
    assert_eq!(errors(&m), 0, "the firmware answered its own lines");
    // The stream went on all along (about 5 scans a second), each scan echoed back to it.
    let scans = m
        .iter()
        .filter(|m| matches!(m, RobotMessage::Scan(s) if s.seq == 1))
        .count();
    assert!(scans >= 25, "{scans} scans");
}

#[test]
fn the_firmware_answers_the_table_of_host_lines() {
    if !available("the_firmware_answers_the_table_of_host_lines") {
        return;
    }
    let cases = host_lines::cases();
    let mut script = String::new();
    for (ms, line) in host_lines::script(&cases) {
        let text = String::from_utf8(line).expect("ASCII");
        script.push_str(&format!("{ms} {}\n", text.trim_end_matches('\n')));
    }
    let s = session("host_lines", &script, host_lines::script_ms(&cases));
    let got = host_lines::answers(&s.capture, &cases, "the firmware");
    host_lines::check(&got, &cases, "the firmware");
}

/// A robot body for the virtual robot: 12 sonars that hear nothing, moves that always succeed.
#[derive(Debug, Default)]
struct Open {
    x_cm: f64,
}

impl sonarmap_core::protocol::RobotBody for Open {
    fn layout(&self) -> sonarmap_core::protocol::BodyLayout {
        sonarmap_core::protocol::BodyLayout {
            bearings_deg: (0..12).map(|i| f64::from(i) * 30.0).collect(),
            max_range_cm: 250.0,
            wheel_base_cm: 30.0,
        }
    }
    fn scan(&mut self, ranges_cm: &mut [f64]) {
        ranges_cm.fill(250.0);
    }
    fn step(&mut self, distance_cm: f64) -> sonarmap_core::protocol::Moved {
        self.x_cm += distance_cm;
        sonarmap_core::protocol::Moved {
            distance_cm,
            ..Default::default()
        }
    }
    fn turn(&mut self, angle_deg: f64) -> sonarmap_core::protocol::Moved {
        sonarmap_core::protocol::Moved {
            angle_deg,
            ..Default::default()
        }
    }
    fn drive(&mut self, l: f64, r: f64, dt_s: f64) -> sonarmap_core::protocol::Moved {
        self.step(0.5 * (l + r) * dt_s)
    }
    fn pose(&self) -> sonarmap_core::robot::Pose {
        sonarmap_core::robot::Pose::new(self.x_cm, 0.0, 0.0)
    }
}

/// A session in protocol version 2: asked for with VERSION, commands in version 2, a bad checksum
/// and an unknown version refused, a version 1 command back to version 1, where a version 2 line
/// is malformed, then version 2 again and a version 1 INFO.
fn version_script() -> Vec<(u64, String)> {
    use sonarmap_core::protocol::Framing::{V1, V2};
    let line = |f, body: &str| frame_as(f, body).trim_end().to_owned();
    vec![
        (100, line(V1, "PING,1")),
        (200, line(V1, "VERSION,2,2")),
        (300, line(V2, "PING,3")),
        (400, line(V2, "STEP,4,10")),
        (700, line(V2, "KEEP,5")),
        (1000, "$PING,7*0000".to_owned()),
        (1100, line(V2, "VERSION,8,3")),
        (1200, line(V1, "PING,9")),
        (1300, line(V2, "PING,10")),
        (1400, line(V1, "VERSION,11,2")),
        (1500, line(V1, "INFO,12")),
    ]
}

/// `"TAG seq vN"` of every line but ODOM.
fn framed_answers(capture: &[u8], who: &str) -> Vec<String> {
    RobotDecoder::new()
        .push_framed(capture)
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("{who} sent a bad line: {e}")))
        .filter(|(m, _)| !matches!(m, RobotMessage::Odometry(_)))
        .map(|(m, f)| format!("{} v{}", host_lines::key(&m), f.version()))
        .collect()
}

const VERSION_ANSWERS: [&str; 11] = [
    "HELLO - v1",
    "PONG 1 v1",
    "HELLO - v2",
    "PONG 3 v2",
    "DONE 4 v2",
    "ERR - 1 v2",
    "ERR 8 8 v2",
    "PONG 9 v1",
    "ERR - 2 v1",
    "HELLO - v2",
    "HELLO - v1",
];

#[test]
fn the_virtual_robot_speaks_version_2_when_asked() {
    let mut robot = VirtualRobot::new(Open::default(), VirtualRobotConfig::default());
    robot.open(0);
    let script = version_script();
    let mut capture = robot.take_output();
    let mut next = 0;
    for t in 0..2000 {
        while next < script.len() && script[next].0 == t {
            robot.receive(t, format!("{}\n", script[next].1).as_bytes());
            next += 1;
        }
        robot.tick(t);
        capture.extend(robot.take_output());
    }
    assert_eq!(
        framed_answers(&capture, "the virtual robot"),
        VERSION_ANSWERS
    );
}

#[test]
fn the_firmware_speaks_version_2_when_asked() {
    if !available("the_firmware_speaks_version_2_when_asked") {
        return;
    }
    let script: String = version_script()
        .into_iter()
        .map(|(ms, line)| format!("{ms} {line}\n"))
        .collect();
    let s = session("version_2", &script, 2000);
    assert_eq!(framed_answers(&s.capture, "the firmware"), VERSION_ANSWERS);
    // The step in version 2 drove its 10 cm.
    let driven = distance_cm(&s.motors);
    assert!((driven - 10.0).abs() <= 1.0, "{driven:.1} cm");
}
