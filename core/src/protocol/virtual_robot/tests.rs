//! Tests of the virtual robot on a fake body: handshake, motions, watchdog, streaming, bad lines.

use super::*;
use crate::protocol::{encode_command, encode_command_as, RobotDecoder};

/// A point robot on a line with a wall at `wall_x_cm`; sonars read the distance to the wall
/// ahead, `max` elsewhere.
#[derive(Debug)]
struct FakeBody {
    pose: Pose,
    wall_x_cm: f64,
    stops: u32,
    drive_time_s: f64,
    step_calls: u32,
}

impl FakeBody {
    fn new() -> Self {
        Self {
            pose: Pose::new(0.0, 0.0, 0.0),
            wall_x_cm: 1000.0,
            stops: 0,
            drive_time_s: 0.0,
            step_calls: 0,
        }
    }
}

impl RobotBody for FakeBody {
    fn layout(&self) -> BodyLayout {
        BodyLayout {
            bearings_deg: (0..12)
                .map(|i| {
                    let b = f64::from(i) * 30.0;
                    if b > 180.0 {
                        b - 360.0
                    } else {
                        b
                    }
                })
                .collect(),
            max_range_cm: 250.0,
            wheel_base_cm: 30.0,
        }
    }
    fn scan(&mut self, ranges_cm: &mut [f64]) {
        ranges_cm.fill(250.0);
        ranges_cm[0] = (self.wall_x_cm - self.pose.x_cm).min(250.0);
    }
    fn step(&mut self, distance_cm: f64) -> Moved {
        self.step_calls += 1;
        let target = self.pose.x_cm + distance_cm;
        if target >= self.wall_x_cm {
            let moved = self.wall_x_cm - self.pose.x_cm;
            self.pose.x_cm = self.wall_x_cm;
            Moved {
                distance_cm: moved,
                angle_deg: 0.0,
                bumped: true,
            }
        } else {
            self.pose.x_cm = target;
            Moved {
                distance_cm,
                ..Moved::default()
            }
        }
    }
    fn turn(&mut self, angle_deg: f64) -> Moved {
        self.pose.heading_rad += angle_deg.to_radians();
        Moved {
            angle_deg,
            ..Moved::default()
        }
    }
    fn drive(&mut self, left_cm_s: f64, right_cm_s: f64, dt_s: f64) -> Moved {
        self.drive_time_s += dt_s;
        let d = 0.5 * (left_cm_s + right_cm_s) * dt_s;
        self.step(d)
    }
    fn stop(&mut self) {
        self.stops += 1;
    }
    fn pose(&self) -> Pose {
        self.pose
    }
}

fn robot() -> VirtualRobot<FakeBody> {
    VirtualRobot::new(FakeBody::new(), VirtualRobotConfig::default())
}

fn send(robot: &mut VirtualRobot<FakeBody>, now_ms: u64, command: HostCommand) {
    robot.receive(now_ms, encode_command(&command).as_bytes());
}

fn replies(robot: &mut VirtualRobot<FakeBody>) -> Vec<RobotMessage> {
    let mut host = RobotDecoder::new();
    let out: Vec<_> = host.push(&robot.take_output());
    out.into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("robot sent a bad line: {e}")))
        .collect()
}

