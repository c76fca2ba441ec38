//! How often a corrupted line gets through the protocol's checksum: the undetected-error rate of
//! the CRC-8 of protocol version 1, and of a CRC-16 that a version 2 could use, under independent
//! random bit errors (docs/protocol.md, "How often a bad line gets through", has the criterion
//! and the verdict).
//!
//! ```sh
//! cargo run --release -p sonarmap-core --example crc_error_rate            # about a minute
//! cargo run --release -p sonarmap-core --example crc_error_rate -- --quick # a few seconds
//! ```
//!
//! Model: `SONAR` lines of the reference 12-sonar ring as the firmware sends them (`\r\n`), with
//! seeded random values; every one of the 8 data bits of every byte of a line is flipped
//! independently with probability BER (start and stop bits are not modelled). A line is followed
//! by a clean one, so a corruption that merges or splits lines is judged as a decoder sees it.
//! An *undetected bad line* is a message that decodes but is not one that was sent.
//!
//! For each error weight w (number of flipped bits in the line) the fraction f_w of weight-w
//! patterns that give an undetected bad line is found exactly for w = 1, 2 (every pattern) and by
//! seeded sampling for w = 3..=6; then P(undetected line) = sum_w f_w C(n, w) BER^w (1-BER)^(n-w),
//! n the line's data bits, averaged over the lines; weights of 7 and more add at most P(W >= 7).
//! Lines go through the codec's own `RobotDecoder` (CRC-8), or through a decoder of the same rules
//! with a 4-hex-digit CRC-16/XMODEM (polynomial 0x1021, init 0, no reflection, no final XOR; the
//! same body parser); both are checked against the codec's decoder (which reads version 2 lines
//! too) on every pattern of weight 1 and 2 of the first two lines. A direct simulation of a long stream at BER 1e-4 through `RobotDecoder`
//! checks the sum.

use sonarmap_core::protocol::{
    crc16, crc8, decode_line, encode_message, frame, Framing, RobotDecoder, RobotMessage, Scan,
    MAX_BODY_LEN,
};
use sonarmap_core::rng::SimRng;
use std::collections::HashSet;

/// Bytes a second at 115200 baud, 8N1 (10 bits a byte).
const BYTES_PER_S: f64 = 115_200.0 / 10.0;
const HOURS: f64 = 1000.0;
const BERS: [f64; 2] = [1e-5, 1e-4];
const SAMPLED_WEIGHTS: std::ops::RangeInclusive<usize> = 3..=6;

/// A line checksum: how many hex digits it takes and how it is computed.
#[derive(Clone, Copy)]
struct Check {
    name: &'static str,
    digits: usize,
    crc: fn(&[u8]) -> u32,
}

fn crc8_of(body: &[u8]) -> u32 {
    u32::from(crc8(body))
}

/// CRC-16/XMODEM: polynomial 0x1021, init 0, MSB first, no final XOR (check value 0x31C3), the
/// checksum of protocol version 2.
fn crc16_of(body: &[u8]) -> u32 {
    u32::from(crc16(body))
}

const CRC8: Check = Check {
    name: "CRC-8/SMBUS, 2 hex digits (protocol v1)",
    digits: 2,
    crc: crc8_of,
};
const CRC16: Check = Check {
    name: "CRC-16/XMODEM, 4 hex digits (protocol v2)",
    digits: 4,
    crc: crc16_of,
};

impl Check {
    /// `$BODY*CK\r\n`.
    fn line(&self, body: &str) -> Vec<u8> {
        let ck = (self.crc)(body.as_bytes());
        format!("${body}*{ck:0width$X}\r\n", width = self.digits).into_bytes()
    }

    /// Longest content between `$` and LF.
    fn max_content(&self) -> usize {
        MAX_BODY_LEN + 1 + self.digits + 1
    }

    /// The message in one line's content (bytes after `$`, before LF), by the receiving rules of
    /// docs/protocol.md section 2 with this checksum.
    fn message(&self, content: &[u8]) -> Option<RobotMessage> {
        let content = content.strip_suffix(b"\r").unwrap_or(content);
        let star = content.iter().position(|&b| b == b'*')?;
        let (body, ck) = (&content[..star], &content[star + 1..]);
        if ck.len() != self.digits
            || !ck.iter().all(u8::is_ascii_hexdigit)
            || body.len() > MAX_BODY_LEN
        {
            return None;
        }
        let received = u32::from_str_radix(std::str::from_utf8(ck).ok()?, 16).ok()?;
        if received != (self.crc)(body) {
            return None;
        }
        // The checksum verified: the body goes to the codec's parser (framed as a v1 line).
        let body = std::str::from_utf8(body).ok()?;
        decode_line::<RobotMessage>(&frame(body)).ok()
    }

