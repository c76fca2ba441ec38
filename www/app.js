// sonarmap in the browser: the page's thin JS layer over the wasm bindings (www/pkg/, built by
// `cargo xtask build-web`). Drawing is done by core's tiny-skia renderer (WorldView, Figure); only
// the node-link graph uses Canvas 2D, for its labels. Heavy work (instant exploration, learning)
// runs in worker.js so the page never freezes; the current world, dataset and map live in
// IndexedDB (store.js) and survive a reload.

import init, * as wasm from './pkg/sonarmap_wasm.js';
import * as store from './store.js';
import * as graph from './graph.js';
import { Editor, emptyRoom } from './editor.js';
import { Navigation } from './navigate.js';
import { initRobotPanel } from './robot.js';
import { initPanels } from './panels.js';
import { initFiles } from './files.js';

const $ = (id) => document.getElementById(id);
const t0 = performance.now();

const state = {
  world: null, // wasm World
  worldKey: null, // "bundled:NAME.json" or "custom"
  dataset: null, // wasm Dataset (its CSV text is `state.datasetCsv`, made when first asked for)
  datasetSaved: 0, // sequences of the dataset known to be saved in IndexedDB (in order)
  map: null, // wasm StateMap (with assignments when they belong to the dataset)
  explorer: null, // wasm Explorer while an animated exploration runs
  paused: false,
  busy: null, // 'explore' | 'learn' while the worker works
  editor: null,
  selected: [],
  hover: null,
  figures: {},
  graphLayout: null,
  dirty: true,
  metrics: { firstRenderMs: null, frames: 0 },
};
// The CSV of state.dataset, made lazily (a robot run appends sequence by sequence).
let datasetCsv = null;
Object.defineProperty(state, 'datasetCsv', {
  get() {
    if (datasetCsv === null && state.dataset) datasetCsv = state.dataset.toCsv();
    return datasetCsv;
  },
  enumerable: true,
});
let view = null;
let worker = null;
let compiledModule = null; // the WebAssembly.Module of pkg/, compiled once for page and worker
// Navigate (navigate.js); created in main() once the helpers below exist.
let nav = null;

// ---------------------------------------------------------------- messages and status

function showMessage(text, kind = 'error') {
  const box = $('message');
  delete box.dataset.storage;
  $('message-text').textContent = text;
  box.classList.toggle('info', kind === 'info');
  box.hidden = false;
  box.dataset.kind = kind;
}

let confirming = Promise.resolve();

/** An in-page confirm dialog: resolves true when the user picks `ok`, false for `cancel` or
 * Escape. Dialogs asked for while one is open wait their turn. */
function confirmDialog(text, ok = 'OK', cancel = 'Cancel') {
  const ask = () => new Promise((resolve) => {
    const d = $('confirm');
    $('confirm-text').textContent = text;
    $('confirm-ok').textContent = ok;
    $('confirm-cancel').textContent = cancel;
    d.returnValue = '';
    d.onclose = () => resolve(d.returnValue === 'ok');
    d.showModal();
  });
  confirming = confirming.then(ask);
  return confirming;
}

function hideMessage() {
  $('message').hidden = true;
}

let unsaved = false; // a save failed: what the page shows differs from what a reload brings back

function status(text) {
  $('status').textContent = unsaved ? `${text} · not saved` : text;
}

function errorText(e) {
  return e && e.message ? e.message : String(e);
}

/** A storage problem (store.onProblem): a failed save keeps the data on the page and says so. */
function storageProblem(p) {
  if (p.kind === 'unblocked') {
    if ($('message').dataset.storage === 'blocked') hideMessage();
    return;
  }
  const text = p.kind === 'failed'
    ? `${p.message}. What is on the page is kept here until you close or reload the tab: export it (Dataset CSV, Save map) to keep it.`
    : p.message;
  showMessage(text, p.kind === 'blocked' ? 'info' : 'error');
  $('message').dataset.storage = p.kind;
  document.body.dataset.storage = p.kind;
  if (p.kind === 'failed' && !unsaved) {
    unsaved = true;
    status($('status').textContent);
  }
}

window.addEventListener('error', (e) => showMessage(`Unexpected error: ${errorText(e.error || e.message)}`));
window.addEventListener('unhandledrejection', (e) => showMessage(`Unexpected error: ${errorText(e.reason)}`));

function progress(done, total, label) {
  const wrap = $('progress-wrap');
  const bar = $('progress');
  wrap.hidden = false;
  if (total > 0) {
    bar.max = total;
    bar.value = done;
  } else {
    bar.removeAttribute('value'); // indeterminate
  }
  $('progress-label').textContent = label;
}

function progressDone() {
  $('progress-wrap').hidden = true;
}

