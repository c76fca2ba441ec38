//! Digests that pin a seeded run: the 64-bit FNV-1a hash of a dataset's CSV, and the fingerprint
//! of a whole run (explore with the default settings, then learn with the default settings).
//!
//! The golden tests compare a fingerprint with a committed file (`core/tests/golden/`), natively
//! (`core/tests/golden.rs`) and in the browser (`wasm/tests/golden.rs`), so both compute it with
//! this one function.

use crate::dataset::Dataset;
use crate::explore::{explore, ExploreError, ExploreParams, RobotConfig};
use crate::learn::{learn, LearnSettings, MapError};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::hash::Hasher;
use thiserror::Error;

/// The 64-bit FNV-1a hash of `bytes` as 16 lower-case hex digits.
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    format!("{:016x}", h.finish())
}

/// The digest of a dataset: [`fnv1a64_hex`] of its CSV text (which holds every reading, action,
/// pose and the source line).
pub fn dataset_digest(dataset: &Dataset) -> String {
    fnv1a64_hex(dataset.to_csv().as_bytes())
}

/// What a seeded run produced: the dataset's digest, the components kept (k) and the states.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFingerprint {
    /// The world's name.
    pub world: String,
    pub seed: u64,
    pub sequences: u32,
    /// [`dataset_digest`] of the explored dataset.
    pub csv_fnv1a64: String,
    /// Principal components kept (k).
    pub components: u32,
    pub states: u32,
}

/// A run that could not be fingerprinted, or a fingerprint file that does not parse.
#[derive(Debug, Error)]
pub enum DigestError {
    #[error("exploring: {0}")]
    Explore(#[from] ExploreError),
    #[error("learning: {0}")]
    Learn(#[from] MapError),
    #[error("fingerprint file: {0}")]
    Json(#[from] crate::json::JsonError),
}

/// Explore `world` for `sequences` sequences from `seed` with the default robot and exploration
/// settings, learn a map with the default settings, and fingerprint the result.
pub fn fingerprint_run(
    world: &World,
    sequences: u32,
    seed: u64,
) -> Result<RunFingerprint, DigestError> {
    let params = ExploreParams {
        sequences,
        ..ExploreParams::default()
    };
    let (dataset, _) = explore(world, RobotConfig::default(), params, seed)?;
    let learned = learn(&dataset, &LearnSettings::default())?;
    Ok(RunFingerprint {
        world: world.name.clone(),
        seed,
        sequences,
        csv_fnv1a64: dataset_digest(&dataset),
        components: learned.map.pca.kept() as u32,
        states: learned.map.states.len() as u32,
    })
}

impl RunFingerprint {
    /// Parse a fingerprint file; an error names the JSON path.
    pub fn from_json(text: &str) -> Result<RunFingerprint, DigestError> {
        Ok(crate::json::from_text(text)?)
    }

    /// Pretty JSON with a final newline (the committed file's form).
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).unwrap_or_default();
        text.push('\n');
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): the empty string, "a" and "foobar".
        assert_eq!(fnv1a64_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64_hex(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a64_hex(b"foobar"), "85944171f73967e8");
    }

    #[test]
    fn fingerprint_files_round_trip_and_name_a_bad_key() {
        let f = RunFingerprint {
            world: "lab".into(),
            seed: 7,
            sequences: 300,
            csv_fnv1a64: "0123456789abcdef".into(),
            components: 9,
            states: 19,
        };
        let back = RunFingerprint::from_json(&f.to_json()).expect("round trip");
        assert_eq!(back, f);
        let bad = f.to_json().replace("\"states\"", "\"stats\"");
        let err = RunFingerprint::from_json(&bad).expect_err("unknown key");
        assert!(err.to_string().contains("stats"), "{err}");
    }
}