fn dones(messages: &[RobotMessage]) -> Vec<Done> {
    messages
        .iter()
        .filter_map(|m| match m {
            RobotMessage::Done(d) => Some(d.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn silent_until_opened_then_hello_first() {
    let mut r = robot();
    send(&mut r, 0, HostCommand::Ping { seq: 1 });
    r.tick(10);
    assert!(r.take_output().is_empty());
    r.open(100);
    let m = replies(&mut r);
    assert_eq!(m.len(), 1);
    let RobotMessage::Hello(h) = &m[0] else {
        panic!("first line is not HELLO: {m:?}")
    };
    assert_eq!(h.version, 1, "robots boot in protocol version 1");
    assert_eq!(h.bearings_deg.len(), 12);
    assert_eq!(h.bearings_deg[11], -30.0);
    assert_eq!(h.max_range_cm, 250.0);
    assert_eq!(h.name, "sonarmap-virtual");
}

#[test]
fn ping_gets_pong_with_robot_clock() {
    let mut r = robot();
    r.open(5000);
    let _ = r.take_output();
    send(&mut r, 5250, HostCommand::Ping { seq: 77 });
    assert_eq!(
        replies(&mut r),
        vec![RobotMessage::Pong {
            seq: 77,
            time_ms: 250
        }]
    );
    send(&mut r, 5300, HostCommand::Info { seq: 78 });
    assert!(matches!(
        replies(&mut r).as_slice(),
        [RobotMessage::Hello(_)]
    ));
}

#[test]
fn step_ends_with_done_and_odometry_after_its_duration() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    send(
        &mut r,
        0,
        HostCommand::Step {
            seq: 5,
            distance_cm: 20.0,
        },
    );
    for t in (50..1000).step_by(50) {
        r.tick(t);
        if t % 400 == 0 {
            send(&mut r, t, HostCommand::Keepalive { seq: 6 });
        }
    }
    assert!(r.is_moving());
    assert!(replies(&mut r).is_empty(), "no answer before the step ends");
    r.tick(1000);
    let m = replies(&mut r);
    assert_eq!(m.len(), 2, "{m:?}");
    assert_eq!(
        m[0],
        RobotMessage::Done(Done {
            seq: 5,
            distance_cm: 20.0,
            angle_deg: 0.0,
            end: MotionEnd::Completed
        })
    );
    assert!(
        matches!(&m[1], RobotMessage::Odometry(o) if o.time_ms == 1000 && (o.x_cm - 20.0).abs() < 1e-9)
    );
    assert!(
        r.body().step_calls > 10,
        "the step reached the body in slices"
    );
    assert!(!r.is_moving());
}

#[test]
fn step_into_a_wall_reports_the_bump() {
    let mut body = FakeBody::new();
    body.wall_x_cm = 12.0;
    let config = VirtualRobotConfig {
        step_speed_cm_s: f64::INFINITY,
        ..VirtualRobotConfig::default()
    };
    let mut r = VirtualRobot::new(body, config);
    r.open(0);
    let _ = r.take_output();
    send(
        &mut r,
        10,
        HostCommand::Step {
            seq: 1,
            distance_cm: 20.0,
        },
    );
    let d = dones(&replies(&mut r));
    assert_eq!(d.len(), 1);
    assert!(d[0].bumped());
    assert_eq!(d[0].distance_cm, 12.0);
}

#[test]
fn watchdog_stops_a_drive_after_one_second_of_silence() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    send(
        &mut r,
        100,
        HostCommand::Drive {
            seq: 3,
            left_cm_s: 10.0,
            right_cm_s: 10.0,
        },
    );
    for t in (110..1100).step_by(10) {
        r.tick(t);
    }
    assert!(r.is_moving(), "still driving 990 ms after the last line");
    assert!(replies(&mut r).is_empty());
    r.tick(1100);
    assert!(!r.is_moving());
    let m = replies(&mut r);
    let d = dones(&m);
    assert_eq!(d.len(), 1, "{m:?}");
    assert_eq!(d[0].seq, 3);
    assert_eq!(d[0].end, MotionEnd::Watchdog);
    assert!((d[0].distance_cm - 10.0).abs() < 1e-9, "{d:?}");
    assert!((r.body().drive_time_s - 1.0).abs() < 1e-9);
    assert!(r.body().stops >= 1);
    assert_eq!(r.watchdog_trips(), 1);
}

#[test]
fn keepalives_keep_a_drive_going_and_any_late_tick_stops_it_at_the_deadline() {
    let mut r = robot();
    r.open(0);
    send(
        &mut r,
        0,
        HostCommand::Drive {
            seq: 1,
            left_cm_s: 10.0,
            right_cm_s: 10.0,
        },
    );
    for t in (400..=4000).step_by(400) {
        send(&mut r, t, HostCommand::Keepalive { seq: 2 });
    }
    assert!(r.is_moving());
    // One late tick long after the deadline: the drive ran only until 5000 ms.
    r.tick(60_000);
    assert!(!r.is_moving());
    assert!((r.body().drive_time_s - 5.0).abs() < 1e-9);
    let d = dones(&replies(&mut r));
    assert_eq!(d.last().map(|d| d.end), Some(MotionEnd::Watchdog));
}

#[test]
fn stop_and_newer_motions_end_the_running_one() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    send(
        &mut r,
        0,
        HostCommand::Step {
            seq: 1,
            distance_cm: 100.0,
        },
    );
    r.tick(500);
    send(
        &mut r,
        500,
        HostCommand::Turn {
            seq: 2,
            angle_deg: 90.0,
        },
    );
    r.tick(750);
    send(&mut r, 750, HostCommand::Stop { seq: 3 });
    let m = replies(&mut r);
    let d = dones(&m);
    assert_eq!(d.len(), 2, "{m:?}");
    assert_eq!(
        (d[0].seq, d[0].end, d[0].distance_cm),
        (1, MotionEnd::Stopped, 10.0)
    );
    assert_eq!(
        (d[1].seq, d[1].end, d[1].angle_deg),
        (2, MotionEnd::Stopped, 22.5)
    );
    assert_eq!(m.last(), Some(&RobotMessage::Ok { seq: 3 }));
}

#[test]
fn streams_at_the_requested_rate_and_stops_on_zero() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    send(
        &mut r,
        0,
        HostCommand::Stream {
            seq: 9,
            rate_hz: 10.0,
        },
    );
    for t in 1..2000 {
        r.tick(t);
    }
    let m = replies(&mut r);
    assert_eq!(m[0], RobotMessage::Ok { seq: 9 });
    let scans: Vec<&Scan> = m
        .iter()
        .filter_map(|m| match m {
            RobotMessage::Scan(s) => Some(s),
            _ => None,
        })
        .collect();
    assert_eq!(scans.len(), 20, "10 Hz for 2 s");
    let times: Vec<u32> = scans.iter().map(|s| s.time_ms).collect();
    assert_eq!(times, (0..20).map(|i| i * 100).collect::<Vec<_>>());
    assert!(scans.iter().all(|s| s.seq == 9 && s.ranges_cm.len() == 12));
    assert_eq!(r.stream_rate_hz(), 10.0);
    send(
        &mut r,
        1999,
        HostCommand::Stream {
            seq: 10,
            rate_hz: 0.0,
        },
    );
    for t in 2001..3000 {
        r.tick(t);
    }
    assert_eq!(replies(&mut r), vec![RobotMessage::Ok { seq: 10 }]);
}