// ---------------------------------------------------------------- worker

let nextId = 1;
const pending = new Map();

function startWorker() {
  worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  // The module the page compiled (index.html): a worker instantiates it without compiling again.
  if (compiledModule) worker.postMessage({ type: 'module', module: compiledModule });
  worker.onmessage = (e) => {
    const { id, type } = e.data;
    const job = pending.get(id);
    if (!job) return;
    if (type === 'progress') job.onProgress(e.data);
    else {
      pending.delete(id);
      if (type === 'result') job.resolve(e.data.result);
      else job.reject(new Error(e.data.message));
    }
  };
  worker.onerror = (e) => {
    // A panic in the worker arrives here: fail every waiting job with its message, restart.
    e.preventDefault();
    const msg = e.message || 'the worker stopped';
    for (const job of pending.values()) job.reject(new Error(msg));
    pending.clear();
    worker.terminate();
    startWorker();
  };
}

function request(type, payload, onProgress = () => {}) {
  const id = nextId++;
  return new Promise((resolve, reject) => {
    pending.set(id, { resolve, reject, onProgress });
    worker.postMessage({ id, type, ...payload });
  });
}

// ---------------------------------------------------------------- settings

const num = (id) => Number($(id).value);

function exploreSettings() {
  const sonar = { ...state.defaults.explore.sonar };
  for (const el of document.querySelectorAll('[data-sonar]')) {
    const key = el.dataset.sonar;
    sonar[key] = el.type === 'checkbox' ? el.checked : Number(el.value);
  }
  return {
    sequences: Math.round(num('sequences')),
    steps: Math.round(num('steps')),
    step_cm: num('step-cm'),
    episodes: state.defaults.explore.episodes,
    seed: Math.round(num('seed')),
    sonar,
  };
}

function learnSettings() {
  const s = structuredClone(state.defaults.learn);
  s.normalize = $('normalize').value;
  const v = num('selection-value');
  s.selection = $('selection-kind').value === 'fixed' ? { fixed: Math.round(v) } : { variance: v };
  s.whiten = $('whiten').checked;
  for (const el of document.querySelectorAll('[data-iso]')) s.isodata[el.dataset.iso] = Number(el.value);
  s.smoothing = num('smoothing');
  s.peak_threshold = num('peak-threshold');
  s.exemplars = Math.round(num('exemplars'));
  return s;
}

function fillForms(explore, learn) {
  $('sequences').value = explore.sequences;
  $('steps').value = explore.steps;
  $('step-cm').value = explore.step_cm;
  $('seed').value = explore.seed;
  for (const el of document.querySelectorAll('[data-sonar]')) {
    const v = explore.sonar[el.dataset.sonar];
    if (el.type === 'checkbox') el.checked = !!v;
    else el.value = v;
  }
  for (const el of document.querySelectorAll('[data-iso]')) el.value = learn.isodata[el.dataset.iso];
  $('normalize').value = learn.normalize;
  if ('fixed' in learn.selection) {
    $('selection-kind').value = 'fixed';
    $('selection-value').value = learn.selection.fixed;
  } else {
    $('selection-kind').value = 'variance';
    $('selection-value').value = learn.selection.variance;
  }
  $('whiten').checked = learn.whiten;
  $('smoothing').value = learn.smoothing;
  $('peak-threshold').value = learn.peak_threshold;
  $('exemplars').value = learn.exemplars;
}

/** Fill every form from core's defaults (`wasm.defaults()`); the HTML carries no values. */
function fillDefaults(d) {
  fillForms(d.explore, d.learn);
  for (const el of document.querySelectorAll('[data-ring]')) el.value = d.import[el.dataset.ring] ?? '';
  $('nav-budget').value = d.navigate.budget;
  $('robot-sequences').value = d.robot.sequences;
}

function saveSettings() {
  store.set('settings', {
    explore: exploreSettings(),
    learn: learnSettings(),
    speed: speed(),
    perFrame: num('per-frame'),
  });
}

const speed = () => document.querySelector('input[name=speed]:checked').value;

// ---------------------------------------------------------------- world view

function canvasSize() {
  const canvas = $('world-canvas');
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.max(50, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(50, Math.round(canvas.clientHeight * dpr));
  return { w, h, dpr };
}

function resizeCanvas(fit) {
  const canvas = $('world-canvas');
  const { w, h } = canvasSize();
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    view.resize(w, h);
    if (fit && state.world) view.fit(state.world);
  }
  state.dirty = true;
}

function datasetBelongsToWorld() {
  if (!state.dataset || !state.world) return false;
  const s = state.dataset.summary();
  if (!s.has_poses) return false;
  // Simulated datasets name their world in the source ("simulator world=NAME seed=S").
  const m = /world=(.*) seed=/.exec(s.source);
  return !m || m[1] === state.world.name;
}

