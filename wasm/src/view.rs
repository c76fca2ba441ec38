//! The world view on a canvas: the same tiny-skia renderer as `sonarmap render`, redrawn every
//! animation frame into one reused pixmap, with zoom and pan.

use crate::error::{invalid, JsContext, JsResult};
use crate::explore::{DatasetHandle, ExplorerHandle};
use crate::learn::MapHandle;
use crate::navigate::NavRunHandle;
use crate::world::{from_plain, WorldHandle};
use sonarmap_core::explore::metrics::Cell;
use sonarmap_core::explore::{Explorer, RobotConfig};
use sonarmap_core::geom::DVec2;
use sonarmap_core::render::draw;
use sonarmap_core::render::editor::{draw_spec, Selected};
use sonarmap_core::render::scene::{self, View};
use sonarmap_core::render::world_view::{
    coverage_cells, dataset_trail, dataset_trail_by_state, draw_world_into, fit_world,
    RobotPicture, WorldOverlay,
};
use sonarmap_core::render::{new_pixmap, Pixmap, Rgba};
use sonarmap_core::robot::Pose;
use sonarmap_core::world::WorldSpec;
use wasm_bindgen::prelude::*;
use wasm_bindgen::Clamped;
use web_sys::ImageData;

/// The trail's colour while sequences are highlighted on it.
const DIMMED_TRAIL: Rgba = [210, 210, 210, 255];

/// The world picture of the page (`WorldView` in JS).
#[wasm_bindgen]
#[derive(Debug)]
pub struct WorldView {
    view: View,
    pixmap: Option<Pixmap>,
    trail: Vec<DVec2>,
    trail_colors: Option<Vec<Rgba>>,
    robot: Option<RobotPicture>,
    highlight: Vec<(DVec2, f64)>,
    highlight_color: Rgba,
    highlight_len_cm: f64,
    regions: bool,
    /// Whether the coverage overlay is on, and the cells of the trail's sequence starts.
    coverage: bool,
    cells: Vec<Cell>,
}

#[wasm_bindgen]
impl WorldView {
    /// A view of `width × height` pixels (call [`WorldView::fit`] to frame a world).
    #[wasm_bindgen(constructor)]
    pub fn new(width_px: u32, height_px: u32) -> WorldView {
        WorldView {
            view: View::fit(
                DVec2::splat(-100.0),
                DVec2::splat(100.0),
                width_px.max(1),
                height_px.max(1),
                16.0,
            ),
            pixmap: None,
            trail: Vec::new(),
            trail_colors: None,
            robot: None,
            highlight: Vec::new(),
            highlight_color: draw::RED,
            highlight_len_cm: 60.0,
            regions: false,
            coverage: false,
            cells: Vec::new(),
        }
    }

    /// Change the pixel size, keeping the centre and scale.
    pub fn resize(&mut self, width_px: u32, height_px: u32) {
        self.view.width_px = width_px.max(1);
        self.view.height_px = height_px.max(1);
    }

    /// Frame the whole world.
    pub fn fit(&mut self, world: &WorldHandle) {
        self.view = fit_world(&world.world, self.view.width_px, self.view.height_px);
    }

    /// Frame the box `[min_x, min_y, max_x, max_y]` (cm).
    #[wasm_bindgen(js_name = fitBox)]
    pub fn fit_box(&mut self, min_x: f64, min_y: f64, max_x: f64, max_y: f64) {
        self.view = View::fit(
            DVec2::new(min_x, min_y),
            DVec2::new(max_x, max_y),
            self.view.width_px,
            self.view.height_px,
            16.0,
        );
    }

    /// Zoom by `factor` (> 1 zooms in) keeping the world point under pixel `(x, y)` in place.
    pub fn zoom(&mut self, factor: f64, x_px: f64, y_px: f64) {
        self.view.zoom_at(factor, DVec2::new(x_px, y_px));
    }

    /// Move the picture by `(dx, dy)` pixels (drag).
    pub fn pan(&mut self, dx_px: f64, dy_px: f64) {
        self.view.pan_px(dx_px, dy_px);
    }

