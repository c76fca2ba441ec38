//! The line checksum: CRC-8/SMBUS (polynomial 0x07, initial value 0, no reflection, no final XOR).
//!
//! It is the polynomial of the ATM header check and of SMBus (without the ATM's final XOR 0x55).
//! Its factor (x + 1) makes it catch every error that flips an odd number of bits; it catches every
//! burst of up to 8 bits, every two-bit error less than 127 bits apart (so every one- to three-bit
//! error in a body of up to 14 bytes), and passes a random corruption with probability 1/256. The
//! NMEA XOR, by contrast, misses any two flips in the same bit column and any swap of two bytes.
//! An Arduino computes it bitwise in eight lines, without a table.

/// CRC-8/SMBUS of `bytes`: polynomial x^8 + x^2 + x + 1 (0x07), init 0x00, MSB first, no final XOR.
///
/// The catalogue check value: `crc8(b"123456789") == 0xF4`.
pub fn crc8(bytes: &[u8]) -> u8 {
    let mut crc: u8 = 0;
    for &b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x07
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// CRC-16/XMODEM of `bytes`: polynomial x^16 + x^12 + x^5 + 1 (0x1021), init 0x0000, MSB first,
/// no final XOR: the line checksum of protocol version 2. Its factor (x + 1) catches every odd
/// number of flips, and it catches every two- and three-bit error in any line this protocol
/// allows (its period, 32767 bits, is far longer than a line).
///
/// The catalogue check value: `crc16(b"123456789") == 0x31C3`.
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &b in bytes {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// How a line carries its checksum: the one thing that differs on the wire between the
/// protocol's versions (`docs/protocol.md` sections 2 and 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Framing {
    /// Version 1: `*HH`, the CRC-8 ([`crc8`]) in two hex digits.
    #[default]
    V1,
    /// Version 2: `*HHHH`, the CRC-16 ([`crc16`]) in four hex digits.
    V2,
}

impl Framing {
    /// The framing of protocol `version`, if this crate speaks it.
    pub fn of_version(version: u16) -> Option<Framing> {
        match version {
            1 => Some(Framing::V1),
            2 => Some(Framing::V2),
            _ => None,
        }
    }

    /// The protocol version that uses this framing.
    pub fn version(self) -> u16 {
        match self {
            Framing::V1 => 1,
            Framing::V2 => 2,
        }
    }

    /// Hex digits of the checksum.
    pub fn digits(self) -> usize {
        match self {
            Framing::V1 => 2,
            Framing::V2 => 4,
        }
    }

    /// The checksum of a body.
    pub fn checksum(self, body: &[u8]) -> u16 {
        match self {
            Framing::V1 => u16::from(crc8(body)),
            Framing::V2 => crc16(body),
        }
    }

    /// Longest line: `$`, body, `*`, the checksum, CR, LF.
    pub fn max_line_len(self) -> usize {
        1 + super::MAX_BODY_LEN + 1 + self.digits() + 2
    }

    /// The checksum's name in messages (`"CRC-8"`, `"CRC-16"`).
    pub fn crc_name(self) -> &'static str {
        match self {
            Framing::V1 => "CRC-8",
            Framing::V2 => "CRC-16",
        }
    }

    /// `value` as the checksum field writes it (upper case, zero-padded).
    pub fn hex(self, value: &u16) -> String {
        format!("{value:0width$X}", width = self.digits())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc16_catalogue_check_value() {
        assert_eq!(crc16(b"123456789"), 0x31C3);
        assert_eq!(Framing::V2.hex(&0x1A), "001A");
        assert_eq!(Framing::V1.hex(&0x1A), "1A");
    }

    #[test]
    fn crc16_detects_every_two_bit_error_in_the_longest_body() {
        let body: Vec<u8> = (0..super::super::MAX_BODY_LEN)
            .map(|i| b'0' + (i % 10) as u8)
            .collect();
        let bits = body.len() * 8;
        // The CRC is linear: the syndrome of a flip pattern is the XOR of its bits' syndromes.
        let zero = vec![0u8; body.len()];
        let syndrome: Vec<u16> = (0..bits)
            .map(|i| {
                let mut e = zero.clone();
                e[i / 8] ^= 1 << (i % 8);
                crc16(&e)
            })
            .collect();
        for i in 0..bits {
            assert_ne!(syndrome[i], 0);
            for j in i + 1..bits {
                assert_ne!(syndrome[i] ^ syndrome[j], 0, "bits {i}, {j}");
            }
        }
        // Odd numbers of flips: with the factor (x + 1) every single bit's syndrome has an odd
        // number of ones, so the XOR of an odd number of them is never zero.
        assert!(syndrome.iter().all(|s| s.count_ones() % 2 == 1));
    }

    #[test]
    fn catalogue_check_value() {
        assert_eq!(crc8(b"123456789"), 0xF4);
        assert_eq!(crc8(b""), 0x00);
    }

    #[test]
    fn detects_every_single_and_double_bit_flip_in_a_short_body() {
        let body = b"STEP,12,20".to_vec();
        let good = crc8(&body);
        let bits = body.len() * 8;
        for i in 0..bits {
            for j in i..bits {
                let mut b = body.clone();
                b[i / 8] ^= 1 << (i % 8);
                if j != i {
                    b[j / 8] ^= 1 << (j % 8);
                }
                assert_ne!(crc8(&b), good, "flips at bits {i} and {j} went unseen");
            }
        }
    }
}
