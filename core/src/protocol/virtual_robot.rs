//! [`VirtualRobot`]: the robot side of the protocol over any simulated [`RobotBody`].
//!
//! It reads host command bytes, answers with robot bytes, and runs motions, scan streaming and
//! the keepalive watchdog on a clock that the caller advances ([`VirtualRobot::tick`]): core has
//! no clock. Motions take time (`step_speed_cm_s`, `turn_speed_deg_s`) and reach the body in
//! slices, one per tick, so a long move goes on only while the host keeps the link alive.
//!
//! ```
//! use sonarmap_core::protocol::*;
//! use sonarmap_core::robot::Pose;
//!
//! /// A robot in an empty world whose sonars never see anything.
//! #[derive(Debug)]
//! struct Open { pose: Pose }
//! impl RobotBody for Open {
//!     fn layout(&self) -> BodyLayout {
//!         BodyLayout { bearings_deg: (0..12).map(|i| f64::from(i) * 30.0).collect(),
//!                      max_range_cm: 250.0, wheel_base_cm: 30.0 }
//!     }
//!     fn scan(&mut self, ranges_cm: &mut [f64]) { ranges_cm.fill(250.0) }
//!     fn step(&mut self, distance_cm: f64) -> Moved {
//!         self.pose.x_cm += distance_cm;
//!         Moved { distance_cm, ..Moved::default() }
//!     }
//!     fn turn(&mut self, angle_deg: f64) -> Moved { Moved { angle_deg, ..Moved::default() } }
//!     fn drive(&mut self, _l: f64, _r: f64, _dt_s: f64) -> Moved { Moved::default() }
//!     fn pose(&self) -> Pose { self.pose }
//! }
//!
//! let body = Open { pose: Pose::new(0.0, 0.0, 0.0) };
//! let mut robot = VirtualRobot::new(body, VirtualRobotConfig::default());
//! robot.open(0);
//! robot.receive(0, encode_command(&HostCommand::Step { seq: 1, distance_cm: 20.0 }).as_bytes());
//! for t in (0..=1000).step_by(100) {
//!     robot.tick(t);
//! }
//! let mut host = RobotDecoder::new();
//! let replies: Vec<RobotMessage> = host.push(&robot.take_output()).into_iter().flatten().collect();
//! assert!(matches!(replies[0], RobotMessage::Hello(_)));
//! assert!(matches!(&replies[1], RobotMessage::Done(d) if d.seq == 1 && d.distance_cm == 20.0));
//! ```

use super::codec::encode_message_as;
use super::crc::Framing;
use super::decoder::{DecoderStats, HostDecoder};
use super::error::ProtocolError;
use super::message::*;
use crate::robot::Pose;

/// The fixed geometry a body announces in `HELLO`.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyLayout {
    /// Sonar bearings in the robot frame, degrees counter-clockwise from forward, sonar 0 first
    /// (at most [`MAX_SONARS`] are announced).
    pub bearings_deg: Vec<f64>,
    pub max_range_cm: f64,
    pub wheel_base_cm: f64,
}

/// What a body actually did in one motion slice.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moved {
    /// Distance driven along the heading (negative: backwards).
    pub distance_cm: f64,
    /// Angle turned, counter-clockwise positive.
    pub angle_deg: f64,
    /// The body hit something; the motion ends.
    pub bumped: bool,
}

/// A simulated robot that a [`VirtualRobot`] drives. Motion methods are called with slices of a
/// motion (one per tick, or the whole motion when the speed is infinite) and report what the
/// body really did.
pub trait RobotBody {
    /// The sonar ring and wheel base; read once, when the [`VirtualRobot`] is made.
    fn layout(&self) -> BodyLayout;
    /// Fills one reading per sonar (cm, `max_range_cm` for no echo); `ranges_cm` has one slot per
    /// announced bearing.
    fn scan(&mut self, ranges_cm: &mut [f64]);
    /// Drives straight by up to `distance_cm` (negative: backwards).
    fn step(&mut self, distance_cm: f64) -> Moved;
    /// Turns on the spot by up to `angle_deg` (counter-clockwise positive).
    fn turn(&mut self, angle_deg: f64) -> Moved;
    /// Runs the wheels at these speeds for `dt_s` seconds (Power Wheeled Steering).
    fn drive(&mut self, left_cm_s: f64, right_cm_s: f64, dt_s: f64) -> Moved;
    /// Motors off: called whenever a motion ends, for any reason.
    fn stop(&mut self) {}
    /// The pose reported in `ODOM` (for a simulator, the world-frame pose).
    fn pose(&self) -> Pose;
}

