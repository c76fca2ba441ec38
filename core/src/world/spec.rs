//! The raw, serde-level world file (`worlds/*.json`, schema in `worlds/README.md`).
//!
//! This is only the shape of the JSON; [`crate::world::World::from_spec`] turns it into a checked
//! world. Unknown keys are rejected by name, and a malformed point is reported with its JSON path
//! and what was expected (`walls[3][1]: expected [x, y] numbers`).

use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The schema version this build reads and writes.
pub const SCHEMA_VERSION: u32 = 1;

/// A point `[x, y]` in cm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointSpec(pub [f64; 2]);

impl Serialize for PointSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for PointSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PointVisitor;
        impl<'de> Visitor<'de> for PointVisitor {
            type Value = PointSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[x, y] numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PointSpec, A::Error> {
                let x: f64 = seq
                    .next_element()
                    .map_err(|_| de::Error::custom("expected [x, y] numbers"))?
                    .ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let y: f64 = seq
                    .next_element()
                    .map_err(|_| de::Error::custom("expected [x, y] numbers"))?
                    .ok_or_else(|| de::Error::invalid_length(1, &self))?;
                if seq
                    .next_element::<de::IgnoredAny>()
                    .map_err(|_| de::Error::custom("expected [x, y] numbers"))?
                    .is_some()
                {
                    return Err(de::Error::invalid_length(3, &self));
                }
                Ok(PointSpec([x, y]))
            }
        }
        d.deserialize_seq(PointVisitor)
    }
}

/// Start pose as written in the file (heading in degrees, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    pub x_cm: f64,
    pub y_cm: f64,
    pub heading_deg: f64,
}

/// A labelled ground-truth region (evaluation only, never seen by the robot).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    pub label: String,
    pub polygon: Vec<PointSpec>,
}

/// The whole world file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    pub schema_version: u32,
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub units: String,
    pub walls: Vec<Vec<PointSpec>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Vec<PointSpec>>,
    pub start: StartSpec,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionSpec>,
}
