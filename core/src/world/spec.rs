//! The raw, serde-level world file (`worlds/*.json`, schema in `worlds/README.md`).
//!
//! This is only the shape of the JSON; [`crate::world::World::from_spec`] turns it into a checked
//! world. Unknown keys are rejected by name, and a malformed point is reported with its JSON path
//! and what was expected (`walls[3][1]: expected [x, y] numbers`).

use serde::de;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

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
    /// Reads the point as one JSON value, so an error names the point's own path
    /// (`walls[3][1]`), not a coordinate inside it.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let found = match &v {
            serde_json::Value::Array(a) if a.len() == 2 => {
                if let (Some(x), Some(y)) = (a[0].as_f64(), a[1].as_f64()) {
                    return Ok(PointSpec([x, y]));
                }
                "an array with non-numbers".to_string()
            }
            serde_json::Value::Array(a) => format!("an array of {} values", a.len()),
            serde_json::Value::Null => "null".into(),
            serde_json::Value::Bool(_) => "a boolean".into(),
            serde_json::Value::Number(_) => "a number".into(),
            serde_json::Value::String(_) => "a string".into(),
            serde_json::Value::Object(_) => "an object".into(),
        };
        Err(de::Error::custom(format!(
            "expected [x, y] numbers, found {found}"
        )))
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
