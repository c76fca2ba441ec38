//! The host session against core's virtual robot in a bundled world, on a simulated clock:
//! handshake, teleoperation, exploration with the simulator's controller, reproducibility by
//! seed, timeouts, keepalives and garbage on the line.
use super::*;
use crate::protocol::{SimBody, VirtualRobot, VirtualRobotConfig};
use crate::world::World;

const TICK: f64 = 10.0;

fn robot(speed: f64, seed: u64) -> VirtualRobot<SimBody> {
    let world = World::from_json(include_str!("../../../../worlds/corridors.json")).expect("world");
    let d = VirtualRobotConfig::default();
    VirtualRobot::new(
        SimBody::new(world, RobotConfig::default(), seed),
        VirtualRobotConfig {
            step_speed_cm_s: d.step_speed_cm_s * speed,
            turn_speed_deg_s: d.turn_speed_deg_s * speed,
            ..d
        },
    )
}

/// Runs host and robot together until `done` or `limit_ms`; returns the time reached.
fn run(
    s: &mut HostSession,
    r: &mut VirtualRobot<SimBody>,
    t: &mut f64,
    limit_ms: f64,
    mut done: impl FnMut(&HostSession) -> bool,
    mut line: impl FnMut(Vec<u8>) -> Vec<u8>,
) -> bool {
    let end = *t + limit_ms;
    while *t < end {
        *t += TICK;
        r.tick(*t as u64);
        let bytes = line(r.take_output());
        s.receive(*t, &bytes);
        s.poll(*t);
        r.receive(*t as u64, &s.take_output());
        if done(s) {
            return true;
        }
    }
    false
}

fn connected(speed: f64, seed: u64) -> (HostSession, VirtualRobot<SimBody>, f64) {
    let mut s = HostSession::new();
    let mut r = robot(speed, seed);
    r.open(0);
    s.opened(0.0);
    s.odometry_is_world = true;
    let mut t = 0.0;
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        1000.0,
        |s| s.hello().is_some(),
        |b| b
    ));
    (s, r, t)
}

#[test]
fn handshake_and_teleop_step_then_scan() {
    let (mut s, mut r, mut t) = connected(1.0, 1);
    let h = s.hello().expect("hello").clone();
    assert_eq!(h.bearings_deg.len(), 12);
    assert_eq!(HostSession::robot_config(&h).ring.bearings_deg()[11], 330.0);
    s.step(t, 20.0).expect("ready");
    assert!(s.step(t, 20.0).is_err(), "one command at a time");
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        5000.0,
        |s| s.scans() > 0,
        |b| b
    ));
    let done = s.last_done().expect("done").clone();
    assert!((done.distance_cm - 20.0).abs() < 1.0, "{done:?}");
    assert_eq!(done.end, MotionEnd::Completed);
    assert_eq!(s.last_scan().len(), 12);
    assert!(s.busy_with().is_none());
    let c = s.counters();
    assert_eq!(
        (c.lines_dropped, c.commands_timed_out, c.robot_errors),
        (0, 0, 0)
    );
    assert!(c.lines_received >= 4, "{c:?}");
}

#[test]
fn keepalives_carry_a_slow_step_past_the_watchdog() {
    let (mut s, mut r, mut t) = connected(0.1, 1); // 2 cm/s: a 20 cm step takes 10 s
    s.scan_after_motion = false;
    s.step(t, 20.0).expect("ready");
    let mut gap = 0.0f64;
    let mut last;
    let ok = run(
        &mut s,
        &mut r,
        &mut t,
        15_000.0,
        |s| s.last_done().is_some(),
        |b| b,
    );
    assert!(ok);
    // A second step, measuring the longest silence of the host.
    s.step(t, 4.0).expect("ready");
    last = t;
    let end = t + 4000.0;
    while t < end {
        t += TICK;
        r.tick(t as u64);
        s.receive(t, &r.take_output());
        s.poll(t);
        let out = s.take_output();
        if !out.is_empty() {
            gap = gap.max(t - last);
            last = t;
        }
        r.receive(t as u64, &out);
    }
    assert!(
        gap <= KEEPALIVE_INTERVAL_MS as f64,
        "longest silence {gap} ms"
    );
    assert_eq!(r.watchdog_trips(), 0);
    assert_eq!(s.last_done().map(|d| d.end), Some(MotionEnd::Completed));
}

