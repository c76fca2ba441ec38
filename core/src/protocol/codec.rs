//! Line framing and the body syntax of every message: [`WireMessage`] for both directions,
//! [`encode_command`], [`encode_message`], [`decode_line`].

use super::crc::Framing;
use super::error::ProtocolError;
use super::message::*;
use super::wire::{self, is_body_byte, push_dec, push_text, push_uint, Fields};

/// A message type of one direction of the protocol: [`HostCommand`] (host to robot) or
/// [`RobotMessage`] (robot to host).
pub trait WireMessage: Sized {
    /// The body (the text between `$` and `*`). Numbers are clamped into their field's range and
    /// rounded to a tenth, texts sanitised (`?` for any character a body may not hold) and
    /// truncated, and at most [`MAX_SONARS`] sonars are written, so every body decodes and is at
    /// most [`MAX_BODY_LEN`] bytes.
    fn encode_body(&self) -> String;

    /// Parses a body whose bytes are printable ASCII without `$` and `*`. `line_offset` is only
    /// used in errors.
    fn parse_body(body: &str, line_offset: u64) -> Result<Self, ProtocolError>;

    /// The whole line in version 1: `$`, body, `*`, the CRC-8 as two uppercase hex digits, LF.
    fn encode(&self) -> String {
        frame(&self.encode_body())
    }

    /// The whole line in `framing`.
    fn encode_as(&self, framing: Framing) -> String {
        frame_as(framing, &self.encode_body())
    }
}

/// Frames a body into a version 1 line: `$<body>*<CK>\n`, CK the CRC-8 in two hex digits.
pub fn frame(body: &str) -> String {
    frame_as(Framing::V1, body)
}

/// Frames a body into a line of `framing` (version 2: the CRC-16 in four hex digits).
pub fn frame_as(framing: Framing, body: &str) -> String {
    format!(
        "${body}*{}\n",
        framing.hex(&framing.checksum(body.as_bytes()))
    )
}

/// One host command as a version 1 line (LF-terminated).
pub fn encode_command(command: &HostCommand) -> String {
    command.encode()
}

/// One host command as a line of `framing`.
pub fn encode_command_as(framing: Framing, command: &HostCommand) -> String {
    command.encode_as(framing)
}

/// One robot message as a version 1 line (LF-terminated).
pub fn encode_message(message: &RobotMessage) -> String {
    message.encode()
}

/// One robot message as a line of `framing`.
pub fn encode_message_as(framing: Framing, message: &RobotMessage) -> String {
    message.encode_as(framing)
}

/// Decodes one complete version 1 line (`$...*CK`, with or without CR/LF) as a message of type
/// `M`. Errors count from the line's `$` (offset 0).
pub fn decode_line<M: WireMessage>(line: &str) -> Result<M, ProtocolError> {
    decode_line_as(&[Framing::V1], line).map(|(m, _)| m)
}

/// Decodes one complete line in any of `framings` (told apart by the checksum's length); returns
/// the message and the framing it came in.
pub fn decode_line_as<M: WireMessage>(
    framings: &[Framing],
    line: &str,
) -> Result<(M, Framing), ProtocolError> {
    let bytes = line.as_bytes();
    let bytes = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let max_line = max_line_len(framings);
    match bytes.split_first() {
        Some((b'$', content)) if content.len() + 2 <= max_line => {
            match content.iter().position(|&b| b == b'$' || b == b'\n') {
                Some(i) => Err(ProtocolError::BadFrame {
                    line_offset: 0,
                    column: u32::try_from(i + 1).unwrap_or(u32::MAX),
                    expected: "one line: no dollar sign or line feed inside",
                    found: String::from_utf8_lossy(&content[i..i + 1]).into_owned(),
                }),
                None => parse_frame(content, 0, framings),
            }
        }
        Some((b'$', _)) => Err(ProtocolError::Overlong {
            line_offset: 0,
            max_bytes: max_line as u32,
        }),
        _ => Err(ProtocolError::BadFrame {
            line_offset: 0,
            column: 0,
            expected: "a dollar sign at the start of the line",
            found: line.chars().take(1).collect(),
        }),
    }
}

