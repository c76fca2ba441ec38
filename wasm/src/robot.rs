//! The host side of the robot wire protocol (`docs/protocol.md`), without the browser: what the
//! page's robot panel runs over any transport (Web Serial in `crate::serial`, or the in-page
//! virtual robot).
//!
//! [`HostSession`] is pure: bytes from the robot in ([`HostSession::receive`]), bytes for the
//! robot out ([`HostSession::take_output`]), time given by the caller in milliseconds
//! ([`HostSession::poll`]), and what the page should show as [`SessionEvent`]s. It decodes with
//! core's [`RobotDecoder`] (never re-implementing the codec), keeps one command in flight with a
//! deadline, sends `KEEP` so the robot's watchdog never fires while the page is alive, and runs an
//! explore run (the simulator's behaviour code, [`SequenceController`]) over the protocol.
//! Native unit tests at the end drive it against core's `VirtualRobot<SimBody>`.

use sonarmap_core::dataset::{turn_action_table, Dataset, SequenceMeta};
use sonarmap_core::explore::{
    Action, ExploreParams, RecordedSequence, RobotConfig, SequenceController,
};
use sonarmap_core::protocol::{
    encode_command, Done, Hello, HostCommand, MotionEnd, Odometry, RobotDecoder, RobotMessage, Seq,
    KEEPALIVE_INTERVAL_MS, PROTOCOL_VERSION,
};
use sonarmap_core::rng::SimRng;
use sonarmap_core::robot::sonar::{SonarMount, SonarRing};
use sonarmap_core::robot::Pose;
use sonarmap_core::world::DEFAULT_BODY_RADIUS_CM;
use std::collections::VecDeque;

/// The host sends `KEEP` when it has sent nothing for this long: half the protocol's 500 ms, so a
/// late timer still keeps the robot's 1 s watchdog fed.
pub const KEEPALIVE_SEND_MS: f64 = KEEPALIVE_INTERVAL_MS as f64 / 2.0;

/// How long the host waits for the boot `HELLO` before asking with `INFO` (an Arduino reboots
/// when the port opens and answers after its boot loader, about 1.5 s).
pub const HELLO_WAIT_MS: f64 = 3000.0;

/// Base answer time of every command; motions add time for their length
/// ([`command_timeout_ms`]).
pub const ANSWER_TIMEOUT_MS: f64 = 3000.0;

/// Slowest forward speed assumed when timing out a `STEP` (cm/s).
pub const SLOWEST_STEP_CM_S: f64 = 5.0;

/// Slowest turning speed assumed when timing out a `TURN` (°/s).
pub const SLOWEST_TURN_DEG_S: f64 = 15.0;

/// Recent robot `LOG`/`ERR` lines kept for the panel.
const RECENT_LINES: usize = 8;

/// How long the robot may take to answer `command` before the host gives up on it.
pub fn command_timeout_ms(command: &HostCommand) -> f64 {
    match *command {
        HostCommand::Step { distance_cm, .. } => {
            ANSWER_TIMEOUT_MS + 1000.0 * distance_cm.abs() / SLOWEST_STEP_CM_S
        }
        HostCommand::Turn { angle_deg, .. } => {
            ANSWER_TIMEOUT_MS + 1000.0 * angle_deg.abs() / SLOWEST_TURN_DEG_S
        }
        _ => ANSWER_TIMEOUT_MS,
    }
}

/// Counters shown on the panel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// Lines decoded into a message (core's `DecoderStats::lines_ok`).
    pub lines_received: u64,
    /// Lines dropped for any reason (bad checksum + malformed + overlong).
    pub lines_dropped: u64,
    /// Of which: a checksum that did not match the body.
    pub bad_checksum: u64,
    /// Of which: bad framing, a line cut by a new `$`, or a field that does not fit.
    pub malformed: u64,
    /// Of which: no line feed within 246 bytes.
    pub overlong: u64,
    /// Garbage bytes between lines and bytes of dropped lines.
    pub bytes_discarded: u64,
    /// Commands the robot did not answer in time.
    pub commands_timed_out: u64,
    /// `ERR` lines from the robot.
    pub robot_errors: u64,
    /// Commands sent (keepalives not included).
    pub commands_sent: u64,
}