fn explore(seed: u64, n: u32) -> (Dataset, HostSession) {
    let (mut s, mut r, mut t) = connected(20.0, 5);
    s.start_explore(
        t,
        RobotExploreSettings {
            sequences: n,
            seed,
            ..RobotExploreSettings::default()
        },
    )
    .expect("explore");
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        600_000.0,
        |s| !s.exploring(),
        |b| b
    ));
    let mut d = s.new_dataset("test").expect("layout");
    let seqs = s.take_sequences();
    let (k, err) = append_sequences(&mut d, &seqs, &mut 0, |_| None);
    assert_eq!((k, err), (n, None));
    (d, s)
}

#[test]
fn explore_records_sequences_with_the_simulators_behaviour_reproducibly() {
    let (a, s) = explore(7, 30);
    assert_eq!(a.len(), 30);
    assert_eq!(a.dims(), 48);
    assert!(a.meta().iter().all(|m| m.start_pose.is_some()));
    assert_eq!(s.counters().commands_timed_out, 0);
    assert!(s
        .take_events_clone()
        .iter()
        .any(|e| matches!(e, SessionEvent::ExploreEnded { error: false, .. })));
    // The same seeds on the same clock give the same dataset; another seed other turns.
    let (b, _) = explore(7, 30);
    assert_eq!(a.to_csv(), b.to_csv());
    let (c, _) = explore(8, 30);
    let turns = |d: &Dataset| d.meta().iter().map(|m| m.action).collect::<Vec<_>>();
    assert_ne!(turns(&a), turns(&c));
    // The simulator's ring: the dataset fits one the simulator made.
    let world = World::from_json(include_str!("../../../../worlds/corridors.json")).expect("world");
    let sim = crate::explore::Explorer::new(
        &world,
        RobotConfig::default(),
        ExploreParams {
            sequences: 1,
            ..ExploreParams::default()
        },
        1,
    )
    .expect("explorer");
    assert!(s.fits(sim.dataset()));
}

#[test]
fn a_robot_that_stops_answering_times_out_and_keeps_what_was_recorded() {
    let (mut s, mut r, mut t) = connected(20.0, 5);
    s.start_explore(t, RobotExploreSettings::default())
        .expect("explore");
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        60_000.0,
        |s| s.sequences_waiting() >= 3,
        |b| b
    ));
    // The cable is cut for the robot's answers: nothing comes back.
    let ok = run(
        &mut s,
        &mut r,
        &mut t,
        60_000.0,
        |s| !s.exploring(),
        |_| Vec::new(),
    );
    assert!(ok, "the run must end on a timeout");
    assert_eq!(s.counters().commands_timed_out, 1);
    let events = s.take_events();
    let ended = events
        .iter()
        .find_map(|e| match e {
            SessionEvent::ExploreEnded { text, error: true } => Some(text.clone()),
            _ => None,
        })
        .expect("an explore-ended error");
    assert!(ended.contains("did not answer"), "{ended}");
    assert!(s.sequences_waiting() >= 3);
}

#[test]
fn garbage_on_the_line_is_counted_and_never_stops_the_session() {
    let (mut s, mut r, mut t) = connected(20.0, 5);
    let mut rng = SimRng::seed_from_u64(99);
    let mut junk = |mut b: Vec<u8>| {
        // Random bytes, a bad checksum and an overlong line between the robot's own lines.
        for _ in 0..(rng.below(40)) {
            b.push(rng.below(256) as u8);
        }
        b.extend_from_slice(b"\n$SONAR,1,2,3*00\n$");
        b.extend(std::iter::repeat_n(b'A', 300));
        b.push(b'\n');
        b
    };
    s.start_explore(
        t,
        RobotExploreSettings {
            sequences: 5,
            ..RobotExploreSettings::default()
        },
    )
    .expect("explore");
    // Robot lines cut by garbage are lost too, so commands may time out; the session goes
    // on and counts.
    run(
        &mut s,
        &mut r,
        &mut t,
        20_000.0,
        |s| !s.exploring(),
        &mut junk,
    );
    let c = s.counters();
    assert!(c.bad_checksum > 0 && c.overlong > 0, "{c:?}");
    assert_eq!(c.lines_dropped, c.bad_checksum + c.malformed + c.overlong);
    assert!(c.lines_received > 0);
    // And with a clean line again, it still works.
    s.stop(t);
    run(
        &mut s,
        &mut r,
        &mut t,
        4000.0,
        |s| s.busy_with().is_none() && !s.exploring(),
        |b| b,
    );
    let scans = s.scans();
    s.scan(t).expect("ready");
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        4000.0,
        |s| s.scans() > scans,
        |b| b
    ));
}

