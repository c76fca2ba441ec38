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

#[cfg(test)]
mod tests {
    use super::*;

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
