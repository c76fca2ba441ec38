//! The robot wire protocol: a line-based ASCII protocol over a serial port (115200 baud, 8N1),
//! specified in `docs/protocol.md`.
//!
//! A line is `$<BODY>*<CK>` followed by an optional CR and a LF, where CK is the CRC-8/SMBUS of
//! BODY ([`crc8`]) as two hex digits in protocol version 1, or its CRC-16/XMODEM ([`crc16`]) as
//! four in version 2 ([`Framing`]; robots boot in version 1 and a host asks for 2 with
//! `VERSION`), and BODY is comma-separated fields starting with a tag:
//!
//! ```text
//! host  -> robot: $STEP,12,20*9E
//! robot -> host:  $DONE,12,19.6,0.4,C*E0
//! ```
//!
//! - [`HostCommand`] and [`RobotMessage`] are the two directions' messages;
//!   [`encode_command`] and [`encode_message`] write one version 1 line each
//!   ([`encode_command_as`] and [`encode_message_as`] in any version);
//! - [`Decoder`] ([`HostDecoder`], [`RobotDecoder`]) reads a byte stream in chunks of any size,
//!   resynchronises after garbage, bounds its memory and counts what it drops ([`DecoderStats`]);
//!   it reads lines of both versions ([`Decoder::push_framed`] says which each was);
//! - [`VirtualRobot`] speaks the robot side over any [`RobotBody`], with time given by the caller;
//! - [`host::HostSession`] speaks the host side: handshake, one command in flight, keepalives,
//!   teleoperation and explore runs on the robot (the page and `sonarmap robot` drive it).
//!
//! Everything here is pure: no clock, no I/O, no panics on any input.

mod codec;
mod crc;
mod decoder;
mod error;
pub mod host;
mod message;
mod sim_body;
pub mod virtual_robot;
mod wire;

pub use codec::{
    decode_line, decode_line_as, encode_command, encode_command_as, encode_message,
    encode_message_as, frame, frame_as, WireMessage,
};
pub use crc::{crc16, crc8, Framing};
pub use decoder::{Decoder, DecoderStats, HostDecoder, RobotDecoder};
pub use error::ProtocolError;
pub use message::*;
pub use sim_body::SimBody;
pub use virtual_robot::{BodyLayout, Moved, RobotBody, VirtualRobot, VirtualRobotConfig};