    #[wasm_bindgen(getter, js_name = cmPerPx)]
    pub fn cm_per_px(&self) -> f64 {
        self.view.cm_per_px
    }

    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.view.width_px
    }

    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.view.height_px
    }

    /// The world point `[x_cm, y_cm]` under pixel `(x, y)`.
    #[wasm_bindgen(js_name = pxToWorld)]
    pub fn px_to_world(&self, x_px: f64, y_px: f64) -> Vec<f64> {
        let p = self.view.px_to_world(DVec2::new(x_px, y_px));
        vec![p.x, p.y]
    }

    /// The pixel `[x, y]` of world point `(x_cm, y_cm)`.
    #[wasm_bindgen(js_name = worldToPx)]
    pub fn world_to_px(&self, x_cm: f64, y_cm: f64) -> Vec<f64> {
        let p = self.view.world_to_px(DVec2::new(x_cm, y_cm));
        vec![p.x, p.y]
    }

    /// Show a running exploration: its trail, the robot and its latest scan.
    #[wasm_bindgen(js_name = showExplorer)]
    pub fn show_explorer(&mut self, explorer: &ExplorerHandle) {
        self.show_running(explorer.inner());
    }

    /// Show a navigation run like an exploration: its path, the robot and its latest scan.
    #[wasm_bindgen(js_name = showNavRun)]
    pub fn show_nav_run(&mut self, run: &NavRunHandle) {
        self.show_running(run.inner());
    }

    /// Show the robot at `[x, y, heading_deg]` with a noiseless scan of `world` (default sonar
    /// model, or the `sonar` object of the exploration settings).
    #[wasm_bindgen(js_name = showRobotAt)]
    pub fn show_robot_at(
        &mut self,
        world: &WorldHandle,
        x_cm: f64,
        y_cm: f64,
        heading_deg: f64,
        sonar: JsValue,
    ) -> JsResult<()> {
        let mut config = RobotConfig::default();
        if !(sonar.is_undefined() || sonar.is_null()) {
            config.sonar = from_plain(&sonar, "sonar settings")?;
            config.sonar.validate().js("sonar settings")?;
        }
        let pose = Pose::new(x_cm, y_cm, heading_deg.to_radians());
        self.robot = Some(RobotPicture::scanning(&world.world, pose, &config));
        Ok(())
    }

    /// The robot at `[x, y, heading_deg]` with given readings (the end of an exploration done in
    /// the worker, a replay, a real robot); `sonar` as in [`WorldView::show_robot_at`].
    #[wasm_bindgen(js_name = setRobot)]
    pub fn set_robot(
        &mut self,
        x_cm: f64,
        y_cm: f64,
        heading_deg: f64,
        readings_cm: Vec<f64>,
        sonar: JsValue,
    ) -> JsResult<()> {
        let mut config = RobotConfig::default();
        if !(sonar.is_undefined() || sonar.is_null()) {
            config.sonar = from_plain(&sonar, "sonar settings")?;
        }
        let pose = Pose::new(x_cm, y_cm, heading_deg.to_radians());
        self.robot = Some(RobotPicture::of_config(pose, readings_cm, &config));
        Ok(())
    }

    /// Show a trail given as `[x0, y0, x1, y1, ...]` (NaN pairs break it), uncoloured.
    #[wasm_bindgen(js_name = setTrail)]
    pub fn set_trail(&mut self, xy: Vec<f64>) {
        self.trail = xy.chunks_exact(2).map(|p| DVec2::new(p[0], p[1])).collect();
        self.trail_colors = None;
    }

    #[wasm_bindgen(js_name = clearRobot)]
    pub fn clear_robot(&mut self) {
        self.robot = None;
    }

    /// Show a dataset's trajectory (its sequences' snapshot positions).
    #[wasm_bindgen(js_name = showDataset)]
    pub fn show_dataset(&mut self, dataset: &DatasetHandle) {
        self.dataset_trail(dataset, None);
    }

    /// [`WorldView::show_dataset`] coloured by the states of `map` (when it holds assignments for
    /// this dataset).
    #[wasm_bindgen(js_name = showDatasetStates)]
    pub fn show_dataset_states(&mut self, dataset: &DatasetHandle, map: &MapHandle) {
        self.dataset_trail(dataset, Some(map));
    }

    #[wasm_bindgen(js_name = clearTrail)]
    pub fn clear_trail(&mut self) {
        self.trail.clear();
        self.trail_colors = None;
        self.cells.clear();
    }

    /// Mark sequences of `dataset` on the world (Fig. 7 on the world view): a dot at each start
    /// and its straight path, in colour `[r, g, b, a]`.
    pub fn highlight(&mut self, dataset: &DatasetHandle, ids: Vec<u32>, rgba: Vec<u8>) {
        let d = &dataset.dataset;
        self.highlight = d.start_rays(&ids);
        self.highlight_len_cm = d.sequence_length_cm();
        if let [r, g, b, a] = rgba[..] {
            self.highlight_color = [r, g, b, a];
        }
    }

    #[wasm_bindgen(js_name = clearHighlight)]
    pub fn clear_highlight(&mut self) {
        self.highlight.clear();
    }

    /// Draw the labelled ground-truth regions.
    #[wasm_bindgen(js_name = setRegions)]
    pub fn set_regions(&mut self, on: bool) {
        self.regions = on;
    }

    /// Shade the 50 cm cells holding a sequence start of the shown dataset or exploration.
    #[wasm_bindgen(js_name = setCoverage)]
    pub fn set_coverage(&mut self, on: bool) {
        self.coverage = on;
    }

    /// How many cells the coverage overlay shades (whether or not it is on).
    #[wasm_bindgen(js_name = coverageCells)]
    pub fn coverage_cells(&self) -> u32 {
        self.cells.len() as u32
    }

    /// Draw the world and everything shown on it; returns the `ImageData` to put on the canvas
    /// at (0, 0).
    pub fn render(&mut self, world: &WorldHandle) -> JsResult<ImageData> {
        let pixmap = self.draw(world)?;
        image_data(pixmap.data(), pixmap.width(), pixmap.height())
    }

    /// The editor's picture (returned as `ImageData`) of a raw world spec object (not necessarily
    /// valid yet): walls, obstacles, the start pose and a handle on every vertex; `selected` is
    /// `[]` or `[kind, i, j]` (kind 0 = wall vertex, 1 = obstacle vertex, 2 = start) drawn
    /// highlighted.
    #[wasm_bindgen(js_name = renderSpec)]
    pub fn render_spec(&mut self, spec: JsValue, selected: Vec<i32>) -> JsResult<ImageData> {
        let spec: WorldSpec = from_plain(&spec, "world spec")?;
        let selected = match selected[..] {
            [k, i, j] => Selected::from_triple(k, i, j),
            _ => None,
        };
        let view = self.view;
        let pixmap = self.pixmap_sized()?;
        draw_spec(pixmap, &view, &spec, selected);
        image_data(pixmap.data(), pixmap.width(), pixmap.height())
    }
}