#[test]
fn slow_ticks_give_one_scan_per_tick_not_bursts() {
    let mut r = robot();
    r.open(0);
    send(
        &mut r,
        0,
        HostCommand::Stream {
            seq: 1,
            rate_hz: 50.0,
        },
    );
    let _ = r.take_output();
    r.tick(1000);
    let n = replies(&mut r)
        .iter()
        .filter(|m| matches!(m, RobotMessage::Scan(_)))
        .count();
    assert_eq!(n, 1);
}

#[test]
fn bad_lines_get_errors() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    r.receive(0, b"$PING,1*00\n");
    r.receive(0, crate::protocol::frame("DANCE,4").as_bytes());
    r.receive(0, crate::protocol::frame("STEP,5,5000").as_bytes());
    r.receive(0, b"noise without a dollar\n");
    let m = replies(&mut r);
    let codes: Vec<(Option<Seq>, ErrorCode)> = m
        .iter()
        .filter_map(|m| match m {
            RobotMessage::Error(e) => Some((e.seq, e.code)),
            _ => None,
        })
        .collect();
    assert_eq!(
        codes,
        vec![
            (None, ErrorCode::BadChecksum),
            (Some(4), ErrorCode::UnknownCommand),
            (Some(5), ErrorCode::BadArgument)
        ]
    );
    let stats = r.decoder_stats();
    assert_eq!(
        (stats.bad_checksum, stats.malformed, stats.lines_ok),
        (1, 2, 0)
    );
}

/// The robot's own lines as a link that echoes would bring them back.
fn own_lines() -> Vec<u8> {
    let mut r = robot();
    r.open(0);
    send(&mut r, 0, HostCommand::Scan { seq: 9 });
    send(
        &mut r,
        0,
        HostCommand::Step {
            seq: 10,
            distance_cm: 1e3,
        },
    );
    send(&mut r, 0, HostCommand::Stop { seq: 11 });
    r.receive(0, b"$PING,1*00\n");
    let out = r.take_output();
    let tags: Vec<&str> = RobotDecoder::new()
        .push(&out)
        .into_iter()
        .map(|m| m.map(|m| m.tag()).unwrap_or("bad"))
        .collect();
    assert_eq!(
        tags,
        ["HELLO", "SONAR", "ODOM", "DONE", "ODOM", "OK", "ERR"]
    );
    out
}

#[test]
fn only_host_commands_feed_the_watchdog() {
    let echo = own_lines();
    let noise: Vec<Vec<u8>> = vec![
        b"$PING,1*00\n".to_vec(),
        crate::protocol::frame("DANCE,4").into_bytes(),
        crate::protocol::frame("STEP,5,1000.04").into_bytes(),
        crate::protocol::frame("").into_bytes(),
        echo,
    ];
    for (i, bad) in noise.iter().enumerate() {
        let mut r = robot();
        r.open(0);
        send(
            &mut r,
            0,
            HostCommand::Drive {
                seq: 1,
                left_cm_s: 10.0,
                right_cm_s: 10.0,
            },
        );
        let _ = r.take_output();
        for t in (50..1000).step_by(50) {
            r.receive(t, bad);
        }
        r.tick(999);
        assert!(r.is_moving(), "case {i}");
        r.tick(1000);
        assert!(
            !r.is_moving(),
            "case {i}: lines that are no host command fed the watchdog"
        );
        let d = dones(&replies(&mut r));
        assert_eq!(
            d.last().map(|d| (d.seq, d.end)),
            Some((1, MotionEnd::Watchdog))
        );
        assert!((r.body().drive_time_s - 1.0).abs() < 1e-9, "case {i}");
    }
    // A command the robot runs does feed it.
    let mut r = robot();
    r.open(0);
    send(
        &mut r,
        0,
        HostCommand::Drive {
            seq: 1,
            left_cm_s: 10.0,
            right_cm_s: 10.0,
        },
    );
    send(&mut r, 900, HostCommand::Ping { seq: 2 });
    r.tick(1800);
    assert!(r.is_moving());
    r.tick(1900);
    assert!(!r.is_moving());
}

