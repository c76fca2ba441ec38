//! Navigation in the page: the simulated robot goes to a goal on the learned map, one sequence
//! per step, localising with a belief over states: core's [`NavRun`] (the same [`Navigator`]
//! as `sonarmap navigate`).
//!
//! A goal is a state of the map (`{state: 12}`) or a point of the world (`{point: [x_cm, y_cm]}`,
//! optional `radius_cm`, default 60): core's [`GoalArea`].
//!
//! [`Navigator`]: sonarmap_core::nav::Navigator

use crate::error::{invalid, JsResult};
use crate::explore::{pose_of, trail_of, DatasetHandle, ExploreSettings};
use crate::learn::MapHandle;
use crate::world::{from_plain, to_plain, WorldHandle};
use serde::Deserialize;
use sonarmap_core::explore::Explorer;
use sonarmap_core::geom::DVec2;
use sonarmap_core::nav::run::{NavRun, RunSettings};
use sonarmap_core::nav::GoalArea;
use std::sync::Arc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

/// What to go to (a plain JS object: `{state: 12}` or `{point: [x_cm, y_cm]}`, optional
/// `radius_cm`, default 60).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalSpec {
    #[serde(default)]
    state: Option<u32>,
    #[serde(default)]
    point: Option<[f64; 2]>,
    #[serde(default = "default_radius")]
    radius_cm: f64,
}

fn default_radius() -> f64 {
    sonarmap_core::nav::area::DEFAULT_DISC_RADIUS_CM
}

impl GoalSpec {
    fn area(&self) -> JsResult<GoalArea> {
        match (self.state, self.point) {
            (Some(s), None) => Ok(GoalArea::State(s)),
            (None, Some([x, y])) => Ok(GoalArea::Disc {
                centre: DVec2::new(x, y),
                radius_cm: self.radius_cm,
            }),
            _ => Err(invalid(
                "navigation goal: give exactly one of {state: id} or {point: [x, y]}",
            )),
        }
    }
}

/// Run options: core's [`RunSettings`] (`{start: [x_cm, y_cm, heading_deg], budget: 100, seed: 1,
/// turn_cost: 6, min_start_distance_cm: 300}`) and `explore`, the page's exploration settings
/// object (sonar model; steps and step length are taken from the dataset the map was learned
/// from). Returns both; `undefined` or `null` gives the defaults.
fn run_options(options: &JsValue) -> JsResult<(RunSettings, ExploreSettings)> {
    if options.is_undefined() || options.is_null() {
        return Ok((RunSettings::default(), ExploreSettings::default()));
    }
    let explore = js_sys::Reflect::get(options, &"explore".into()).unwrap_or(JsValue::UNDEFINED);
    let rest = js_sys::Object::assign(&js_sys::Object::new(), options.unchecked_ref());
    let _ = js_sys::Reflect::delete_property(&rest, &"explore".into());
    let run: RunSettings = from_plain(&rest, "navigation options")?;
    let explore = if explore.is_undefined() || explore.is_null() {
        ExploreSettings::default()
    } else {
        from_plain(&explore, "navigation options: explore")?
    };
    Ok((run, explore))
}

/// A navigation run (`NavRun` in JS).
#[wasm_bindgen(js_name = NavRun)]
#[derive(Debug)]
pub struct NavRunHandle {
    run: NavRun,
}

#[wasm_bindgen(js_class = NavRun)]
impl NavRunHandle {
    /// Set up a run on `world` with `map` (which must carry the assignments of `dataset`, the
    /// data it was learned from), towards `goal`, with `options` (see [`run_options`]). Throws,
    /// naming what is wrong: no assignments, a goal no training sequence reached, a bad option.
    #[wasm_bindgen(constructor)]
    pub fn new(
        world: &WorldHandle,
        map: &MapHandle,
        dataset: &DatasetHandle,
        goal: JsValue,
        options: JsValue,
    ) -> JsResult<NavRunHandle> {
        let goal: GoalSpec = from_plain(&goal, "navigation goal")?;
        let (settings, explore) = run_options(&options)?;
        let assignments = map.assignments.as_deref().ok_or_else(|| {
            invalid(
                "navigation needs the map learned from the current dataset (learn the map again)",
            )
        })?;
        let area = goal.area()?;
        // The robot as in the page's exploration settings.
        let (config, _) = explore.split();
        let run = NavRun::new(
            Arc::clone(&world.world),
            &map.map,
            &dataset.dataset,
            assignments,
            area,
            config,
            &settings,
        )
        .map_err(invalid)?;
        Ok(NavRunHandle { run })
    }

    /// Record one sequence, update the belief, take the planned turn (avoidance may override it).
    /// Returns false when the run was already over.
    pub fn step(&mut self) -> JsResult<bool> {
        self.run
            .step()
            .map_err(|e| invalid(format!("navigation: {e}")))
    }

    /// Whether the goal was reached or the budget spent.
    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.run.is_done()
    }

    /// The run's status (core's `RunStatus`: sequences, reached, believed state, ...).
    pub fn status(&self) -> JsResult<JsValue> {
        to_plain(&self.run.status())
    }

    /// The belief over states.
    pub fn belief(&self) -> Vec<f64> {
        self.run.belief().to_vec()
    }

    /// Each state's mean training start position `[x0, y0, x1, y1, ...]` (NaN when unknown):
    /// where the page draws the belief.
    pub fn centroids(&self) -> Vec<f64> {
        self.run
            .centroids()
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect()
    }

    /// The goal point and radius `[x, y, r]`, or empty for a state goal.
    #[wasm_bindgen(js_name = goalPoint)]
    pub fn goal_point(&self) -> Vec<f64> {
        match self.run.area() {
            GoalArea::Disc { centre, radius_cm } => vec![centre.x, centre.y, *radius_cm],
            _ => Vec::new(),
        }
    }

    /// `[x_cm, y_cm, heading_deg]`.
    pub fn pose(&self) -> Vec<f64> {
        pose_of(self.run.explorer())
    }

    /// The latest scan, cm per sensor.
    #[wasm_bindgen(js_name = lastScan)]
    pub fn last_scan(&self) -> Vec<f64> {
        self.run.explorer().last_scan().to_vec()
    }

    /// The path so far as `[x0, y0, x1, y1, ...]`.
    pub fn trail(&self) -> Vec<f64> {
        trail_of(self.run.explorer())
    }

    /// The number of states of the map.
    #[wasm_bindgen(getter)]
    pub fn states(&self) -> u32 {
        self.run.n_states()
    }
}

impl NavRunHandle {
    pub(crate) fn inner(&self) -> &Explorer {
        self.run.explorer()
    }
}
