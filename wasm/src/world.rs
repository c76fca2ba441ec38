//! Worlds: parse and check a world file, save it, and hand the editor its raw spec.

use crate::error::{invalid, JsContext, JsResult};
use sonarmap_core::world::{World, WorldSpec};
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// A checked world (`World` in JS).
#[wasm_bindgen(js_name = World)]
#[derive(Debug, Clone)]
pub struct WorldHandle {
    /// Shared with every exploration and navigation run started on it.
    pub(crate) world: Arc<World>,
}

#[wasm_bindgen(js_class = World)]
impl WorldHandle {
    /// Parse and check a world file (JSON, `worlds/README.md`). Throws with the JSON path and
    /// what was expected.
    #[wasm_bindgen(js_name = fromJson)]
    pub fn from_json(text: &str) -> JsResult<WorldHandle> {
        let world = World::from_json(text).js("world file")?;
        Ok(WorldHandle {
            world: Arc::new(world),
        })
    }

    /// Check a raw spec object (the shape of the file, as `spec()` returns it).
    #[wasm_bindgen(js_name = fromSpec)]
    pub fn from_spec(spec: JsValue) -> JsResult<WorldHandle> {
        let spec: WorldSpec = from_plain(&spec, "world")?;
        let world =
            World::from_spec(spec, sonarmap_core::world::DEFAULT_BODY_RADIUS_CM).js("world")?;
        Ok(WorldHandle {
            world: Arc::new(world),
        })
    }

    /// Pretty JSON in the world-file schema.
    #[wasm_bindgen(js_name = toJson)]
    pub fn to_json(&self) -> String {
        self.world.to_json()
    }

    /// The raw spec as a plain object (`{schema_version, name, walls: [[[x, y], ...]], ...}`),
    /// for the editor.
    pub fn spec(&self) -> JsResult<JsValue> {
        to_plain(&self.world.to_spec())
    }

    #[wasm_bindgen(getter)]
    pub fn name(&self) -> String {
        self.world.name.clone()
    }

    #[wasm_bindgen(getter)]
    pub fn description(&self) -> String {
        self.world.description.clone()
    }

    /// `[min_x, min_y, max_x, max_y]` in cm.
    pub fn bounds(&self) -> Vec<f64> {
        let (lo, hi) = self.world.bounds();
        vec![lo.x, lo.y, hi.x, hi.y]
    }

    /// `[x_cm, y_cm, heading_deg]` of the start pose.
    pub fn start(&self) -> Vec<f64> {
        let s = self.world.start;
        vec![s.x_cm, s.y_cm, s.heading_deg()]
    }

    /// The label of the region containing `(x, y)`, if any.
    #[wasm_bindgen(js_name = regionAt)]
    pub fn region_at(&self, x_cm: f64, y_cm: f64) -> Option<String> {
        self.world
            .region_at(sonarmap_core::geom::DVec2::new(x_cm, y_cm))
            .map(str::to_string)
    }

    /// Whether `(x, y)` is free space for the robot's body (reachable from the start).
    #[wasm_bindgen(js_name = isFree)]
    pub fn is_free(&self, x_cm: f64, y_cm: f64) -> bool {
        self.world
            .free_space()
            .contains(sonarmap_core::geom::DVec2::new(x_cm, y_cm))
    }
}

/// Check a raw world spec object (the editor's) without keeping it: `null` when valid, otherwise
/// the error message (the editor shows it while the user edits).
#[wasm_bindgen(js_name = checkWorldSpec)]
pub fn check_world_spec(spec: JsValue) -> Option<String> {
    match read_plain::<WorldSpec>(&spec, "world") {
        Ok(spec) => World::from_spec(spec, sonarmap_core::world::DEFAULT_BODY_RADIUS_CM)
            .err()
            .map(|e| e.to_string()),
        Err(e) => Some(e),
    }
}

/// Read a plain JS object (settings, a world spec, import options) into a serde type, naming the
/// path of a bad value and any key the type does not know (`sonar.beam_width_deg: ...`).
///
/// serde-wasm-bindgen reads the object into a `serde_json::Value` (no JSON text; one
/// instantiation for every type), which core's JSON reader (`sonarmap_core::json::from_value`) then reads into `T`.
/// Deserializing `T` straight from the JS object would not do: serde-wasm-bindgen reads a struct
/// by looking up only the fields it declares, so `deny_unknown_fields` would never see a misspelt
/// key, and every type would carry a second deserializer in the module.
pub(crate) fn from_plain<T: serde::de::DeserializeOwned>(
    value: &JsValue,
    context: &str,
) -> JsResult<T> {
    read_plain(value, context).map_err(invalid)
}

/// [`from_plain`] with the message as text: core's one JSON reader over the tree.
fn read_plain<T: serde::de::DeserializeOwned>(value: &JsValue, context: &str) -> Result<T, String> {
    let tree = js_to_tree(value, context)?;
    sonarmap_core::json::from_value(tree).map_err(|e| match e.path.as_deref() {
        Some("(top level)") | None => format!("{context}: {}", e.message),
        Some(path) => format!("{context}: {path}: {}", e.message),
    })
}

/// A JS value as a JSON tree (the one place serde-wasm-bindgen deserializes).
fn js_to_tree(value: &JsValue, context: &str) -> Result<serde_json::Value, String> {
    serde_wasm_bindgen::from_value(value.clone())
        .map_err(|e| format!("{context}: expected a plain object ({e})"))
}

/// A value as a plain JS object (numbers, strings, arrays, objects; `None` as `null`) with the
/// shape of its JSON: `serde_json::to_value`, then serde-wasm-bindgen's JSON-compatible
/// serializer over that tree (one instantiation for every type).
pub(crate) fn to_plain<T: serde::Serialize + ?Sized>(value: &T) -> JsResult<JsValue> {
    let tree =
        serde_json::to_value(value).map_err(|e| invalid(format!("converting to JS: {e}")))?;
    tree_to_js(&tree)
}

/// A JSON tree as a JS value (the one place serde-wasm-bindgen serializes).
fn tree_to_js(tree: &serde_json::Value) -> JsResult<JsValue> {
    use serde::Serialize;
    tree.serialize(&serde_wasm_bindgen::Serializer::json_compatible())
        .map_err(|e| invalid(format!("converting to JS: {e}")))
}