function refreshTrail() {
  if (state.explorer) return;
  if (datasetBelongsToWorld()) {
    if (state.map && state.map.assignments()) view.showDatasetStates(state.dataset, state.map);
    else view.showDataset(state.dataset);
  } else {
    view.clearTrail();
  }
  state.dirty = true;
}

function drawWorld() {
  const ctx = $('world-canvas').getContext('2d');
  let image;
  if (state.editor) {
    image = view.renderSpec(state.editor.preview(), new Int32Array(state.editor.selected));
  } else if (state.world) {
    image = view.render(state.world);
  } else {
    return;
  }
  ctx.putImageData(image, 0, 0);
  if (nav && !state.editor) nav.drawOverlay(ctx);
  if (state.metrics.firstRenderMs === null) {
    state.metrics.firstRenderMs = performance.now();
    document.body.dataset.firstRender = String(Math.round(state.metrics.firstRenderMs));
  }
}

function frame() {
  state.metrics.frames++;
  if (nav) nav.frame(performance.now());
  if (state.explorer && !state.paused) {
    const n = state.explorer.step(Math.max(1, num('per-frame')));
    view.showExplorer(state.explorer);
    state.dirty = true;
    const done = state.explorer.recorded;
    progress(done, state.explorer.total, `exploring ${done}/${state.explorer.total}`);
    updateExploreStats(state.explorer.stats());
    if (n === 0 || state.explorer.done) finishAnimatedExplore();
  }
  if (state.dirty) {
    state.dirty = false;
    try {
      drawWorld();
    } catch (e) {
      showMessage(`Drawing the world failed: ${errorText(e)}`);
    }
  }
  requestAnimationFrame(frame);
}

function updateExploreStats(s) {
  $('explore-stats').textContent = s
    ? `${s.sequences} sequences · ${s.snapshots} snapshots · ${s.avoidances} avoidance turns · ${s.bumps} bumps`
    : '';
}

function updateWorldInfo() {
  const w = state.world;
  $('world-info').textContent = w ? `${w.name}${w.description ? ' — ' + w.description : ''}` : '';
}

function showRobotAtStart() {
  const [x, y, h] = state.world.start();
  try {
    view.showRobotAt(state.world, x, y, h, exploreSettings().sonar);
  } catch (e) {
    view.showRobotAt(state.world, x, y, h, null);
  }
  state.dirty = true;
}

// ---------------------------------------------------------------- world selection

async function setWorld(world, key, { persist = true, fit = true } = {}) {
  if (nav) nav.reset();
  if (state.world && state.world !== world) state.world.free();
  state.world = world;
  state.worldKey = key;
  stopAnimatedExplore();
  if (fit) view.fit(world);
  showRobotAtStart();
  refreshTrail();
  updateWorldInfo();
  selectWorldOption(key);
  if (persist) {
    await store.set('world', world.toJson());
    await store.set('worldKey', key);
  }
}

function selectWorldOption(key) {
  const sel = $('world-select');
  let opt = [...sel.options].find((o) => o.value === key);
  if (!opt && key === 'custom') {
    opt = new Option(`(custom) ${state.world.name}`, 'custom');
    sel.add(opt);
  } else if (opt && key === 'custom') {
    opt.text = `(custom) ${state.world.name}`;
  }
  sel.value = key;
}

async function loadBundledWorld(file) {
  const res = await fetch(`pkg/worlds/${file}`);
  if (!res.ok) throw new Error(`cannot fetch ${file}: HTTP ${res.status}`);
  return wasm.World.fromJson(await res.text());
}

// ---------------------------------------------------------------- dataset and map

/** Use `dataset` (its CSV text `csv` when known); saved whole unless `persist` is false. */
async function setDataset(dataset, csv, { persist = true } = {}) {
  if (state.dataset && state.dataset !== dataset) state.dataset.free();
  state.dataset = dataset;
  datasetCsv = csv ?? null;
  state.datasetSaved = persist ? 0 : dataset.length;
  setMap(null, { persist });
  updateDatasetSummary();
  refreshTrail();
  if (persist) await saveDataset();
}

/** Sequences `from..` were appended to the current dataset: show them and save only them. */
async function datasetGrew(from) {
  datasetCsv = null;
  setMap(null);
  updateDatasetSummary();
  refreshTrail();
  await saveDataset(from);
}

/** Save the sequences after `from` as a chunk when everything before is saved, else the whole. */
async function saveDataset(from = 0) {
  const d = state.dataset;
  const n = d.length;
  const ok = from > 0 && state.datasetSaved === from
    ? await store.appendDataset(d.tailCsv(from))
    : await store.setDataset(state.datasetCsv);
  if (ok && state.dataset === d) state.datasetSaved = n;
}

