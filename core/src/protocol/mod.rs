//! The robot wire protocol: a line-based ASCII protocol over a serial port (115200 baud, 8N1),
//! specified in `docs/protocol.md`.
//!
//! A line is `$<BODY>*<CK>` followed by an optional CR and a LF, where CK is the CRC-8/SMBUS of
//! BODY ([`crc8`]) as two hex digits, and BODY is comma-separated fields starting with a tag:
//!
//! ```text
//! host  -> robot: $STEP,12,20*9E
//! robot -> host:  $DONE,12,19.6,0.4,C*E0
//! ```
//!
//! - [`HostCommand`] and [`RobotMessage`] are the two directions' messages;
//!   [`encode_command`] and [`encode_message`] write one line each;
//! - [`Decoder`] ([`HostDecoder`], [`RobotDecoder`]) reads a byte stream in chunks of any size,
//!   resynchronises after garbage, bounds its memory and counts what it drops ([`DecoderStats`]);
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

pub use codec::{decode_line, encode_command, encode_message, frame, WireMessage};
pub use crc::crc8;
pub use decoder::{Decoder, DecoderStats, HostDecoder, RobotDecoder};
pub use error::ProtocolError;
pub use message::*;
pub use sim_body::SimBody;
pub use virtual_robot::{BodyLayout, Moved, RobotBody, VirtualRobot, VirtualRobotConfig};