    /// Every message a decoder following section 2 gets from `stream`.
    fn decode(&self, stream: &[u8], out: &mut Vec<RobotMessage>) {
        let mut start: Option<usize> = None;
        for (i, &b) in stream.iter().enumerate() {
            match (start, b) {
                (_, b'$') => start = Some(i + 1),
                (Some(s), b'\n') => {
                    if let Some(m) = self.message(&stream[s..i]) {
                        out.push(m);
                    }
                    start = None;
                }
                (Some(s), _) if i - s >= self.max_content() => start = None,
                _ => {}
            }
        }
    }
}

/// Seeded `SONAR` lines of a 12-sonar ring: ranges 2..250 cm, 40 % of them "no echo" (250).
fn sonar_lines(n: usize, rng: &mut SimRng) -> Vec<RobotMessage> {
    (0..n)
        .map(|_| {
            RobotMessage::Scan(Scan {
                seq: rng.below(65_536) as u16,
                time_ms: (10_000 + rng.below(100_000_000)) as u32,
                ranges_cm: (0..12)
                    .map(|_| {
                        if rng.chance(0.4) {
                            250.0
                        } else {
                            (rng.uniform_range(2.0, 250.0) * 10.0).round() / 10.0
                        }
                    })
                    .collect(),
            })
        })
        .collect()
}

fn body_of(m: &RobotMessage) -> String {
    let line = encode_message(m);
    line[1..line.find('*').unwrap_or(line.len())].to_owned()
}

fn flip(buf: &mut [u8], bit: usize) {
    buf[bit / 8] ^= 1 << (bit % 8);
}

/// One line under test: the line, then a clean next line.
struct Case {
    stream: Vec<u8>,
    /// Data bits of the line under test.
    bits: usize,
    sent: [RobotMessage; 2],
}

impl Case {
    fn new(check: &Check, line: &RobotMessage, next: &RobotMessage) -> Case {
        let mut stream = check.line(&body_of(line));
        let bits = stream.len() * 8;
        stream.extend(check.line(&body_of(next)));
        Case {
            stream,
            bits,
            sent: [line.clone(), next.clone()],
        }
    }

    /// How many messages decoded from the (corrupted) stream were not sent.
    fn wrong(&self, check: &Check, scratch: &mut Vec<RobotMessage>) -> usize {
        scratch.clear();
        check.decode(&self.stream, scratch);
        scratch.iter().filter(|m| !self.sent.contains(m)).count()
    }

