//! Exploration and datasets: the animated or instant explorer, dataset CSV and ring-log import.

use crate::error::{invalid, JsContext, JsResult};
use crate::world::{from_plain, to_plain, WorldHandle};
use serde::{Deserialize, Serialize};
use sonarmap_core::dataset::{import_ring_log, Dataset, ImportOptions, RangeUnit, SkippedRow};
use sonarmap_core::explore::{ExploreParams, Explorer, RobotConfig};
use sonarmap_core::robot::SonarModel;
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// The page's exploration settings (a plain JS object; every key optional, defaults as
/// `sonarmap explore`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExploreSettings {
    pub sequences: u32,
    pub steps: u32,
    pub step_cm: f64,
    pub episodes: u32,
    pub seed: u64,
    pub sonar: SonarModel,
}

impl Default for ExploreSettings {
    fn default() -> Self {
        let p = ExploreParams::default();
        Self {
            sequences: p.sequences,
            steps: p.steps,
            step_cm: p.step_cm,
            episodes: p.episodes,
            seed: sonarmap_core::DEFAULT_SEED,
            sonar: SonarModel::default(),
        }
    }
}

impl ExploreSettings {
    pub(crate) fn split(&self) -> (RobotConfig, ExploreParams) {
        let config = RobotConfig {
            sonar: self.sonar.clone(),
            ..RobotConfig::default()
        };
        let params = ExploreParams {
            sequences: self.sequences,
            steps: self.steps,
            step_cm: self.step_cm,
            episodes: self.episodes,
            ..ExploreParams::default()
        };
        (config, params)
    }
}

/// A running exploration (`Explorer` in JS).
#[wasm_bindgen(js_name = Explorer)]
#[derive(Debug)]
pub struct ExplorerHandle {
    explorer: Explorer,
}

#[wasm_bindgen(js_class = Explorer)]
impl ExplorerHandle {
    /// Set up a run on `world` with the settings object (see [`ExploreSettings`]). Throws on a bad
    /// setting, naming it.
    #[wasm_bindgen(constructor)]
    pub fn new(world: &WorldHandle, settings: JsValue) -> JsResult<ExplorerHandle> {
        let settings: ExploreSettings = if settings.is_undefined() || settings.is_null() {
            ExploreSettings::default()
        } else {
            from_plain(&settings, "exploration settings")?
        };
        let (config, params) = settings.split();
        let explorer = Explorer::new(Arc::clone(&world.world), config, params, settings.seed)
            .js("exploration")?;
        Ok(ExplorerHandle { explorer })
    }

    /// Record up to `max_sequences` more sequences (each with the turn after it); returns how many
    /// were recorded (0 once done).
    pub fn step(&mut self, max_sequences: u32) -> u32 {
        let mut n = 0;
        while n < max_sequences && self.explorer.step_sequence().is_some() {
            n += 1;
        }
        n
    }

    /// Run to the end, calling `progress(done, total)` every `every` sequences (for the worker).
    #[wasm_bindgen(js_name = runAll)]
    pub fn run_all(&mut self, progress: Option<js_sys::Function>, every: u32) -> JsResult<()> {
        let every = every.max(1);
        let total = self.total();
        while let Some(i) = self.explorer.step_sequence() {
            let done = i as u32 + 1;
            if let Some(f) = &progress {
                if done % every == 0 || done == total {
                    f.call2(&JsValue::NULL, &done.into(), &total.into())
                        .map_err(|e| invalid(format!("progress callback failed: {e:?}")))?;
                }
            }
        }
        Ok(())
    }

    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.explorer.is_done()
    }

    /// Sequences recorded so far.
    #[wasm_bindgen(getter)]
    pub fn recorded(&self) -> u32 {
        self.explorer.dataset().len() as u32
    }

    /// Sequences requested.
    #[wasm_bindgen(getter)]
    pub fn total(&self) -> u32 {
        self.explorer.params().sequences
    }

    /// `[x_cm, y_cm, heading_deg]`.
    pub fn pose(&self) -> Vec<f64> {
        pose_of(&self.explorer)
    }

    /// The latest scan, cm per sensor.
    #[wasm_bindgen(js_name = lastScan)]
    pub fn last_scan(&self) -> Vec<f64> {
        self.explorer.last_scan().to_vec()
    }

    /// The body-centre trail as `[x0, y0, x1, y1, ...]` (NaN pairs separate episodes).
    pub fn trail(&self) -> Vec<f64> {
        trail_of(&self.explorer)
    }

    /// A copy of the dataset recorded so far.
    pub fn dataset(&self) -> DatasetHandle {
        DatasetHandle {
            dataset: self.explorer.dataset().clone(),
        }
    }

    /// The counters `{sequences, snapshots, moves, avoidances, bumps}`.
    pub fn stats(&self) -> JsResult<JsValue> {
        to_plain(&self.explorer.stats())
    }
}

/// An explorer's pose as `[x_cm, y_cm, heading_deg]` (for JS).
pub(crate) fn pose_of(e: &Explorer) -> Vec<f64> {
    let p = e.pose();
    vec![p.x_cm, p.y_cm, p.heading_deg()]
}

/// An explorer's trail as `[x0, y0, x1, y1, ...]` (for JS).
pub(crate) fn trail_of(e: &Explorer) -> Vec<f64> {
    e.trail().iter().flat_map(|p| [p.x, p.y]).collect()
}