#[test]
fn a_robot_of_another_version_is_refused() {
    let mut s = HostSession::new();
    s.opened(0.0);
    let line = crate::protocol::frame("HELLO,3,2,0,180,250,30,future,fw-9");
    s.receive(1.0, line.as_bytes());
    assert!(s.hello().is_none());
    assert!(s
        .take_events()
        .contains(&SessionEvent::WrongVersion { version: 3 }));
}

#[test]
fn silence_after_open_asks_info_then_warns() {
    let mut s = HostSession::new();
    s.opened(0.0);
    s.poll(HELLO_WAIT_MS + 1.0);
    assert!(String::from_utf8(s.take_output())
        .expect("ascii")
        .starts_with("$INFO,"));
    s.poll(HELLO_WAIT_MS + ANSWER_TIMEOUT_MS + 2.0);
    assert!(s.take_events().iter().any(
        |e| matches!(e, SessionEvent::Message { text, error: true } if text.contains("No HELLO"))
    ));
}

#[test]
fn bearings_wrap_like_the_simulators_ring() {
    assert_eq!(clean_bearing_deg(-30.0), 330.0);
    assert_eq!(clean_bearing_deg(180.0), 180.0);
    assert_eq!(clean_bearing_deg(-0.0), 0.0);
    assert_eq!(clean_bearing_deg(360.0), 0.0);
}

#[test]
fn a_sequence_after_a_break_starts_a_new_episode_once_the_current_one_has_sequences() {
    let mut d = Dataset::new(
        (0..12).map(|i| f64::from(i) * 30.0).collect(),
        2,
        20.0,
        250.0,
        turn_action_table(),
        "t",
    );
    let seq = |after_break| RobotSequence {
        recorded: RecordedSequence {
            readings: vec![100.0; 24],
            turn_deg: 30,
            action: 1,
            avoided: false,
            bumped: false,
            after_break,
        },
        start_pose: None,
    };
    let mut episode = 4;
    // The run's first sequence follows a break at its start: nothing to separate it from.
    let batch = [seq(true), seq(false), seq(true), seq(false)];
    assert_eq!(
        append_sequences(&mut d, &batch, &mut episode, |_| None),
        (4, None)
    );
    let episodes: Vec<u32> = d.meta().iter().map(|m| m.episode).collect();
    assert_eq!(episodes, [4, 4, 5, 5]);
    assert_eq!(episode, 5);
    // A later batch of the same run goes on in the episode it left off.
    assert_eq!(
        append_sequences(&mut d, &[seq(false), seq(true)], &mut episode, |_| None),
        (2, None)
    );
    let episodes: Vec<u32> = d.meta().iter().map(|m| m.episode).collect();
    assert_eq!(episodes, [4, 4, 5, 5, 5, 6]);
}

/// Like [`run`], with `tamper` deciding every tick, after the host polled, whether the host's
/// bytes reach the robot (it may also give the robot bytes of its own).
fn run_tampered(
    s: &mut HostSession,
    r: &mut VirtualRobot<SimBody>,
    t: &mut f64,
    limit_ms: f64,
    mut done: impl FnMut(&HostSession) -> bool,
    mut tamper: impl FnMut(&HostSession, f64, &mut VirtualRobot<SimBody>) -> bool,
) -> bool {
    let end = *t + limit_ms;
    while *t < end {
        *t += TICK;
        r.tick(*t as u64);
        s.receive(*t, &r.take_output());
        s.poll(*t);
        let out = s.take_output();
        if tamper(s, *t, r) {
            r.receive(*t as u64, &out);
        }
        if done(s) {
            return true;
        }
    }
    false
}

/// The sequences of a finished run in a fresh dataset: their episodes.
fn episodes_of(s: &mut HostSession) -> Vec<u32> {
    let mut d = s.new_dataset("test").expect("layout");
    let (n, err) = s.take_sequences_into(&mut d, |_| None).expect("fits");
    assert_eq!(err, None);
    assert_eq!(n as usize, d.len());
    d.meta().iter().map(|m| m.episode).collect()
}

