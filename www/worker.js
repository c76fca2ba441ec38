// The Web Worker that does the heavy work off the page's thread: instant exploration and learning.
// Messages in: {id, type: 'explore', worldJson, settings} | {id, type: 'learn', csv, settings}.
// Messages out: {id, type: 'progress', done, total, stage} (exploring) | {id, type: 'progress',
// stage, fraction} (learning: core's stages, fraction of the whole run in [0, 1]) |
// {id, type: 'result', result} | {id, type: 'error', message}.
// The page's first message is {type: 'module', module}: the WebAssembly.Module it compiled, so
// the worker instantiates it instead of fetching and compiling the file again.
import init, { World, Explorer, Dataset, learnMap } from './pkg/sonarmap_wasm.js';

let ready = null;

function explore(id, { worldJson, settings }) {
  const t0 = performance.now();
  const world = World.fromJson(worldJson);
  const explorer = new Explorer(world, settings);
  const every = Math.max(1, Math.floor(explorer.total / 100));
  explorer.runAll((done, total) => postMessage({ id, type: 'progress', done, total, stage: 'exploring' }), every);
  const dataset = explorer.dataset();
  const trail = new Float64Array(explorer.trail());
  const result = {
    csv: dataset.toCsv(),
    trail,
    pose: Array.from(explorer.pose()),
    scan: Array.from(explorer.lastScan()),
    stats: explorer.stats(),
    ms: performance.now() - t0,
  };
  dataset.free(); explorer.free(); world.free();
  postMessage({ id, type: 'result', result }, [trail.buffer]);
}

function learn(id, { csv, settings }) {
  const t0 = performance.now();
  postMessage({ id, type: 'progress', stage: 'reading the dataset', fraction: 0 });
  const dataset = Dataset.fromCsv(csv);
  const parsedMs = performance.now() - t0;
  const t1 = performance.now();
  const map = learnMap(dataset, settings, (stage, fraction) => postMessage({ id, type: 'progress', stage, fraction }));
  const learnMs = performance.now() - t1;
  const assignments = new Uint32Array(map.assignments());
  const result = { mapJson: map.toJson(), assignments, ms: learnMs, parseMs: parsedMs };
  map.free(); dataset.free();
  postMessage({ id, type: 'result', result }, [assignments.buffer]);
}

onmessage = async (e) => {
  const { id, type } = e.data;
  if (type === 'module') {
    ready = init({ module_or_path: e.data.module });
    return;
  }
  try {
    if (!ready) ready = init();
    await ready;
    if (type === 'explore') explore(id, e.data);
    else if (type === 'learn') learn(id, e.data);
    else throw new Error(`unknown request ${type}`);
  } catch (err) {
    postMessage({ id, type: 'error', message: String(err && err.message ? err.message : err) });
  }
};