impl ExplorerHandle {
    pub(crate) fn inner(&self) -> &Explorer {
        &self.explorer
    }
}

/// A dataset of sonar sequences (`Dataset` in JS).
#[wasm_bindgen(js_name = Dataset)]
#[derive(Debug, Clone)]
pub struct DatasetHandle {
    pub(crate) dataset: Dataset,
}

/// Ring-log import options from the page, with the names and defaults of `sonarmap import`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImportSettings {
    range_columns: String,
    #[serde(default = "default_unit")]
    range_unit: String,
    max_range: f64,
    first_bearing_deg: f64,
    bearing_step_deg: f64,
    action_column: String,
    #[serde(default = "default_steps")]
    steps: u32,
    #[serde(default)]
    stride: Option<u32>,
    #[serde(default)]
    step_cm: f64,
}

fn default_unit() -> String {
    ImportOptions::default().range_unit.as_str().into()
}

fn default_steps() -> u32 {
    ImportOptions::default().steps
}

#[wasm_bindgen(js_class = Dataset)]
impl DatasetHandle {
    /// Parse the dataset CSV (`docs/formats.md`). Throws naming the line and column.
    #[wasm_bindgen(js_name = fromCsv)]
    pub fn from_csv(text: &str) -> JsResult<DatasetHandle> {
        let dataset = Dataset::from_csv(text).js("dataset CSV")?;
        Ok(DatasetHandle { dataset })
    }

    /// Import a raw ring log with the options of `sonarmap import` (`{range_columns, range_unit,
    /// max_range, first_bearing_deg, bearing_step_deg, action_column, steps, stride}`); returns
    /// `{dataset, rows, skipped: [{line, reason}], clamped}`.
    #[wasm_bindgen(js_name = importRingLog)]
    pub fn import_ring_log(text: &str, options: JsValue) -> JsResult<JsValue> {
        let s: ImportSettings = from_plain(&options, "import options")?;
        let unit: RangeUnit = s.range_unit.parse().js("import options")?;
        let opts = ImportOptions {
            range_columns: s.range_columns,
            range_unit: unit,
            max_range: s.max_range,
            first_bearing_deg: s.first_bearing_deg,
            bearing_step_deg: s.bearing_step_deg,
            action_column: s.action_column,
            steps: s.steps,
            stride: s.stride,
            step_cm: s.step_cm,
        };
        let out = import_ring_log(text, &opts).js("ring log")?;
        #[derive(Serialize)]
        struct Report<'a> {
            rows: u32,
            skipped: &'a [SkippedRow],
            clamped: u64,
        }
        let report = Report {
            rows: out.rows,
            skipped: &out.skipped,
            clamped: out.clamped,
        };
        let obj = to_plain(&report)?;
        let handle = DatasetHandle {
            dataset: out.dataset,
        };
        js_sys::Reflect::set(&obj, &"dataset".into(), &handle.into())
            .map_err(|_| invalid("import: cannot build the result object"))?;
        Ok(obj)
    }

    /// The CSV text (lossless).
    #[wasm_bindgen(js_name = toCsv)]
    pub fn to_csv(&self) -> String {
        self.dataset.to_csv()
    }

    /// The CSV text of the sequences from index `from` on (the same header), for saving what
    /// was appended since `from` without writing the whole dataset again.
    #[wasm_bindgen(js_name = tailCsv)]
    pub fn tail_csv(&self, from: u32) -> String {
        self.dataset.filter(|i, _| i >= from as usize).to_csv()
    }

    /// Number of sequences.
    #[wasm_bindgen(getter)]
    pub fn length(&self) -> u32 {
        self.dataset.len() as u32
    }

    /// `{sequences, sensors, steps, dims, step_cm, max_range_cm, bearings_deg, source, episodes,
    /// avoidances, has_poses}`.
    pub fn summary(&self) -> JsResult<JsValue> {
        to_plain(&self.dataset.summary())
    }

    /// The readings of sequence `i` (p values, snapshot-major, cm).
    pub fn sequence(&self, i: u32) -> JsResult<Vec<f64>> {
        let i = i as usize;
        if i >= self.dataset.len() {
            return Err(invalid(format!(
                "sequence {i}: the dataset has {} sequences",
                self.dataset.len()
            )));
        }
        Ok(self.dataset.sequence(i).to_vec())
    }

    /// `[x_cm, y_cm, heading_deg]` where sequence `i` started, when known.
    #[wasm_bindgen(js_name = startPose)]
    pub fn start_pose(&self, i: u32) -> Option<Vec<f64>> {
        let m = self.dataset.meta().get(i as usize)?;
        let p = m.start_pose?;
        Some(vec![p.x_cm, p.y_cm, p.heading_deg()])
    }

    /// Append every sequence of `other` (same layout); throws and keeps this one unchanged
    /// otherwise.
    pub fn append(&mut self, other: &DatasetHandle) -> JsResult<()> {
        self.dataset.append(&other.dataset).js("appending datasets")
    }

    /// A deterministic digest of the readings and actions (FNV-1a over the CSV, core's
    /// `digest::dataset_digest`, as the golden tests), to compare runs.
    pub fn digest(&self) -> String {
        sonarmap_core::digest::dataset_digest(&self.dataset)
    }
}
