//! The one JSON reader behind every file and plain object core reads (world files, map files,
//! run fingerprints, the dataset CSV's header line, and the page's settings objects).
//!
//! Text is parsed into a [`serde_json::Value`] first and the typed value is then read from that
//! tree with `serde_path_to_error`. Reading every type from the tree (rather than straight from
//! the text) means each type carries one deserializer, shared by files and by the page's JS
//! objects (which arrive as trees): in the `.wasm` a second, text-reading copy of every type's
//! deserializer was a measurable part of the module (`docs/hosting.md`).
//!
//! Errors say where: a syntax error names its line and column (the text is not JSON there), a
//! type error names the JSON path of the bad value (`walls[3].to[1]`) and what was expected.
//! One difference from reading the text directly: a key given twice in one object is not an
//! error, the last one counts (as in `JSON.parse`).

use serde::de::DeserializeOwned;
use serde_json::Value;
use std::fmt;

/// A JSON value that could not be read: where, and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonError {
    /// JSON path of the bad value (`(top level)` for the whole value); `None` for a syntax error.
    pub path: Option<String>,
    /// What was wrong (serde's message, without serde_json's position suffix).
    pub message: String,
    /// Line and column (from 1) of a syntax error; `None` for a type error.
    pub position: Option<(u32, u32)>,
}

impl fmt::Display for JsonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.path {
            Some(path) => write!(f, "{path}: {}", self.message)?,
            None => write!(f, "not valid JSON: {}", self.message)?,
        }
        if let Some((line, column)) = self.position {
            write!(f, " (line {line}, column {column})")?;
        }
        Ok(())
    }
}

impl std::error::Error for JsonError {}

/// Read `T` from JSON text.
pub fn from_text<T: DeserializeOwned>(text: &str) -> Result<T, JsonError> {
    let tree: Value = serde_json::from_str(text).map_err(|e| JsonError {
        path: None,
        message: strip_position(&e.to_string()),
        position: Some((e.line() as u32, e.column() as u32)),
    })?;
    from_value(tree)
}

/// Read `T` from a JSON tree.
pub fn from_value<T: DeserializeOwned>(tree: Value) -> Result<T, JsonError> {
    serde_path_to_error::deserialize(tree).map_err(|e| {
        let path = e.path().to_string();
        JsonError {
            path: Some(if path == "." {
                "(top level)".into()
            } else {
                path
            }),
            message: strip_position(&e.into_inner().to_string()),
            position: None,
        }
    })
}

/// serde_json appends " at line L column C" to a syntax error; [`JsonError`] keeps those apart.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Point {
        x: f64,
        tags: Vec<u32>,
    }

    #[test]
    fn a_type_error_names_the_path_and_a_syntax_error_its_position() {
        let ok: Point = from_text(r#"{"x": 1.5, "tags": [1, 2]}"#).expect("reads");
        assert_eq!(
            ok,
            Point {
                x: 1.5,
                tags: vec![1, 2]
            }
        );
        let e = from_text::<Point>(r#"{"x": 1.5, "tags": [1, "two"]}"#).expect_err("type");
        assert_eq!(e.path.as_deref(), Some("tags[1]"));
        assert_eq!(
            e.to_string(),
            "tags[1]: invalid type: string \"two\", expected u32"
        );
        let e = from_text::<Point>("{\"x\": 1.5,\n  \"tags\": [1 2]}").expect_err("syntax");
        assert_eq!(e.position, Some((2, 14)));
        assert_eq!(
            e.to_string(),
            "not valid JSON: expected `,` or `]` (line 2, column 14)"
        );
        let e = from_text::<Point>(r#"{"x": 1, "tags": [], "y": 0}"#).expect_err("unknown");
        assert!(e.to_string().starts_with("y: unknown field `y`"), "{e}");
        let e = from_text::<Point>("7").expect_err("shape");
        assert_eq!(
            e.to_string(),
            "(top level): invalid type: integer `7`, expected struct Point"
        );
        // A number too large for f64 is refused by the text parser, so it is named by position.
        let e = from_text::<Point>("{\"x\": 1e999, \"tags\": []}").expect_err("range");
        assert_eq!(
            e.to_string(),
            "not valid JSON: number out of range (line 1, column 11)"
        );
    }

    #[test]
    fn numbers_read_from_the_tree_are_the_numbers_of_the_text() {
        // float_roundtrip parsing: the tree holds the exact f64 a direct read gives.
        for text in [
            "0.1",
            "1e-310",
            "123456789.123456789",
            "-0.0",
            "17",
            "1.7976931348623157e308",
        ] {
            let direct: f64 = serde_json::from_str(text).expect("direct");
            let via: f64 = from_text(text).expect("tree");
            assert_eq!(direct.to_bits(), via.to_bits(), "{text}");
        }
    }
}