/// The longest line any of `framings` allows.
pub(crate) fn max_line_len(framings: &[Framing]) -> usize {
    framings
        .iter()
        .map(|f| f.max_line_len())
        .max()
        .unwrap_or(MAX_LINE_LEN)
}

/// Checks the framing and checksum of a line's content (the bytes after `$`, before LF) in any of
/// `framings` (told apart by the checksum's number of hex digits) and parses its body.
pub(crate) fn parse_frame<M: WireMessage>(
    content: &[u8],
    line_offset: u64,
    framings: &[Framing],
) -> Result<(M, Framing), ProtocolError> {
    let content = content.strip_suffix(b"\r").unwrap_or(content);
    let col = |i: usize| u32::try_from(i + 1).unwrap_or(u32::MAX);
    let bad_frame = |i: usize, expected: &'static str| ProtocolError::BadFrame {
        line_offset,
        column: col(i),
        expected,
        found: String::from_utf8_lossy(&content[i.min(content.len())..])
            .chars()
            .take(32)
            .collect(),
    };
    let v2 = framings.contains(&Framing::V2);
    let (no_star, bad_ck) = match (framings.contains(&Framing::V1), v2) {
        (true, false) => (
            "an asterisk and two hex digits at the end of the line",
            "an asterisk followed by exactly two hex digits and the line end",
        ),
        (false, true) => (
            "an asterisk and four hex digits at the end of the line",
            "an asterisk followed by exactly four hex digits and the line end",
        ),
        _ => (
            "an asterisk and two or four hex digits at the end of the line",
            "an asterisk followed by exactly two or four hex digits and the line end",
        ),
    };
    let Some(star) = content.iter().position(|&b| b == b'*') else {
        return Err(bad_frame(content.len(), no_star));
    };
    let (body, ck) = (&content[..star], &content[star + 1..]);
    let framing = framings.iter().copied().find(|f| f.digits() == ck.len());
    let Some(framing) = framing.filter(|_| ck.iter().all(u8::is_ascii_hexdigit)) else {
        return Err(bad_frame(star, bad_ck));
    };
    if body.len() > MAX_BODY_LEN {
        return Err(ProtocolError::Overlong {
            line_offset,
            max_bytes: framing.max_line_len() as u32,
        });
    }
    let received = ck
        .iter()
        .fold(0u16, |acc, &d| (acc << 4) | u16::from(hex_value(d)));
    let computed = framing.checksum(body);
    if received != computed {
        return Err(ProtocolError::BadChecksum {
            line_offset,
            received,
            computed,
            framing,
        });
    }
    if let Some(i) = body.iter().position(|&b| !is_body_byte(b)) {
        return Err(bad_frame(i, "printable ASCII in the body"));
    }
    let body = std::str::from_utf8(body).map_err(|e| bad_frame(e.valid_up_to(), "ASCII"))?;
    M::parse_body(body, line_offset).map(|m| (m, framing))
}

fn hex_value(b: u8) -> u8 {
    match b {
        b'0'..=b'9' => b - b'0',
        b'a'..=b'f' => b - b'a' + 10,
        b'A'..=b'F' => b - b'A' + 10,
        _ => 0,
    }
}

const HOST_TAGS: &str =
    "a host command tag: PING, INFO, SCAN, STREAM, STEP, TURN, DRIVE, STOP, KEEP or VERSION";
const ROBOT_TAGS: &str = "a robot message tag: HELLO, PONG, OK, SONAR, DONE, ODOM, ERR or LOG";
const TIME_MS: &str = "a robot time in ms from 0 to 4294967295";