/// Who asked for the command in flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Origin {
    Handshake,
    Teleop,
    Explore,
}

#[derive(Debug, Clone, PartialEq)]
struct Pending {
    command: HostCommand,
    origin: Origin,
    deadline_ms: f64,
}

/// Something the page should know about; taken with [`HostSession::take_events`].
#[derive(Debug, Clone, PartialEq)]
pub enum SessionEvent {
    /// The robot announced itself (first `HELLO` or a new one).
    Hello,
    /// A `SONAR` line arrived: the ring display changes.
    Scan,
    /// A motion ended.
    Done(Done),
    /// A robot speaking another protocol version: the page closes the port.
    WrongVersion { version: u16 },
    /// A recorded sequence is ready ([`HostSession::take_sequences`]).
    Sequence,
    /// The explore run ended: all its sequences are recorded, it was stopped, or it failed
    /// (`error`).
    ExploreEnded { text: String, error: bool },
    /// A line for the user: a timeout, a robot error, the handshake's progress.
    Message { text: String, error: bool },
}

/// A sequence recorded on the robot, as it goes into the page's [`Dataset`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSequence {
    pub recorded: RecordedSequence,
    /// Where the sequence started, when the robot's odometry is the world frame (the virtual
    /// robot); `None` for real robots, whose odometry is not ground truth.
    pub start_pose: Option<Pose>,
}

/// An exploration on the robot: [`SequenceController`] decides, the robot moves and scans.
#[derive(Debug)]
struct ExploreRun {
    controller: SequenceController,
    rng: SimRng,
    target: u32,
    recorded: u32,
    /// Waiting for the `ODOM` after the first scan of the sequence, to note its start pose.
    want_start_pose: bool,
    start_pose: Option<Pose>,
    stop_requested: bool,
}

/// Settings of an explore run on the robot (the page's form; defaults as the simulator's).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotExploreSettings {
    pub sequences: u32,
    pub steps: u32,
    pub step_cm: f64,
    pub seed: u64,
}

impl Default for RobotExploreSettings {
    fn default() -> Self {
        let p = ExploreParams::default();
        Self {
            sequences: 50,
            steps: p.steps,
            step_cm: p.step_cm,
            seed: 7,
        }
    }
}

/// The host side of one connection (see the module docs).
#[derive(Debug)]
pub struct HostSession {
    decoder: RobotDecoder,
    out: Vec<u8>,
    events: Vec<SessionEvent>,
    next_seq: Seq,
    opened_ms: f64,
    last_sent_ms: f64,
    info_sent: bool,
    hello_warned: bool,
    hello: Option<Hello>,
    /// The `HELLO` of the robot that recorded the sequences (kept after the port closes, so
    /// what it recorded can still be taken into a dataset of its layout).
    layout: Option<Hello>,
    pending: Option<Pending>,
    last_scan: Vec<f64>,
    scans: u64,
    last_odometry: Option<Odometry>,
    last_done: Option<Done>,
    counters: Counters,
    recent: VecDeque<String>,
    /// Scan after every teleoperated motion, so the ring shows where the robot got to.
    pub scan_after_motion: bool,
    /// Whether the robot's odometry is the world frame (the virtual robot): recorded sequences
    /// then carry their start pose.
    pub odometry_is_world: bool,
    explore: Option<ExploreRun>,
    explore_settings: RobotExploreSettings,
    sequences: Vec<RobotSequence>,
    open: bool,
}

impl Default for HostSession {
    fn default() -> Self {
        Self::new()
    }
}

impl HostSession {
    pub fn new() -> Self {
        Self {
            decoder: RobotDecoder::new(),
            out: Vec::new(),
            events: Vec::new(),
            next_seq: 1,
            opened_ms: 0.0,
            last_sent_ms: 0.0,
            info_sent: false,
            hello_warned: false,
            hello: None,
            layout: None,
            pending: None,
            last_scan: Vec::new(),
            scans: 0,
            last_odometry: None,
            last_done: None,
            counters: Counters::default(),
            recent: VecDeque::new(),
            scan_after_motion: true,
            odometry_is_world: false,
            explore: None,
            explore_settings: RobotExploreSettings::default(),
            sequences: Vec::new(),
            open: false,
        }
    }

