//! Replays the fuzz targets' seed corpora on stable, with the very checks the fuzz targets run
//! (`fuzz/harness/<target>.rs`, included here): every file under `fuzz/seeds/<target>/` goes
//! through its target's check, which must not panic. A seed named `ok_*` must be accepted and one
//! named `bad_*` refused with an error, so the corpora also pin what each parser takes. Add a
//! crash the fuzzer found to `fuzz/seeds/<target>/` once it is fixed, and it is replayed here.

use std::path::{Path, PathBuf};

mod decode {
    include!("../../fuzz/harness/decode.rs");
}
mod world {
    include!("../../fuzz/harness/world.rs");
}
mod dataset {
    include!("../../fuzz/harness/dataset.rs");
}
mod import {
    include!("../../fuzz/harness/import.rs");
}
mod map {
    include!("../../fuzz/harness/map.rs");
}

/// The seed files of one target, sorted by name (at least one).
fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/seeds")
        .join(target);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.map(|e| e.path()))
        .collect::<Result<_, _>>()
        .unwrap_or_else(|e| panic!("listing {}: {e}", dir.display()));
    paths.sort();
    assert!(!paths.is_empty(), "no seeds in {}", dir.display());
    paths
        .into_iter()
        .map(|p| {
            let name = p
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned());
            let bytes =
                std::fs::read(&p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
            (name, bytes)
        })
        .collect()
}

/// Every seed of `target` through `check`: `ok_*` accepted, `bad_*` refused, the rest either.
/// Returns how many were accepted.
fn replay<E: std::fmt::Display>(target: &str, check: impl Fn(&[u8]) -> Result<(), E>) -> usize {
    let mut accepted = 0;
    for (name, bytes) in seeds(target) {
        match check(&bytes) {
            Ok(()) => {
                assert!(!name.starts_with("bad_"), "{target}/{name} was accepted");
                accepted += 1;
            }
            Err(e) => {
                assert!(!name.starts_with("ok_"), "{target}/{name} was refused: {e}");
                assert!(!e.to_string().is_empty(), "{target}/{name}: an empty error");
            }
        }
    }
    accepted
}

#[test]
fn decoder_seeds_replay() {
    let lines: u64 = seeds("decode")
        .iter()
        .map(|(_, bytes)| decode::check(bytes))
        .sum();
    // The seeds are the example lines of docs/protocol.md, most of which decode in one direction
    // or the other (64 lines in all today).
    assert!(
        lines >= 60,
        "only {lines} lines decoded from the decode seeds"
    );
}

#[test]
fn world_seeds_replay() {
    assert!(replay("world", world::check) >= 5);
}

#[test]
fn dataset_seeds_replay() {
    assert!(replay("dataset", dataset::check) >= 2);
}

#[test]
fn import_seeds_replay() {
    assert!(replay("import", import::check) >= 3);
}

#[test]
fn map_seeds_replay() {
    assert!(replay("map", map::check) >= 1);
}