#[test]
fn a_step_cut_short_by_the_watchdog_drops_its_sequence_and_the_next_starts_a_new_episode() {
    // Half speed: a 20 cm step takes 2 s, so the watchdog ends it when the host goes quiet.
    let (mut s, mut r, mut t) = connected(0.5, 5);
    s.start_explore(
        t,
        RobotExploreSettings {
            sequences: 5,
            ..RobotExploreSettings::default()
        },
    )
    .expect("explore");
    // Once two sequences are recorded, the host's bytes stop reaching the robot after the next
    // STEP went out (a throttled tab), until that STEP is answered.
    let mut phase = 0;
    let mut recorded_before = 0;
    let finished = run_tampered(
        &mut s,
        &mut r,
        &mut t,
        600_000.0,
        |s| !s.exploring(),
        |s, _, _| match phase {
            0 if s.busy_with() == Some("STEP") && s.sequences_waiting() >= 2 => {
                recorded_before = s.sequences_waiting();
                phase = 1;
                true
            }
            1 if s.busy_with() == Some("STEP") => false,
            1 => {
                phase = 2;
                true
            }
            _ => true,
        },
    );
    assert!(finished && phase == 2);
    assert_eq!(r.watchdog_trips(), 1);
    let events = s.take_events();
    assert!(
        events
            .iter()
            .any(|e| matches!(e, SessionEvent::ExploreEnded { error: false, .. })),
        "{events:?}"
    );
    let c = s.counters();
    assert_eq!((c.motions_cut_short, c.sequences_dropped), (1, 1));
    assert_eq!(c.commands_timed_out, 0);
    let text = s.status().cut_short.expect("said in the status").to_owned();
    assert!(
        text.contains("STEP") && text.contains("watchdog") && text.contains("dropped"),
        "{text}"
    );
    assert!(events
        .iter()
        .any(|e| matches!(e, SessionEvent::Message { text: m, error: false } if *m == text)));
    // Five complete sequences: the ones before the cut in one episode, the rest in the next.
    let episodes = episodes_of(&mut s);
    let mut expected = vec![0; recorded_before];
    expected.resize(5, 1);
    assert_eq!(episodes, expected);
}

#[test]
fn motions_stopped_from_elsewhere_are_cut_short_and_three_in_a_row_end_the_run() {
    let (mut s, mut r, mut t) = connected(1.0, 5);
    s.start_explore(t, RobotExploreSettings::default())
        .expect("explore");
    // Once a sequence is recorded, a STOP from elsewhere ends every motion the host starts.
    let mut stops = 0u16;
    let ended = run_tampered(
        &mut s,
        &mut r,
        &mut t,
        600_000.0,
        |s| !s.exploring(),
        |s, now, r| {
            let moving = matches!(s.busy_with(), Some("STEP" | "TURN"));
            if moving && s.sequences_waiting() >= 1 && r.is_moving() {
                stops += 1;
                let stop = crate::protocol::encode_command_as(
                    s.framing,
                    &HostCommand::Stop {
                        seq: 60_000 + stops,
                    },
                );
                r.receive(now as u64, stop.as_bytes());
            }
            true
        },
    );
    assert!(ended);
    assert_eq!(stops, MAX_CUTS_IN_A_ROW as u16);
    let c = s.counters();
    assert_eq!(c.motions_cut_short, u64::from(MAX_CUTS_IN_A_ROW));
    assert!(c.sequences_dropped <= 1, "{c:?}");
    let events = s.take_events();
    let text = events
        .iter()
        .find_map(|e| match e {
            SessionEvent::ExploreEnded { text, error: true } => Some(text.clone()),
            _ => None,
        })
        .expect("the run ends with an error");
    assert!(text.contains("3 motions in a row were cut short"), "{text}");
    assert!(text.contains("a stop"), "{text}");
    // What was recorded before is kept, in one episode.
    let episodes = episodes_of(&mut s);
    assert!(!episodes.is_empty() && episodes.iter().all(|&e| e == 0));
}