/// How the virtual robot presents itself and how fast it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualRobotConfig {
    /// Name in `HELLO` (default `"sonarmap-virtual"`).
    pub name: String,
    /// Firmware text in `HELLO` (default `"core-<crate version>"`).
    pub firmware: String,
    /// Speed of `STEP` (default 20 cm/s); `f64::INFINITY` makes steps instantaneous.
    pub step_speed_cm_s: f64,
    /// Speed of `TURN` (default 90 °/s); `f64::INFINITY` makes turns instantaneous.
    pub turn_speed_deg_s: f64,
    /// Motors stop after this long without a host command (default [`WATCHDOG_MS`]).
    pub watchdog_ms: u64,
    /// The highest protocol version it agrees to with `VERSION` (default [`PROTOCOL_VERSION`]);
    /// at 1 it is a version 1 robot, which does not know `VERSION` (`ERR` 4).
    pub max_version: u16,
}

impl Default for VirtualRobotConfig {
    fn default() -> Self {
        Self {
            name: "sonarmap-virtual".to_owned(),
            firmware: concat!("core-", env!("CARGO_PKG_VERSION")).to_owned(),
            step_speed_cm_s: 20.0,
            turn_speed_deg_s: 90.0,
            watchdog_ms: WATCHDOG_MS,
            max_version: PROTOCOL_VERSION,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum MotionKind {
    Step { remaining_cm: f64 },
    Turn { remaining_deg: f64 },
    Drive { left_cm_s: f64, right_cm_s: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Motion {
    seq: Seq,
    kind: MotionKind,
    done: Moved,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stream {
    seq: Seq,
    rate_hz: f64,
    period_ms: f64,
    next_ms: f64,
}

/// The robot side of the protocol: host bytes in ([`receive`](Self::receive)), robot bytes out
/// ([`take_output`](Self::take_output)), time advanced by the caller ([`tick`](Self::tick)).
///
/// Behaviour (as in `docs/protocol.md`): `HELLO` on [`open`](Self::open); one answer per command
/// (`PONG`, `HELLO`, `SONAR`, `OK`, or `DONE` when a motion ends; none for `KEEP`; `ERR` for a
/// line it cannot run; none for its own lines echoed back); `ODOM` after every `SONAR` and
/// `DONE`; a newer motion or `STOP` ends the running motion (`DONE ... S`); no host command for
/// `watchdog_ms` ends it too (`DONE ... W`): only a line that decodes as a host command feeds the
/// watchdog, not a bad line, a rejected one or an echo.
#[derive(Debug)]
pub struct VirtualRobot<B> {
    body: B,
    config: VirtualRobotConfig,
    layout: BodyLayout,
    decoder: HostDecoder,
    out: Vec<u8>,
    is_open: bool,
    boot_ms: u64,
    now_ms: u64,
    last_rx_ms: u64,
    motion: Option<Motion>,
    stream: Option<Stream>,
    ranges_cm: Vec<f64>,
    watchdog_trips: u64,
    /// The version it speaks now (1 from boot).
    framing: Framing,
}

impl<B: RobotBody> VirtualRobot<B> {
    /// A closed robot (silent until [`open`](Self::open)). Speeds that are not positive are
    /// replaced by the defaults.
    pub fn new(body: B, mut config: VirtualRobotConfig) -> Self {
        let defaults = VirtualRobotConfig::default();
        if config.step_speed_cm_s.is_nan() || config.step_speed_cm_s <= 0.0 {
            config.step_speed_cm_s = defaults.step_speed_cm_s;
        }
        if config.turn_speed_deg_s.is_nan() || config.turn_speed_deg_s <= 0.0 {
            config.turn_speed_deg_s = defaults.turn_speed_deg_s;
        }
        let mut layout = body.layout();
        layout.bearings_deg.truncate(MAX_SONARS);
        let ranges_cm = vec![0.0; layout.bearings_deg.len()];
        Self {
            body,
            config,
            layout,
            decoder: HostDecoder::new(),
            out: Vec::new(),
            is_open: false,
            boot_ms: 0,
            now_ms: 0,
            last_rx_ms: 0,
            motion: None,
            stream: None,
            ranges_cm,
            watchdog_trips: 0,
            framing: Framing::V1,
        }
    }

    /// The port opens at `now_ms`: the robot "boots" (clock 0, no motion, no stream, a fresh
    /// decoder, protocol version 1) and sends `HELLO`.
    pub fn open(&mut self, now_ms: u64) {
        if self.motion.take().is_some() {
            self.body.stop();
        }
        self.stream = None;
        self.decoder = HostDecoder::new();
        self.framing = Framing::V1;
        self.out.clear();
        self.is_open = true;
        self.boot_ms = now_ms;
        self.now_ms = now_ms;
        self.last_rx_ms = now_ms;
        let hello = self.hello();
        self.emit(&hello);
    }

    /// The port closes: motors stop at once, streaming stops, unread output is dropped.
    pub fn close(&mut self) {
        if self.motion.take().is_some() {
            self.body.stop();
        }
        self.stream = None;
        self.out.clear();
        self.is_open = false;
    }

    pub fn is_open(&self) -> bool {
        self.is_open
    }

    /// Bytes from the host arriving at `now_ms`: time advances to `now_ms` first (see
    /// [`tick`](Self::tick)), then every complete command runs. Ignored while closed.
    pub fn receive(&mut self, now_ms: u64, bytes: &[u8]) {
        if !self.is_open {
            return;
        }
        self.tick(now_ms);
        for result in self.decoder.push_framed(bytes) {
            match result {
                // Speaking version 2, a version 1 command takes it back to version 1 (a
                // version 1 host, or one that opened the port of a robot that did not reset).
                Ok((command, Framing::V1)) if self.framing == Framing::V2 => {
                    self.framing = Framing::V1;
                    self.last_rx_ms = self.now_ms;
                    self.handle(command);
                }
                Ok((_, framing)) if framing != self.framing => {
                    let expected = match self.framing {
                        Framing::V1 => "two hex digits (protocol version 1)",
                        Framing::V2 => "four hex digits (protocol version 2)",
                    };
                    let error = RobotMessage::Error(RobotError {
                        seq: None,
                        code: ErrorCode::Malformed,
                        text: format!("expected a checksum of {expected}"),
                    });
                    self.emit(&error);
                }
                Ok((HostCommand::Version { seq, .. }, _)) if self.config.max_version < 2 => {
                    // A version 1 robot does not know the command.
                    let error = RobotMessage::Error(RobotError {
                        seq: Some(seq),
                        code: ErrorCode::UnknownCommand,
                        text: "unknown command VERSION".to_owned(),
                    });
                    self.emit(&error);
                }
                Ok((command, _)) => {
                    self.last_rx_ms = self.now_ms;
                    self.handle(command);
                }
                Err(e) => self.reject(&e),
            }
        }
        self.emit_due_scans();
    }

    /// The protocol version it speaks now (1 from boot; 2 after `VERSION` asked for it).
    pub fn version(&self) -> u16 {
        self.framing.version()
    }

    /// Advances the clock to `now_ms` (earlier times count as the current time): the running
    /// motion progresses, the watchdog stops it if no host command has arrived for `watchdog_ms`, and due
    /// stream scans are sent. Does nothing while closed.
    pub fn tick(&mut self, now_ms: u64) {
        if !self.is_open {
            return;
        }
        let now_ms = now_ms.max(self.now_ms);
        let deadline = self.last_rx_ms.saturating_add(self.config.watchdog_ms);
        if self.motion.is_some() && now_ms >= deadline {
            self.advance_to(deadline);
            if self.motion.is_some() {
                self.watchdog_trips += 1;
                self.end_motion(MotionEnd::Watchdog);
            }
        }
        self.advance_to(now_ms);
        self.emit_due_scans();
    }

    /// Takes the robot bytes written since the last call.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    pub fn body(&self) -> &B {
        &self.body
    }

    pub fn body_mut(&mut self) -> &mut B {
        &mut self.body
    }

    pub fn into_body(self) -> B {
        self.body
    }

    /// Whether a `STEP`, `TURN` or `DRIVE` is running.
    pub fn is_moving(&self) -> bool {
        self.motion.is_some()
    }

    /// The streaming rate in force (0 when not streaming).
    pub fn stream_rate_hz(&self) -> f64 {
        self.stream.map_or(0.0, |s| s.rate_hz)
    }

    /// How many motions the watchdog has ended.
    pub fn watchdog_trips(&self) -> u64 {
        self.watchdog_trips
    }

    /// The host-command decoder's counters since the last [`open`](Self::open).
    pub fn decoder_stats(&self) -> DecoderStats {
        self.decoder.stats()
    }

    /// The robot clock written in messages: ms since [`open`](Self::open), wrapping like
    /// Arduino's `millis()`.
    fn robot_time_ms(&self) -> u32 {
        (self.now_ms.saturating_sub(self.boot_ms) & u64::from(u32::MAX)) as u32
    }

    fn hello(&self) -> RobotMessage {
        RobotMessage::Hello(Hello {
            version: self.framing.version(),
            bearings_deg: self.layout.bearings_deg.clone(),
            max_range_cm: self.layout.max_range_cm,
            wheel_base_cm: self.layout.wheel_base_cm,
            name: self.config.name.clone(),
            firmware: self.config.firmware.clone(),
        })
    }

    fn emit(&mut self, message: &RobotMessage) {
        self.out
            .extend_from_slice(encode_message_as(self.framing, message).as_bytes());
    }

    fn emit_odometry(&mut self) {
        let pose = self.body.pose();
        let odometry = RobotMessage::Odometry(Odometry {
            time_ms: self.robot_time_ms(),
            x_cm: pose.x_cm,
            y_cm: pose.y_cm,
            heading_deg: pose.heading_deg(),
        });
        self.emit(&odometry);
    }

    fn emit_scan(&mut self, seq: Seq) {
        self.body.scan(&mut self.ranges_cm);
        let max = self.layout.max_range_cm;
        let ranges_cm = self
            .ranges_cm
            .iter()
            .map(|&r| if r.is_nan() { max } else { r.clamp(0.0, max) })
            .collect();
        let scan = RobotMessage::Scan(Scan {
            seq,
            time_ms: self.robot_time_ms(),
            ranges_cm,
        });
        self.emit(&scan);
        self.emit_odometry();
    }

    fn emit_due_scans(&mut self) {
        let now = self.now_ms as f64;
        let Some(mut stream) = self.stream else {
            return;
        };
        if now >= stream.next_ms {
            self.emit_scan(stream.seq);
            stream.next_ms += stream.period_ms;
            if stream.next_ms <= now {
                // Ticks slower than the rate: one scan per tick, no bursts.
                stream.next_ms = now + stream.period_ms;
            }
            self.stream = Some(stream);
        }
    }

    /// Answers a line the decoder dropped (it does not feed the watchdog); the robot's own lines
    /// coming back over a link that echoes get no answer.
    fn reject(&mut self, e: &ProtocolError) {
        if e.is_echo() {
            return;
        }
        let error = RobotMessage::Error(RobotError {
            seq: e.seq(),
            code: e.error_code(),
            text: e.to_string(),
        });
        self.emit(&error);
    }

    fn handle(&mut self, command: HostCommand) {
        match command {
            HostCommand::Ping { seq } => {
                let pong = RobotMessage::Pong {
                    seq,
                    time_ms: self.robot_time_ms(),
                };
                self.emit(&pong);
            }
            HostCommand::Info { .. } => {
                let hello = self.hello();
                self.emit(&hello);
            }
            HostCommand::Scan { seq } => self.emit_scan(seq),
            HostCommand::Stream { seq, rate_hz } => {
                self.emit(&RobotMessage::Ok { seq });
                self.stream = (rate_hz > 0.0).then(|| Stream {
                    seq,
                    rate_hz,
                    period_ms: 1000.0 / rate_hz,
                    next_ms: self.now_ms as f64,
                });
            }
            HostCommand::Step { seq, distance_cm } => {
                self.start_motion(
                    seq,
                    MotionKind::Step {
                        remaining_cm: distance_cm,
                    },
                );
            }
            HostCommand::Turn { seq, angle_deg } => {
                self.start_motion(
                    seq,
                    MotionKind::Turn {
                        remaining_deg: angle_deg,
                    },
                );
            }
            HostCommand::Drive {
                seq,
                left_cm_s,
                right_cm_s,
            } => self.start_motion(
                seq,
                MotionKind::Drive {
                    left_cm_s,
                    right_cm_s,
                },
            ),
            HostCommand::Stop { seq } => {
                if self.motion.is_some() {
                    self.end_motion(MotionEnd::Stopped);
                } else {
                    self.body.stop();
                }
                self.emit(&RobotMessage::Ok { seq });
            }
            HostCommand::Keepalive { .. } => {}
            HostCommand::Version { seq, version } => {
                match Framing::of_version(version).filter(|_| version <= self.config.max_version) {
                    Some(framing) => {
                        // The answer already speaks the new version.
                        self.framing = framing;
                        let hello = self.hello();
                        self.emit(&hello);
                    }
                    None => {
                        let error = RobotMessage::Error(RobotError {
                            seq: Some(seq),
                            code: ErrorCode::Unsupported,
                            text: format!(
                                "protocol version {version} unsupported: this robot speaks 1 to {}",
                                self.config.max_version
                            ),
                        });
                        self.emit(&error);
                    }
                }
            }
        }
    }

    fn start_motion(&mut self, seq: Seq, kind: MotionKind) {
        if self.motion.is_some() {
            self.end_motion(MotionEnd::Stopped);
        }
        self.motion = Some(Motion {
            seq,
            kind,
            done: Moved::default(),
        });
        // A zero-length motion, or one at infinite speed, is over at once.
        let instant = match kind {
            MotionKind::Step { remaining_cm } => {
                remaining_cm == 0.0 || self.config.step_speed_cm_s.is_infinite()
            }
            MotionKind::Turn { remaining_deg } => {
                remaining_deg == 0.0 || self.config.turn_speed_deg_s.is_infinite()
            }
            MotionKind::Drive { .. } => false,
        };
        if instant {
            self.run_slice(f64::INFINITY);
        }
    }

    /// Moves the motion clock to `t_ms`, running the motion for the time in between.
    fn advance_to(&mut self, t_ms: u64) {
        if t_ms > self.now_ms {
            let dt_s = (t_ms - self.now_ms) as f64 / 1000.0;
            self.now_ms = t_ms;
            self.run_slice(dt_s);
        }
    }

    /// Runs the current motion for `dt_s` seconds (infinite: to its end, for steps and turns).
    fn run_slice(&mut self, dt_s: f64) {
        let Some(mut motion) = self.motion else {
            return;
        };
        let (moved, finished) = match &mut motion.kind {
            MotionKind::Step { remaining_cm } => {
                let slice = slice(*remaining_cm, self.config.step_speed_cm_s, dt_s);
                *remaining_cm -= slice;
                let moved = if slice != 0.0 {
                    self.body.step(slice)
                } else {
                    Moved::default()
                };
                (moved, remaining_cm.abs() < 1e-9)
            }
            MotionKind::Turn { remaining_deg } => {
                let slice = slice(*remaining_deg, self.config.turn_speed_deg_s, dt_s);
                *remaining_deg -= slice;
                let moved = if slice != 0.0 {
                    self.body.turn(slice)
                } else {
                    Moved::default()
                };
                (moved, remaining_deg.abs() < 1e-9)
            }
            MotionKind::Drive {
                left_cm_s,
                right_cm_s,
            } => {
                let moved = if dt_s.is_finite() && dt_s > 0.0 {
                    self.body.drive(*left_cm_s, *right_cm_s, dt_s)
                } else {
                    Moved::default()
                };
                (moved, false)
            }
        };
        motion.done.distance_cm += moved.distance_cm;
        motion.done.angle_deg += moved.angle_deg;
        self.motion = Some(motion);
        if moved.bumped {
            self.end_motion(MotionEnd::Bumped);
        } else if finished {
            self.end_motion(MotionEnd::Completed);
        }
    }

    /// Ends the running motion: motors off, `DONE` with what was done, then `ODOM`.
    fn end_motion(&mut self, end: MotionEnd) {
        let Some(motion) = self.motion.take() else {
            return;
        };
        self.body.stop();
        let done = RobotMessage::Done(Done {
            seq: motion.seq,
            distance_cm: motion.done.distance_cm,
            angle_deg: motion.done.angle_deg,
            end,
        });
        self.emit(&done);
        self.emit_odometry();
    }
}

/// The part of `remaining` covered at `speed` in `dt_s` (all of it when that is infinite).
fn slice(remaining: f64, speed: f64, dt_s: f64) -> f64 {
    let reach = if dt_s.is_infinite() || speed.is_infinite() {
        f64::INFINITY
    } else {
        speed * dt_s
    };
    if reach >= remaining.abs() {
        remaining
    } else {
        reach.copysign(remaining)
    }
}

#[cfg(test)]
mod tests;