#[test]
fn echoed_lines_get_no_answer() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    // Everything the robot says, said back to it: nothing comes out, so no echo storm.
    let echo = own_lines();
    for t in 0..20 {
        r.receive(t, &echo);
    }
    assert!(r.take_output().is_empty());
    assert_eq!(r.decoder_stats().lines_ok, 0);
}

#[test]
fn closing_the_port_stops_the_motors() {
    let mut r = robot();
    r.open(0);
    send(
        &mut r,
        0,
        HostCommand::Drive {
            seq: 1,
            left_cm_s: 5.0,
            right_cm_s: -5.0,
        },
    );
    r.tick(100);
    let stops = r.body().stops;
    r.close();
    assert!(!r.is_moving());
    assert_eq!(r.body().stops, stops + 1);
    r.tick(5000);
    assert!(r.take_output().is_empty());
}

/// The robot's lines, decoded, with the framing each came in.
fn framed_replies(robot: &mut VirtualRobot<FakeBody>) -> Vec<(RobotMessage, Framing)> {
    RobotDecoder::new()
        .push_framed(&robot.take_output())
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("robot sent a bad line: {e}")))
        .collect()
}

#[test]
fn version_2_is_asked_for_with_version_and_spoken_until_a_version_1_command() {
    let mut r = robot();
    r.open(0);
    let _ = r.take_output();
    send(&mut r, 10, HostCommand::Version { seq: 1, version: 2 });
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Hello(h), Framing::V2)] if h.version == 2),
        "{m:?}"
    );
    assert_eq!(r.version(), 2);
    // Version 2 lines are answered in version 2.
    r.receive(
        20,
        encode_command_as(Framing::V2, &HostCommand::Ping { seq: 2 }).as_bytes(),
    );
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Pong { seq: 2, .. }, Framing::V2)]),
        "{m:?}"
    );
    // A version 1 command takes it back to version 1, and is answered in it.
    send(&mut r, 30, HostCommand::Ping { seq: 3 });
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Pong { seq: 3, .. }, Framing::V1)]),
        "{m:?}"
    );
    assert_eq!(r.version(), 1);
    // So does a version 1 INFO (a version 1 host finding it in version 2).
    send(
        &mut r,
        35,
        HostCommand::Version {
            seq: 31,
            version: 2,
        },
    );
    let _ = r.take_output();
    send(&mut r, 40, HostCommand::Info { seq: 4 });
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Hello(h), Framing::V1)] if h.version == 1),
        "{m:?}"
    );
    assert_eq!(r.version(), 1);
    // A version 2 line is malformed in version 1.
    r.receive(
        50,
        encode_command_as(Framing::V2, &HostCommand::Ping { seq: 5 }).as_bytes(),
    );
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Error(e), Framing::V1)] if e.code == ErrorCode::Malformed),
        "{m:?}"
    );
    // Versions it does not speak are refused, in the version it speaks.
    send(&mut r, 60, HostCommand::Version { seq: 6, version: 3 });
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Error(e), Framing::V1)] if e.code == ErrorCode::Unsupported && e.seq == Some(6)),
        "{m:?}"
    );
    // Opening the port again boots it in version 1.
    send(&mut r, 70, HostCommand::Version { seq: 7, version: 2 });
    r.open(80);
    assert_eq!(r.version(), 1);
}

#[test]
fn a_version_1_robot_does_not_know_version() {
    let mut r = VirtualRobot::new(
        FakeBody::new(),
        VirtualRobotConfig {
            max_version: 1,
            ..VirtualRobotConfig::default()
        },
    );
    r.open(0);
    let _ = r.take_output();
    send(&mut r, 10, HostCommand::Version { seq: 1, version: 2 });
    let m = framed_replies(&mut r);
    assert!(
        matches!(&m[..], [(RobotMessage::Error(e), Framing::V1)] if e.code == ErrorCode::UnknownCommand && e.seq == Some(1)),
        "{m:?}"
    );
    assert_eq!(r.version(), 1);
}
