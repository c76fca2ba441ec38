//! Pins down the wire protocol (`docs/protocol.md`) from outside the crate:
//! - every example line of the document decodes, has a correct checksum and is exactly what the
//!   encoder writes for its value, and the "bad lines" examples get exactly the answers shown;
//! - random commands and messages round-trip through encoder and decoder across any chunking;
//! - the decoder resynchronises after garbage, counts what it drops, bounds its memory, and
//!   recovers every valid line from a seeded stream of noise mixed with lines;
//! - the scripted host session `firmware/sim/session.txt` gets the answers the document asks for
//!   from the virtual robot;
//! - with `SONARMAP_FIRMWARE_UART=<file>` (the reference firmware's UART0 captured from simavr by
//!   `firmware/check.sh`), the firmware's first line is a valid `HELLO` for a 12-sonar ring; with
//!   `SONARMAP_FIRMWARE_SESSION=<file>` (the same script played against the firmware in simavr),
//!   the firmware gives the same answers as the virtual robot. Relative paths are taken from the
//!   workspace root;
//! - the table of host lines `core/tests/data/host_lines.json` gets the answers it lists from the
//!   codec and from the virtual robot (`core/tests/firmware.rs` holds the firmware to the same
//!   table).

#[path = "common/host_lines.rs"]
mod host_lines;

/// In a module so that `cargo test -p sonarmap-core protocol` selects these tests too.
mod protocol {
    use proptest::prelude::*;
    use sonarmap_core::protocol::*;
    use sonarmap_core::rng::SimRng;
    use sonarmap_core::robot::Pose;

    const DOC: &str = include_str!("../../docs/protocol.md");

    // ---------------------------------------------------------------------------------------------
    // The document's examples

    fn three_worked_examples() -> [(String, String); 3] {
        let step = HostCommand::Step {
            seq: 12,
            distance_cm: 20.0,
        };
        let hello = RobotMessage::Hello(Hello {
            version: 1,
            bearings_deg: vec![
                0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0, -150.0, -120.0, -90.0, -60.0, -30.0,
            ],
            max_range_cm: 250.0,
            wheel_base_cm: 30.0,
            name: "sonarmap-mega".into(),
            firmware: "sonarmap-fw-0.1.0".into(),
        });
        let scan = RobotMessage::Scan(Scan {
            seq: 13,
            time_ms: 48_210,
            ranges_cm: vec![
                102.4, 250.0, 250.0, 87.0, 45.5, 60.0, 250.0, 250.0, 250.0, 250.0, 131.0, 98.2,
            ],
        });
        [
        (encode_command(&step), "$STEP,12,20*9E\n".to_owned()),
        (
            encode_message(&hello),
            "$HELLO,1,12,0,30,60,90,120,150,180,-150,-120,-90,-60,-30,250,30,sonarmap-mega,sonarmap-fw-0.1.0*44\n"
                .to_owned(),
        ),
        (
            encode_message(&scan),
            "$SONAR,13,48210,102.4,250,250,87,45.5,60,250,250,250,250,131,98.2*1A\n".to_owned(),
        ),
    ]
    }

    #[test]
    fn the_three_worked_examples_are_what_the_encoder_writes() {
        for (encoded, expected) in three_worked_examples() {
            assert_eq!(encoded, expected);
            let line = format!("R: {}", expected.trim_end());
            let host_line = format!("H: {}", expected.trim_end());
            assert!(
                DOC.contains(&line) || DOC.contains(&host_line),
                "docs/protocol.md lost the example {expected}"
            );
        }
    }

    #[test]
    fn crc_of_the_hand_worked_example_and_the_catalogue_check() {
        assert_eq!(crc8(b"123456789"), 0xF4);
        assert_eq!(crc8(b"PING,1"), 0x51);
        assert!(DOC.contains("`$PING,1*51`"));
        let mut register = Vec::new();
        for i in 1..=6 {
            register.push(format!("{:02X}", crc8(&b"PING,1"[..i])));
        }
        assert_eq!(register, ["B7", "F4", "2F", "1F", "99", "51"]);
    }

    /// `(mark, line)` for every `H:`/`R:`/`X:` example line in a code block of the document; a
    /// `('-', "")` ends each block.
    fn doc_example_lines() -> Vec<(char, &'static str)> {
        let mut out = Vec::new();
        let mut in_block = false;
        for line in DOC.lines() {
            if line.starts_with("```") {
                if in_block {
                    out.push(('-', ""));
                }
                in_block = !in_block;
                continue;
            }
            if !in_block {
                continue;
            }
            for mark in ['H', 'R', 'X'] {
                if let Some(rest) = line.strip_prefix(&format!("{mark}: ")) {
                    out.push((mark, rest));
                }
            }
        }
        out
    }

