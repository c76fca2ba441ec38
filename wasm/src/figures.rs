//! The paper's figures 5-8 from a map (and its dataset), as canvas pixels or PNG bytes.

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::DatasetHandle;
use crate::learn::MapHandle;
use crate::view::{demultiplied, image_data};
use crate::world::WorldHandle;
use sonarmap_core::render::{Pixmap, RenderError};
use sonarmap_core::report;
use wasm_bindgen::prelude::*;
use web_sys::ImageData;

/// A finished figure (`Figure` in JS): draw it on a canvas of its size, or download its PNG.
#[wasm_bindgen]
#[derive(Debug)]
pub struct Figure {
    pixmap: Pixmap,
}

/// The map's states for `dataset`'s sequences (learned here, or classified after loading).
fn assignments_for<'a>(map: &'a MapHandle, dataset: &DatasetHandle) -> JsResult<&'a [u32]> {
    map.assignments
        .as_deref()
        .filter(|a| a.len() == dataset.dataset.len())
        .ok_or_else(|| invalid("this figure needs the states of the dataset's sequences (learn or load a map for it)"))
}

fn figure(result: Result<Pixmap, RenderError>) -> JsResult<Figure> {
    Ok(Figure {
        pixmap: result.js("figure")?,
    })
}

#[wasm_bindgen]
impl Figure {
    /// Fig. 5: cumulative contribution of the components, the threshold line and k (as
    /// `sonarmap report` draws it).
    pub fn cumulative(map: &MapHandle) -> JsResult<Figure> {
        figure(report::fig5(&map.map))
    }

    /// Fig. 6: the chosen components (0-based, among the k kept) as sensor × time-step maps.
    pub fn components(map: &MapHandle, picks: Vec<u32>) -> JsResult<Figure> {
        let picks: Vec<usize> = picks.into_iter().map(|p| p as usize).collect();
        figure(report::fig6(&map.map, &picks))
    }

    /// Fig. 7: for each chosen state, its sequences on the world (needs a dataset with poses and
    /// the map's assignments for it). With `exemplars_only`, only the state's exemplars.
    pub fn states(
        map: &MapHandle,
        dataset: &DatasetHandle,
        world: &WorldHandle,
        states: Vec<u32>,
        exemplars_only: bool,
    ) -> JsResult<Figure> {
        let d = &dataset.dataset;
        let assignments = assignments_for(map, dataset)?;
        if exemplars_only {
            figure(report::fig7_exemplars(&map.map, d, &world.world, &states))
        } else {
            figure(report::fig7(d, assignments, Some(&world.world), &states))
        }
    }

    /// Fig. 7 without poses: each chosen state's mean sonar ring per snapshot, from its members in
    /// `dataset` (the map's assignments).
    pub fn rings(map: &MapHandle, dataset: &DatasetHandle, states: Vec<u32>) -> JsResult<Figure> {
        let assignments = assignments_for(map, dataset)?;
        figure(report::fig7(&dataset.dataset, assignments, None, &states))
    }

    /// Fig. 8: per-state transition probabilities by action (rows = the actions that occur in the
    /// graph, columns = the next states reached).
    pub fn transitions(map: &MapHandle, states: Vec<u32>) -> JsResult<Figure> {
        let n = map.map.states.len() as u32;
        let states: Vec<u32> = states.into_iter().filter(|&s| s < n).collect();
        figure(report::fig8(&map.map, &states))
    }

    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.pixmap.width()
    }

    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.pixmap.height()
    }

    /// The pixels as `ImageData` (put it on a canvas of `width × height` at 0, 0).
    #[wasm_bindgen(js_name = imageData)]
    pub fn image_data(&self) -> JsResult<ImageData> {
        let data = demultiplied(&self.pixmap);
        image_data(&data, self.pixmap.width(), self.pixmap.height())
    }
}
