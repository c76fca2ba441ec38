//! The host side of the robot wire protocol (`docs/protocol.md`): what drives a robot over any
//! transport (Web Serial in the page, a serial port in `sonarmap robot`, or the virtual robot).
//!
//! [`HostSession`] is pure: bytes from the robot in ([`HostSession::receive`]), bytes for the
//! robot out ([`HostSession::take_output`]), time given by the caller in milliseconds
//! ([`HostSession::poll`]), and what the user should see as [`SessionEvent`]s. It decodes with
//! [`RobotDecoder`] (never re-implementing the codec), keeps one command in flight with a
//! deadline, sends `KEEP` so the robot's watchdog never fires while the host is alive, and runs an
//! explore run (the simulator's behaviour code, [`SequenceController`]) over the protocol.
//! Requests it cannot carry out are refused with a [`HostError`]. [`exchange`] and [`catch_up`]
//! run it against a [`VirtualRobot`](super::VirtualRobot) on a simulated clock. The unit tests
//! (`host/tests.rs`) drive it against `VirtualRobot<SimBody>`.

use crate::dataset::{turn_action_table, Dataset};
use crate::explore::{ExploreParams, RecordedSequence, RobotConfig, SequenceController};
use crate::protocol::{
    encode_command_as, Done, Framing, Hello, HostCommand, MotionEnd, Odometry, RobotDecoder,
    RobotMessage, Scan, Seq, KEEPALIVE_INTERVAL_MS, PROTOCOL_VERSION,
};
use crate::rng::SimRng;
use crate::robot::Pose;
use std::collections::VecDeque;

pub use error::HostError;
pub use explore::MAX_CUTS_IN_A_ROW;
pub use layout::{append_sequences, clean_bearing_deg};
pub use status::{DoneStatus, HelloStatus, SessionStatus};
pub use virtual_link::{catch_up, clock_ms, exchange, VirtualRobotOptions};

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
    /// Explore motions the robot cut short (`DONE ... W` by its watchdog, `... S` stopped).
    pub motions_cut_short: u64,
    /// Partial sequences dropped because a motion of theirs was cut short.
    pub sequences_dropped: u64,
}

/// Who asked for the command in flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Origin {
    Handshake,
    /// `VERSION`, asking the robot for protocol version 2.
    Negotiate,
    Teleop,
    Explore,
}

#[derive(Debug, Clone, PartialEq)]
struct Pending {
    command: HostCommand,
    origin: Origin,
    deadline_ms: f64,
}

/// Something the user should know about; taken with [`HostSession::take_events`].
#[derive(Debug, Clone, PartialEq)]
pub enum SessionEvent {
    /// The robot announced itself (first `HELLO` or a new one).
    Hello,
    /// A `SONAR` line arrived: the ring display changes.
    Scan,
    /// A motion ended.
    Done(Done),
    /// A robot speaking another protocol version: the host closes the port
    /// ([`wrong_version_text`] says so).
    WrongVersion { version: u16 },
    /// A recorded sequence is ready ([`HostSession::take_sequences`]).
    Sequence,
    /// The explore run ended: all its sequences are recorded, it was stopped, or it failed
    /// (`error`).
    ExploreEnded { text: String, error: bool },
    /// A line for the user: a timeout, a robot error, the handshake's progress.
    Message { text: String, error: bool },
}

/// A sequence recorded on the robot, as it goes into a [`Dataset`].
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
    /// A motion was cut short since the last recorded sequence: the next one starts a new
    /// episode (the rule for sequences ended early in `docs/formats.md`).
    after_cut: bool,
    /// Motions cut short in a row (a completed or bumped one resets it).
    cuts_in_a_row: u32,
}

