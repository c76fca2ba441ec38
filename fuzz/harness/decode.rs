// The wire decoder's fuzz check, shared by `fuzz_targets/decode.rs` (libFuzzer) and
// `core/tests/fuzz_corpus.rs` (which replays `fuzz/seeds/decode/` on stable). Plain `//` comments:
// this file is `include!`d.
//
// Arbitrary bytes, in arbitrary chunks (the first byte picks the chunking), go to both
// directions' decoders; what must hold for any input: no panic, memory bounded by one line, every
// byte accounted for, and every decoded message re-encodes, in the protocol version it came in, to
// a line that decodes to a message with the same canonical line. Returns how many lines decoded
// (host + robot direction).

use sonarmap_core::protocol::{
    decode_line, decode_line_as, Decoder, Framing, HostCommand, RobotMessage, WireMessage,
};

/// Lines of both protocol versions.
const BOTH: [Framing; 2] = [Framing::V1, Framing::V2];

fn decode_in_chunks<M: WireMessage + PartialEq + std::fmt::Debug>(
    data: &[u8],
    chunk_seed: u8,
) -> u64 {
    let mut decoder = Decoder::<M>::new();
    let mut ok_lines = 0u64;
    let mut rest = data;
    let mut step = usize::from(chunk_seed % 64) + 1;
    while !rest.is_empty() {
        let n = step.min(rest.len());
        let (chunk, tail) = rest.split_at(n);
        rest = tail;
        step = (step * 7 + 3) % 97 + 1;
        for result in decoder.push_framed(chunk) {
            let Ok((message, framing)) = result else { continue };
            ok_lines += 1;
            let line = message.encode_as(framing);
            assert!(line.len() <= framing.max_line_len(), "encoded line too long: {line}");
            let (again, again_framing): (M, Framing) = decode_line_as(&BOTH, &line)
                .unwrap_or_else(|e| panic!("re-encoded line does not decode: {line:?}: {e}"));
            assert_eq!(again_framing, framing);
            assert_eq!(again.encode_as(framing), line, "encoding is not canonical");
        }
        assert!(decoder.buffered() <= Framing::V2.max_line_len());
    }
    let stats = decoder.stats();
    assert_eq!(stats.lines_ok, ok_lines);
    assert_eq!(stats.bytes_received, data.len() as u64);
    assert!(stats.bytes_discarded + decoder.buffered() as u64 <= stats.bytes_received);
    ok_lines
}

pub fn check(data: &[u8]) -> u64 {
    let (seed, bytes) = match data.split_first() {
        Some((&s, rest)) => (s, rest),
        None => (0, data),
    };
    let ok = decode_in_chunks::<HostCommand>(bytes, seed)
        + decode_in_chunks::<RobotMessage>(bytes, seed);
    if let Ok(text) = std::str::from_utf8(bytes) {
        let _ = decode_line::<HostCommand>(text);
        let _ = decode_line::<RobotMessage>(text);
        let _ = decode_line_as::<HostCommand>(&BOTH, text);
        let _ = decode_line_as::<RobotMessage>(&BOTH, text);
    }
    ok
}
