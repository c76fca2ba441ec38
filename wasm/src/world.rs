//! Worlds: parse and check a world file, save it, and hand the editor its raw spec.

use crate::error::{JsContext, JsResult};
use sonarmap_core::world::{parse_spec, World, WorldSpec};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

/// A checked world (`World` in JS).
#[wasm_bindgen(js_name = World)]
#[derive(Debug, Clone)]
pub struct WorldHandle {
    pub(crate) world: World,
}

#[wasm_bindgen(js_class = World)]
impl WorldHandle {
    /// Parse and check a world file (JSON, `worlds/README.md`). Throws with the JSON path and
    /// what was expected.
    #[wasm_bindgen(js_name = fromJson)]
    pub fn from_json(text: &str) -> JsResult<WorldHandle> {
        let world = World::from_json(text).js("world file")?;
        Ok(WorldHandle { world })
    }

    /// Check a raw spec object (the shape of the file, as `spec()` returns it).
    #[wasm_bindgen(js_name = fromSpec)]
    pub fn from_spec(spec: JsValue) -> JsResult<WorldHandle> {
        let spec: WorldSpec = from_plain(&spec, "world")?;
        let world =
            World::from_spec(spec, sonarmap_core::world::DEFAULT_BODY_RADIUS_CM).js("world")?;
        Ok(WorldHandle { world })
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

/// Check a world spec given as JSON text without keeping it: `null` when valid, otherwise the
/// error message (the editor shows it while the user edits).
#[wasm_bindgen(js_name = checkWorldJson)]
pub fn check_world_json(text: &str) -> Option<String> {
    World::from_json(text).err().map(|e| e.to_string())
}

/// Parse only the raw shape of a world file (no geometric checks); for the editor, which may hold
/// a world that is not valid yet.
pub(crate) fn parse_raw(text: &str) -> JsResult<WorldSpec> {
    parse_spec(text).js("world file")
}

/// Read a plain JS object (settings, a world spec, import options) into a serde type, through its
/// JSON text: a field-by-field reader (such as serde-wasm-bindgen) only looks up the fields a
/// struct declares, so a misspelt key would be ignored silently; through JSON,
/// `deny_unknown_fields` names it and the error carries its path (`sonar.beam_width_deg: ...`).
pub(crate) fn from_plain<T: serde::de::DeserializeOwned>(
    value: &JsValue,
    context: &str,
) -> JsResult<T> {
    let text: String = js_sys::JSON::stringify(value)
        .map_err(|_| crate::error::invalid(format!("{context}: not a plain object")))?
        .into();
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        let inner = match inner.rfind(" at line ") {
            Some(i) => inner[..i].to_string(),
            None => inner,
        };
        if path == "." {
            crate::error::invalid(format!("{context}: {inner}"))
        } else {
            crate::error::invalid(format!("{context}: {path}: {inner}"))
        }
    })
}

/// Read a plain JS object into a serde type through a `serde_json::Value` (an error without a
/// path, for nested settings objects).
pub(crate) fn from_plain_value<T: serde::de::DeserializeOwned>(
    value: &JsValue,
) -> Result<T, String> {
    let text: String = js_sys::JSON::stringify(value)
        .map_err(|_| "not a plain object".to_string())?
        .into();
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    serde_json::from_value(v).map_err(|e| e.to_string())
}

/// Serialize a value to a plain JS object (numbers, strings, arrays, objects) through its JSON
/// text, the same form the files use.
pub(crate) fn to_plain<T: serde::Serialize + ?Sized>(value: &T) -> JsResult<JsValue> {
    let text = serde_json::to_string(value).js("converting to JS")?;
    js_sys::JSON::parse(&text).map_err(|_| crate::error::invalid("converting to JS: bad JSON"))
}

thread_local! {
    /// Worlds lent to running explorers for the rest of the page's life, one per distinct world
    /// file (see [`lend`]).
    static LENT: RefCell<Vec<(String, &'static World)>> = const { RefCell::new(Vec::new()) };
}

/// A `'static` borrow of a world for [`sonarmap_core::explore::Explorer`], which borrows its
/// world: each distinct world (by its JSON) is leaked once and reused, so exploring the same world
/// again costs nothing and memory grows only with the number of different worlds explored in one
/// page session. (An owning explorer in core would remove this.)
pub(crate) fn lend(world: &World) -> &'static World {
    let key = world.to_json();
    LENT.with(|lent| {
        let mut lent = lent.borrow_mut();
        if let Some((_, w)) = lent.iter().find(|(k, _)| *k == key) {
            return *w;
        }
        let leaked: &'static World = Box::leak(Box::new(world.clone()));
        lent.push((key, leaked));
        leaked
    })
}
