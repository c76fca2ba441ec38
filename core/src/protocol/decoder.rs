//! [`Decoder`]: the incremental, resynchronising, bounded line decoder.

use std::marker::PhantomData;

use super::codec::{parse_frame, WireMessage};
use super::crc::Framing;
use super::error::ProtocolError;
use super::message::{HostCommand, RobotMessage};

/// What a decoder reads: lines of either version, told apart by their checksum's length. Which
/// of them a side acts on depends on the version it speaks (`docs/protocol.md` section 12).
const FRAMINGS: [Framing; 2] = [Framing::V1, Framing::V2];

/// Decodes the host's commands (what a robot reads).
pub type HostDecoder = Decoder<HostCommand>;

/// Decodes the robot's messages (what a host reads).
pub type RobotDecoder = Decoder<RobotMessage>;

/// What a [`Decoder`] has seen so far. Every byte pushed is either in a line counted in
/// `lines_ok`, counted in `bytes_discarded`, or still buffered:
/// `bytes_received == bytes_in_ok_lines + bytes_discarded + buffered`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Every byte pushed.
    pub bytes_received: u64,
    /// Lines that decoded into a message.
    pub lines_ok: u64,
    /// Lines dropped because the checksum did not match the body.
    pub bad_checksum: u64,
    /// Lines dropped for bad framing (no `*HH`, bad characters), for a new `$` before their end,
    /// or for a bad field in a body whose checksum verified.
    pub malformed: u64,
    /// Lines dropped for running past the longest line ([`Framing::max_line_len`]) without a
    /// line feed.
    pub overlong: u64,
    /// Bytes that are not part of a decoded line: garbage between lines and every byte of a
    /// dropped line.
    pub bytes_discarded: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Discarding bytes until a `$`.
    Hunting,
    /// Inside a line that started at `line_offset`; `buf` holds the bytes after the `$`.
    InLine,
}

/// An incremental decoder for one direction of the protocol.
///
/// Push bytes in chunks of any size (a line may be split anywhere); every line that ends in the
/// chunk comes out, in order, as a message or as the [`ProtocolError`] it was dropped for. Bytes
/// before a `$` are skipped, a `$` inside a line starts a new line, and a line with no line feed
/// within [`Framing::max_line_len`] bytes (of version 2, the longer) is dropped, so memory stays
/// bounded by one line and the decoder finds the next good line after any garbage. It never
/// panics. Lines of both versions are read ([`push_framed`](Self::push_framed) says which each
/// one was); `push` leaves it to the caller to know.
#[derive(Debug, Clone)]
pub struct Decoder<M> {
    state: State,
    buf: Vec<u8>,
    line_offset: u64,
    stats: DecoderStats,
    _message: PhantomData<fn() -> M>,
}

impl<M: WireMessage> Default for Decoder<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: WireMessage> Decoder<M> {
    /// Longest content a line may have between `$` and LF (body, `*HHHH`, CR).
    const MAX_CONTENT: usize = 1 + super::MAX_BODY_LEN + 4 + 1;

    pub fn new() -> Self {
        Self {
            state: State::Hunting,
            buf: Vec::with_capacity(Self::MAX_CONTENT),
            line_offset: 0,
            stats: DecoderStats::default(),
            _message: PhantomData,
        }
    }

    /// Counters since creation.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Bytes held for a line not yet ended (at most [`Framing::max_line_len`] of version 2).
    pub fn buffered(&self) -> usize {
        match self.state {
            State::Hunting => 0,
            State::InLine => 1 + self.buf.len(),
        }
    }