    /// The port is open at `now_ms`: a fresh decoder, and the wait for `HELLO` starts. Counters
    /// and sequences not yet taken survive a reconnection.
    pub fn opened(&mut self, now_ms: f64) {
        self.decoder = RobotDecoder::new();
        self.out.clear();
        self.opened_ms = now_ms;
        self.last_sent_ms = now_ms;
        self.info_sent = false;
        self.hello_warned = false;
        self.hello = None;
        self.pending = None;
        self.last_done = None;
        self.open = true;
    }

    /// The port closed or was lost: a running explore run ends (what it recorded is kept).
    pub fn closed(&mut self, reason: &str) {
        self.open = false;
        self.hello = None;
        self.pending = None;
        self.out.clear();
        if let Some(run) = self.explore.take() {
            self.events.push(SessionEvent::ExploreEnded {
                text: format!(
                    "{reason}: the explore run stopped after {} of {} sequences (all of them kept)",
                    run.recorded, run.target
                ),
                error: true,
            });
        }
    }

    pub fn is_open(&self) -> bool {
        self.open
    }

    /// The connected robot's announcement, once it came (`None` when closed).
    pub fn hello(&self) -> Option<&Hello> {
        self.hello.as_ref()
    }

    /// The announcement of the robot whose layout recorded sequences have (the latest robot
    /// that said `HELLO`, connected or not).
    pub fn layout(&self) -> Option<&Hello> {
        self.layout.as_ref()
    }

    /// Readings of the latest scan (cm, `HELLO` order); empty before the first.
    pub fn last_scan(&self) -> &[f64] {
        &self.last_scan
    }

    /// How many scans arrived.
    pub fn scans(&self) -> u64 {
        self.scans
    }

    pub fn last_odometry(&self) -> Option<&Odometry> {
        self.last_odometry.as_ref()
    }

    pub fn last_done(&self) -> Option<&Done> {
        self.last_done.as_ref()
    }

    /// The counters, with the decoder's.
    pub fn counters(&self) -> Counters {
        let s = self.decoder.stats();
        Counters {
            lines_received: self.counters.lines_received,
            lines_dropped: self.counters.bad_checksum
                + self.counters.malformed
                + self.counters.overlong,
            bytes_discarded: self.counters.bytes_discarded + s.bytes_discarded,
            ..self.counters
        }
    }

    /// Recent `LOG` and `ERR` texts from the robot, oldest first.
    pub fn recent_lines(&self) -> impl Iterator<Item = &str> {
        self.recent.iter().map(String::as_str)
    }