/// The checksum lengths of every line in `bytes`.
fn checksum_digits(bytes: &[u8]) -> Vec<usize> {
    String::from_utf8_lossy(bytes)
        .lines()
        .filter_map(|l| l.rsplit_once('*').map(|(_, ck)| ck.trim_end().len()))
        .collect()
}

#[test]
fn the_host_asks_for_version_2_and_both_sides_then_speak_it() {
    let (mut s, mut r, mut t) = connected(1.0, 1);
    assert_eq!((s.version(), r.version()), (2, 2));
    assert_eq!(s.hello().map(|h| h.version), Some(2));
    assert_eq!(s.status().hello.map(|h| h.version), Some(2));
    assert_eq!(s.counters().robot_errors, 0);
    s.scan(t).expect("ready");
    let mut host_digits = Vec::new();
    let mut robot_digits = Vec::new();
    let end = t + 3000.0;
    while t < end && s.scans() == 0 {
        t += TICK;
        r.tick(t as u64);
        let from_robot = r.take_output();
        robot_digits.extend(checksum_digits(&from_robot));
        s.receive(t, &from_robot);
        s.poll(t);
        let from_host = s.take_output();
        host_digits.extend(checksum_digits(&from_host));
        r.receive(t as u64, &from_host);
    }
    assert_eq!(s.scans(), 1);
    assert!(
        !host_digits.is_empty() && host_digits.iter().all(|&d| d == 4),
        "{host_digits:?}"
    );
    assert!(
        !robot_digits.is_empty() && robot_digits.iter().all(|&d| d == 4),
        "{robot_digits:?}"
    );
    assert_eq!(s.counters().lines_dropped, 0);
}

#[test]
fn a_version_1_robot_stays_in_version_1_without_an_error() {
    let world = World::from_json(include_str!("../../../../worlds/corridors.json")).expect("world");
    let mut r = VirtualRobot::new(
        SimBody::new(world, RobotConfig::default(), 1),
        VirtualRobotConfig {
            max_version: 1,
            ..VirtualRobotConfig::default()
        },
    );
    let mut s = HostSession::new();
    r.open(0);
    s.opened(0.0);
    let mut t = 0.0;
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        2000.0,
        |s| s.hello().is_some(),
        |b| b
    ));
    assert_eq!((s.version(), r.version()), (1, 1));
    assert_eq!(s.hello().map(|h| h.version), Some(1));
    let c = s.counters();
    assert_eq!((c.robot_errors, c.commands_timed_out), (0, 0));
    assert!(s.recent_lines().any(|l| l.contains("version 1 only")));
    s.scan(t).expect("ready");
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        3000.0,
        |s| s.scans() > 0,
        |b| b
    ));
    // Its INFO answer later does not start the negotiation again.
    let before = s.counters().commands_sent;
    r.receive(
        t as u64,
        crate::protocol::encode_command(&HostCommand::Info { seq: 999 }).as_bytes(),
    );
    run(&mut s, &mut r, &mut t, 200.0, |_| false, |b| b);
    assert_eq!(s.counters().commands_sent, before);
}

#[test]
fn a_host_limited_to_version_1_never_asks() {
    let mut s = HostSession::new();
    s.max_version = 1;
    let mut r = robot(1.0, 1);
    r.open(0);
    s.opened(0.0);
    let mut t = 0.0;
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        1000.0,
        |s| s.hello().is_some(),
        |b| b
    ));
    assert_eq!((s.version(), r.version()), (1, 1));
}

#[test]
fn a_robot_that_restarts_in_version_1_is_noticed_and_asked_again() {
    let (mut s, mut r, mut t) = connected(1.0, 1);
    assert_eq!(r.version(), 2);
    s.start_explore(t, RobotExploreSettings::default())
        .expect("explore");
    run(&mut s, &mut r, &mut t, 1000.0, |_| false, |b| b);
    // The robot reboots: version 1 again, and its boot HELLO is a version 1 line.
    r.open(t as u64);
    let _ = s.take_events();
    assert!(run(
        &mut s,
        &mut r,
        &mut t,
        2000.0,
        |s| s.version() == 2 && s.hello().is_some(),
        |b| b
    ));
    let events = s.take_events();
    assert!(
        events.iter().any(|e| matches!(e, SessionEvent::ExploreEnded { text, error: true } if text.contains("restarted"))),
        "{events:?}"
    );
    assert_eq!(r.version(), 2);
}
