//! The messages of the wire protocol, in both directions, and the protocol's limits.
//!
//! Values are plain numbers in the units their names say (cm, degrees, Hz, ms). On the wire every
//! length, angle and rate is a decimal with at most one fraction digit, so a value survives an
//! encode/decode round trip exactly when it is a multiple of 0.1 within its field's range (see
//! `docs/protocol.md`).

/// The highest protocol version this crate speaks (robots boot in version 1; a host asks for
/// version 2 with `VERSION`, `docs/protocol.md` section 12).
pub const PROTOCOL_VERSION: u16 = 2;

/// Longest body (the bytes between `$` and `*`).
pub const MAX_BODY_LEN: usize = 240;

/// Longest line on the wire in version 1: `$`, body, `*`, two hex digits, CR, LF (version 2's
/// four hex digits make it two bytes longer: [`Framing::max_line_len`](super::Framing::max_line_len)).
pub const MAX_LINE_LEN: usize = 1 + MAX_BODY_LEN + 3 + 2;

/// Most sonars a `HELLO` or a `SONAR` line may carry.
pub const MAX_SONARS: usize = 24;

/// Longest robot name or firmware text in `HELLO`.
pub const MAX_NAME_LEN: usize = 20;

/// Longest text of a `LOG` line.
pub const MAX_LOG_LEN: usize = 200;

/// Longest text of an `ERR` line.
pub const MAX_ERROR_TEXT_LEN: usize = 160;

/// The host must send a line at least this often while connected.
pub const KEEPALIVE_INTERVAL_MS: u64 = 500;

/// The robot stops its motors when no line has arrived for this long.
pub const WATCHDOG_MS: u64 = 1000;

/// Default serial speed (8 data bits, no parity, 1 stop bit).
pub const DEFAULT_BAUD: u32 = 115_200;

/// Highest scan streaming rate a host may ask for.
pub const MAX_STREAM_RATE_HZ: f64 = 50.0;

/// A command's sequence id, chosen by the host (wraps from 65535 to 0).
pub type Seq = u16;

/// A command from the host to the robot.
#[derive(Debug, Clone, PartialEq)]
pub enum HostCommand {
    /// `PING,<seq>`: the robot answers `PONG`.
    Ping { seq: Seq },
    /// `INFO,<seq>`: the robot answers with its `HELLO` line again.
    Info { seq: Seq },
    /// `SCAN,<seq>`: one scan now; the robot answers `SONAR` (then `ODOM`).
    Scan { seq: Seq },
    /// `STREAM,<seq>,<rate_hz>`: scan repeatedly at this rate (0 stops); the robot answers `OK`.
    Stream { seq: Seq, rate_hz: f64 },
    /// `STEP,<seq>,<distance_cm>`: drive straight (negative: backwards); ends with `DONE`.
    Step { seq: Seq, distance_cm: f64 },
    /// `TURN,<seq>,<angle_deg>`: turn on the spot, counter-clockwise positive; ends with `DONE`.
    Turn { seq: Seq, angle_deg: f64 },
    /// `DRIVE,<seq>,<left_cm_s>,<right_cm_s>`: wheel speeds until stopped; ends with `DONE`.
    Drive {
        seq: Seq,
        left_cm_s: f64,
        right_cm_s: f64,
    },
    /// `STOP,<seq>`: stop the motors; the robot answers `OK`.
    Stop { seq: Seq },
    /// `KEEP,<seq>`: keepalive; no answer.
    Keepalive { seq: Seq },
    /// `VERSION,<seq>,<version>` (version 2): speak this protocol version from now on; the robot
    /// answers `HELLO` in it, or `ERR` 8 when it cannot (a version 1 robot: `ERR` 4).
    Version { seq: Seq, version: u16 },
}

impl HostCommand {
    /// The command's sequence id.
    pub fn seq(&self) -> Seq {
        match *self {
            HostCommand::Ping { seq }
            | HostCommand::Info { seq }
            | HostCommand::Scan { seq }
            | HostCommand::Stream { seq, .. }
            | HostCommand::Step { seq, .. }
            | HostCommand::Turn { seq, .. }
            | HostCommand::Drive { seq, .. }
            | HostCommand::Stop { seq }
            | HostCommand::Keepalive { seq }
            | HostCommand::Version { seq, .. } => seq,
        }
    }

