// The world-file fuzz check, shared by `fuzz_targets/world.rs` (libFuzzer) and
// `core/tests/fuzz_corpus.rs` (which replays `fuzz/seeds/world/` on stable). Plain `//` comments:
// this file is `include!`d.
//
// Any text goes to `World::from_json`: it must return a `Result`, never panic. A world it accepts
// must write itself out (`to_json`) as a file it accepts again.

use sonarmap_core::world::{World, WorldError};

pub fn check(data: &[u8]) -> Result<(), WorldError> {
    let text = String::from_utf8_lossy(data);
    let world = World::from_json(&text)?;
    let again = world.to_json();
    if let Err(e) = World::from_json(&again) {
        panic!("a world read back from its own to_json is refused: {e}\n{again}");
    }
    Ok(())
}