    #[test]
    fn every_example_line_of_the_document_is_canonical() {
        let lines = doc_example_lines();
        assert!(
            lines.len() >= 30,
            "found only {} example lines",
            lines.len()
        );
        // Lines of either version (section 12 has version 2 lines).
        let both = [Framing::V1, Framing::V2];
        for (mark, line) in lines {
            let canonical = format!("{line}\n");
            match mark {
                'H' => {
                    let (c, f) = decode_line_as::<HostCommand>(&both, line)
                        .unwrap_or_else(|e| panic!("{line}: {e}"));
                    assert_eq!(encode_command_as(f, &c), canonical);
                }
                'R' => {
                    let (m, f) = decode_line_as::<RobotMessage>(&both, line)
                        .unwrap_or_else(|e| panic!("{line}: {e}"));
                    assert_eq!(encode_message_as(f, &m), canonical);
                }
                '-' => {}
                _ => assert!(
                    decode_line::<HostCommand>(line).is_err(),
                    "{line} is marked bad but decodes"
                ),
            }
        }
    }

    /// A body for the virtual robot: 12 sonars that see nothing, moves that always succeed.
    #[derive(Debug)]
    struct Idle {
        pose: Pose,
    }

    impl Default for Idle {
        fn default() -> Self {
            Self {
                pose: Pose::new(0.0, 0.0, 0.0),
            }
        }
    }

    impl RobotBody for Idle {
        fn layout(&self) -> BodyLayout {
            BodyLayout {
                bearings_deg: vec![
                    0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0, -150.0, -120.0, -90.0, -60.0, -30.0,
                ],
                max_range_cm: 250.0,
                wheel_base_cm: 30.0,
            }
        }
        fn scan(&mut self, ranges_cm: &mut [f64]) {
            ranges_cm.fill(250.0);
        }
        fn step(&mut self, distance_cm: f64) -> Moved {
            self.pose.x_cm += distance_cm;
            Moved {
                distance_cm,
                ..Moved::default()
            }
        }
        fn turn(&mut self, angle_deg: f64) -> Moved {
            self.pose.heading_rad += angle_deg.to_radians();
            Moved {
                angle_deg,
                ..Moved::default()
            }
        }
        fn drive(&mut self, left_cm_s: f64, right_cm_s: f64, dt_s: f64) -> Moved {
            self.step(0.5 * (left_cm_s + right_cm_s) * dt_s)
        }
        fn pose(&self) -> Pose {
            self.pose
        }
    }

    #[test]
    fn bad_line_examples_get_the_answers_the_document_shows() {
        // Each `X:` line is sent to a freshly opened virtual robot; the `R:` lines right after it are
        // its complete answer (none: it answers nothing).
        let lines = doc_example_lines();
        let mut checked = 0;
        for (i, &(mark, line)) in lines.iter().enumerate() {
            if mark != 'X' {
                continue;
            }
            let expected: String = lines[i + 1..]
                .iter()
                .take_while(|(m, _)| *m == 'R')
                .map(|(_, l)| format!("{l}\n"))
                .collect();
            let mut robot = VirtualRobot::new(Idle::default(), VirtualRobotConfig::default());
            robot.open(0);
            let _hello = robot.take_output();
            robot.receive(10, format!("{line}\n").as_bytes());
            let answer = String::from_utf8(robot.take_output()).unwrap_or_default();
            assert_eq!(answer, expected, "answer to {line}");
            checked += 1;
        }
        assert!(checked >= 4);
    }

    #[test]
    fn two_bit_errors_of_the_sonar_example_that_get_through_the_crc8() {
        // docs/protocol.md, "How often a bad line gets through": every two-bit error of the
        // section 8 example, through the decoder.
        let line = "$SONAR,13,48210,102.4,250,250,87,45.5,60,250,250,250,250,131,98.2*1A\n";
        let sent = decode_line::<RobotMessage>(line).expect("the example decodes");
        let bits = line.len() * 8;
        let mut bytes = line.as_bytes().to_vec();
        let (mut tried, mut through) = (0, 0);
        for i in 0..bits {
            bytes[i / 8] ^= 1 << (i % 8);
            for j in i + 1..bits {
                bytes[j / 8] ^= 1 << (j % 8);
                tried += 1;
                let wrong = RobotDecoder::new()
                    .push(&bytes)
                    .into_iter()
                    .any(|m| m.is_ok_and(|m| m != sent));
                through += usize::from(wrong);
                bytes[j / 8] ^= 1 << (j % 8);
            }
            bytes[i / 8] ^= 1 << (i % 8);
        }
        assert_eq!((through, tried), (87, 152_076));
        assert!(DOC.contains("87 of the\n152,076 two-bit errors"));
    }