impl WireMessage for HostCommand {
    fn encode_body(&self) -> String {
        let mut out = String::with_capacity(32);
        out.push_str(self.tag());
        out.push(',');
        push_uint(&mut out, u64::from(self.seq()));
        match *self {
            HostCommand::Ping { .. }
            | HostCommand::Info { .. }
            | HostCommand::Scan { .. }
            | HostCommand::Stop { .. }
            | HostCommand::Keepalive { .. } => {}
            HostCommand::Version { version, .. } => {
                out.push(',');
                push_uint(&mut out, u64::from(version));
            }
            HostCommand::Stream { rate_hz, .. } => {
                out.push(',');
                push_dec(&mut out, rate_hz, wire::RATE_HZ);
            }
            HostCommand::Step { distance_cm, .. } => {
                out.push(',');
                push_dec(&mut out, distance_cm, wire::STEP_CM);
            }
            HostCommand::Turn { angle_deg, .. } => {
                out.push(',');
                push_dec(&mut out, angle_deg, wire::TURN_DEG);
            }
            HostCommand::Drive {
                left_cm_s,
                right_cm_s,
                ..
            } => {
                out.push(',');
                push_dec(&mut out, left_cm_s, wire::LEFT_CM_S);
                out.push(',');
                push_dec(&mut out, right_cm_s, wire::RIGHT_CM_S);
            }
        }
        out
    }

    fn parse_body(body: &str, line_offset: u64) -> Result<Self, ProtocolError> {
        let mut f = Fields::new(body, line_offset);
        let (tag, at) = f.tag()?;
        let command = match tag {
            "PING" => HostCommand::Ping { seq: f.seq()? },
            "INFO" => HostCommand::Info { seq: f.seq()? },
            "SCAN" => HostCommand::Scan { seq: f.seq()? },
            "STOP" => HostCommand::Stop { seq: f.seq()? },
            "KEEP" => HostCommand::Keepalive { seq: f.seq()? },
            "VERSION" => HostCommand::Version {
                seq: f.seq()?,
                version: u16::try_from(f.uint(
                    "version",
                    65_535,
                    5,
                    "a protocol version from 0 to 65535",
                )?)
                .unwrap_or(u16::MAX),
            },
            "STREAM" => HostCommand::Stream {
                seq: f.seq()?,
                rate_hz: f.dec(wire::RATE_HZ)?,
            },
            "STEP" => HostCommand::Step {
                seq: f.seq()?,
                distance_cm: f.dec(wire::STEP_CM)?,
            },
            "TURN" => HostCommand::Turn {
                seq: f.seq()?,
                angle_deg: f.dec(wire::TURN_DEG)?,
            },
            "DRIVE" => HostCommand::Drive {
                seq: f.seq()?,
                left_cm_s: f.dec(wire::LEFT_CM_S)?,
                right_cm_s: f.dec(wire::RIGHT_CM_S)?,
            },
            other => {
                f.adopt_peeked_seq();
                return Err(f.error(at, "tag", HOST_TAGS, other));
            }
        };
        f.finish()?;
        Ok(command)
    }
}

impl WireMessage for RobotMessage {
    fn encode_body(&self) -> String {
        let mut out = String::with_capacity(96);
        out.push_str(self.tag());
        out.push(',');
        match self {
            RobotMessage::Hello(h) => {
                let n = h.bearings_deg.len().min(MAX_SONARS);
                push_uint(&mut out, u64::from(h.version));
                out.push(',');
                push_uint(&mut out, n as u64);
                for &b in &h.bearings_deg[..n] {
                    out.push(',');
                    push_dec(&mut out, b, wire::BEARING_DEG);
                }
                out.push(',');
                push_dec(&mut out, h.max_range_cm, wire::MAX_RANGE_CM);
                out.push(',');
                push_dec(&mut out, h.wheel_base_cm, wire::WHEEL_BASE_CM);
                out.push(',');
                push_text(&mut out, &h.name, false, MAX_NAME_LEN);
                out.push(',');
                push_text(&mut out, &h.firmware, false, MAX_NAME_LEN);
            }
            RobotMessage::Pong { seq, time_ms } => {
                push_uint(&mut out, u64::from(*seq));
                out.push(',');
                push_uint(&mut out, u64::from(*time_ms));
            }
            RobotMessage::Ok { seq } => push_uint(&mut out, u64::from(*seq)),
            RobotMessage::Scan(s) => {
                push_uint(&mut out, u64::from(s.seq));
                out.push(',');
                push_uint(&mut out, u64::from(s.time_ms));
                for &r in s.ranges_cm.iter().take(MAX_SONARS) {
                    out.push(',');
                    push_dec(&mut out, r, wire::RANGE_CM);
                }
            }
            RobotMessage::Done(d) => {
                push_uint(&mut out, u64::from(d.seq));
                out.push(',');
                push_dec(&mut out, d.distance_cm, wire::DONE_CM);
                out.push(',');
                push_dec(&mut out, d.angle_deg, wire::DONE_DEG);
                out.push(',');
                out.push(d.end.code());
            }
            RobotMessage::Odometry(o) => {
                push_uint(&mut out, u64::from(o.time_ms));
                out.push(',');
                push_dec(&mut out, o.x_cm, wire::X_CM);
                out.push(',');
                push_dec(&mut out, o.y_cm, wire::Y_CM);
                out.push(',');
                push_dec(&mut out, o.heading_deg, wire::HEADING_DEG);
            }
            RobotMessage::Error(e) => {
                match e.seq {
                    Some(seq) => push_uint(&mut out, u64::from(seq)),
                    None => out.push('-'),
                }
                out.push(',');
                push_uint(&mut out, u64::from(e.code.code()));
                out.push(',');
                push_text(&mut out, &e.text, true, MAX_ERROR_TEXT_LEN);
            }
            RobotMessage::Log { text } => push_text(&mut out, text, true, MAX_LOG_LEN),
        }
        out
    }

