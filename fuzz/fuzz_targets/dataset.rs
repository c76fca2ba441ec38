//! Fuzz target: see `fuzz/harness/dataset.rs` for what it checks (the same check replays
//! `fuzz/seeds/dataset/` on stable in `core/tests/fuzz_corpus.rs`).
#![no_main]

include!("../harness/dataset.rs");

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = check(data);
});