impl WorldView {
    /// A simulated robot on the move: its trail, the robot and its latest scan.
    fn show_running(&mut self, e: &Explorer) {
        self.trail.clear();
        self.trail.extend_from_slice(e.trail());
        self.trail_colors = None;
        self.cells = coverage_cells(e.dataset());
        self.robot = Some(RobotPicture::of_config(
            e.pose(),
            e.last_scan().to_vec(),
            e.config(),
        ));
    }

    fn dataset_trail(&mut self, dataset: &DatasetHandle, map: Option<&MapHandle>) {
        let d = &dataset.dataset;
        self.cells = coverage_cells(d);
        let by_state = map.and_then(|m| {
            let a = m.assignments.as_deref()?;
            dataset_trail_by_state(d, a, m.map.states.len())
        });
        (self.trail, self.trail_colors) = match by_state {
            Some((points, colors)) => (points, Some(colors)),
            None => (dataset_trail(d), None),
        };
    }

    fn pixmap_sized(&mut self) -> JsResult<&mut Pixmap> {
        let (w, h) = (self.view.width_px, self.view.height_px);
        let stale = self
            .pixmap
            .as_ref()
            .is_none_or(|p| p.width() != w || p.height() != h);
        if stale {
            self.pixmap = Some(new_pixmap(w, h, draw::WHITE).js("world view")?);
        }
        self.pixmap
            .as_mut()
            .ok_or_else(|| invalid("world view: no pixmap"))
    }

    fn draw(&mut self, world: &WorldHandle) -> JsResult<&Pixmap> {
        self.pixmap_sized()?;
        let mut pixmap = self
            .pixmap
            .take()
            .ok_or_else(|| invalid("world view: no pixmap"))?;
        // While sequences are highlighted the trail steps back in light grey.
        let dimmed = (!self.highlight.is_empty()).then(|| vec![DIMMED_TRAIL; self.trail.len()]);
        let overlay = WorldOverlay {
            trail: &self.trail,
            trail_colors: dimmed.as_deref().or(self.trail_colors.as_deref()),
            robot: self.robot.as_ref().map(RobotPicture::overlay),
            regions: self.regions,
            coverage: if self.coverage { &self.cells } else { &[] },
        };
        draw_world_into(&mut pixmap, &world.world, &self.view, &overlay);
        if !self.highlight.is_empty() {
            scene::draw_sequences(
                &mut pixmap,
                &self.view,
                &self.highlight,
                self.highlight_len_cm,
                self.highlight_color,
            );
        }
        Ok(self.pixmap.insert(pixmap))
    }
}

/// Canvas `ImageData` from straight-alpha RGBA bytes. A pixmap drawn on an opaque white
/// background can pass its premultiplied data as is (premultiplied equals straight when every
/// pixel is opaque); others go through [`demultiplied`] first.
pub(crate) fn image_data(rgba: &[u8], width: u32, height: u32) -> JsResult<ImageData> {
    ImageData::new_with_u8_clamped_array_and_sh(Clamped(rgba), width, height)
        .map_err(|e| invalid(format!("canvas: {e:?}")))
}

/// Straight-alpha RGBA bytes of a pixmap (for canvas `ImageData` of pictures with transparency).
pub(crate) fn demultiplied(pixmap: &Pixmap) -> Vec<u8> {
    pixmap
        .pixels()
        .iter()
        .flat_map(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue(), c.alpha()]
        })
        .collect()
}