function updateDatasetSummary() {
  const d = state.dataset;
  if (!d) {
    $('summary-dataset').textContent = 'none';
    return;
  }
  const s = d.summary();
  $('summary-dataset').textContent =
    `${s.sequences} sequences of ${s.steps} × ${s.sensors} readings (p = ${s.dims}) · ${s.source}`;
  $('summary-dataset').dataset.sequences = String(s.sequences);
}

function setMap(map, { persist = true } = {}) {
  if (nav) nav.reset();
  if (state.map && state.map !== map) state.map.free();
  state.map = map;
  state.selected = [];
  state.hover = null;
  state.graphLayout = null;
  for (const f of Object.values(state.figures)) f && f.free();
  state.figures = {};
  view.clearHighlight();
  const set = (id, text) => { $(id).textContent = text; };
  if (!map) {
    set('summary-components', '–');
    set('summary-cumulative', '–');
    set('summary-states', '–');
    set('summary-entropy', '–');
    if (persist) store.del('map');
  } else {
    const s = map.summary();
    set('summary-components', String(s.components));
    set('summary-cumulative', `${(100 * s.cumulative).toFixed(1)} % (normalize: ${s.normalize})`);
    set('summary-states', String(s.states));
    set('summary-entropy', `${s.mean_entropy_bits.toFixed(3)} bits`);
    if (persist) store.set('map', map.toJson());
  }
  $('fig6-picks').value = map ? firstK(map) : '1,2,3,4';
  buildStateList();
  refreshTrail();
  renderActiveTab();
  if (nav) nav.refreshButtons();
}

const firstK = (map) => Array.from({ length: Math.min(map.components, 12) }, (_, i) => i + 1).join(',');

/** Adopt a map: its assignments when they belong to the current dataset, else classify it.
 * Throws (changing nothing) when the map does not fit the dataset's layout (core's check). */
function attachMapToDataset(map) {
  if (!state.dataset) return;
  map.checkFits(state.dataset);
  const a = map.assignments();
  if (a && a.length === state.dataset.length) return;
  map.classifyDataset(state.dataset);
}

// ---------------------------------------------------------------- explore

function setBusy(what) {
  state.busy = what;
  document.body.dataset.busy = what || '';
  $('explore').disabled = !!what;
  $('learn').disabled = !!what;
  $('edit-world').disabled = !!what;
  if (nav) nav.refreshButtons();
}

function stopAnimatedExplore() {
  if (state.explorer) {
    state.explorer.free();
    state.explorer = null;
    progressDone();
    setBusy(null);
  }
  $('pause').disabled = true;
  $('stop').disabled = true;
  state.paused = false;
  $('pause').textContent = 'Pause';
}

async function explore() {
  hideMessage();
  if (!state.world || state.busy) return;
  stopAnimatedExplore();
  saveSettings();
  const settings = exploreSettings();
  if (speed() === 'instant') {
    setBusy('explore');
    const started = performance.now();
    progress(0, settings.sequences, 'exploring…');
    try {
      const r = await request('explore', { worldJson: state.world.toJson(), settings }, (p) =>
        progress(p.done, p.total, `exploring ${p.done}/${p.total}`));
      const dataset = wasm.Dataset.fromCsv(r.csv);
      await setDataset(dataset, r.csv);
      view.setTrail(r.trail);
      view.setRobot(r.pose[0], r.pose[1], r.pose[2], new Float64Array(r.scan), settings.sonar);
      refreshTrail();
      // Show the true trail of the run (not only the snapshot positions) right after exploring.
      view.setTrail(r.trail);
      state.dirty = true;
      updateExploreStats(r.stats);
      state.metrics.exploreMs = r.ms;
      state.metrics.exploreWallMs = performance.now() - started;
      status(`explored ${r.stats.sequences} sequences in ${(r.ms / 1000).toFixed(2)} s`);
    } catch (e) {
      showMessage(`Exploration failed: ${errorText(e)}`);
    } finally {
      progressDone();
      setBusy(null);
    }
    return;
  }
  try {
    state.explorer = new wasm.Explorer(state.world, settings);
  } catch (e) {
    showMessage(`Cannot explore: ${errorText(e)}`);
    return;
  }
  setBusy('explore');
  $('pause').disabled = false;
  $('stop').disabled = false;
  state.exploreStarted = performance.now();
  view.clearHighlight();
}