    /// The same through the codec's decoder, counting the lines of `framing` (a host speaking
    /// version 2 acts on version 2 lines only).
    fn wrong_by_the_codec(&self, framing: Framing) -> usize {
        RobotDecoder::new()
            .push_framed(&self.stream)
            .into_iter()
            .filter_map(Result::ok)
            .filter(|(m, f)| *f == framing && !self.sent.contains(m))
            .count()
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// P(exactly w of n bits flipped).
fn p_weight(n: usize, w: usize, ber: f64) -> f64 {
    binomial(n, w) * ber.powi(w as i32) * (1.0 - ber).powi((n - w) as i32)
}

/// For one line: the undetected fraction of each weight 1..=6 and a 95 % upper bound on it
/// (the fraction itself where every pattern was tried; for samples, f + 2 sd, or 3 / samples
/// when none got through).
struct LineResult {
    bits: usize,
    fraction: [f64; 7],
    upper: [f64; 7],
}

fn analyse(
    check: &Check,
    case: &mut Case,
    samples: usize,
    rng: &mut SimRng,
    cross_check: bool,
) -> LineResult {
    let framing = if check.digits == 2 {
        Framing::V1
    } else {
        Framing::V2
    };
    let n = case.bits;
    let mut scratch = Vec::new();
    let mut fraction = [0.0; 7];
    let mut upper = [0.0; 7];
    // Weight 1 and 2: every pattern.
    let (mut one, mut two) = (0usize, 0usize);
    for i in 0..n {
        flip(&mut case.stream, i);
        let w = case.wrong(check, &mut scratch);
        if cross_check {
            assert_eq!(
                w,
                case.wrong_by_the_codec(framing),
                "decoders disagree at bit {i}"
            );
        }
        one += usize::from(w > 0);
        for j in i + 1..n {
            flip(&mut case.stream, j);
            let w = case.wrong(check, &mut scratch);
            if cross_check {
                assert_eq!(
                    w,
                    case.wrong_by_the_codec(framing),
                    "decoders disagree at bits {i}, {j}"
                );
            }
            two += usize::from(w > 0);
            flip(&mut case.stream, j);
        }
        flip(&mut case.stream, i);
    }
    fraction[1] = one as f64 / n as f64;
    fraction[2] = two as f64 / binomial(n, 2);
    upper[1] = fraction[1];
    upper[2] = fraction[2];
    // Weights 3 to 6: seeded samples of distinct positions.
    let mut picked = Vec::with_capacity(6);
    for w in SAMPLED_WEIGHTS {
        let mut hits = 0usize;
        for _ in 0..samples {
            picked.clear();
            while picked.len() < w {
                let b = rng.below(n as u64) as usize;
                if !picked.contains(&b) {
                    picked.push(b);
                }
            }
            for &b in &picked {
                flip(&mut case.stream, b);
            }
            hits += usize::from(case.wrong(check, &mut scratch) > 0);
            for &b in &picked {
                flip(&mut case.stream, b);
            }
        }
        let f = hits as f64 / samples as f64;
        fraction[w] = f;
        upper[w] = if hits == 0 {
            3.0 / samples as f64
        } else {
            f + 2.0 * (f * (1.0 - f) / samples as f64).sqrt()
        };
    }
    LineResult {
        bits: n,
        fraction,
        upper,
    }
}

/// Mean P(undetected bad line) over the lines at `ber`, and a 95 % upper bound on it (weights
/// of 7 and more counted as if every such pattern got through).
fn rate(results: &[LineResult], ber: f64) -> (f64, f64) {
    let m = results.len() as f64;
    let mut mean = 0.0;
    let mut upper = 0.0;
    for r in results {
        let mut upto6 = p_weight(r.bits, 0, ber);
        for w in 1..=6 {
            let pw = p_weight(r.bits, w, ber);
            upto6 += pw;
            mean += r.fraction[w] * pw / m;
            upper += r.upper[w] * pw / m;
        }
        upper += (1.0 - upto6).max(0.0) / m;
    }
    (mean, upper)
}

struct Args {
    lines: usize,
    samples: usize,
    stream_lines: usize,
}

fn args() -> Args {
    let quick = std::env::args().any(|a| a == "--quick");
    if quick {
        Args {
            lines: 4,
            samples: 20_000,
            stream_lines: 200_000,
        }
    } else {
        Args {
            lines: 24,
            samples: 400_000,
            stream_lines: 10_000_000,
        }
    }
}

/// A long stream of lines at `ber` through the codec's decoder: (lines sent, undetected).
fn simulate(lines: &[RobotMessage], count: usize, ber: f64, rng: &mut SimRng) -> (usize, usize) {
    let encoded: Vec<Vec<u8>> = lines.iter().map(|m| CRC8.line(&body_of(m))).collect();
    let sent: HashSet<String> = lines.iter().map(encode_message).collect();
    let mut decoder = RobotDecoder::new();
    let mut undetected = 0;
    // Bits to the next flip: geometric with parameter `ber`.
    let gap = |rng: &mut SimRng| -> u64 {
        let u = rng.uniform().max(f64::MIN_POSITIVE);
        (u.ln() / (1.0 - ber).ln()).floor() as u64
    };
    let mut next = gap(rng);
    let mut chunk = Vec::with_capacity(1 << 16);
    let mut done = 0;
    while done < count {
        chunk.clear();
        while chunk.len() < (1 << 16) - 256 && done < count {
            let line = &encoded[rng.below(encoded.len() as u64) as usize];
            let start = chunk.len();
            chunk.extend_from_slice(line);
            let bits = (line.len() * 8) as u64;
            while next < bits {
                let b = next as usize;
                chunk[start + b / 8] ^= 1 << (b % 8);
                next += 1 + gap(rng);
            }
            next -= bits;
            done += 1;
        }
        for m in decoder.push(&chunk).into_iter().filter_map(Result::ok) {
            if !sent.contains(&encode_message(&m)) {
                undetected += 1;
            }
        }
    }
    (done, undetected)
}

fn main() {
    let a = args();
    assert_eq!(crc8(b"123456789"), 0xF4);
    assert_eq!(crc16_of(b"123456789"), 0x31C3);
    let mut rng = SimRng::seed_from_u64(0xC3C8);
    let lines = sonar_lines(a.lines + 1, &mut rng);

    // The spec's own example line.
    let example = "$SONAR,13,48210,102.4,250,250,87,45.5,60,250,250,250,250,131,98.2*1A\n";
    let example_msg = decode_line::<RobotMessage>(example).expect("the example decodes");
    let mut spec = Case {
        stream: example.as_bytes().to_vec(),
        bits: example.len() * 8,
        sent: [example_msg.clone(), example_msg],
    };
    let mut spec_two = 0;
    for i in 0..spec.bits {
        for j in i + 1..spec.bits {
            flip(&mut spec.stream, i);
            flip(&mut spec.stream, j);
            spec_two += usize::from(spec.wrong_by_the_codec(Framing::V1) > 0);
            flip(&mut spec.stream, i);
            flip(&mut spec.stream, j);
        }
    }
    println!(
        "docs/protocol.md's SONAR example ({} bytes): {spec_two} of {:.0} two-bit errors decode to another message",
        example.len(),
        binomial(spec.bits, 2)
    );

    let mut crc8_results = Vec::new();
    for check in [CRC8, CRC16] {
        let mut results = Vec::new();
        let mut bytes = 0usize;
        for k in 0..a.lines {
            let mut case = Case::new(&check, &lines[k], &lines[k + 1]);
            bytes += case.bits / 8;
            let cross = k < 2;
            results.push(analyse(&check, &mut case, a.samples, &mut rng, cross));
        }
        let mean_bytes = bytes as f64 / a.lines as f64;
        let lines_per_1000h = BYTES_PER_S / mean_bytes * 3600.0 * HOURS;
        println!(
            "\n{}: {} SONAR lines, mean {mean_bytes:.1} bytes ({:.0} data bits)",
            check.name,
            a.lines,
            mean_bytes * 8.0
        );
        println!("  weight  undetected fraction of the patterns   (how)");
        for w in 1..=6 {
            let f: f64 = results.iter().map(|r| r.fraction[w]).sum::<f64>() / a.lines as f64;
            let how = if w <= 2 {
                "every pattern".to_owned()
            } else {
                format!("{} samples a line", a.samples)
            };
            println!("  {w}       {f:.3e}                            ({how})");
        }
        println!("  at 115200 baud, saturated with these lines: {:.0} lines/s, {lines_per_1000h:.3e} lines per 1,000 h", BYTES_PER_S / mean_bytes);
        for ber in BERS {
            let (p, upper) = rate(&results, ber);
            // The exact weight-2 term alone is a lower bound.
            let lower: f64 = results
                .iter()
                .map(|r| r.fraction[2] * p_weight(r.bits, 2, ber))
                .sum::<f64>()
                / a.lines as f64;
            let verdict = if upper * lines_per_1000h <= 1.0 {
                "meets it"
            } else if lower * lines_per_1000h > 1.0 {
                "fails it"
            } else {
                "undecided"
            };
            println!(
                "  BER {ber:.0e}: P(undetected bad line) = {p:.3e} (95 % bound {upper:.3e}) -> {:.3e} \
                 per 1,000 h (at most {:.3e}); criterion <= 1: {verdict}",
                p * lines_per_1000h,
                upper * lines_per_1000h
            );
        }
        if check.digits == 2 {
            crc8_results = results;
        }
    }

    // The sum checked against a plain simulation of a long stream, where it predicts enough events.
    println!();
    for (ber, count) in [(1e-3, a.stream_lines / 5), (1e-4, a.stream_lines)] {
        let (sent, undetected) = simulate(&lines[..a.lines], count, ber, &mut rng);
        let predicted = rate(&crc8_results, ber).0;
        println!(
            "direct simulation, CRC-8, BER {ber:.0e}: {undetected} undetected bad lines in {sent} lines \
             ({:.3e} a line); the sum predicts {predicted:.3e} a line, {:.1} lines",
            undetected as f64 / sent as f64,
            predicted * sent as f64
        );
    }
}