    /// Every host command tag.
    pub const TAGS: [&'static str; 10] = [
        "PING", "INFO", "SCAN", "STREAM", "STEP", "TURN", "DRIVE", "STOP", "KEEP", "VERSION",
    ];

    /// The wire tag (`"PING"`, `"STEP"`, ...).
    pub fn tag(&self) -> &'static str {
        match self {
            HostCommand::Ping { .. } => "PING",
            HostCommand::Info { .. } => "INFO",
            HostCommand::Scan { .. } => "SCAN",
            HostCommand::Stream { .. } => "STREAM",
            HostCommand::Step { .. } => "STEP",
            HostCommand::Turn { .. } => "TURN",
            HostCommand::Drive { .. } => "DRIVE",
            HostCommand::Stop { .. } => "STOP",
            HostCommand::Keepalive { .. } => "KEEP",
            HostCommand::Version { .. } => "VERSION",
        }
    }

    /// Whether the command starts a motion (answered by `DONE` when the motion ends).
    pub fn is_motion(&self) -> bool {
        matches!(
            self,
            HostCommand::Step { .. } | HostCommand::Turn { .. } | HostCommand::Drive { .. }
        )
    }
}

/// The robot's announcement, sent at boot (port open) and in answer to `INFO`.
#[derive(Debug, Clone, PartialEq)]
pub struct Hello {
    /// Protocol version the robot speaks now: 1 at boot, 2 after `VERSION` asked for it.
    pub version: u16,
    /// Bearing of each sonar in the robot frame, degrees counter-clockwise from forward, sonar 0
    /// first; its length is the sonar count (at most [`MAX_SONARS`]).
    pub bearings_deg: Vec<f64>,
    /// The sonars' maximum range; a reading equal to it means no echo.
    pub max_range_cm: f64,
    /// Distance between the wheels' contact points.
    pub wheel_base_cm: f64,
    /// Robot name (at most [`MAX_NAME_LEN`] characters, no comma).
    pub name: String,
    /// Firmware name and version (at most [`MAX_NAME_LEN`] characters, no comma).
    pub firmware: String,
}

/// One reading of every sonar.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// The `SCAN` command asked for it, or the `STREAM` command that started the stream.
    pub seq: Seq,
    /// Robot clock when the scan finished (ms since boot, wraps after 49.7 days).
    pub time_ms: u32,
    /// One reading per sonar in `HELLO` order; `max_range_cm` means no echo.
    pub ranges_cm: Vec<f64>,
}

/// How a motion ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MotionEnd {
    /// `C`: the commanded distance or angle was reached.
    Completed,
    /// `B`: a bumper or a stall stopped it.
    Bumped,
    /// `S`: `STOP` or a newer motion command ended it.
    Stopped,
    /// `W`: the keepalive watchdog ended it.
    Watchdog,
}

impl MotionEnd {
    /// The one-letter wire code.
    pub fn code(self) -> char {
        match self {
            MotionEnd::Completed => 'C',
            MotionEnd::Bumped => 'B',
            MotionEnd::Stopped => 'S',
            MotionEnd::Watchdog => 'W',
        }
    }

    /// The end for a wire code.
    pub fn from_code(c: char) -> Option<Self> {
        match c {
            'C' => Some(MotionEnd::Completed),
            'B' => Some(MotionEnd::Bumped),
            'S' => Some(MotionEnd::Stopped),
            'W' => Some(MotionEnd::Watchdog),
            _ => None,
        }
    }
}

/// The end of a motion command, with what was actually done.
#[derive(Debug, Clone, PartialEq)]
pub struct Done {
    /// The motion command's sequence id.
    pub seq: Seq,
    /// Distance driven (signed: negative is backwards), from odometry.
    pub distance_cm: f64,
    /// Angle turned, counter-clockwise positive, from odometry.
    pub angle_deg: f64,
    /// Why the motion ended.
    pub end: MotionEnd,
}

impl Done {
    /// Whether a bump ended the motion.
    pub fn bumped(&self) -> bool {
        self.end == MotionEnd::Bumped
    }
}

/// The robot's dead-reckoned pose, in its odometry frame (origin and heading 0 at boot).
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// Robot clock (ms since boot).
    pub time_ms: u32,
    pub x_cm: f64,
    pub y_cm: f64,
    /// Heading, counter-clockwise from the boot heading, in `[-180, 180]`.
    pub heading_deg: f64,
}