async function finishAnimatedExplore() {
  const e = state.explorer;
  state.explorer = null;
  state.paused = false;
  $('pause').textContent = 'Pause';
  $('pause').disabled = true;
  $('stop').disabled = true;
  progressDone();
  const dataset = e.dataset();
  const trail = e.trail();
  updateExploreStats(e.stats());
  e.free();
  setBusy(null);
  await setDataset(dataset);
  view.setTrail(trail);
  state.dirty = true;
  status(`explored ${dataset.length} sequences`);
}

// ---------------------------------------------------------------- learn

async function learnMap() {
  hideMessage();
  if (state.busy) return;
  if (!state.dataset || state.dataset.length === 0) {
    showMessage('There is no dataset to learn from: explore a world or import a dataset first.');
    return;
  }
  saveSettings();
  setBusy('learn');
  const started = performance.now();
  progress(0, 1, 'learning…');
  // Every fraction shown, for the tests: it only rises, and ends at 1.
  state.metrics.learnProgress = [];
  try {
    const r = await request('learn', { csv: state.datasetCsv, settings: learnSettings() }, (p) => {
      state.metrics.learnProgress.push(p.fraction);
      progress(p.fraction, 1, `learning: ${p.stage} ${Math.round(p.fraction * 100)} %`);
    });
    const map = wasm.StateMap.fromJson(r.mapJson);
    map.setAssignments(r.assignments);
    setMap(map);
    state.metrics.learnMs = r.ms;
    state.metrics.learnWallMs = performance.now() - started;
    const ex = state.metrics.exploreMs;
    $('summary-timing').textContent =
      `learn ${(r.ms / 1000).toFixed(2)} s` + (ex ? ` · explore ${(ex / 1000).toFixed(2)} s` : '');
    status(`learned ${map.stateCount} states on ${map.components} components`);
  } catch (e) {
    showMessage(`Learning failed: ${errorText(e)}. The previous map (if any) is unchanged.`);
  } finally {
    progressDone();
    setBusy(null);
  }
}

// ---------------------------------------------------------------- learning panels (panels.js)

const { showTab, renderActiveTab, buildStateList, selectState } = initPanels({
  wasm, state, num, showMessage, errorText, datasetBelongsToWorld, view: () => view, nav: () => nav,
});

// ---------------------------------------------------------------- files (files.js)

const { download, downloadImage, baseName, importCsv, importRingLog, importMap, importWorld, downloadFigure } = initFiles({
  wasm, state, showMessage, hideMessage, status, errorText, stopAnimatedExplore, setDataset, setMap,
  setWorld, attachMapToDataset,
});

// ---------------------------------------------------------------- editor

function enterEditor() {
  if (state.busy) return;
  stopAnimatedExplore();
  state.editor = new Editor(state.world.spec());
  $('editor-bar').hidden = false;
  $('editor-name').value = state.editor.spec.name;
  $('world-canvas').classList.add('editing');
  $('edit-world').disabled = true;
  document.querySelector('input[name=tool][value=move]').checked = true;
  checkEditor();
}

function leaveEditor() {
  state.editor = null;
  $('editor-bar').hidden = true;
  $('world-canvas').classList.remove('editing');
  $('edit-world').disabled = false;
  state.dirty = true;
}

function checkEditor() {
  const err = wasm.checkWorldSpec(state.editor.spec);
  const el = $('editor-check');
  el.textContent = err ? `not valid yet: ${err}` : 'valid world';
  el.dataset.valid = err ? 'false' : 'true';
  $('editor-apply').disabled = !!err;
  state.dirty = true;
}

async function applyEditor() {
  state.editor.finish();
  state.editor.spec.name = $('editor-name').value.trim() || 'my world';
  let world;
  try {
    world = wasm.World.fromSpec(state.editor.spec);
  } catch (e) {
    showMessage(`This world cannot be used yet: ${errorText(e)}`);
    return;
  }
  leaveEditor();
  await setWorld(world, 'custom', { fit: false });
  status(`using the edited world ${world.name}`);
}

function editorDraw() {
  state.dirty = true;
}

// ---------------------------------------------------------------- pointer: zoom, pan, edit