    fn parse_body(body: &str, line_offset: u64) -> Result<Self, ProtocolError> {
        let mut f = Fields::new(body, line_offset);
        let (tag, at) = f.tag()?;
        let message = match tag {
            "HELLO" => {
                let version = f.uint("version", 65_535, 5, "a protocol version from 0 to 65535")?;
                let n = f.uint(
                    "sonar_count",
                    MAX_SONARS as u64,
                    2,
                    "a sonar count from 0 to 24",
                )?;
                let mut bearings_deg = Vec::with_capacity(n as usize);
                for _ in 0..n {
                    bearings_deg.push(f.dec(wire::BEARING_DEG)?);
                }
                RobotMessage::Hello(Hello {
                    version: u16::try_from(version).unwrap_or(u16::MAX),
                    bearings_deg,
                    max_range_cm: f.dec(wire::MAX_RANGE_CM)?,
                    wheel_base_cm: f.dec(wire::WHEEL_BASE_CM)?,
                    name: f.token("name", MAX_NAME_LEN, "a name of at most 20 characters")?,
                    firmware: f.token(
                        "firmware",
                        MAX_NAME_LEN,
                        "a firmware text of at most 20 characters",
                    )?,
                })
            }
            "PONG" => RobotMessage::Pong {
                seq: f.seq()?,
                time_ms: time(&mut f)?,
            },
            "OK" => RobotMessage::Ok { seq: f.seq()? },
            "SONAR" => {
                let seq = f.seq()?;
                let time_ms = time(&mut f)?;
                let mut ranges_cm = Vec::with_capacity(12);
                while ranges_cm.len() < MAX_SONARS && f.has_more() {
                    ranges_cm.push(f.dec(wire::RANGE_CM)?);
                }
                RobotMessage::Scan(Scan {
                    seq,
                    time_ms,
                    ranges_cm,
                })
            }
            "DONE" => {
                let seq = f.seq()?;
                let distance_cm = f.dec(wire::DONE_CM)?;
                let angle_deg = f.dec(wire::DONE_DEG)?;
                const EXPECTED: &str = "a motion end: C, B, S or W";
                let (code, at) = f.raw("end", EXPECTED)?;
                let mut chars = code.chars();
                let end = match (chars.next().and_then(MotionEnd::from_code), chars.next()) {
                    (Some(end), None) => end,
                    _ => return Err(f.error(at, "end", EXPECTED, code)),
                };
                RobotMessage::Done(Done {
                    seq,
                    distance_cm,
                    angle_deg,
                    end,
                })
            }
            "ODOM" => RobotMessage::Odometry(Odometry {
                time_ms: time(&mut f)?,
                x_cm: f.dec(wire::X_CM)?,
                y_cm: f.dec(wire::Y_CM)?,
                heading_deg: f.dec(wire::HEADING_DEG)?,
            }),
            "ERR" => RobotMessage::Error(RobotError {
                seq: f.opt_seq()?,
                code: ErrorCode::from_code(
                    f.uint("code", 255, 3, "an error code from 0 to 255")? as u8
                ),
                text: f.rest(
                    "text",
                    MAX_ERROR_TEXT_LEN,
                    "an error text of at most 160 characters",
                )?,
            }),
            "LOG" => RobotMessage::Log {
                text: f.rest("text", MAX_LOG_LEN, "a log text of at most 200 characters")?,
            },
            other => return Err(f.error(at, "tag", ROBOT_TAGS, other)),
        };
        f.finish()?;
        Ok(message)
    }
}