    /// The name of the command in flight (`"STEP"`, ...), if any.
    pub fn busy_with(&self) -> Option<&'static str> {
        self.pending.as_ref().map(|p| p.command.tag())
    }

    /// Whether an explore run is going on.
    pub fn exploring(&self) -> bool {
        self.explore.is_some()
    }

    /// `(recorded, target)` of the running explore run.
    pub fn explore_progress(&self) -> Option<(u32, u32)> {
        self.explore.as_ref().map(|r| (r.recorded, r.target))
    }

    /// The settings of the latest explore run (for the dataset's layout).
    pub fn explore_settings(&self) -> &RobotExploreSettings {
        &self.explore_settings
    }

    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    pub fn take_events(&mut self) -> Vec<SessionEvent> {
        std::mem::take(&mut self.events)
    }

    #[cfg(test)]
    fn take_events_clone(&self) -> Vec<SessionEvent> {
        self.events.clone()
    }

    /// Recorded sequences not taken yet, oldest first.
    pub fn take_sequences(&mut self) -> Vec<RobotSequence> {
        std::mem::take(&mut self.sequences)
    }

    /// Sequences waiting to be taken.
    pub fn sequences_waiting(&self) -> usize {
        self.sequences.len()
    }

    fn message(&mut self, text: String, error: bool) {
        self.events.push(SessionEvent::Message { text, error });
    }

    fn fresh_seq(&mut self) -> Seq {
        let s = self.next_seq;
        self.next_seq = self.next_seq.wrapping_add(1);
        s
    }

    fn write(&mut self, now_ms: f64, command: &HostCommand) {
        self.out
            .extend_from_slice(encode_command(command).as_bytes());
        self.last_sent_ms = now_ms;
        if !matches!(command, HostCommand::Keepalive { .. }) {
            self.counters.commands_sent += 1;
        }
    }

    fn send(&mut self, now_ms: f64, command: HostCommand, origin: Origin) {
        self.write(now_ms, &command);
        let deadline_ms = now_ms + command_timeout_ms(&command);
        self.pending = Some(Pending {
            command,
            origin,
            deadline_ms,
        });
    }

    /// Whether a teleoperation command may go now; the reason when not.
    fn teleop_ready(&self) -> Result<(), String> {
        if !self.open {
            return Err("not connected".into());
        }
        if self.hello.is_none() {
            return Err("waiting for the robot's HELLO".into());
        }
        if self.explore.is_some() {
            return Err("an explore run is going on (Stop ends it)".into());
        }
        if let Some(p) = &self.pending {
            return Err(format!("the robot is busy with {}", p.command.tag()));
        }
        Ok(())
    }

    /// `STEP` by `distance_cm` (negative: backwards).
    pub fn step(&mut self, now_ms: f64, distance_cm: f64) -> Result<(), String> {
        self.teleop_ready()?;
        let seq = self.fresh_seq();
        self.send(
            now_ms,
            HostCommand::Step { seq, distance_cm },
            Origin::Teleop,
        );
        Ok(())
    }

    /// `TURN` by `angle_deg` (counter-clockwise positive).
    pub fn turn(&mut self, now_ms: f64, angle_deg: f64) -> Result<(), String> {
        self.teleop_ready()?;
        let seq = self.fresh_seq();
        self.send(now_ms, HostCommand::Turn { seq, angle_deg }, Origin::Teleop);
        Ok(())
    }

    /// One `SCAN`.
    pub fn scan(&mut self, now_ms: f64) -> Result<(), String> {
        self.teleop_ready()?;
        let seq = self.fresh_seq();
        self.send(now_ms, HostCommand::Scan { seq }, Origin::Teleop);
        Ok(())
    }

    /// `STOP` now, whatever is going on; a running explore run ends. The motion in flight stays
    /// pending: the robot answers it with `DONE ... S`.
    pub fn stop(&mut self, now_ms: f64) {
        if let Some(run) = self.explore.take() {
            self.events.push(SessionEvent::ExploreEnded {
                text: format!(
                    "explore run stopped after {} of {} sequences",
                    run.recorded, run.target
                ),
                error: false,
            });
        }
        if !self.open {
            return;
        }
        let seq = self.fresh_seq();
        self.write(now_ms, &HostCommand::Stop { seq });
    }

    /// The bytes of a `STOP` line, for a last write when the page goes away.
    pub fn stop_line(&mut self) -> Vec<u8> {
        let seq = self.fresh_seq();
        encode_command(&HostCommand::Stop { seq }).into_bytes()
    }

    /// The robot's ring, drive and layout as the simulator's [`RobotConfig`]: bearings from
    /// `HELLO` (wrapped into `[0, 360)` like the simulator's ring, so both fill compatible
    /// datasets), mounted on a body of the default radius, the robot's maximum range and wheel
    /// base.
    pub fn robot_config(hello: &Hello) -> RobotConfig {
        let defaults = RobotConfig::default();
        RobotConfig {
            body_radius_cm: DEFAULT_BODY_RADIUS_CM,
            ring: SonarRing {
                mounts: hello
                    .bearings_deg
                    .iter()
                    .map(|&b| SonarMount {
                        bearing_rad: clean_bearing_deg(b).to_radians(),
                        offset_cm: DEFAULT_BODY_RADIUS_CM,
                    })
                    .collect(),
            },
            sonar: sonarmap_core::robot::SonarModel {
                max_range_cm: hello.max_range_cm,
                ..defaults.sonar
            },
            drive: sonarmap_core::robot::drive::DriveModel {
                wheel_base_cm: hello.wheel_base_cm,
                ..defaults.drive
            },
        }
    }

    /// An empty dataset with the layout of this robot and the latest explore settings.
    pub fn new_dataset(&self, source: &str) -> Option<Dataset> {
        let hello = self.layout.as_ref()?;
        Some(Dataset::new(
            hello
                .bearings_deg
                .iter()
                .map(|&b| clean_bearing_deg(b))
                .collect(),
            self.explore_settings.steps,
            self.explore_settings.step_cm,
            hello.max_range_cm,
            turn_action_table(),
            source,
        ))
    }

    /// Whether sequences of this robot (with the latest explore settings) can be appended to
    /// `dataset`.
    pub fn fits(&self, dataset: &Dataset) -> bool {
        self.new_dataset("").is_some_and(|d| {
            d.bearings_deg == dataset.bearings_deg
                && d.steps == dataset.steps
                && d.max_range_cm == dataset.max_range_cm
                && d.actions == dataset.actions
        })
    }

    /// Start an explore run of `settings.sequences` sequences with the simulator's behaviour.
    pub fn start_explore(
        &mut self,
        now_ms: f64,
        settings: RobotExploreSettings,
    ) -> Result<(), String> {
        self.teleop_ready()?;
        let hello = self.hello.as_ref().ok_or("waiting for the robot's HELLO")?;
        if settings.sequences == 0 {
            return Err("explore: expected at least 1 sequence".into());
        }
        let config = Self::robot_config(hello);
        let params = ExploreParams {
            sequences: settings.sequences,
            steps: settings.steps,
            step_cm: settings.step_cm,
            ..ExploreParams::default()
        };
        let mut controller =
            SequenceController::new(&config, &params).map_err(|e| e.to_string())?;
        // The robot stands wherever it was put: look around before the first move.
        controller.begin_at_new_place();
        self.explore = Some(ExploreRun {
            controller,
            rng: SimRng::seed_from_u64(settings.seed),
            target: settings.sequences,
            recorded: 0,
            want_start_pose: false,
            start_pose: None,
            stop_requested: false,
        });
        self.explore_settings = settings;
        self.advance_explore(now_ms);
        Ok(())
    }

    /// Bytes from the robot arriving at `now_ms`.
    pub fn receive(&mut self, now_ms: f64, bytes: &[u8]) {
        let results = self.decoder.push(bytes);
        for result in results {
            match result {
                Ok(message) => {
                    self.counters.lines_received += 1;
                    self.handle(now_ms, message);
                }
                Err(e) => {
                    use sonarmap_core::protocol::ProtocolError as P;
                    match e {
                        P::BadChecksum { .. } => self.counters.bad_checksum += 1,
                        P::Overlong { .. } => self.counters.overlong += 1,
                        _ => self.counters.malformed += 1,
                    }
                }
            }
        }
        self.advance_explore(now_ms);
    }

    /// Time passes: the handshake, command deadlines, keepalives, the explore run's next command.
    pub fn poll(&mut self, now_ms: f64) {
        if !self.open {
            return;
        }
        if self.hello.is_none() && self.pending.is_none() {
            let waited = now_ms - self.opened_ms;
            if !self.info_sent && waited >= HELLO_WAIT_MS {
                self.info_sent = true;
                let seq = self.fresh_seq();
                self.send(now_ms, HostCommand::Info { seq }, Origin::Handshake);
            }
        }
        if let Some(p) = &self.pending {
            if now_ms >= p.deadline_ms {
                let tag = p.command.tag();
                let origin = p.origin;
                let waited_s = command_timeout_ms(&p.command) / 1000.0;
                self.pending = None;
                self.counters.commands_timed_out += 1;
                let text = format!("the robot did not answer {tag} within {waited_s:.1} s");
                match origin {
                    Origin::Explore => {
                        if let Some(run) = self.explore.take() {
                            self.events.push(SessionEvent::ExploreEnded {
                                text: format!(
                                    "{text}: the explore run stopped after {} of {} sequences \
                                     (all of them kept)",
                                    run.recorded, run.target
                                ),
                                error: true,
                            });
                        }
                        let seq = self.fresh_seq();
                        self.write(now_ms, &HostCommand::Stop { seq });
                    }
                    Origin::Handshake if !self.hello_warned => {
                        self.hello_warned = true;
                        self.message(
                            format!(
                                "No HELLO from the robot within {:.0} s, not even after INFO: is \
                                 the baud rate right and does it speak sonarmap protocol version \
                                 {PROTOCOL_VERSION}? ({} lines dropped so far)",
                                (now_ms - self.opened_ms) / 1000.0,
                                self.counters().lines_dropped
                            ),
                            true,
                        );
                    }
                    Origin::Handshake => {}
                    Origin::Teleop => self.message(text, true),
                }
            }
        }
        self.advance_explore(now_ms);
        if now_ms - self.last_sent_ms >= KEEPALIVE_SEND_MS {
            let seq = self.fresh_seq();
            self.write(now_ms, &HostCommand::Keepalive { seq });
        }
    }

    fn note(&mut self, text: String) {
        if self.recent.len() == RECENT_LINES {
            self.recent.pop_front();
        }
        self.recent.push_back(text);
    }

    /// Takes the pending command if `seq` answers it.
    fn answer(&mut self, seq: Seq) -> Option<Pending> {
        if self
            .pending
            .as_ref()
            .is_some_and(|p| p.command.seq() == seq)
        {
            self.pending.take()
        } else {
            None
        }
    }

    fn handle(&mut self, now_ms: f64, message: RobotMessage) {
        match message {
            RobotMessage::Hello(h) => {
                if h.version != PROTOCOL_VERSION {
                    self.events
                        .push(SessionEvent::WrongVersion { version: h.version });
                    return;
                }
                if self
                    .pending
                    .as_ref()
                    .is_some_and(|p| matches!(p.command, HostCommand::Info { .. }))
                {
                    self.pending = None;
                }
                let changed = self.hello.as_ref() != Some(&h);
                if changed && self.hello.is_some() {
                    // A robot that rebooted (or another one): nothing in flight survives.
                    self.pending = None;
                    if let Some(run) = self.explore.take() {
                        self.events.push(SessionEvent::ExploreEnded {
                            text: format!(
                                "the robot restarted: the explore run stopped after {} of {} \
                                 sequences (all of them kept)",
                                run.recorded, run.target
                            ),
                            error: true,
                        });
                    }
                }
                if self.last_scan.len() != h.bearings_deg.len() {
                    self.last_scan.clear();
                }
                self.layout = Some(h.clone());
                self.hello = Some(h);
                self.events.push(SessionEvent::Hello);
            }
            RobotMessage::Pong { seq, .. } | RobotMessage::Ok { seq } => {
                self.answer(seq);
            }
            RobotMessage::Scan(scan) => {
                let answered = self.answer(scan.seq);
                let Some(hello) = &self.hello else { return };
                if scan.ranges_cm.len() != hello.bearings_deg.len() {
                    self.note(format!(
                        "SONAR {} has {} readings, HELLO announced {}: ignored",
                        scan.seq,
                        scan.ranges_cm.len(),
                        hello.bearings_deg.len()
                    ));
                    return;
                }
                let max = hello.max_range_cm;
                self.last_scan = scan.ranges_cm.iter().map(|&r| r.clamp(0.0, max)).collect();
                self.scans += 1;
                self.events.push(SessionEvent::Scan);
                if answered.is_some_and(|p| p.origin == Origin::Explore) {
                    self.explore_scanned(now_ms);
                }
            }
            RobotMessage::Done(done) => {
                let answered = self.answer(done.seq);
                self.last_done = Some(done.clone());
                self.events.push(SessionEvent::Done(done.clone()));
                match answered.map(|p| p.origin) {
                    Some(Origin::Explore) => self.explore_moved(now_ms, &done),
                    Some(Origin::Teleop) if self.scan_after_motion => {
                        let seq = self.fresh_seq();
                        self.send(now_ms, HostCommand::Scan { seq }, Origin::Teleop);
                    }
                    _ => {}
                }
            }
            RobotMessage::Odometry(odometry) => {
                if let Some(run) = self.explore.as_mut() {
                    if run.want_start_pose {
                        run.want_start_pose = false;
                        run.start_pose = Some(Pose::new(
                            odometry.x_cm,
                            odometry.y_cm,
                            odometry.heading_deg.to_radians(),
                        ));
                    }
                }
                self.last_odometry = Some(odometry);
            }
            RobotMessage::Error(e) => {
                self.counters.robot_errors += 1;
                let seq = e.seq.map_or("-".to_string(), |s| s.to_string());
                let text = format!("robot error {} (seq {seq}): {}", e.code.code(), e.text);
                self.note(text.clone());
                if let Some(p) = e.seq.and_then(|s| self.answer(s)) {
                    match p.origin {
                        Origin::Explore => {
                            if let Some(run) = self.explore.take() {
                                self.events.push(SessionEvent::ExploreEnded {
                                    text: format!(
                                        "{text}: the explore run stopped after {} of {} \
                                         sequences (all of them kept)",
                                        run.recorded, run.target
                                    ),
                                    error: true,
                                });
                            }
                        }
                        _ => self.message(text, true),
                    }
                }
            }
            RobotMessage::Log { text } => self.note(format!("robot: {text}")),
        }
    }

    fn end_explore_with_error(&mut self, what: String) {
        if let Some(run) = self.explore.take() {
            self.events.push(SessionEvent::ExploreEnded {
                text: format!(
                    "{what}: the explore run stopped after {} of {} sequences (all of them kept)",
                    run.recorded, run.target
                ),
                error: true,
            });
        }
    }

    fn explore_scanned(&mut self, now_ms: f64) {
        let scan = self.last_scan.clone();
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        // The pose at the first snapshot of a sequence (not at the scans of looking around).
        let first_snapshot = run.controller.action() == (Action::Scan { in_sequence: true })
            && run.controller.partial_readings().is_empty();
        if first_snapshot && self.odometry_is_world {
            run.start_pose = None;
            run.want_start_pose = true;
        }
        if let Err(e) = run.controller.scanned(&scan) {
            self.end_explore_with_error(format!("explore: {e}"));
        }
        self.advance_explore(now_ms);
    }

    fn explore_moved(&mut self, now_ms: f64, done: &Done) {
        let Some(run) = self.explore.as_mut() else {
            return;
        };
        if let Err(e) = run.controller.moved(done.distance_cm, done.bumped()) {
            self.end_explore_with_error(format!("explore: {e}"));
            return;
        }
        if done.end == MotionEnd::Watchdog {
            self.note(format!(
                "the robot's watchdog ended motion {} (keepalives late?)",
                done.seq
            ));
        }
        self.advance_explore(now_ms);
    }

    /// Issues the explore run's next command when nothing is in flight; records finished
    /// sequences.
    fn advance_explore(&mut self, now_ms: f64) {
        loop {
            if !self.open || self.pending.is_some() {
                return;
            }
            let Some(run) = self.explore.as_mut() else {
                return;
            };
            let command = match run.controller.action() {
                Action::Scan { .. } => HostCommand::Scan { seq: 0 },
                Action::Forward { cm } => HostCommand::Step {
                    seq: 0,
                    distance_cm: cm,
                },
                Action::Turn { deg } => HostCommand::Turn {
                    seq: 0,
                    angle_deg: f64::from(deg),
                },
                Action::ChooseTurn => {
                    let wanted = run.controller.random_turn(&mut run.rng);
                    if let Err(e) = run.controller.choose(wanted) {
                        self.end_explore_with_error(format!("explore: {e}"));
                        return;
                    }
                    continue;
                }
                Action::Finished => {
                    if let Some(recorded) = run.controller.take_sequence() {
                        let start_pose = run.start_pose.take();
                        run.recorded += 1;
                        self.sequences.push(RobotSequence {
                            recorded,
                            start_pose,
                        });
                        self.events.push(SessionEvent::Sequence);
                    }
                    let run = self.explore.as_mut().expect("still exploring");
                    if run.recorded >= run.target || run.stop_requested {
                        let (recorded, target) = (run.recorded, run.target);
                        self.explore = None;
                        self.events.push(SessionEvent::ExploreEnded {
                            text: format!("explored {recorded} of {target} sequences on the robot"),
                            error: false,
                        });
                        return;
                    }
                    run.start_pose = None;
                    run.controller.begin();
                    continue;
                }
            };
            let seq = self.fresh_seq();
            let command = with_seq(command, seq);
            self.send(now_ms, command, Origin::Explore);
            return;
        }
    }

    /// Ask the explore run to end after the sequence being recorded.
    pub fn finish_explore_after_sequence(&mut self) {
        if let Some(run) = self.explore.as_mut() {
            run.stop_requested = true;
        }
    }
}

