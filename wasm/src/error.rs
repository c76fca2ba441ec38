//! Errors become JS errors here, and only here ("handle each error once").
//!
//! Every fallible binding returns [`JsResult`]; core errors (`WorldError`, `DatasetError`,
//! `MapError`, ...) and settings errors convert through [`to_js`], which keeps core's
//! message (it names the file line, JSON path or parameter) and prefixes what was being done.

use std::fmt::Display;
use wasm_bindgen::JsError;

/// The result type of every fallible binding: `Err` arrives in JS as a thrown `Error`.
pub type JsResult<T> = Result<T, JsError>;

/// A JS `Error` with the message `"{context}: {error}"`.
pub fn to_js(context: &str, error: impl Display) -> JsError {
    JsError::new(&format!("{context}: {error}"))
}

/// Extension to convert any displayable error with a context in one call: `res.js("reading the
/// world")?`.
pub trait JsContext<T> {
    fn js(self, context: &str) -> JsResult<T>;
}

impl<T, E: Display> JsContext<T> for Result<T, E> {
    fn js(self, context: &str) -> JsResult<T> {
        self.map_err(|e| to_js(context, e))
    }
}

/// A JS error for a bad argument from the page (not from core).
pub fn invalid(message: impl Display) -> JsError {
    JsError::new(&message.to_string())
}
