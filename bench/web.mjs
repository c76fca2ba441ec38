// The browser app's speed against native, in Debian's headless Chromium (`cargo xtask bench-web`,
// which checks the module's size first; not run by `cargo xtask test`, since timings on a loaded
// machine are no pass/fail for CI). It prints every figure and exits non-zero when a target is
// missed:
//
// - first render: ms from navigation start to the first drawn world, median of RUNS fresh
//   browser profiles (a first visit: nothing cached), target <= FIRST_RENDER_MS;
// - browser / native time of explore + learn of 3000 sequences on corridors.json with the
//   default settings: the page's own wasm module on the page, against `sonarmap bench
//   --paper-only --repeat 1` (the same core functions in-process, release build), alternated
//   RUNS times so both see the same load; the ratio of the medians, target <= RATIO;
// - also printed: ready ms after `goto` and the frames the page drew while its
//   worker ran Learn map (with that run's worker times).
//
// Environment: SONARMAP_URL (else a Node server over www/), SONARMAP_CLI (the release `sonarmap`),
// CHROMIUM.
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { serve, launch, open, idle, startFrames, stopFrames, ROOT } from '../tests/helpers.mjs';

const RUNS = 5;
const SEQUENCES = 3000;
const WORLD = 'corridors.json';
const FIRST_RENDER_MS = 400;
const RATIO = 1.2;

const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
const fmt = (v) => v.map((x) => x.toFixed(0)).join(', ');