/// `command` with sequence id `seq`.
fn with_seq(command: HostCommand, seq: Seq) -> HostCommand {
    match command {
        HostCommand::Scan { .. } => HostCommand::Scan { seq },
        HostCommand::Step { distance_cm, .. } => HostCommand::Step { seq, distance_cm },
        HostCommand::Turn { angle_deg, .. } => HostCommand::Turn { seq, angle_deg },
        other => other,
    }
}

/// A bearing from `HELLO` (−180..180) as the simulator writes them: in `[0, 360)`, rounded to
/// 1e-9°.
pub fn clean_bearing_deg(b: f64) -> f64 {
    let b = b.rem_euclid(360.0);
    let b = (b * 1e9).round() / 1e9;
    if b >= 360.0 {
        0.0
    } else {
        b
    }
}

/// Appends recorded robot sequences to `dataset` as episode `episode`; returns how many went in.
/// A sequence that does not fit (which the controller never makes) is skipped with its error.
pub fn append_sequences(
    dataset: &mut Dataset,
    sequences: &[RobotSequence],
    episode: u32,
    region_of: impl Fn(&Pose) -> Option<String>,
) -> (u32, Option<String>) {
    let mut n = 0;
    let mut first_error = None;
    for s in sequences {
        let max = dataset.max_range_cm;
        let readings: Vec<f64> = s
            .recorded
            .readings
            .iter()
            .map(|&r| {
                if r.is_finite() {
                    r.clamp(0.0, max)
                } else {
                    max
                }
            })
            .collect();
        let meta = SequenceMeta {
            episode,
            action: s.recorded.action,
            avoid: s.recorded.avoided,
            start_pose: s.start_pose,
            region: s.start_pose.as_ref().and_then(&region_of),
        };
        match dataset.push(&readings, meta) {
            Ok(()) => n += 1,
            Err(e) => {
                first_error.get_or_insert_with(|| e.to_string());
            }
        }
    }
    (n, first_error)
}