function setupPointer() {
  const canvas = $('world-canvas');
  let panning = null;
  const pos = (e) => {
    const { dpr } = canvasSize();
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * dpr, (e.clientY - r.top) * dpr];
  };
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const [x, y] = pos(e);
    view.zoom(Math.exp(-e.deltaY * 0.0015), x, y);
    state.dirty = true;
  }, { passive: false });
  let downAt = null;
  canvas.addEventListener('pointerdown', (e) => {
    const [x, y] = pos(e);
    downAt = [x, y];
    canvas.setPointerCapture(e.pointerId);
    if (state.editor && state.editor.pointerDown(view, x, y)) {
      checkEditor();
      return;
    }
    panning = [x, y];
  });
  canvas.addEventListener('pointermove', (e) => {
    const [x, y] = pos(e);
    if (panning) {
      view.pan(x - panning[0], y - panning[1]);
      panning = [x, y];
      state.dirty = true;
    } else if (state.editor && state.editor.pointerMove(view, x, y)) {
      editorDraw();
    }
  });
  const up = () => {
    panning = null;
    if (state.editor && state.editor.pointerUp()) checkEditor();
  };
  canvas.addEventListener('pointerup', (e) => {
    const [x, y] = pos(e);
    // A click (no drag) picks a navigation goal while Navigate waits for one.
    if (downAt && Math.hypot(x - downAt[0], y - downAt[1]) < 5 && !state.editor) {
      const [wx, wy] = view.pxToWorld(x, y);
      if (nav && nav.worldClick(wx, wy)) {
        panning = null;
        return;
      }
    }
    downAt = null;
    up();
  });
  canvas.addEventListener('pointercancel', up);
  canvas.addEventListener('dblclick', () => {
    if (state.editor && state.editor.finish()) checkEditor();
  });
  window.addEventListener('keydown', (e) => {
    if (e.key === 'Escape' && nav && (nav.picking || nav.run)) nav.stop('Navigation cancelled.');
    if (!state.editor) return;
    if (e.key === 'Enter' && state.editor.finish()) checkEditor();
    if (e.key === 'Escape') {
      state.editor.drawing = null;
      state.editor.hover = null;
      checkEditor();
    }
  });
}

// ---------------------------------------------------------------- wiring

function wire() {
  wireRunAndView();
  wireEditor();
  wireFiles();
  wireFigures();
  wireSettings();
  new ResizeObserver(() => resizeCanvas(true)).observe($('canvas-wrap'));
  setupPointer();
}

/** Explore, learn, navigate, pause and stop; the world choice and the view's buttons. */
function wireRunAndView() {
  $('message-close').onclick = hideMessage;
  $('explore').onclick = explore;
  $('learn').onclick = learnMap;
  $('navigate').onclick = () => nav.toggle();
  $('nav-go-state').onclick = () => nav.goToSelectedState();
  $('nav-pause').onclick = () => {
    nav.paused = !nav.paused;
    $('nav-pause').textContent = nav.paused ? 'Resume' : 'Pause';
  };
  $('pause').onclick = () => {
    state.paused = !state.paused;
    $('pause').textContent = state.paused ? 'Resume' : 'Pause';
  };
  $('stop').onclick = () => {
    if (state.explorer) finishAnimatedExplore();
  };
  $('world-select').onchange = async (e) => {
    const key = e.target.value;
    if (key === 'custom') return;
    try {
      await setWorld(await loadBundledWorld(key.replace(/^bundled:/, '')), key);
    } catch (err) {
      showMessage(`Cannot load the world: ${errorText(err)}`);
      selectWorldOption(state.worldKey);
    }
  };
  $('show-regions').onchange = (e) => {
    view.setRegions(e.target.checked);
    state.dirty = true;
  };
  $('show-coverage').onchange = (e) => {
    view.setCoverage(e.target.checked);
    const n = view.coverageCells();
    if (e.target.checked) status(`coverage: ${n} cells of 50 cm hold a sequence start`);
    state.dirty = true;
  };
  $('fit-view').onclick = () => {
    if (state.editor) {
      const s = state.editor.spec;
      const pts = [...s.walls.flat(), ...s.obstacles.flat()];
      if (pts.length) view.fitBox(Math.min(...pts.map((p) => p[0])), Math.min(...pts.map((p) => p[1])), Math.max(...pts.map((p) => p[0])), Math.max(...pts.map((p) => p[1])));
    } else view.fit(state.world);
    state.dirty = true;
  };
  const zoomBy = (f) => {
    view.zoom(f, view.width / 2, view.height / 2);
    state.dirty = true;
  };
  $('zoom-in').onclick = () => zoomBy(1.25);
  $('zoom-out').onclick = () => zoomBy(0.8);
  $('download-world').onclick = () => downloadImage(`${baseName()}-world.png`, view.render(state.world));
}

/** The world editor's buttons, name and tools. */
function wireEditor() {
  $('edit-world').onclick = enterEditor;
  $('editor-apply').onclick = applyEditor;
  $('editor-cancel').onclick = leaveEditor;
  $('editor-finish').onclick = () => {
    if (state.editor.finish()) checkEditor();
  };
  $('editor-new').onclick = () => {
    state.editor = new Editor(emptyRoom($('editor-name').value || 'my room'));
    view.fitBox(0, 0, 600, 400);
    checkEditor();
  };
  $('editor-name').oninput = (e) => {
    if (state.editor) state.editor.spec.name = e.target.value;
  };
  for (const r of document.querySelectorAll('input[name=tool]')) {
    r.onchange = () => {
      state.editor.setTool(r.value);
      checkEditor();
    };
  }
}

