//! Learning: PCA → ISODATA → transition graph, the map file, and the numbers the panels show.

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::DatasetHandle;
use crate::world::{from_plain, to_plain};
use sonarmap_core::learn::{learn_with_progress, LearnSettings, LearnStage, Map};
use sonarmap_core::nav::experiment::classify_all;
use sonarmap_core::report;
use wasm_bindgen::prelude::*;

/// Learn a map from a dataset with a settings object (missing keys take the defaults). Throws
/// with the stage and the reason (an empty dataset, a bad ISODATA parameter, ...).
///
/// `progress(stage, fraction)`, when given, is called as core's learning goes: the stage's name
/// (`PCA`, `scores`, `ISODATA`, `graph`) and the fraction of the whole run done, rising to 1.
#[wasm_bindgen(js_name = learnMap)]
pub fn learn_map(
    dataset: &DatasetHandle,
    settings: JsValue,
    progress: Option<js_sys::Function>,
) -> JsResult<MapHandle> {
    let settings: LearnSettings = if settings.is_undefined() || settings.is_null() {
        LearnSettings::default()
    } else {
        from_plain(&settings, "learning settings")?
    };
    // A throwing callback cannot stop core midway: its first error is thrown at the end.
    let mut failed: Option<JsValue> = None;
    let mut report = |stage: LearnStage, fraction: f64| {
        if let (Some(f), None) = (&progress, &failed) {
            if let Err(e) = f.call2(&JsValue::NULL, &stage.name().into(), &fraction.into()) {
                failed = Some(e);
            }
        }
    };
    let learned = learn_with_progress(&dataset.dataset, &settings, &mut report).js("learning")?;
    if let Some(e) = failed {
        return Err(invalid(format!("progress callback failed: {e:?}")));
    }
    Ok(MapHandle {
        map: learned.map,
        assignments: Some(learned.assignments),
    })
}

/// A learned map (`StateMap` in JS, so it does not shadow the built-in `Map`), with the state of each training sequence when known.
#[wasm_bindgen(js_name = StateMap)]
#[derive(Debug, Clone)]
pub struct MapHandle {
    pub(crate) map: Map,
    pub(crate) assignments: Option<Vec<u32>>,
}

#[wasm_bindgen(js_class = StateMap)]
impl MapHandle {
    /// Parse and check a map file. Throws naming the JSON path or the inconsistency.
    #[wasm_bindgen(js_name = fromJson)]
    pub fn from_json(text: &str) -> JsResult<MapHandle> {
        let map = Map::from_json(text).js("map file")?;
        Ok(MapHandle {
            map,
            assignments: None,
        })
    }

    /// The map file (pretty JSON).
    #[wasm_bindgen(js_name = toJson)]
    pub fn to_json(&self) -> String {
        self.map.to_json()
    }

    /// `{sequences, dims, components, cumulative, states, mean_entropy_bits, normalize}`: the
    /// same keys as `sonarmap learn`.
    pub fn summary(&self) -> JsResult<JsValue> {
        to_plain(&self.map.summary())
    }

    /// The settings the map was learned with (plain object).
    pub fn settings(&self) -> JsResult<JsValue> {
        to_plain(&self.map.settings)
    }

    /// Number of states.
    #[wasm_bindgen(getter, js_name = stateCount)]
    pub fn state_count(&self) -> u32 {
        self.map.states.len() as u32
    }

    /// Number of principal components kept (k).
    #[wasm_bindgen(getter)]
    pub fn components(&self) -> u32 {
        self.map.pca.kept() as u32
    }

    /// Cumulative proportion of variance for 1..=p components.
    pub fn cumulative(&self) -> Vec<f64> {
        self.map.pca.cumulative.clone()
    }

    /// The 80 % line of Fig. 5: the variance threshold, or the cumulative share of a fixed k.
    pub fn threshold(&self) -> f64 {
        report::variance_line(&self.map)
    }

    /// `[{id, members, spread, exemplars}]`, largest state first.
    pub fn states(&self) -> JsResult<JsValue> {
        to_plain(&report::state_rows(&self.map))
    }

    /// Labels of the action table, by id.
    #[wasm_bindgen(js_name = actionLabels)]
    pub fn action_labels(&self) -> Vec<String> {
        self.map
            .layout
            .actions
            .iter()
            .map(|a| a.label.clone())
            .collect()
    }

    /// Every transition with `Pr(s, a, s') >= min_p`: `[{from, action, to, count, p}]`, in
    /// `(from, action, to)` order.
    pub fn edges(&self, min_p: f64) -> JsResult<JsValue> {
        to_plain(&report::edges(&self.map, min_p))
    }

    /// The state of each training sequence, when this map was learned here (`undefined` for a
    /// loaded map file until [`MapHandle::classify_dataset`] fills it).
    pub fn assignments(&self) -> Option<Vec<u32>> {
        self.assignments.clone()
    }

    /// Classify every sequence of `dataset` with this map (nearest state centre), keep the result
    /// as this map's assignments and return it. Throws when the layouts differ.
    #[wasm_bindgen(js_name = classifyDataset)]
    pub fn classify_dataset(&mut self, dataset: &DatasetHandle) -> JsResult<Vec<u32>> {
        let d = &dataset.dataset;
        self.map.check_fits(d).map_err(invalid)?;
        let out = classify_all(&self.map, d).js("classifying")?;
        self.assignments = Some(out.clone());
        Ok(out)
    }

    /// Throws, naming the first difference, when `dataset` does not have this map's layout
    /// (core's `Map::check_fits`).
    #[wasm_bindgen(js_name = checkFits)]
    pub fn check_fits(&self, dataset: &DatasetHandle) -> JsResult<()> {
        self.map.check_fits(&dataset.dataset).map_err(invalid)
    }

    /// Use these per-sequence states (e.g. from the worker that learned the map).
    #[wasm_bindgen(js_name = setAssignments)]
    pub fn set_assignments(&mut self, assignments: Vec<u32>) -> JsResult<()> {
        let n = self.map.states.len() as u32;
        if let Some(bad) = assignments.iter().find(|&&s| s >= n) {
            return Err(invalid(format!(
                "assignment {bad} is not a state of this map ({n} states)"
            )));
        }
        self.assignments = Some(assignments);
        Ok(())
    }

    /// The colour of each state, `[r, g, b, a, ...]` (the same palette as every figure).
    pub fn palette(&self) -> Vec<u8> {
        sonarmap_core::render::scene::state_palette(self.map.states.len())
            .into_iter()
            .flatten()
            .collect()
    }
}
