// Files: downloads, and importing a CSV dataset, a ring log, a map or a world from the file
// inputs, with a clear message (and nothing changed) when a file is malformed, holds no sequence
// or (a map) does not fit the dataset on the page; `app` gives what the page shares.

// What the page shares, set once by initFiles.
let wasm, state, showMessage, hideMessage, status, errorText, stopAnimatedExplore, setDataset, setMap;
let setWorld, attachMapToDataset;
const $ = (id) => document.getElementById(id);

/**
 * Set up the file functions. `app` gives {wasm, state, showMessage(text, kind), hideMessage(),
 * status(text), errorText(e), stopAnimatedExplore(), setDataset(dataset, csv), setMap(map),
 * setWorld(world, key), attachMapToDataset(map)}.
 */
export function initFiles(app) {
  ({
    wasm, state, showMessage, hideMessage, status, errorText, stopAnimatedExplore, setDataset, setMap,
    setWorld, attachMapToDataset,
  } = app);
  return { download, downloadImage, baseName, importCsv, importRingLog, importMap, importWorld, downloadFigure };
}

/** Download an `ImageData` as a PNG file, encoded by the browser's canvas. */
function downloadImage(name, image) {
  const canvas = document.createElement('canvas');
  canvas.width = image.width;
  canvas.height = image.height;
  canvas.getContext('2d').putImageData(image, 0, 0);
  canvas.toBlob((b) => download(name, b), 'image/png');
}

function download(name, data, type) {
  const blob = data instanceof Blob ? data : new Blob([data], { type });
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

const baseName = () => (state.world ? state.world.name.replace(/[^\w.-]+/g, '_') : 'sonarmap');

async function readFile(input) {
  const file = input.files && input.files[0];
  input.value = '';
  if (!file) return null;
  return { name: file.name, text: await file.text() };
}

async function importCsv(input) {
  const f = await readFile(input);
  if (!f) return;
  let dataset;
  try {
    dataset = wasm.Dataset.fromCsv(f.text);
  } catch (e) {
    showMessage(`Could not read ${f.name}: ${errorText(e)}. Nothing was changed.`);
    return;
  }
  if (dataset.length === 0) {
    dataset.free();
    showMessage(`${f.name} has a header but no sequences, so it was not imported. Nothing was changed.`);
    return;
  }
  hideMessage();
  stopAnimatedExplore();
  await setDataset(dataset, f.text);
  status(`imported ${dataset.length} sequences from ${f.name}`);
}

async function importRingLog(input) {
  const f = await readFile(input);
  if (!f) return;
  const opts = {};
  for (const el of document.querySelectorAll('[data-ring]')) {
    const k = el.dataset.ring;
    if (el.type === 'number') {
      if (el.value !== '') opts[k] = Number(el.value);
    } else {
      opts[k] = el.value;
    }
  }
  let out;
  try {
    out = wasm.Dataset.importRingLog(f.text, opts);
  } catch (e) {
    showMessage(`Could not import ${f.name}: ${errorText(e)}. Nothing was changed.`);
    return;
  }
  if (out.dataset.length === 0) {
    const usable = out.rows - out.skipped.length;
    const steps = opts.steps ?? state.defaults.import.steps;
    out.dataset.free();
    showMessage(`${f.name} gives no sequence: it has ${usable} usable rows, fewer than the ${steps} snapshots of one sequence (steps). Nothing was changed.`);
    return;
  }
  stopAnimatedExplore();
  await setDataset(out.dataset);
  const skipped = out.skipped.length
    ? ` ${out.skipped.length} rows skipped (first: line ${out.skipped[0].line}: ${out.skipped[0].reason}).`
    : '';
  showMessage(`Imported ${out.dataset.length} sequences from ${out.rows} rows of ${f.name}; ${out.clamped} readings clamped to the maximum range.${skipped}`, 'info');
}

async function importMap(input) {
  const f = await readFile(input);
  if (!f) return;
  let map;
  try {
    map = wasm.StateMap.fromJson(f.text);
  } catch (e) {
    showMessage(`Could not read ${f.name}: ${errorText(e)}. Nothing was changed.`);
    return;
  }
  try {
    attachMapToDataset(map);
  } catch (e) {
    map.free();
    showMessage(`Could not use ${f.name}: ${errorText(e)} (${state.dataset.length} sequences). Nothing was changed.`);
    return;
  }
  hideMessage();
  setMap(map);
  status(`loaded map ${f.name}: ${map.stateCount} states`);
}

async function importWorld(input) {
  const f = await readFile(input);
  if (!f) return;
  let world;
  try {
    world = wasm.World.fromJson(f.text);
  } catch (e) {
    showMessage(`Could not read ${f.name}: ${errorText(e)}. Nothing was changed.`);
    return;
  }
  hideMessage();
  await setWorld(world, 'custom');
  status(`loaded world ${world.name}`);
}

function downloadFigure(which) {
  if (which === 'graph') {
    $('graph-canvas').toBlob((b) => download(`${baseName()}-graph.png`, b));
    return;
  }
  const fig = state.figures[which];
  if (!fig) {
    showMessage('Nothing to download yet: learn a map first.', 'info');
    return;
  }
  downloadImage(`${baseName()}-${which}.png`, fig.imageData());
}
