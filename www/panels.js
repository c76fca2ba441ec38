// The learning panels: the figure tabs (the paper's Figs. 5-8, drawn by core's renderer), the
// list of states (hover and select them) and the node-link graph (graph.js). Moved out of app.js
// unchanged; `app` gives what the page shares.

import * as graph from './graph.js';

// What the page shares, set once by initPanels (the page has one set of panels).
let wasm, state, num, showMessage, errorText, datasetBelongsToWorld, view, nav;
const $ = (id) => document.getElementById(id);

/**
 * Set up the panels. `app` gives {wasm, state, num(id), showMessage(text, kind),
 * errorText(e), datasetBelongsToWorld(), view() (the WorldView), nav() (the Navigation or
 * null)} and the returned functions are the ones the page calls.
 */
export function initPanels(app) {
  ({ wasm, state, num, showMessage, errorText, datasetBelongsToWorld, view, nav } = app);
  return { showTab, renderActiveTab, buildStateList, selectState };
}

function activeTab() {
  const b = document.querySelector('.tabs button[aria-selected=true]');
  return b ? b.dataset.tab : 'summary';
}

function showTab(name) {
  for (const b of document.querySelectorAll('.tabs button')) b.setAttribute('aria-selected', String(b.dataset.tab === name));
  for (const p of document.querySelectorAll('.tab-panel')) p.hidden = p.id !== `tab-${name}`;
  renderActiveTab();
}

function putNote(canvas, text) {
  const ctx = canvas.getContext('2d');
  canvas.width = 640;
  canvas.height = 60;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = '#666';
  ctx.font = '14px system-ui, sans-serif';
  ctx.fillText(text, 10, 35);
}

function putFigure(canvasId, key, make, needsDataset = false) {
  const canvas = $(canvasId);
  const ctx = canvas.getContext('2d');
  if (!state.map) {
    putNote(canvas, 'No map yet: explore, then "Learn map".');
    return;
  }
  const a = state.map.assignments();
  if (needsDataset && !(state.dataset && a && a.length === state.dataset.length)) {
    putNote(canvas, 'This figure needs the dataset the map was learned from (explore or import it).');
    return;
  }
  try {
    if (state.figures[key]) state.figures[key].free();
    const fig = make();
    state.figures[key] = fig;
    canvas.width = fig.width;
    canvas.height = fig.height;
    ctx.putImageData(fig.imageData(), 0, 0);
  } catch (e) {
    showMessage(`Drawing ${key} failed: ${errorText(e)}`);
  }
}

function chosenStates(max) {
  if (state.selected.length) return state.selected.slice(0, max);
  const n = state.map ? state.map.stateCount : 0;
  return Array.from({ length: Math.min(n, max) }, (_, i) => i);
}

function renderActiveTab() {
  const tab = activeTab();
  const map = state.map;
  if (tab === 'fig5') putFigure('fig5-canvas', 'fig5', () => wasm.Figure.cumulative(map));
  if (tab === 'fig6') {
    const picks = $('fig6-picks').value.split(',').map((s) => Number(s.trim()) - 1).filter((v) => Number.isInteger(v) && v >= 0);
    putFigure('fig6-canvas', 'fig6', () => wasm.Figure.components(map, new Uint32Array(picks)));
  }
  if (tab === 'states') {
    const states = new Uint32Array(chosenStates(6));
    const withPoses = state.dataset && datasetBelongsToWorld();
    putFigure('fig7-canvas', 'fig7', () => (withPoses
      ? wasm.Figure.states(map, state.dataset, state.world, states, $('fig7-exemplars').checked)
      : wasm.Figure.rings(map, state.dataset, states)), true);
  }
  if (tab === 'fig8') {
    const states = chosenStates(3);
    $('fig8-which').textContent = map ? `states ${states.join(', ')} (select states in the Fig. 7 tab)` : '';
    putFigure('fig8-canvas', 'fig8', () => wasm.Figure.transitions(map, new Uint32Array(states)));
  }
  if (tab === 'graph') drawGraph();
}

function buildStateList() {
  const list = $('state-list');
  list.textContent = '';
  if (!state.map) return;
  const states = state.map.states();
  const pal = state.map.palette();
  for (const s of states) {
    const chip = document.createElement('span');
    chip.className = 'state-chip';
    chip.dataset.state = String(s.id);
    chip.title = `state ${s.id}: ${s.members} sequences, spread ${s.spread.toFixed(2)}`;
    const sw = document.createElement('span');
    sw.className = 'swatch';
    sw.style.background = `rgb(${pal[4 * s.id]},${pal[4 * s.id + 1]},${pal[4 * s.id + 2]})`;
    chip.append(sw, `${s.id} · ${s.members}`);
    chip.addEventListener('mouseenter', () => hoverState(s.id));
    chip.addEventListener('mouseleave', () => hoverState(null));
    chip.addEventListener('click', (e) => selectState(s.id, e.shiftKey));
    list.append(chip);
  }
}

function highlightStates() {
  const ids = state.hover !== null ? [state.hover] : state.selected;
  view().clearHighlight();
  if (!state.map || !state.dataset || !datasetBelongsToWorld() || ids.length === 0) {
    state.dirty = true;
    return;
  }
  const states = state.map.states();
  const pal = state.map.palette();
  // One colour per call: highlight the last id on top.
  const id = ids[ids.length - 1];
  const exemplars = ids.flatMap((i) => states[i].exemplars);
  view().highlight(state.dataset, new Uint32Array(exemplars), new Uint8Array([pal[4 * id], pal[4 * id + 1], pal[4 * id + 2], 255]));
  state.dirty = true;
}

function hoverState(id) {
  state.hover = id;
  highlightStates();
}

function selectState(id, add) {
  if (add) {
    const i = state.selected.indexOf(id);
    if (i >= 0) state.selected.splice(i, 1);
    else state.selected.push(id);
  } else {
    state.selected = state.selected.length === 1 && state.selected[0] === id ? [] : [id];
  }
  for (const c of document.querySelectorAll('.state-chip')) c.classList.toggle('selected', state.selected.includes(Number(c.dataset.state)));
  if (nav()) nav().refreshButtons();
  highlightStates();
  renderActiveTab();
}

function drawGraph() {
  const canvas = $('graph-canvas');
  const ctx = canvas.getContext('2d');
  if (!state.map) {
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = '#666';
    ctx.font = '14px system-ui, sans-serif';
    ctx.fillText('No map yet: explore, then "Learn map".', 10, 35);
    return;
  }
  const minP = num('graph-min-p');
  const key = `${minP}|${$('graph-self').checked}`;
  if (!state.graphLayout || state.graphLayout.key !== key) {
    const states = state.map.states();
    const edges = graph.collapse(state.map.edges(minP), $('graph-self').checked);
    const pos = graph.layout(states.length, edges, canvas.width, canvas.height);
    state.graphLayout = { key, states, edges, pos, palette: state.map.palette(), actionLabels: state.map.actionLabels() };
  }
  graph.draw(ctx, { ...state.graphLayout, selected: state.selected });
}
