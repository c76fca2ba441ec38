//! Every default the page shows, read from core's `Default`s: the page fills its forms from
//! [`defaults`] at start-up (its HTML carries no values of its own), so the page and the command
//! line start from the same numbers.

use crate::error::JsResult;
use crate::explore::ExploreSettings;
use crate::world::to_plain;
use serde::Serialize;
use sonarmap_core::dataset::ImportOptions;
use sonarmap_core::learn::LearnSettings;
use sonarmap_core::nav::TrialParams;
use wasm_bindgen::prelude::*;

/// The ring-log import form (the keys of `Dataset.importRingLog`'s options).
#[derive(Debug, Serialize)]
struct ImportDefaults {
    range_columns: String,
    range_unit: &'static str,
    max_range: f64,
    first_bearing_deg: f64,
    bearing_step_deg: f64,
    action_column: String,
    steps: u32,
    /// `null`: windows start every `steps` rows.
    stride: Option<u32>,
}

impl From<ImportOptions> for ImportDefaults {
    fn from(o: ImportOptions) -> Self {
        Self {
            range_columns: o.range_columns,
            range_unit: o.range_unit.as_str(),
            max_range: o.max_range,
            first_bearing_deg: o.first_bearing_deg,
            bearing_step_deg: o.bearing_step_deg,
            action_column: o.action_column,
            steps: o.steps,
            stride: o.stride,
        }
    }
}

/// The Navigate panel.
#[derive(Debug, Serialize)]
struct NavigateDefaults {
    /// Sequences before a run gives up.
    budget: u32,
}

/// The robot panel.
#[derive(Debug, Serialize)]
struct RobotDefaults {
    /// Sequences to record on the robot.
    sequences: u32,
}

#[derive(Debug, Serialize)]
struct PageDefaults {
    explore: ExploreSettings,
    learn: LearnSettings,
    import: ImportDefaults,
    navigate: NavigateDefaults,
    robot: RobotDefaults,
}

/// `{explore, learn, import, navigate: {budget}, robot: {sequences}}`: the initial value of every
/// setting on the page (`explore` and `learn` are the settings objects `Explorer` and `learnMap`
/// take; `import` the options of `Dataset.importRingLog`).
#[wasm_bindgen]
pub fn defaults() -> JsResult<JsValue> {
    to_plain(&PageDefaults {
        explore: ExploreSettings::default(),
        learn: LearnSettings::default(),
        import: ImportOptions::default().into(),
        navigate: NavigateDefaults {
            budget: TrialParams::default().budget,
        },
        robot: RobotDefaults {
            sequences: sonarmap_core::protocol::host::RobotExploreSettings::default().sequences,
        },
    })
}