/** Imports and exports. */
function wireFiles() {
  $('import-csv').onchange = (e) => importCsv(e.target);
  $('import-map').onchange = (e) => importMap(e.target);
  $('import-world').onchange = (e) => importWorld(e.target);
  $('import-ringlog').onchange = (e) => importRingLog(e.target);
  $('export-csv').onclick = () => {
    if (!state.dataset) return showMessage('There is no dataset to export yet.', 'info');
    download(`${baseName()}-dataset.csv`, state.datasetCsv, 'text/csv');
  };
  $('export-map').onclick = () => {
    if (!state.map) return showMessage('There is no map to save yet.', 'info');
    download(`${baseName()}-map.json`, state.map.toJson(), 'application/json');
  };
  $('export-world').onclick = () => download(`${baseName()}.json`, state.world.toJson(), 'application/json');
}

/** The tabs, the figures' options and downloads, and clicks on the graph. */
function wireFigures() {
  for (const b of document.querySelectorAll('.tabs button')) b.onclick = () => showTab(b.dataset.tab);
  for (const b of document.querySelectorAll('.download-fig')) b.onclick = () => downloadFigure(b.dataset.fig);
  $('fig6-picks').onchange = renderActiveTab;
  $('fig6-first').onclick = () => {
    if (state.map) $('fig6-picks').value = firstK(state.map);
    renderActiveTab();
  };
  $('fig7-exemplars').onchange = renderActiveTab;
  $('graph-min-p').onchange = renderActiveTab;
  $('graph-self').onchange = renderActiveTab;
  $('graph-canvas').addEventListener('click', (e) => {
    if (!state.graphLayout) return;
    const c = $('graph-canvas');
    const r = c.getBoundingClientRect();
    const x = ((e.clientX - r.left) * c.width) / r.width;
    const y = ((e.clientY - r.top) * c.height) / r.height;
    const i = graph.hit(state.graphLayout.pos, state.graphLayout.states, x, y);
    if (i >= 0) selectState(i, e.shiftKey);
  });
}

/** Settings are saved as they change; the robot is redrawn when the sonar changes. */
function wireSettings() {
  for (const el of document.querySelectorAll('#sonar-form input')) {
    el.addEventListener('change', () => {
      if (!state.explorer && !state.busy) showRobotAtStart();
      saveSettings();
    });
  }
  for (const el of document.querySelectorAll('#controls input, #controls select')) el.addEventListener('change', saveSettings);
  $('clear-storage').onclick = async () => {
    if (await store.clear()) showMessage('Saved data forgotten: a reload starts fresh (what is on the page stays until then).', 'info');
  };
}