    // ---------------------------------------------------------------------------------------------
    // Round trips

    fn grid(min: f64, max: f64) -> impl Strategy<Value = f64> {
        ((min * 10.0) as i64..=(max * 10.0) as i64).prop_map(|k| k as f64 / 10.0)
    }

    fn text(max_len: usize, commas: bool) -> impl Strategy<Value = String> {
        let alphabet: Vec<char> = (0x20u8..=0x7E)
            .filter(|&b| b != b'$' && b != b'*' && (commas || b != b','))
            .map(char::from)
            .collect();
        prop::collection::vec(prop::sample::select(alphabet), 0..=max_len)
            .prop_map(|cs| cs.into_iter().collect())
    }

    fn any_command() -> impl Strategy<Value = HostCommand> {
        let seq = any::<u16>();
        prop_oneof![
            seq.prop_map(|seq| HostCommand::Ping { seq }),
            seq.prop_map(|seq| HostCommand::Info { seq }),
            seq.prop_map(|seq| HostCommand::Scan { seq }),
            seq.prop_map(|seq| HostCommand::Stop { seq }),
            seq.prop_map(|seq| HostCommand::Keepalive { seq }),
            (seq, any::<u16>()).prop_map(|(seq, version)| HostCommand::Version { seq, version }),
            (seq, grid(0.0, 50.0)).prop_map(|(seq, rate_hz)| HostCommand::Stream { seq, rate_hz }),
            (seq, grid(-1000.0, 1000.0))
                .prop_map(|(seq, distance_cm)| HostCommand::Step { seq, distance_cm }),
            (seq, grid(-360.0, 360.0))
                .prop_map(|(seq, angle_deg)| HostCommand::Turn { seq, angle_deg }),
            (seq, grid(-500.0, 500.0), grid(-500.0, 500.0)).prop_map(
                |(seq, left_cm_s, right_cm_s)| {
                    HostCommand::Drive {
                        seq,
                        left_cm_s,
                        right_cm_s,
                    }
                }
            ),
        ]
    }

    fn any_message() -> impl Strategy<Value = RobotMessage> {
        let seq = any::<u16>();
        let far = || grid(-999_999.9, 999_999.9);
        let hello = (
            any::<u16>(),
            prop::collection::vec(grid(-179.9, 180.0), 0..=MAX_SONARS),
            grid(0.1, 1000.0),
            grid(0.1, 1000.0),
            text(MAX_NAME_LEN, false),
            text(MAX_NAME_LEN, false),
        )
            .prop_map(
                |(version, bearings_deg, max_range_cm, wheel_base_cm, name, firmware)| {
                    RobotMessage::Hello(Hello {
                        version,
                        bearings_deg,
                        max_range_cm,
                        wheel_base_cm,
                        name,
                        firmware,
                    })
                },
            );
        let end = prop::sample::select(vec![
            MotionEnd::Completed,
            MotionEnd::Bumped,
            MotionEnd::Stopped,
            MotionEnd::Watchdog,
        ]);
        prop_oneof![
            hello,
            (seq, any::<u32>()).prop_map(|(seq, time_ms)| RobotMessage::Pong { seq, time_ms }),
            seq.prop_map(|seq| RobotMessage::Ok { seq }),
            (
                seq,
                any::<u32>(),
                prop::collection::vec(grid(0.0, 1000.0), 0..=MAX_SONARS)
            )
                .prop_map(|(seq, time_ms, ranges_cm)| RobotMessage::Scan(Scan {
                    seq,
                    time_ms,
                    ranges_cm
                })),
            (seq, far(), far(), end).prop_map(|(seq, distance_cm, angle_deg, end)| {
                RobotMessage::Done(Done {
                    seq,
                    distance_cm,
                    angle_deg,
                    end,
                })
            }),
            (any::<u32>(), far(), far(), grid(-179.9, 180.0)).prop_map(
                |(time_ms, x_cm, y_cm, heading_deg)| RobotMessage::Odometry(Odometry {
                    time_ms,
                    x_cm,
                    y_cm,
                    heading_deg
                })
            ),
            (
                prop::option::of(seq),
                any::<u8>(),
                text(MAX_ERROR_TEXT_LEN, true)
            )
                .prop_map(|(seq, code, text)| RobotMessage::Error(RobotError {
                    seq,
                    code: ErrorCode::from_code(code),
                    text
                })),
            text(MAX_LOG_LEN, true).prop_map(|text| RobotMessage::Log { text }),
        ]
    }