    /// Decodes every line that ends in `bytes`, in order.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Result<M, ProtocolError>> {
        let mut out = Vec::new();
        for &b in bytes {
            if let Some(result) = self.push_byte(b) {
                out.push(result);
            }
        }
        out
    }

    /// Like [`push`](Self::push), with the framing each decoded line came in.
    pub fn push_framed(&mut self, bytes: &[u8]) -> Vec<Result<(M, Framing), ProtocolError>> {
        let mut out = Vec::new();
        for &b in bytes {
            if let Some(result) = self.push_byte_framed(b) {
                out.push(result);
            }
        }
        out
    }

    /// Feeds one byte; returns the outcome of a line that ended with it.
    pub fn push_byte(&mut self, b: u8) -> Option<Result<M, ProtocolError>> {
        self.push_byte_framed(b).map(|r| r.map(|(m, _)| m))
    }

    /// Feeds one byte; returns the outcome of a line that ended with it, and its framing.
    pub fn push_byte_framed(&mut self, b: u8) -> Option<Result<(M, Framing), ProtocolError>> {
        let offset = self.stats.bytes_received;
        self.stats.bytes_received += 1;
        match self.state {
            State::Hunting => {
                if b == b'$' {
                    self.start_line(offset);
                } else {
                    self.stats.bytes_discarded += 1;
                }
                None
            }
            State::InLine => match b {
                b'$' => {
                    let received_bytes = self.drop_line();
                    self.stats.malformed += 1;
                    let err = ProtocolError::Interrupted {
                        line_offset: self.line_offset,
                        received_bytes,
                    };
                    self.start_line(offset);
                    Some(Err(err))
                }
                b'\n' => {
                    let result = parse_frame::<M>(&self.buf, self.line_offset, &FRAMINGS);
                    match &result {
                        Ok(_) => self.stats.lines_ok += 1,
                        Err(ProtocolError::BadChecksum { .. }) => self.stats.bad_checksum += 1,
                        Err(ProtocolError::Overlong { .. }) => self.stats.overlong += 1,
                        Err(_) => self.stats.malformed += 1,
                    }
                    if result.is_err() {
                        self.drop_line();
                        self.stats.bytes_discarded += 1; // the line feed
                    }
                    self.buf.clear();
                    self.state = State::Hunting;
                    Some(result)
                }
                _ if self.buf.len() >= Self::MAX_CONTENT => {
                    self.drop_line();
                    self.stats.bytes_discarded += 1; // this byte
                    self.stats.overlong += 1;
                    self.state = State::Hunting;
                    Some(Err(ProtocolError::Overlong {
                        line_offset: self.line_offset,
                        max_bytes: Framing::V2.max_line_len() as u32,
                    }))
                }
                _ => {
                    self.buf.push(b);
                    None
                }
            },
        }
    }

    fn start_line(&mut self, offset: u64) {
        self.state = State::InLine;
        self.line_offset = offset;
        self.buf.clear();
    }

    /// Discards the buffered line (its `$` and content); returns how many bytes that was.
    fn drop_line(&mut self) -> u32 {
        let n = 1 + self.buf.len();
        self.stats.bytes_discarded += n as u64;
        self.buf.clear();
        u32::try_from(n).unwrap_or(u32::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::codec::frame;
    use crate::protocol::MAX_LINE_LEN;

    #[test]
    fn lines_split_anywhere_come_out_whole() {
        let text = format!("{}{}", frame("PING,1"), frame("STEP,2,20"));
        for split in 0..=text.len() {
            let mut d = HostDecoder::new();
            let mut got = d.push(&text.as_bytes()[..split]);
            got.extend(d.push(&text.as_bytes()[split..]));
            assert_eq!(
                got,
                vec![
                    Ok(HostCommand::Ping { seq: 1 }),
                    Ok(HostCommand::Step {
                        seq: 2,
                        distance_cm: 20.0
                    })
                ]
            );
            assert_eq!(d.stats().lines_ok, 2);
            assert_eq!(d.stats().bytes_discarded, 0);
        }
    }

    #[test]
    fn overlong_line_is_dropped_and_memory_stays_bounded() {
        let mut d = HostDecoder::new();
        let mut junk = vec![b'$'];
        junk.extend(std::iter::repeat_n(b'A', 10_000));
        junk.push(b'\n');
        let got = d.push(&junk);
        assert_eq!(got.len(), 1);
        assert!(matches!(
            got[0],
            Err(ProtocolError::Overlong { line_offset: 0, .. })
        ));
        assert!(d.buffered() <= MAX_LINE_LEN);
        assert_eq!(d.stats().overlong, 1);
        assert_eq!(d.stats().bytes_discarded, junk.len() as u64);
        let got = d.push(frame("KEEP,9").as_bytes());
        assert_eq!(got, vec![Ok(HostCommand::Keepalive { seq: 9 })]);
    }

    #[test]
    fn body_length_limit_is_exact() {
        let decode = |line: String| {
            let mut d = RobotDecoder::new();
            let got = d.push(line.as_bytes());
            assert_eq!(got.len(), 1, "{line}");
            got.into_iter().next()
        };
        // 240 bytes of body, with CR: framing and checksum pass, the (unknown) tag is reported.
        let longest = frame(&"X".repeat(240)).replace('\n', "\r\n");
        assert_eq!(longest.len(), MAX_LINE_LEN);
        assert!(matches!(
            decode(longest),
            Some(Err(ProtocolError::BadField { field: "tag", .. }))
        ));
        // 241 bytes of body is too long, with or without CR.
        assert!(matches!(
            decode(frame(&"X".repeat(241))),
            Some(Err(ProtocolError::Overlong { .. }))
        ));
        assert!(matches!(
            decode(frame(&"X".repeat(241)).replace('\n', "\r\n")),
            Some(Err(ProtocolError::Overlong { .. }))
        ));
    }
}