// Started at once, so the saved state, the world list and the default world arrive while the
// module downloads and compiles: the first render waits for none of them one after the other.
const DEFAULT_WORLD = 'corridors.json';
const early = {
  saved: Promise.all([store.get('settings'), store.get('world'), store.get('worldKey'), store.getDataset(), store.get('map')]),
  worldList: fetch('pkg/worlds/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []),
  defaultWorld: fetch(`pkg/worlds/${DEFAULT_WORLD}`).then((r) => (r.ok ? r.text() : null)).catch(() => null),
};

// The module is built with WebAssembly SIMD (simd128). This tiny module uses it
// (`i32.const 0; i8x16.splat; i8x16.popcnt`): a browser that cannot validate it cannot run the app.
const SIMD_PROBE = new Uint8Array([0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 10, 1, 8, 0, 65, 0, 253, 15, 253, 98, 11]);

async function main() {
  store.onProblem(storageProblem);
  if (!WebAssembly.validate(SIMD_PROBE)) {
    throw new Error('this browser does not support WebAssembly SIMD (simd128), which sonarmap needs: please use a current Chrome, Edge or Firefox, or Safari 16.4 or later');
  }
  // The module compiled by index.html's inline script (or, if that script is missing, fetched here).
  // (If streaming compilation failed, e.g. a server that sends the wrong MIME type, init fetches
  // the file itself and falls back to compiling it whole.)
  compiledModule = await (window.sonarmapModule || Promise.resolve(null)).catch(() => null);
  await init({ module_or_path: compiledModule ?? new URL('./pkg/sonarmap_wasm_bg.wasm', import.meta.url) });
  $('version').textContent = `sonarmap ${wasm.version()}`;
  state.defaults = wasm.defaults();
  fillDefaults(state.defaults);
  view = new wasm.WorldView(100, 100);
  nav = new Navigation({
    $, wasm, state, view: () => view, showMessage, hideMessage, status, errorText, exploreSettings, setBusy,
    markDirty: () => { state.dirty = true; },
  });
  wire();

  // A first visit (nothing saved, by store.js's flag) draws the default world at once; the saved
  // state, empty then, is read while it shows.
  if (!store.maybeSaved()) {
    const text = await early.defaultWorld;
    if (text !== null && !state.world) {
      resizeCanvas(false);
      await setWorld(wasm.World.fromJson(text), `bundled:${DEFAULT_WORLD}`, { persist: false });
      drawWorld();
    }
  }

  const [[saved, savedWorld, savedKey, savedDataset, savedMap], worldList] = await Promise.all([early.saved, early.worldList]);
  const sel = $('world-select');
  for (const f of worldList) sel.add(new Option(f.replace(/\.json$/, ''), `bundled:${f}`));

  if (saved) {
    try {
      fillForms(saved.explore, saved.learn);
      document.querySelector(`input[name=speed][value=${saved.speed}]`).checked = true;
      $('per-frame').value = saved.perFrame;
    } catch (e) {
      console.warn('ignoring saved settings', e);
    }
  }

  resizeCanvas(false);
  let world = null;
  let key = savedKey;
  if (savedWorld) {
    try {
      world = wasm.World.fromJson(savedWorld);
    } catch (e) {
      showMessage(`The saved world could not be read (${errorText(e)}); using a bundled one.`);
    }
  }
  if (!world) {
    const file = worldList.includes(DEFAULT_WORLD) ? DEFAULT_WORLD : worldList[0];
    if (!file) throw new Error('no bundled worlds found (pkg/worlds/index.json): run `cargo xtask build-web`');
    const drawn = state.world && state.worldKey === `bundled:${file}` ? state.world : null;
    const text = drawn || file !== DEFAULT_WORLD ? null : await early.defaultWorld;
    world = drawn || (text !== null ? wasm.World.fromJson(text) : await loadBundledWorld(file));
    key = `bundled:${file}`;
  }
  const saving = setWorld(world, key || 'custom', { persist: !savedWorld });
  // Draw the world now: the first render waits neither for saving it nor for the saved dataset.
  drawWorld();
  await saving;
  requestAnimationFrame(frame);
  // The worker compiles its own copy of the module: start it once the world is on screen.
  startWorker();

  if (savedDataset.csv) await loadSavedDataset(savedDataset);
  if (savedMap) {
    try {
      const map = wasm.StateMap.fromJson(savedMap);
      attachMapToDataset(map);
      setMap(map, { persist: false });
    } catch (e) {
      showMessage(`The saved map could not be used (${errorText(e)}); it was not loaded.`);
    }
  }
  startRobotPanel();
  status(`ready in ${Math.round(performance.now() - t0)} ms`);
  document.body.dataset.ready = '1';
}

/** The saved dataset: its CSV and the chunks appended after it, in order. */
async function loadSavedDataset({ csv, chunks }) {
  let dataset;
  try {
    dataset = wasm.Dataset.fromCsv(csv);
  } catch (e) {
    showMessage(`The saved dataset could not be read (${errorText(e)}); it was not loaded.`);
    return;
  }
  let lost = 0;
  for (const chunk of chunks) {
    try {
      const part = wasm.Dataset.fromCsv(chunk);
      dataset.append(part);
      part.free();
    } catch (e) {
      lost++;
      console.warn('saved sequences', e);
    }
  }
  await setDataset(dataset, chunks.length ? null : csv, { persist: false });
  if (lost) {
    showMessage(`${lost} saved batches of sequences could not be read; the other ${dataset.length} sequences were loaded.`);
    state.datasetSaved = 0; // the next save writes the whole dataset again
  }
}

// ---------------------------------------------------------------- robot panel (robot.js)

function startRobotPanel() {
  state.robot = initRobotPanel({
    wasm,
    getWorld: () => state.world,
    getDataset: () => state.dataset,
    setDataset: (dataset) => setDataset(dataset),
    datasetGrew,
    confirm: confirmDialog,
    showMessage,
    status,
    exploreSettings,
    showRobot: (x, y, headingDeg, readings) => {
      if (state.explorer || state.editor) return;
      view.setRobot(x, y, headingDeg, readings, exploreSettings().sonar);
      state.dirty = true;
    },
  });
}

// For tests and curious users: the state and the timings.
window.sonarmap = { state, wasm, get view() { return view; }, get nav() { return nav; }, metrics: state.metrics };

main().catch((e) => {
  showMessage(`sonarmap could not start: ${errorText(e)}`);
  status('failed to start');
});