/** One native run of the paper-scale workloads: seconds of explore, learn and both. */
function nativeOnce() {
  const cli = process.env.SONARMAP_CLI || join(ROOT, 'target', 'release', 'sonarmap');
  const out = execFileSync(cli, ['bench', '--paper-only', '--repeat', '1'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
  const j = JSON.parse(out.trim().split('\n').pop());
  return { explore: j.explore_3000 * 1e3, learn: j.learn_3000 * 1e3, both: j.paper_run_3000 * 1e3 };
}

/** One browser run on the open page: ms of explore and learn, and what it found. */
async function browserOnce(page, worldJson) {
  return page.evaluate(({ worldJson, sequences }) => {
    const wasm = window.sonarmap.wasm;
    const t0 = performance.now();
    const world = wasm.World.fromJson(worldJson);
    const explorer = new wasm.Explorer(world, { sequences });
    explorer.runAll(null, sequences);
    const dataset = explorer.dataset();
    const t1 = performance.now();
    const map = wasm.learnMap(dataset, undefined);
    const t2 = performance.now();
    const found = { sequences: dataset.length, components: map.components, states: map.stateCount };
    map.free(); dataset.free(); explorer.free(); world.free();
    return { explore: t1 - t0, learn: t2 - t1, found };
  }, { worldJson, sequences: SEQUENCES });
}

/** Open the page in a fresh profile: ms to the first render after navigation start, and to ready. */
async function firstRenderOnce(url) {
  const { page, errors, close } = await launch();
  try {
    const t = Date.now();
    await open(page, url);
    const ready = Date.now() - t;
    const first = await page.evaluate(() => {
      const nav = performance.getEntriesByType('navigation')[0];
      return window.sonarmap.metrics.firstRenderMs - (nav ? nav.startTime : 0);
    });
    if (errors.length) throw new Error(`the page logged errors: ${errors.join('; ')}`);
    return { first, ready };
  } finally {
    await close();
  }
}

/** Explore and learn through the page's own buttons (the worker): frames drawn meanwhile. */
async function learnFrames(page) {
  await page.selectOption('#world-select', `bundled:${WORLD}`);
  await page.waitForFunction((w) => window.sonarmap.state.worldKey === `bundled:${w}`, WORLD);
  await page.fill('#sequences', String(SEQUENCES));
  await page.check('#speed-instant');
  await page.click('#explore');
  await page.waitForFunction(() => window.sonarmap.state.dataset && !document.body.dataset.busy, null, { timeout: 300000, polling: 50 });
  await startFrames(page);
  const t = Date.now();
  await page.click('#learn');
  await page.waitForFunction(() => document.body.dataset.busy === 'learn' || window.sonarmap.state.map, null, { timeout: 10000 });
  await idle(page);
  const wall = Date.now() - t;
  const frames = await stopFrames(page);
  const m = await page.evaluate(() => window.sonarmap.metrics);
  return { n: frames.n, gap: frames.maxGapMs, wall, exploreMs: m.exploreMs, learnMs: m.learnMs };
}

async function main() {
  const server = await serve();
  const failures = [];
  try {
    const renders = [];
    for (let i = 0; i < RUNS; i++) renders.push(await firstRenderOnce(server.url));
    const first = median(renders.map((r) => r.first));
    console.log(`first render after navigation start: median ${first.toFixed(0)} ms of ${fmt(renders.map((r) => r.first))} (target <= ${FIRST_RENDER_MS})`);
    console.log(`ready after goto: median ${median(renders.map((r) => r.ready)).toFixed(0)} ms of ${fmt(renders.map((r) => r.ready))}`);
    if (!(first <= FIRST_RENDER_MS)) failures.push(`first render ${first.toFixed(0)} ms > ${FIRST_RENDER_MS} ms`);

    const worldJson = readFileSync(join(ROOT, 'worlds', WORLD), 'utf8');
    const { page, errors, close } = await launch();
    try {
      await open(page, server.url);
      const browser = [];
      const native = [];
      for (let i = 0; i < RUNS; i++) {
        native.push(nativeOnce());
        browser.push(await browserOnce(page, worldJson));
      }
      const found = browser.map((b) => JSON.stringify(b.found));
      if (new Set(found).size !== 1) failures.push(`the browser runs differ: ${found.join(' ')}`);
      const b = {
        explore: median(browser.map((r) => r.explore)),
        learn: median(browser.map((r) => r.learn)),
        both: median(browser.map((r) => r.explore + r.learn)),
      };
      const n = {
        explore: median(native.map((r) => r.explore)),
        learn: median(native.map((r) => r.learn)),
        both: median(native.map((r) => r.both)),
      };
      const ratio = b.both / n.both;
      console.log(`browser explore + learn ${SEQUENCES}: median ${b.both.toFixed(0)} ms of ${fmt(browser.map((r) => r.explore + r.learn))} (explore ${b.explore.toFixed(0)}, learn ${b.learn.toFixed(0)}; ${found[0]})`);
      console.log(`native explore + learn ${SEQUENCES}: median ${n.both.toFixed(0)} ms of ${fmt(native.map((r) => r.both))} (explore ${n.explore.toFixed(0)}, learn ${n.learn.toFixed(0)})`);
      console.log(`browser / native: ${ratio.toFixed(2)} (explore ${(b.explore / n.explore).toFixed(2)}, learn ${(b.learn / n.learn).toFixed(2)}; target <= ${RATIO})`);
      if (!(ratio <= RATIO)) failures.push(`browser / native ${ratio.toFixed(2)} > ${RATIO}`);

      const f = await learnFrames(page);
      console.log(`frames during Learn map in the worker: ${f.n} in ${f.wall} ms (longest gap ${f.gap.toFixed(0)} ms; worker explore ${f.exploreMs.toFixed(0)} ms, learn ${f.learnMs.toFixed(0)} ms)`);
      if (errors.length) failures.push(`the page logged errors: ${errors.join('; ')}`);
    } finally {
      await close();
    }
  } finally {
    await server.close();
  }
  if (failures.length) {
    console.error(`bench-web: FAILED: ${failures.join('; ')}`);
    process.exit(1);
  }
  console.log('bench-web: every target met');
}

main().catch((e) => {
  console.error(`bench-web: ${e.stack || e}`);
  process.exit(1);
});
