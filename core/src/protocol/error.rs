//! [`ProtocolError`]: why a line was dropped, with where it was and what was expected.

use super::crc::Framing;
use super::message::{ErrorCode, HostCommand, RobotMessage, Seq};

/// A line the decoder dropped. Offsets count bytes since the decoder was created: `line_offset`
/// is the offset of the line's `$`, `column` the index within the line (`$` is column 0).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// No line feed within [`MAX_LINE_LEN`](super::MAX_LINE_LEN) bytes of the `$`.
    #[error("line at byte {line_offset}: no line feed within {max_bytes} bytes; dropped")]
    Overlong { line_offset: u64, max_bytes: u32 },

    /// A new `$` arrived before the line feed: the partial line was dropped.
    #[error(
        "line at byte {line_offset}: cut off by a new dollar sign after {received_bytes} bytes"
    )]
    Interrupted {
        line_offset: u64,
        received_bytes: u32,
    },

    /// The framing is wrong: no `*` with two hex digits at the end, or a byte that is not
    /// printable ASCII in the body.
    #[error("line at byte {line_offset}, column {column}: expected {expected}, found {found:?}")]
    BadFrame {
        line_offset: u64,
        column: u32,
        expected: &'static str,
        found: String,
    },

    /// The checksum in the line is not the CRC of its body (the CRC-8 of version 1 for two hex
    /// digits, the CRC-16 of version 2 for four).
    #[error(
        "line at byte {line_offset}: checksum {} does not match the body's {} {}",
        .framing.hex(.received), .framing.crc_name(), .framing.hex(.computed)
    )]
    BadChecksum {
        line_offset: u64,
        received: u16,
        computed: u16,
        framing: Framing,
    },

    /// The checksum verified, but a field of the body is not what the message needs (unknown tag,
    /// missing or extra field, bad number, value out of range, text too long).
    #[error(
        "line at byte {line_offset}, column {column}: field `{field}`: expected {expected}, found {found:?}"
    )]
    BadField {
        line_offset: u64,
        column: u32,
        /// The field's name as in `docs/protocol.md` (`"tag"`, `"seq"`, `"rate_hz"`, ...).
        field: &'static str,
        expected: &'static str,
        /// The offending text (at most 32 bytes of it; empty when the field is missing).
        found: String,
        /// The line's sequence id when it could be read, so a robot can address its `ERR`.
        seq: Option<Seq>,
    },
}

impl ProtocolError {
    /// Stream offset of the `$` that started the dropped line.
    pub fn line_offset(&self) -> u64 {
        match *self {
            ProtocolError::Overlong { line_offset, .. }
            | ProtocolError::Interrupted { line_offset, .. }
            | ProtocolError::BadFrame { line_offset, .. }
            | ProtocolError::BadChecksum { line_offset, .. }
            | ProtocolError::BadField { line_offset, .. } => line_offset,
        }
    }

    /// Whether the line verified but is a message of the other direction: a robot's own `SONAR`,
    /// `ODOM`, ... coming back to it over a link that echoes (or a host's own command coming
    /// back to the host). Such a line gets no answer, which would only echo back too.
    pub fn is_echo(&self) -> bool {
        matches!(self, ProtocolError::BadField { field: "tag", found, .. }
            if RobotMessage::TAGS.contains(&found.as_str())
                || HostCommand::TAGS.contains(&found.as_str()))
    }

    /// The code a robot answers this line with (`docs/protocol.md` section 6).
    pub fn error_code(&self) -> ErrorCode {
        match self {
            ProtocolError::BadChecksum { .. } => ErrorCode::BadChecksum,
            ProtocolError::Overlong { .. } => ErrorCode::Overlong,
            ProtocolError::Interrupted { .. } | ProtocolError::BadFrame { .. } => {
                ErrorCode::Malformed
            }
            ProtocolError::BadField { field: "tag", .. } => ErrorCode::UnknownCommand,
            ProtocolError::BadField { .. } => ErrorCode::BadArgument,
        }
    }

    /// The dropped line's sequence id, when it could be read.
    pub fn seq(&self) -> Option<Seq> {
        match *self {
            ProtocolError::BadField { seq, .. } => seq,
            _ => None,
        }
    }
}