#[cfg(test)]
mod tests {
    //! The host session against core's virtual robot in a bundled world, on a simulated clock:
    //! handshake, teleoperation, exploration with the simulator's controller, reproducibility by
    //! seed, timeouts, keepalives and garbage on the line.
    use super::*;
    use sonarmap_core::protocol::{SimBody, VirtualRobot, VirtualRobotConfig};
    use sonarmap_core::world::World;

    const TICK: f64 = 10.0;

    fn robot(speed: f64, seed: u64) -> VirtualRobot<SimBody> {
        let world = World::from_json(include_str!("../../worlds/corridors.json")).expect("world");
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
        let (k, err) = append_sequences(&mut d, &seqs, 0, |_| None);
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
        let world = World::from_json(include_str!("../../worlds/corridors.json")).expect("world");
        let sim = sonarmap_core::explore::Explorer::new(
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
        let line = sonarmap_core::protocol::frame("HELLO,2,2,0,180,250,30,future,fw-9");
        s.receive(1.0, line.as_bytes());
        assert!(s.hello().is_none());
        assert!(s
            .take_events()
            .contains(&SessionEvent::WrongVersion { version: 2 }));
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
        assert!(s
            .take_events()
            .iter()
            .any(|e| matches!(e, SessionEvent::Message { text, error: true } if text.contains("No HELLO"))));
    }

    #[test]
    fn bearings_wrap_like_the_simulators_ring() {
        assert_eq!(clean_bearing_deg(-30.0), 330.0);
        assert_eq!(clean_bearing_deg(180.0), 180.0);
        assert_eq!(clean_bearing_deg(-0.0), 0.0);
        assert_eq!(clean_bearing_deg(360.0), 0.0);
    }
}
