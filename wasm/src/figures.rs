//! The paper's figures 5-8 from a map (and its dataset), as canvas pixels or PNG bytes.

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::DatasetHandle;
use crate::learn::{threshold_of, transition_panel, MapHandle};
use crate::view::{demultiplied, image_data};
use crate::world::WorldHandle;
use sonarmap_core::geom::DVec2;
use sonarmap_core::render::figures::{
    fig5_cumulative, fig6_components, fig8_transitions, ring_pattern,
};
use sonarmap_core::render::scene::fig7_states;
use sonarmap_core::render::{encode_png, Pixmap, RenderError};
use wasm_bindgen::prelude::*;
use web_sys::ImageData;

/// A finished figure (`Figure` in JS): draw it on a canvas of its size, or download its PNG.
#[wasm_bindgen]
#[derive(Debug)]
pub struct Figure {
    pixmap: Pixmap,
}

fn figure(result: Result<Pixmap, RenderError>) -> JsResult<Figure> {
    Ok(Figure {
        pixmap: result.js("figure")?,
    })
}

#[wasm_bindgen]
impl Figure {
    /// Fig. 5: cumulative contribution of the components, the threshold line and k.
    pub fn cumulative(map: &MapHandle) -> JsResult<Figure> {
        let m = &map.map;
        figure(fig5_cumulative(
            &m.pca.cumulative,
            threshold_of(m),
            m.pca.kept(),
        ))
    }

    /// Fig. 6: the chosen components (0-based) as sensor × time-step maps.
    pub fn components(map: &MapHandle, picks: Vec<u32>) -> JsResult<Figure> {
        let m = &map.map;
        let picks: Vec<usize> = picks.into_iter().map(|p| p as usize).collect();
        figure(fig6_components(
            &m.pca.components,
            &picks,
            m.layout.bearings_deg.len(),
            m.layout.steps as usize,
            &m.layout.bearings_deg,
        ))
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
        let m = &map.map;
        let d = &dataset.dataset;
        let assignments = map
            .assignments
            .as_ref()
            .filter(|a| a.len() == d.len())
            .ok_or_else(|| invalid("Fig. 7 needs the states of this dataset's sequences"))?;
        let start = |i: usize| {
            d.meta()
                .get(i)
                .and_then(|meta| meta.start_pose)
                .map(|p| (p.position(), p.heading_rad))
        };
        let panels: Vec<(String, Vec<(DVec2, f64)>)> = states
            .iter()
            .filter_map(|&s| m.states.get(s as usize))
            .map(|st| {
                let starts: Vec<(DVec2, f64)> = if exemplars_only {
                    st.exemplars
                        .iter()
                        .filter_map(|&i| start(i as usize))
                        .collect()
                } else {
                    assignments
                        .iter()
                        .enumerate()
                        .filter(|(_, &a)| a == st.id)
                        .filter_map(|(i, _)| start(i))
                        .collect()
                };
                (format!("state {}", st.id), starts)
            })
            .collect();
        let w = &world.world;
        figure(fig7_states(
            &w.walls,
            &w.obstacles,
            &panels,
            f64::from(d.steps.saturating_sub(1)) * d.step_cm,
        ))
    }

    /// Fig. 7 without poses: each chosen state's mean sonar ring per snapshot, from its members in
    /// `dataset` (the map's assignments).
    pub fn rings(map: &MapHandle, dataset: &DatasetHandle, states: Vec<u32>) -> JsResult<Figure> {
        let d = &dataset.dataset;
        let assignments = map
            .assignments
            .as_ref()
            .filter(|a| a.len() == d.len())
            .ok_or_else(|| invalid("the ring figure needs the states of this dataset"))?;
        let (r, steps) = (d.sensors(), d.steps as usize);
        let panels: Vec<(String, Vec<Vec<f64>>)> = states
            .iter()
            .map(|&s| {
                let mut sum = vec![0.0; r * steps];
                let mut n = 0.0;
                for (i, _) in assignments.iter().enumerate().filter(|(_, &a)| a == s) {
                    for (acc, v) in sum.iter_mut().zip(d.sequence(i)) {
                        *acc += v;
                    }
                    n += 1.0;
                }
                let mean: Vec<Vec<f64>> = (0..steps)
                    .map(|t| {
                        (0..r)
                            .map(|k| if n > 0.0 { sum[t * r + k] / n } else { 0.0 })
                            .collect()
                    })
                    .collect();
                (format!("state {s}"), mean)
            })
            .collect();
        figure(ring_pattern(&panels, &d.bearings_deg, d.max_range_cm))
    }

    /// Fig. 8: per-state transition probabilities by action (rows = actions, columns = the most
    /// likely next states).
    pub fn transitions(map: &MapHandle, states: Vec<u32>) -> JsResult<Figure> {
        let m = &map.map;
        let panels: Vec<_> = states
            .iter()
            .filter(|&&s| (s as usize) < m.states.len())
            .map(|&s| transition_panel(m, s, 10))
            .collect();
        figure(fig8_transitions(&panels))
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

    /// PNG bytes (for "download figure").
    pub fn png(&self) -> JsResult<Vec<u8>> {
        encode_png(&self.pixmap).js("PNG")
    }
}
