//! Fuzz target: see `fuzz/harness/decode.rs` for what it checks (the same check replays
//! `fuzz/seeds/decode/` on stable in `core/tests/fuzz_corpus.rs`).
#![no_main]

include!("../harness/decode.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = check(data);
});