/// What went wrong, as a number on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// 1: a line's checksum did not match.
    BadChecksum,
    /// 2: a line had no valid checksum field, bad characters, or was cut by a new `$`.
    Malformed,
    /// 3: a line was longer than [`MAX_LINE_LEN`].
    Overlong,
    /// 4: the tag is not a command this robot knows.
    UnknownCommand,
    /// 5: a field is missing, extra, not a number, or out of range.
    BadArgument,
    /// 6: a sensor failed.
    Sensor,
    /// 7: a motor or driver failed.
    Motor,
    /// 8: the robot cannot do this command (e.g. `DRIVE` without speed control).
    Unsupported,
    /// Any other code (0 and 9..=255), kept for later versions.
    Other(u8),
}

impl ErrorCode {
    /// The wire number.
    pub fn code(self) -> u8 {
        match self {
            ErrorCode::BadChecksum => 1,
            ErrorCode::Malformed => 2,
            ErrorCode::Overlong => 3,
            ErrorCode::UnknownCommand => 4,
            ErrorCode::BadArgument => 5,
            ErrorCode::Sensor => 6,
            ErrorCode::Motor => 7,
            ErrorCode::Unsupported => 8,
            ErrorCode::Other(c) => c,
        }
    }

    /// The code for a wire number (every number has one).
    pub fn from_code(c: u8) -> Self {
        match c {
            1 => ErrorCode::BadChecksum,
            2 => ErrorCode::Malformed,
            3 => ErrorCode::Overlong,
            4 => ErrorCode::UnknownCommand,
            5 => ErrorCode::BadArgument,
            6 => ErrorCode::Sensor,
            7 => ErrorCode::Motor,
            8 => ErrorCode::Unsupported,
            other => ErrorCode::Other(other),
        }
    }
}

/// An error the robot reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotError {
    /// The command it concerns, or `None` (`-` on the wire) when it concerns no readable command.
    pub seq: Option<Seq>,
    pub code: ErrorCode,
    /// Human-readable detail (at most [`MAX_ERROR_TEXT_LEN`] characters; may contain commas).
    pub text: String,
}

/// A message from the robot to the host.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotMessage {
    /// `HELLO,...`: the handshake.
    Hello(Hello),
    /// `PONG,<seq>,<time_ms>`: the answer to `PING`, with the robot clock.
    Pong { seq: Seq, time_ms: u32 },
    /// `OK,<seq>`: the answer to `STREAM` and `STOP`.
    Ok { seq: Seq },
    /// `SONAR,<seq>,<time_ms>,<r0>,...`: a scan.
    Scan(Scan),
    /// `DONE,<seq>,<distance_cm>,<angle_deg>,<end>`: a motion ended.
    Done(Done),
    /// `ODOM,<time_ms>,<x_cm>,<y_cm>,<heading_deg>`: sent after every `SONAR` and `DONE`.
    Odometry(Odometry),
    /// `ERR,<seq|->,<code>,<text>`: something went wrong.
    Error(RobotError),
    /// `LOG,<text>`: free text for the host's console (at most [`MAX_LOG_LEN`] characters).
    Log { text: String },
}

impl RobotMessage {
    /// Every robot message tag.
    pub const TAGS: [&'static str; 8] =
        ["HELLO", "PONG", "OK", "SONAR", "DONE", "ODOM", "ERR", "LOG"];

    /// The wire tag (`"HELLO"`, `"SONAR"`, ...).
    pub fn tag(&self) -> &'static str {
        match self {
            RobotMessage::Hello(_) => "HELLO",
            RobotMessage::Pong { .. } => "PONG",
            RobotMessage::Ok { .. } => "OK",
            RobotMessage::Scan(_) => "SONAR",
            RobotMessage::Done(_) => "DONE",
            RobotMessage::Odometry(_) => "ODOM",
            RobotMessage::Error(_) => "ERR",
            RobotMessage::Log { .. } => "LOG",
        }
    }

    /// The sequence id of the command this message answers, if any.
    pub fn seq(&self) -> Option<Seq> {
        match self {
            RobotMessage::Pong { seq, .. } | RobotMessage::Ok { seq } => Some(*seq),
            RobotMessage::Scan(s) => Some(s.seq),
            RobotMessage::Done(d) => Some(d.seq),
            RobotMessage::Error(e) => e.seq,
            RobotMessage::Hello(_) | RobotMessage::Odometry(_) | RobotMessage::Log { .. } => None,
        }
    }
}