/// Settings of an explore run on the robot (defaults as the simulator's; every key optional in a
/// settings object).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
            seed: crate::DEFAULT_SEED,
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
    /// The highest protocol version to ask the robot for (default [`PROTOCOL_VERSION`], 2: its
    /// CRC-16 lets far fewer corrupted lines through); 1 keeps every robot in version 1.
    pub max_version: u16,
    /// The version spoken now: 1 until the robot agreed to 2.
    framing: Framing,
    /// The robot's version 1 `HELLO` while `VERSION` is in flight.
    offered: Option<Hello>,
    /// The robot answered `VERSION` with an error (or not at all): it stays in version 1.
    refused: bool,
    explore: Option<ExploreRun>,
    explore_settings: RobotExploreSettings,
    sequences: Vec<RobotSequence>,
    /// The dataset episode of the current explore run's sequences, fixed when the first of them
    /// is taken ([`HostSession::take_sequences_into`]).
    episode: Option<u32>,
    /// What the latest explore motion cut short did to its run (for the panel).
    cut_short: Option<String>,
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
            max_version: PROTOCOL_VERSION,
            framing: Framing::V1,
            offered: None,
            refused: false,
            explore: None,
            explore_settings: RobotExploreSettings::default(),
            sequences: Vec::new(),
            episode: None,
            cut_short: None,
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
        self.framing = Framing::V1;
        self.offered = None;
        self.refused = false;
        self.open = true;
    }

    /// The protocol version spoken with the robot now (1 until it agreed to version 2).
    pub fn version(&self) -> u16 {
        self.framing.version()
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

    /// What the latest explore motion the robot cut short (`DONE ... W` or `S`) did to the run:
    /// which motion, how far it got, and that its partial sequence was dropped. Cleared when an
    /// explore run starts.
    pub fn cut_short(&self) -> Option<&str> {
        self.cut_short.as_deref()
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
            .extend_from_slice(encode_command_as(self.framing, command).as_bytes());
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
    fn teleop_ready(&self) -> Result<(), HostError> {
        if !self.open {
            return Err(HostError::NotConnected);
        }
        if self.hello.is_none() {
            return Err(HostError::NoHello);
        }
        if self.explore.is_some() {
            return Err(HostError::Exploring);
        }
        if let Some(p) = &self.pending {
            return Err(HostError::Busy {
                command: p.command.tag(),
            });
        }
        Ok(())
    }

    /// `STEP` by `distance_cm` (negative: backwards).
    pub fn step(&mut self, now_ms: f64, distance_cm: f64) -> Result<(), HostError> {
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
    pub fn turn(&mut self, now_ms: f64, angle_deg: f64) -> Result<(), HostError> {
        self.teleop_ready()?;
        let seq = self.fresh_seq();
        self.send(now_ms, HostCommand::Turn { seq, angle_deg }, Origin::Teleop);
        Ok(())
    }

    /// One `SCAN`.
    pub fn scan(&mut self, now_ms: f64) -> Result<(), HostError> {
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

    /// The bytes of a `STOP` line, for a last write when the host goes away.
    pub fn stop_line(&mut self) -> Vec<u8> {
        let seq = self.fresh_seq();
        encode_command_as(self.framing, &HostCommand::Stop { seq }).into_bytes()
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

    /// The source text of a dataset recorded on a real robot: `robot NAME firmware VERSION`.
    pub fn robot_source(&self) -> Result<String, HostError> {
        let hello = self.layout.as_ref().ok_or(HostError::NoLayout)?;
        Ok(format!("robot {} firmware {}", hello.name, hello.firmware))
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

    /// Appends the recorded sequences not taken yet to `dataset`, an explore run in one episode
    /// (the next after the dataset's last, fixed when the run's first sequences are taken) and a
    /// new one after every sequence ended early and dropped ([`append_sequences`]); `region_of`
    /// labels a start pose. Returns how many went in and the error of the
    /// first one that did not (the controller never makes one). Takes nothing when the layouts
    /// differ ([`HostError::DatasetMismatch`]).
    pub fn take_sequences_into(
        &mut self,
        dataset: &mut Dataset,
        region_of: impl Fn(&Pose) -> Option<String>,
    ) -> Result<(u32, Option<HostError>), HostError> {
        if self.sequences.is_empty() {
            return Ok((0, None));
        }
        if !self.fits(dataset) {
            return Err(HostError::DatasetMismatch);
        }
        let mut episode = self.episode.unwrap_or_else(|| {
            dataset
                .meta()
                .iter()
                .map(|m| m.episode + 1)
                .max()
                .unwrap_or(0)
        });
        let sequences = std::mem::take(&mut self.sequences);
        let (n, error) = append_sequences(dataset, &sequences, &mut episode, region_of);
        self.episode = Some(episode);
        Ok((n, error.map(HostError::Skipped)))
    }

    /// Bytes from the robot arriving at `now_ms`.
    pub fn receive(&mut self, now_ms: f64, bytes: &[u8]) {
        let results = self.decoder.push_framed(bytes);
        for result in results {
            match result {
                // Speaking version 2, a version 1 line can only be a HELLO (a robot that
                // restarted); in version 1 any line is read (the answer to VERSION, or lines
                // of a robot still speaking version 2 to an earlier host).
                Ok((message, Framing::V1))
                    if self.framing == Framing::V2
                        && !matches!(message, RobotMessage::Hello(_)) =>
                {
                    self.counters.malformed += 1;
                }
                Ok((message, _)) => {
                    self.counters.lines_received += 1;
                    self.handle(now_ms, message);
                }
                Err(e) => {
                    use crate::protocol::ProtocolError as P;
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
        if self
            .pending
            .as_ref()
            .is_some_and(|p| now_ms >= p.deadline_ms)
        {
            self.timed_out(now_ms);
        }
        self.advance_explore(now_ms);
        // Keepalives once the robot has announced itself: before, no motion of this host can be
        // running, and one left running by an earlier host should meet the watchdog.
        if self.hello.is_some() && now_ms - self.last_sent_ms >= KEEPALIVE_SEND_MS {
            let seq = self.fresh_seq();
            self.write(now_ms, &HostCommand::Keepalive { seq });
        }
    }

    /// The command in flight passed its deadline at `now_ms`.
    fn timed_out(&mut self, now_ms: f64) {
        let Some(p) = self.pending.take() else {
            return;
        };
        let tag = p.command.tag();
        let waited_s = command_timeout_ms(&p.command) / 1000.0;
        self.counters.commands_timed_out += 1;
        let text = format!("the robot did not answer {tag} within {waited_s:.1} s");
        match p.origin {
            Origin::Explore => {
                self.end_explore_with_error(text);
                let seq = self.fresh_seq();
                self.write(now_ms, &HostCommand::Stop { seq });
            }
            Origin::Handshake if !self.hello_warned => {
                self.hello_warned = true;
                self.message(
                    format!(
                        "No HELLO from the robot within {:.0} s, not even after INFO: is \
                         the baud rate right and does it speak sonarmap protocol version \
                         1? ({} lines dropped so far)",
                        (now_ms - self.opened_ms) / 1000.0,
                        self.counters().lines_dropped
                    ),
                    true,
                );
            }
            Origin::Handshake => {}
            Origin::Negotiate => self.negotiation_refused(format!(
                "no answer to VERSION within {waited_s:.1} s: speaking protocol version 1"
            )),
            Origin::Teleop => self.message(text, true),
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
            RobotMessage::Hello(h) => self.handle_hello(now_ms, h),
            RobotMessage::Pong { seq, .. } | RobotMessage::Ok { seq } => {
                self.answer(seq);
            }
            RobotMessage::Scan(scan) => self.handle_scan(now_ms, &scan),
            RobotMessage::Done(done) => self.handle_done(now_ms, done),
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
                let answered = e.seq.and_then(|s| self.answer(s));
                if answered.as_ref().map(|p| p.origin) == Some(Origin::Negotiate) {
                    // A version 1 robot does not know VERSION: no error, it speaks version 1.
                    self.negotiation_refused(format!(
                        "the robot speaks protocol version 1 only (error {} to VERSION)",
                        e.code.code()
                    ));
                    return;
                }
                self.counters.robot_errors += 1;
                let seq = e.seq.map_or("-".to_string(), |s| s.to_string());
                let text = format!("robot error {} (seq {seq}): {}", e.code.code(), e.text);
                self.note(text.clone());
                if let Some(p) = answered {
                    match p.origin {
                        Origin::Explore => self.end_explore_with_error(text),
                        _ => self.message(text, true),
                    }
                }
            }
            RobotMessage::Log { text } => self.note(format!("robot: {text}")),
        }
    }

    fn handle_hello(&mut self, now_ms: f64, h: Hello) {
        if h.version == 0 || h.version > self.max_version.clamp(1, PROTOCOL_VERSION) {
            self.events
                .push(SessionEvent::WrongVersion { version: h.version });
            return;
        }
        let answers_version = self
            .pending
            .as_ref()
            .is_some_and(|p| matches!(p.command, HostCommand::Version { .. }));
        if answers_version
            || self
                .pending
                .as_ref()
                .is_some_and(|p| matches!(p.command, HostCommand::Info { .. }))
        {
            self.pending = None;
        }
        if answers_version && h.version == 1 {
            // Answering VERSION in version 1 is saying no.
            self.refused = true;
        }
        // The same robot says the same HELLO in every version but for the version itself; one
        // in version 1 while version 2 is spoken has restarted.
        let same = |a: &Hello| {
            Hello {
                version: h.version,
                ..a.clone()
            } == h
        };
        let known = self.hello.as_ref().or(self.offered.as_ref());
        let restarted = self.framing == Framing::V2 && h.version == 1;
        if known.is_some_and(|k| restarted || !same(k)) {
            // A robot that rebooted (or another one): nothing in flight survives.
            self.pending = None;
            self.end_explore_with_error("the robot restarted".to_string());
            self.hello = None;
            self.offered = None;
            self.refused = false;
        }
        if h.version == 1 && self.max_version >= 2 && !self.refused {
            // Ask for version 2; the robot answers with its HELLO in version 2, or an error.
            self.framing = Framing::V1;
            self.offered = Some(h);
            let seq = self.fresh_seq();
            self.send(
                now_ms,
                HostCommand::Version {
                    seq,
                    version: PROTOCOL_VERSION,
                },
                Origin::Negotiate,
            );
            return;
        }
        self.framing = Framing::of_version(h.version).unwrap_or_default();
        self.offered = None;
        self.adopt(h);
    }

    /// The robot keeps version 1: its `HELLO` from before `VERSION` stands.
    fn negotiation_refused(&mut self, why: String) {
        self.refused = true;
        self.framing = Framing::V1;
        self.note(why);
        if let Some(h) = self.offered.take() {
            self.adopt(h);
        }
    }

    /// `h` is the connected robot's announcement.
    fn adopt(&mut self, h: Hello) {
        if self.last_scan.len() != h.bearings_deg.len() {
            self.last_scan.clear();
        }
        self.layout = Some(h.clone());
        self.hello = Some(h);
        self.events.push(SessionEvent::Hello);
    }

    fn handle_scan(&mut self, now_ms: f64, scan: &Scan) {
        let answered = self.answer(scan.seq);
        let Some(hello) = &self.hello else { return };
        if scan.ranges_cm.len() != hello.bearings_deg.len() {
            let text = format!(
                "SONAR {} has {} readings, HELLO announced {}: ignored",
                scan.seq,
                scan.ranges_cm.len(),
                hello.bearings_deg.len()
            );
            self.note(text);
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

    fn handle_done(&mut self, now_ms: f64, done: Done) {
        let answered = self.answer(done.seq);
        self.last_done = Some(done.clone());
        self.events.push(SessionEvent::Done(done.clone()));
        match answered.map(|p| (p.origin, p.command)) {
            Some((Origin::Explore, command)) => self.explore_moved(now_ms, &command, &done),
            Some((Origin::Teleop, _)) if self.scan_after_motion => {
                let seq = self.fresh_seq();
                self.send(now_ms, HostCommand::Scan { seq }, Origin::Teleop);
            }
            _ => {}
        }
    }
}

/// What the host tells the user when a robot speaks protocol `version` (and the port closes);
/// `host` names the host program for the user (`"page"`).
pub fn wrong_version_text(version: u16, host: &str) -> String {
    format!(
        "the robot speaks protocol version {version}; this {host} speaks versions 1 to \
         {PROTOCOL_VERSION}: the port was closed (update the firmware or the {host})"
    )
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

mod error;
mod explore;
mod layout;
mod status;
#[cfg(test)]
mod tests;
mod virtual_link;