    /// Splits `bytes` at the given cut points (taken modulo the length).
    fn chunks<'a>(bytes: &'a [u8], cuts: &[usize]) -> Vec<&'a [u8]> {
        let mut points: Vec<usize> = cuts.iter().map(|c| c % (bytes.len() + 1)).collect();
        points.push(0);
        points.push(bytes.len());
        points.sort_unstable();
        points.windows(2).map(|w| &bytes[w[0]..w[1]]).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn commands_round_trip_across_any_chunking(
            commands in prop::collection::vec(any_command(), 1..20),
            cuts in prop::collection::vec(any::<usize>(), 0..30),
            crlf in any::<bool>(),
        ) {
            let mut wire: String = commands.iter().map(encode_command).collect();
            if crlf {
                wire = wire.replace('\n', "\r\n");
            }
            let mut decoder = HostDecoder::new();
            let mut got = Vec::new();
            for chunk in chunks(wire.as_bytes(), &cuts) {
                got.extend(decoder.push(chunk));
            }
            let got: Vec<HostCommand> = got.into_iter().collect::<Result<_, _>>()
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(got, commands);
            let stats = decoder.stats();
            prop_assert_eq!(stats.bytes_discarded, 0);
            prop_assert_eq!(stats.bytes_received, wire.len() as u64);
        }

        #[test]
        fn messages_round_trip_across_any_chunking(
            messages in prop::collection::vec(any_message(), 1..12),
            cuts in prop::collection::vec(any::<usize>(), 0..30),
        ) {
            let wire: String = messages.iter().map(encode_message).collect();
            let mut decoder = RobotDecoder::new();
            let mut got = Vec::new();
            for chunk in chunks(wire.as_bytes(), &cuts) {
                got.extend(decoder.push(chunk));
            }
            let got: Vec<RobotMessage> = got.into_iter().collect::<Result<_, _>>()
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(got, messages);
        }

        #[test]
        fn any_value_encodes_to_a_line_that_decodes_within_rounding(
            distance_cm in any::<f64>(),
            angle_deg in -1e6f64..1e6,
            name in ".{0,40}",
        ) {
            let line = encode_command(&HostCommand::Step { seq: 1, distance_cm });
            let back = decode_line::<HostCommand>(&line).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let HostCommand::Step { distance_cm: d, .. } = back else {
                return Err(TestCaseError::fail("not a step"));
            };
            if distance_cm.abs() <= 1000.0 {
                prop_assert!((d - distance_cm).abs() <= 0.05 + 1e-9);
            } else if !distance_cm.is_nan() {
                prop_assert_eq!(d, 1000.0f64.copysign(distance_cm));
            }
            let hello = RobotMessage::Hello(Hello {
                version: 1,
                bearings_deg: vec![angle_deg; 3],
                max_range_cm: 250.0,
                wheel_base_cm: 30.0,
                name: name.clone(),
                firmware: name,
            });
            let back = decode_line::<RobotMessage>(&encode_message(&hello))
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let RobotMessage::Hello(h) = back else {
                return Err(TestCaseError::fail("not a hello"));
            };
            // Bearings are wrapped: the decoded angle is the same direction.
            let diff = libm::fmod((h.bearings_deg[0] - angle_deg).abs(), 360.0);
            prop_assert!(diff.min(360.0 - diff) <= 0.05 + 1e-6, "{} vs {}", h.bearings_deg[0], angle_deg);
        }

        #[test]
        fn garbage_between_lines_never_hides_a_valid_line(
            commands in prop::collection::vec(any_command(), 1..10),
            garbage in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..400), 10),
            cuts in prop::collection::vec(any::<usize>(), 0..20),
        ) {
            let mut wire = Vec::new();
            for (c, g) in commands.iter().zip(garbage.iter().cycle()) {
                wire.extend_from_slice(g);
                wire.extend_from_slice(encode_command(c).as_bytes());
            }
            let mut decoder = HostDecoder::new();
            let mut got = Vec::new();
            for chunk in chunks(&wire, &cuts) {
                got.extend(decoder.push(chunk).into_iter().filter_map(Result::ok));
            }
            prop_assert!(is_subsequence(&commands, &got), "lost lines: sent {:?}, got {:?}", commands, got);
            prop_assert!(decoder.buffered() <= Framing::V2.max_line_len());
        }

        #[test]
        fn decoder_never_panics_and_accounts_for_every_byte(
            bytes in prop::collection::vec(any::<u8>(), 0..2000),
            cuts in prop::collection::vec(any::<usize>(), 0..20),
        ) {
            let mut decoder = RobotDecoder::new();
            let mut pending = 0u64;
            for chunk in chunks(&bytes, &cuts) {
                let _ = decoder.push(chunk);
                pending += chunk.len() as u64;
            }
            let s = decoder.stats();
            prop_assert_eq!(s.bytes_received, pending);
            prop_assert!(decoder.buffered() <= Framing::V2.max_line_len());
            // Random bytes almost never form a valid line; when they do, the sum still holds with
            // the ok lines' bytes, which are at least 4 each.
            prop_assert!(s.bytes_discarded + decoder.buffered() as u64 + 4 * s.lines_ok <= s.bytes_received);
        }
    }

    fn is_subsequence<T: PartialEq>(needles: &[T], haystack: &[T]) -> bool {
        let mut it = haystack.iter();
        needles.iter().all(|n| it.any(|h| h == n))
    }

    // ---------------------------------------------------------------------------------------------
    // Resynchronisation and counters

    #[test]
    fn resynchronises_after_garbage_and_counts_it() {
        let good = encode_command(&HostCommand::Ping { seq: 5 });
        let mut wire = b"\x00\xffnoise\r\n$half a line".to_vec();
        wire.extend_from_slice(good.as_bytes());
        wire.extend_from_slice(b"junk after");
        wire.extend_from_slice(good.as_bytes());
        let mut d = HostDecoder::new();
        let got = d.push(&wire);
        assert_eq!(got.len(), 3, "{got:?}");
        assert!(matches!(
            got[0],
            Err(ProtocolError::Interrupted {
                line_offset: 9,
                received_bytes: 12
            })
        ));
        assert_eq!(got[1], Ok(HostCommand::Ping { seq: 5 }));
        assert_eq!(got[2], Ok(HostCommand::Ping { seq: 5 }));
        let s = d.stats();
        assert_eq!(
            (s.lines_ok, s.malformed, s.bad_checksum, s.overlong),
            (2, 1, 0, 0)
        );
        assert_eq!(s.bytes_discarded, 9 + 12 + 10);
        assert_eq!(s.bytes_received, 2 * good.len() as u64 + s.bytes_discarded);
    }

    #[test]
    fn checksum_failures_are_counted_and_reported_with_their_offset() {
        let good = encode_command(&HostCommand::Step {
            seq: 12,
            distance_cm: 20.0,
        });
        let mut bad = good.clone().into_bytes();
        bad[3] = b'O'; // STEP -> STOP: one byte changed, the CRC must catch it
        let mut wire = good.as_bytes().to_vec();
        wire.extend_from_slice(&bad);
        wire.extend_from_slice(good.as_bytes());
        let mut d = HostDecoder::new();
        let got = d.push(&wire);
        assert_eq!(got.len(), 3);
        assert!(
            matches!(got[1], Err(ProtocolError::BadChecksum { line_offset, received: 0x9E, .. }) if line_offset == good.len() as u64),
            "{:?}",
            got[1]
        );
        assert_eq!(d.stats().bad_checksum, 1);
        assert_eq!(d.stats().lines_ok, 2);
        let message = got[1]
            .as_ref()
            .err()
            .map(ToString::to_string)
            .unwrap_or_default();
        assert!(message.contains("checksum 9E"), "{message}");
    }

    #[test]
    fn overlong_lines_are_bounded_and_counted() {
        let mut d = RobotDecoder::new();
        let mut wire = vec![b'$'];
        wire.extend(std::iter::repeat_n(b'7', 100_000));
        let got = d.push(&wire);
        assert_eq!(got.len(), 1);
        assert!(d.buffered() <= Framing::V2.max_line_len());
        let got = d.push(encode_message(&RobotMessage::Ok { seq: 1 }).as_bytes());
        assert_eq!(got, vec![Ok(RobotMessage::Ok { seq: 1 })]);
        let s = d.stats();
        assert_eq!((s.overlong, s.lines_ok), (1, 1));
        assert_eq!(s.bytes_discarded, wire.len() as u64);
    }

    #[test]
    fn seeded_noise_mixed_with_valid_lines_loses_no_line() {
        let mut rng = SimRng::seed_from_u64(0x5eed_0001);
        let sample: Vec<RobotMessage> = (0..400u16)
            .map(|i| match i % 5 {
                0 => RobotMessage::Scan(Scan {
                    seq: i,
                    time_ms: u32::from(i) * 100,
                    ranges_cm: (0..12).map(|j| f64::from(j) * 20.5).collect(),
                }),
                1 => RobotMessage::Odometry(Odometry {
                    time_ms: u32::from(i),
                    x_cm: -12.5,
                    y_cm: f64::from(i),
                    heading_deg: 90.0,
                }),
                2 => RobotMessage::Done(Done {
                    seq: i,
                    distance_cm: 19.9,
                    angle_deg: -0.3,
                    end: MotionEnd::Completed,
                }),
                3 => RobotMessage::Log {
                    text: format!("line {i}, all fine"),
                },
                _ => RobotMessage::Pong { seq: i, time_ms: 7 },
            })
            .collect();
        let mut wire = Vec::new();
        let mut sent = Vec::new();
        for m in &sample {
            // Noise: random bytes, sometimes with '$', LF and long runs.
            let n = rng.below(60) as usize;
            for _ in 0..n {
                wire.push(match rng.below(10) {
                    0 => b'$',
                    1 => b'\n',
                    2 => b'*',
                    _ => rng.below(256) as u8,
                });
            }
            if rng.chance(0.02) {
                wire.push(b'$');
                wire.extend(std::iter::repeat_n(b'A', 300));
            }
            wire.extend_from_slice(encode_message(m).as_bytes());
            sent.push(m.clone());
        }
        let mut d = RobotDecoder::new();
        let mut got = Vec::new();
        let mut at = 0;
        while at < wire.len() {
            let n = 1 + rng.below(97) as usize;
            let end = (at + n).min(wire.len());
            got.extend(d.push(&wire[at..end]).into_iter().filter_map(Result::ok));
            at = end;
        }
        assert!(is_subsequence(&sent, &got), "a valid line was lost");
        let s = d.stats();
        assert!(s.lines_ok >= sent.len() as u64);
        assert!(
            s.bytes_discarded > 0 && s.malformed > 0 && s.overlong > 0,
            "{s:?}"
        );
        assert_eq!(s.bytes_received, wire.len() as u64);
    }

    // ---------------------------------------------------------------------------------------------
    // The reference firmware, as captured from simavr

    /// The two capture variables `firmware/check.sh` produces and `cargo xtask test` sets.
    const FIRMWARE_VARS: [&str; 2] = ["SONARMAP_FIRMWARE_UART", "SONARMAP_FIRMWARE_SESSION"];

    /// The capture named by `var`, or `None` (after a `SKIPPED:` line on stderr) when no firmware
    /// capture was given at all. When either variable is set this is a firmware run, and a missing
    /// one fails the test instead of skipping it, so a firmware step that lost a capture cannot
    /// pass.
    fn firmware_capture(var: &str, test: &str, why: &str) -> Option<std::path::PathBuf> {
        if let Some(path) = capture_path(var) {
            return Some(path);
        }
        let set: Vec<&str> = FIRMWARE_VARS
            .into_iter()
            .filter(|v| std::env::var_os(v).is_some())
            .collect();
        assert!(
            set.is_empty(),
            "{test}: {} is set (a firmware run) but {var} is not: firmware/check.sh writes \
             uart0.txt and session.txt side by side; set both",
            set.join(" and ")
        );
        // Straight to stderr, not through `eprintln!`, which the test harness captures and hides
        // for a passing test: a skip must show in every run.
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: {test}: {why}, set {var} (firmware/check.sh writes one; it \
             needs simavr and the Arduino tool chain: install arduino-mk gcc-avr avr-libc \
             arduino-core-avr simavr libsimavr-dev)"
        );
        None
    }

    #[test]
    fn firmware_first_line_is_a_valid_hello() {
        let test = "firmware_first_line_is_a_valid_hello";
        let why = "no firmware capture, so only the firmware source was checked";
        let Some(path) = firmware_capture("SONARMAP_FIRMWARE_UART", test, why) else {
            firmware_source_speaks_this_protocol();
            return;
        };
        let path = path.display().to_string();
        let capture = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
        assert!(
            !capture.is_empty(),
            "{path} is empty: the firmware printed nothing"
        );
        let first = capture
            .split(|&b| b == b'\n')
            .next()
            .map(|l| String::from_utf8_lossy(l).into_owned())
            .unwrap_or_default();
        assert!(
            first.starts_with("$HELLO,"),
            "the first line the firmware printed is not HELLO: {first:?}"
        );
        let hello =
            decode_line::<RobotMessage>(&first).unwrap_or_else(|e| panic!("{first:?}: {e}"));
        let RobotMessage::Hello(h) = hello else {
            panic!("not a HELLO: {hello:?}")
        };
        assert_eq!(h.version, 1, "robots boot in protocol version 1");
        assert_eq!(h.bearings_deg.len(), 12, "{h:?}");
        assert!(h.max_range_cm > 0.0 && h.wheel_base_cm > 0.0);
        // Everything else the firmware printed is valid protocol too.
        let mut d = RobotDecoder::new();
        let all = d.push(&capture);
        let bad: Vec<_> = all.iter().filter_map(|r| r.as_ref().err()).collect();
        assert!(bad.is_empty(), "bad lines in the capture: {bad:?}");
    }

    /// The file named by an environment variable; a relative path is taken from the workspace root
    /// (cargo runs tests in `core/`).
    fn capture_path(var: &str) -> Option<std::path::PathBuf> {
        let path = std::path::PathBuf::from(std::env::var_os(var)?);
        if path.is_absolute() {
            return Some(path);
        }
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap_or(std::path::Path::new("."));
        Some(root.join(path))
    }

    /// Without a capture: the sketch announces the same limits and checksum as this crate.
    fn firmware_source_speaks_this_protocol() {
        const SKETCH: &str = include_str!("../../firmware/sonarmap_robot/sonarmap_robot.ino");
        assert!(SKETCH.contains(&format!("PROTOCOL_VERSION {PROTOCOL_VERSION}")));
        assert!(SKETCH.contains("0x07"), "CRC-8 polynomial");
        assert!(SKETCH.contains("0x1021"), "CRC-16 polynomial");
        assert!(SKETCH.contains(&format!("MAX_BODY_LEN {MAX_BODY_LEN}")));
        assert!(SKETCH.contains(&format!("WATCHDOG_MS {WATCHDOG_MS}")));
        assert!(SKETCH.contains(&format!("{DEFAULT_BAUD}")));
        for tag in HostCommand::TAGS {
            assert!(
                SKETCH.contains(&format!("\"{tag}\"")),
                "firmware misses {tag}"
            );
        }
    }

    // ---------------------------------------------------------------------------------------------
    // The scripted session of firmware/sim/session.txt, against the virtual robot and (with
    // `SONARMAP_FIRMWARE_SESSION=<capture>` from `firmware/check.sh`) against the firmware in simavr.

    const SESSION_SCRIPT: &str = include_str!("../../firmware/sim/session.txt");

    /// `(ms, line, meant_bad)` for each line of the session script; a line is meant to be bad when
    /// the comment right above it starts with `# bad`.
    fn session_script() -> Vec<(u64, &'static str, bool)> {
        let mut out = Vec::new();
        let mut bad = false;
        for line in SESSION_SCRIPT.lines() {
            if let Some(comment) = line.strip_prefix('#') {
                bad = comment.trim_start().starts_with("bad");
                continue;
            }
            let Some((ms, text)) = line.split_once(' ') else {
                continue;
            };
            let ms = ms
                .parse()
                .unwrap_or_else(|_| panic!("session line without a time: {line}"));
            out.push((ms, text, bad));
            bad = false;
        }
        out
    }

    #[test]
    fn session_script_lines_are_what_they_claim() {
        let script = session_script();
        assert!(script.len() >= 15);
        for (_, line, bad) in script {
            let decoded = decode_line::<HostCommand>(line);
            assert_eq!(decoded.is_err(), bad, "{line}: {decoded:?}");
        }
    }

    /// What docs/protocol.md says a robot answers to the session script.
    fn check_session_answers(capture: &[u8], who: &str) {
        let mut decoder = RobotDecoder::new();
        let messages: Vec<RobotMessage> = decoder
            .push(capture)
            .into_iter()
            .map(|r| r.unwrap_or_else(|e| panic!("{who} sent a bad line: {e}")))
            .collect();
        assert_eq!(decoder.buffered(), 0, "{who}: unterminated output");

        // Every SONAR and DONE is followed by an ODOM.
        for (i, m) in messages.iter().enumerate() {
            if matches!(m, RobotMessage::Scan(_) | RobotMessage::Done(_)) {
                assert!(
                    matches!(messages.get(i + 1), Some(RobotMessage::Odometry(_))),
                    "{who}: no ODOM after {m:?}"
                );
            }
        }

        // The answers in order (ODOM left out, repeated stream scans folded).
        let mut answers: Vec<String> = Vec::new();
        for m in messages
            .iter()
            .filter(|m| !matches!(m, RobotMessage::Odometry(_)))
        {
            let seq = m.seq().map_or("-".to_owned(), |s| s.to_string());
            let key = match m {
                RobotMessage::Done(d) => format!("DONE {seq} {}", d.end.code()),
                RobotMessage::Error(e) => format!("ERR {seq} {}", e.code.code()),
                _ => format!("{} {seq}", m.tag()),
            };
            if answers.last() != Some(&key) || key != "SONAR 7" {
                answers.push(key);
            }
        }
        let expected = [
            "HELLO -",
            "PONG 1",
            "SONAR 2",
            "DONE 3 C",
            "DONE 6 W",
            "OK 7",
            "SONAR 7",
            "OK 10",
            "ERR - 1",
            "ERR 12 4",
            "ERR 13 5",
            "DONE 14 S",
            "OK 15",
            "HELLO -",
        ];
        assert_eq!(answers, expected, "{who}");

        let RobotMessage::Hello(hello) = &messages[0] else {
            panic!("{who}: first line is not HELLO")
        };
        assert_eq!(hello.bearings_deg.len(), 12);
        for m in &messages {
            match m {
                RobotMessage::Scan(s) => {
                    assert_eq!(s.ranges_cm.len(), 12, "{who}: {s:?}");
                    // Nothing echoes in either simulation: every reading is "no echo".
                    assert!(
                        s.ranges_cm.iter().all(|&r| r == hello.max_range_cm),
                        "{who}: {s:?}"
                    );
                }
                RobotMessage::Done(d) if d.seq == 3 => {
                    assert!((d.distance_cm - 20.0).abs() <= 0.5, "{who}: {d:?}");
                    assert!(d.angle_deg.abs() <= 0.5, "{who}: {d:?}");
                }
                RobotMessage::Done(d) if d.seq == 14 => assert!(d.angle_deg > 0.0, "{who}: {d:?}"),
                _ => {}
            }
        }
        let stream_scans = messages
            .iter()
            .filter(|m| matches!(m, RobotMessage::Scan(s) if s.seq == 7))
            .count();
        assert!(
            (2..=3).contains(&stream_scans),
            "{who}: {stream_scans} scans at 2 Hz for 1.2 s"
        );
        // The watchdog ended the drive (sent at 2200 ms) 1 s after that last line.
        let watchdog_odom = messages
            .iter()
            .position(|m| matches!(m, RobotMessage::Done(d) if d.seq == 6))
            .and_then(|i| messages.get(i + 1));
        assert!(
            matches!(watchdog_odom, Some(RobotMessage::Odometry(o)) if (3200..=3300).contains(&o.time_ms)),
            "{who}: {watchdog_odom:?}"
        );
    }

    #[test]
    fn virtual_robot_answers_the_scripted_session() {
        let mut robot = VirtualRobot::new(Idle::default(), VirtualRobotConfig::default());
        let script = session_script();
        robot.open(0);
        let mut next = 0;
        let mut capture = Vec::new();
        for t in 0..6000 {
            while next < script.len() && script[next].0 == t {
                robot.receive(t, format!("{}\n", script[next].1).as_bytes());
                next += 1;
            }
            robot.tick(t);
            capture.extend(robot.take_output());
        }
        check_session_answers(&capture, "the virtual robot");
    }

    // ---------------------------------------------------------------------------------------------
    // The table of host lines, against the codec and the virtual robot.

    /// What the codec says a robot answers to `line`.
    fn codec_answer(line: &[u8]) -> String {
        let text = std::str::from_utf8(line).expect("ASCII");
        match decode_line::<HostCommand>(text) {
            Ok(c) => {
                let seq = c.seq();
                match c {
                    HostCommand::Ping { .. } => format!("PONG {seq}"),
                    HostCommand::Info { .. } => "HELLO -".to_owned(),
                    HostCommand::Scan { .. } => format!("SONAR {seq}"),
                    HostCommand::Stream { .. } | HostCommand::Stop { .. } => format!("OK {seq}"),
                    HostCommand::Step { .. }
                    | HostCommand::Turn { .. }
                    | HostCommand::Drive { .. } => format!("DONE {seq}"),
                    HostCommand::Keepalive { .. } => "none".to_owned(),
                    // The table's robots speak versions 1 and 2.
                    HostCommand::Version { version: 1 | 2, .. } => "HELLO -".to_owned(),
                    HostCommand::Version { .. } => format!("ERR {seq} 8"),
                }
            }
            Err(e) if e.is_echo() => "none".to_owned(),
            Err(e) => format!(
                "ERR {} {}",
                e.seq().map_or("-".to_owned(), |s| s.to_string()),
                e.error_code().code()
            ),
        }
    }

    #[test]
    fn host_line_table_against_the_codec() {
        let cases = crate::host_lines::cases();
        assert!(cases.len() >= 50);
        let got: Vec<String> = cases.iter().map(|c| codec_answer(&c.line)).collect();
        crate::host_lines::check(&got, &cases, "the codec");
    }

    #[test]
    fn host_line_table_against_the_virtual_robot() {
        let cases = crate::host_lines::cases();
        let script = crate::host_lines::script(&cases);
        let mut robot = VirtualRobot::new(Idle::default(), VirtualRobotConfig::default());
        robot.open(0);
        let mut capture = robot.take_output();
        let mut next = 0;
        for t in 0..crate::host_lines::script_ms(&cases) {
            while next < script.len() && script[next].0 == t {
                robot.receive(t, &script[next].1);
                next += 1;
            }
            robot.tick(t);
            capture.extend(robot.take_output());
        }
        let got = crate::host_lines::answers(&capture, &cases, "the virtual robot");
        crate::host_lines::check(&got, &cases, "the virtual robot");
    }

    #[test]
    fn firmware_answers_the_scripted_session() {
        let test = "firmware_answers_the_scripted_session";
        let why = "no firmware capture";
        let Some(path) = firmware_capture("SONARMAP_FIRMWARE_SESSION", test, why) else {
            return;
        };
        let path = path.display().to_string();
        let capture = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
        check_session_answers(&capture, "the firmware");
    }
}