fn time(f: &mut Fields<'_>) -> Result<u32, ProtocolError> {
    let t = f.uint("time_ms", u64::from(u32::MAX), 10, TIME_MS)?;
    Ok(u32::try_from(t).unwrap_or(u32::MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn worst_hello() -> RobotMessage {
        RobotMessage::Hello(Hello {
            version: u16::MAX,
            bearings_deg: vec![-179.9; 30],
            max_range_cm: 999.9,
            wheel_base_cm: 999.9,
            name: "n".repeat(50),
            firmware: "f".repeat(50),
        })
    }

    #[test]
    fn worst_case_bodies_fit_the_limit_and_decode() {
        let worst = [
            worst_hello(),
            RobotMessage::Scan(Scan {
                seq: u16::MAX,
                time_ms: u32::MAX,
                ranges_cm: vec![999.9; 40],
            }),
            RobotMessage::Error(RobotError {
                seq: Some(u16::MAX),
                code: ErrorCode::Other(255),
                text: "x,".repeat(200),
            }),
            RobotMessage::Log {
                text: "y".repeat(1000),
            },
            RobotMessage::Done(Done {
                seq: u16::MAX,
                distance_cm: -1e300,
                angle_deg: -1e300,
                end: MotionEnd::Watchdog,
            }),
            RobotMessage::Odometry(Odometry {
                time_ms: u32::MAX,
                x_cm: -1e9,
                y_cm: f64::NAN,
                heading_deg: -179.96,
            }),
        ];
        for m in &worst {
            let body = m.encode_body();
            assert!(body.len() <= MAX_BODY_LEN, "{} bytes: {body}", body.len());
            let line = m.encode();
            assert!(line.len() < MAX_LINE_LEN, "{line}");
            decode_line::<RobotMessage>(&line).unwrap_or_else(|e| panic!("{line}: {e}"));
        }
    }

    #[test]
    fn unknown_command_keeps_its_seq_for_the_error_reply() {
        let e = decode_line::<HostCommand>(&frame("DANCE,42,1"));
        assert!(
            matches!(
                e,
                Err(ProtocolError::BadField {
                    field: "tag",
                    seq: Some(42),
                    column: 1,
                    ..
                })
            ),
            "{e:?}"
        );
    }

    #[test]
    fn out_of_range_argument_is_a_field_error() {
        let e = decode_line::<HostCommand>(&frame("STREAM,3,51"));
        assert!(
            matches!(
                e,
                Err(ProtocolError::BadField {
                    field: "rate_hz",
                    seq: Some(3),
                    column: 10,
                    ..
                })
            ),
            "{e:?}"
        );
    }

    #[test]
    fn framing_errors() {
        assert!(matches!(
            decode_line::<HostCommand>("$PING,1"),
            Err(ProtocolError::BadFrame { column: 7, .. })
        ));
        assert!(matches!(
            decode_line::<HostCommand>("$PING,1*0"),
            Err(ProtocolError::BadFrame { column: 7, .. })
        ));
        assert!(matches!(
            decode_line::<HostCommand>("PING,1*00"),
            Err(ProtocolError::BadFrame { column: 0, .. })
        ));
        let good = frame("PING,1");
        let lower = good.to_lowercase().replacen("$ping", "$PING", 1);
        assert_eq!(
            decode_line::<HostCommand>(&lower),
            Ok(HostCommand::Ping { seq: 1 })
        );
        assert_eq!(
            decode_line::<HostCommand>(&good.replace('\n', "\r\n")),
            Ok(HostCommand::Ping { seq: 1 })
        );
    }
}
