//! The browser app end to end in Debian's headless Chromium: it loads with no console errors and
//! draws the world, or without WebAssembly SIMD says so; Explore 3000 sequences + Learn map shows the same numbers as the native
//! `sonarmap run` for the same world and seed (and the very same dataset, byte for byte), again
//! for the same seed; the page keeps animating while the worker learns, with a
//! progress fraction from core that rises to 1; every main view is drawn
//! (screenshots in target/screenshots/, checked non-blank); datasets survive a reload and a broken
//! CSV changes nothing; the world editor round trips. Speed and size are not measured here (that
//! is the bench's job).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { serve, launch, open, idle, shot, startFrames, stopFrames, ROOT, SHOTS } from './helpers.mjs';

const WORLD = 'corridors.json';
const SEED = 7;
const SEQUENCES = 3000;

let server;
before(async () => {
  server = await serve();
});
after(async () => {
  await server.close();
});

/** The native run for the same world and seed: its summary and dataset. */
function nativeRun() {
  const out = mkdtempSync(join(tmpdir(), 'sonarmap-native-'));
  const world = join(ROOT, 'worlds', WORLD);
  const cli = process.env.SONARMAP_CLI;
  const run = (args) => {
    let stdout;
    try {
      stdout = cli
        ? execFileSync(cli, args, { cwd: ROOT, encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] })
        : execFileSync('cargo', ['run', '--quiet', '--release', '-p', 'sonarmap-cli', '--', ...args], {
          cwd: ROOT, encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'],
        });
    } catch (e) {
      throw new Error(`the native reference \`sonarmap ${args[0]}\` failed (is the CLI built and does it have \`${args[0]}\`?): ${e.message}`);
    }
    return JSON.parse(stdout.trim().split('\n').pop());
  };
  const summary = run(['run', '--world', world, '--sequences', String(SEQUENCES), '--seed', String(SEED), '--out', out]);
  return { summary, csv: readFileSync(join(out, 'data.csv'), 'utf8') };
}

test('loads with no console errors and draws the world at once', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    assert.equal(await page.locator('#world-select option').count() >= 4, true, 'bundled worlds listed');
    assert.equal(await page.isDisabled('#navigate'), true);
    assert.equal(await page.isDisabled('#connect'), false, 'Connect robot opens the robot panel');
    const s = await shot(page.locator('#world-canvas'), '01-world-start');
    assert.ok(s.colors > 20 && s.nonBackground > 0.02, `world view looks blank: ${JSON.stringify(s)}`);
    await shot(page.locator('body'), '00-page-start');
    assert.deepEqual(errors, []);

    // A panic in Rust shows its message on the page.
    const thrown = await page.evaluate(() => {
      try {
        window.sonarmap.wasm.__panicForTests('test panic 42');
        return 'no error';
      } catch (e) {
        return String(e);
      }
    });
    assert.notEqual(thrown, 'no error');
    await page.waitForSelector('#panic-message:not([hidden])');
    assert.match(await page.textContent('#panic-message'), /test panic 42/);
  } finally {
    await close();
  }
});

test('a browser without WebAssembly SIMD gets a clear message', async () => {
  const { page, close } = await launch();
  try {
    await page.addInitScript(() => { WebAssembly.validate = () => false; });
    await page.goto(server.url);
    await page.waitForSelector('#message:not([hidden])');
    assert.match(await page.textContent('#message-text'), /could not start: .*WebAssembly SIMD/);
  } finally {
    await close();
  }
});

test('Explore 3000 + Learn map equals the native run, and the page keeps animating', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    await page.selectOption('#world-select', `bundled:${WORLD}`);
    await page.waitForFunction((w) => window.sonarmap.state.worldKey === `bundled:${w}`, WORLD);
    await page.fill('#seed', String(SEED));
    await page.fill('#sequences', String(SEQUENCES));
    await page.check('#speed-instant');
    await page.click('#explore');
    await page.waitForFunction(() => document.body.dataset.busy === 'explore' || window.sonarmap.state.dataset, null, { timeout: 10000 });
    await idle(page);
    assert.equal(await page.getAttribute('#summary-dataset', 'data-sequences'), String(SEQUENCES));
    await shot(page.locator('#world-canvas'), '02-world-explored');

    // Count animation frames on the page while the worker learns.
    await startFrames(page);
    await page.click('#learn');
    await page.waitForFunction(() => document.body.dataset.busy === 'learn' || window.sonarmap.state.map, null, { timeout: 10000 });
    await idle(page);
    const frames = await stopFrames(page);
    const m = await page.evaluate(() => window.sonarmap.metrics);
    assert.ok(frames.n >= Math.max(5, (m.learnMs / 1000) * 10), `the page froze while learning: ${JSON.stringify(frames)} over ${m.learnMs} ms`);
    assert.ok(frames.maxGapMs < 1000, `a frame took ${frames.maxGapMs} ms`);
    // Learn map showed determinate progress from core: fractions that only rise, through the
    // stages, to 1.
    const fractions = m.learnProgress;
    assert.ok(fractions.length >= 5 && new Set(fractions.filter((f) => f > 0 && f < 1)).size >= 3, `too few progress steps: ${JSON.stringify(fractions)}`);
    assert.ok(fractions.every((f, i) => f >= 0 && f <= 1 && (i === 0 || f >= fractions[i - 1])), `progress went back: ${JSON.stringify(fractions)}`);
    assert.equal(fractions[fractions.length - 1], 1, 'progress ends at 1');

    const components = Number(await page.textContent('#summary-components'));
    const states = Number(await page.textContent('#summary-states'));
    const browserCsv = await page.evaluate(() => window.sonarmap.state.datasetCsv);

    // Once more: the same seed gives the same map.
    await page.click('#explore');
    await page.waitForFunction(() => window.sonarmap.state.dataset && !window.sonarmap.state.map && !document.body.dataset.busy, null, { timeout: 300000, polling: 100 });
    await page.click('#learn');
    await page.waitForFunction(() => window.sonarmap.state.map && !document.body.dataset.busy, null, { timeout: 300000, polling: 100 });
    assert.equal(Number(await page.textContent('#summary-states')), states, 'the same seed gives the same map again');

    const native = nativeRun();
    console.log(`# browser: components ${components}, states ${states}; native: components ${native.summary.components}, states ${native.summary.states}`);
    assert.equal(browserCsv === native.csv, true, 'the browser dataset differs from the native one for the same world and seed');
    assert.equal(components, native.summary.components, 'components');
    assert.equal(states, native.summary.states, 'states');

    // The coverage overlay shades the 50 cm cells holding a sequence start: as many as the
    // native dataset's start poses fall in, and the picture changes when it is toggled.
    const cols = native.csv.split('\n').find((l) => l.startsWith('episode,')).split(',');
    const [ix, iy] = [cols.indexOf('x_cm'), cols.indexOf('y_cm')];
    const cells = new Set(native.csv.split('\n').filter((l) => /^\d/.test(l)).map((l) => {
      const f = l.split(',');
      return `${Math.floor(Number(f[ix]) / 50)},${Math.floor(Number(f[iy]) / 50)}`;
    }));
    const before = await page.locator('#world-canvas').screenshot();
    await page.check('#show-coverage');
    await page.waitForFunction(() => /coverage: \d+ cells/.test(document.getElementById('status').textContent));
    const shown = Number((await page.textContent('#status')).match(/coverage: (\d+) cells/)[1]);
    assert.equal(shown, cells.size, 'coverage cells: page against the native dataset');
    await page.waitForTimeout(200);
    await shot(page.locator('#world-canvas'), '02b-world-coverage');
    const after = await page.locator('#world-canvas').screenshot();
    assert.notEqual(Buffer.compare(before, after), 0, 'the coverage overlay changes the picture');
    await page.uncheck('#show-coverage');

    // Every main view, drawn and not blank.
    const views = [
      ['summary', '#tab-summary', '03-summary'],
      ['fig5', '#fig5-canvas', '04-fig5-cumulative'],
      ['fig6', '#fig6-canvas', '05-fig6-components'],
      ['states', '#fig7-canvas', '06-fig7-states'],
      ['fig8', '#fig8-canvas', '07-fig8-transitions'],
      ['graph', '#graph-canvas', '08-graph'],
    ];
    for (const [tab, sel, name] of views) {
      await page.click(`.tabs button[data-tab=${tab}]`);
      const s = await shot(page.locator(sel), name);
      assert.ok(s.colors > 8 && s.nonBackground > 0.01, `${name} looks blank: ${JSON.stringify(s)}`);
    }
    // Hover a state: its exemplars are drawn on the world (Fig. 7 on the world view).
    await page.click('.tabs button[data-tab=states]');
    await page.hover('.state-chip[data-state="3"]');
    await page.waitForTimeout(100);
    await shot(page.locator('#world-canvas'), '09-world-state-exemplars');
    await page.click('.state-chip[data-state="3"]');
    await page.click('.tabs button[data-tab=fig8]');
    assert.match(await page.textContent('#fig8-which'), /states 3/);
    await page.mouse.move(0, 0);
    await shot(page.locator('#world-canvas'), '10-world-by-state');
    await shot(page.locator('body'), '11-page-learned');
    // The README's picture: the trail coloured by state, Fig. 7 of the largest states.
    await page.click('.tabs button[data-tab=states]');
    await page.click('.state-chip[data-state="3"]'); // deselect
    await page.mouse.move(0, 0);
    await page.setViewportSize({ width: 1400, height: 1250 });
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.waitForTimeout(200);
    await page.screenshot({ path: join(SHOTS, '15-readme.png') });

    // A figure downloads as PNG.
    await page.click('.tabs button[data-tab=fig5]');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#tab-fig5 .download-fig')]);
    const png = readFileSync(await dl.path());
    assert.equal(png.subarray(1, 4).toString(), 'PNG');
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('an imported CSV survives a reload; a broken CSV shows an error and keeps it', async () => {
  const { page, errors, close } = await launch();
  const dir = mkdtempSync(join(tmpdir(), 'sonarmap-csv-'));
  try {
    await open(page, server.url);
    // A small dataset made in the page itself (animated exploration of 40 sequences).
    await page.fill('#sequences', '40');
    await page.fill('#per-frame', '1');
    await page.click('#explore');
    await page.waitForFunction(() => window.sonarmap.state.explorer && window.sonarmap.state.explorer.recorded >= 10, null, { timeout: 20000 });
    await page.click('#pause');
    const paused = await page.evaluate(() => window.sonarmap.state.explorer.recorded);
    await page.waitForTimeout(300);
    assert.equal(await page.evaluate(() => window.sonarmap.state.explorer.recorded), paused, 'Pause stops the robot');
    await shot(page.locator('#world-canvas'), '12-world-exploring');
    await page.click('#pause');
    await page.waitForFunction(() => window.sonarmap.state.dataset && window.sonarmap.state.dataset.length === 40, null, { timeout: 60000 });
    await idle(page, 60000);
    const csv = await page.evaluate(() => window.sonarmap.state.datasetCsv);
    const good = join(dir, 'good.csv');
    writeFileSync(good, csv);
    // Start over, then import the file.
    await page.evaluate(() => indexedDB.deleteDatabase('sonarmap'));
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]');
    assert.equal(await page.textContent('#summary-dataset'), 'none');
    await page.setInputFiles('#import-csv', good);
    await page.waitForFunction(() => window.sonarmap.state.dataset && window.sonarmap.state.dataset.length === 40);
    await page.waitForTimeout(200); // IndexedDB write
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]');
    assert.equal(await page.getAttribute('#summary-dataset', 'data-sequences'), '40');
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), csv);

    const broken = join(dir, 'broken.csv');
    const lines = csv.split('\n');
    const row = lines.findIndex((l) => /^\d/.test(l));
    lines[row + 3] = lines[row + 3].replace(/,[^,]*,/, ',not-a-number,');
    writeFileSync(broken, lines.join('\n'));
    await page.setInputFiles('#import-csv', broken);
    await page.waitForSelector('#message:not([hidden])');
    const msg = await page.textContent('#message-text');
    assert.match(msg, /broken\.csv/);
    assert.match(msg, /line \d+/);
    assert.match(msg, /Nothing was changed/);
    await shot(page.locator('body'), '13-broken-csv-message');
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), csv, 'the old dataset is kept');
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]');
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), csv, 'and still saved');
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('world editor: edit, save, reload, same world', async () => {
  const { page, errors, close } = await launch();
  const dir = mkdtempSync(join(tmpdir(), 'sonarmap-world-'));
  try {
    await open(page, server.url);
    await page.selectOption('#world-select', 'bundled:lab.json');
    await page.waitForFunction(() => window.sonarmap.state.world.name === 'lab');
    const before = JSON.parse(await page.evaluate(() => window.sonarmap.state.world.toJson()));
    await page.click('#edit-world');
    const canvas = page.locator('#world-canvas');
    // Find a free spot near the start pose on screen and draw a small square obstacle there.
    const [sx, sy] = await page.evaluate(() => {
      const v = window.sonarmap.view;
      const [x, y] = window.sonarmap.state.world.start();
      const dpr = Math.min(window.devicePixelRatio || 1, 2);
      const p = v.worldToPx(x + 60, y + 60);
      return [p[0] / dpr, p[1] / dpr];
    });
    await page.check('input[name=tool][value=obstacle]');
    const box = await canvas.boundingBox();
    for (const [dx, dy] of [[0, 0], [20, 0], [20, 20], [0, 20]]) {
      await page.mouse.click(box.x + sx + dx, box.y + sy - dy);
    }
    await page.click('#editor-finish');
    await page.fill('#editor-name', 'lab edited');
    await page.dispatchEvent('#editor-name', 'input');
    await page.waitForSelector('#editor-check[data-valid="true"]');
    await shot(canvas, '14-editor');
    await page.click('#editor-apply');
    const edited = JSON.parse(await page.evaluate(() => window.sonarmap.state.world.toJson()));
    assert.equal(edited.name, 'lab edited');
    assert.equal((edited.obstacles || []).length, (before.obstacles || []).length + 1, 'one obstacle more');

    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#export-world')]);
    const saved = readFileSync(await dl.path(), 'utf8');
    assert.deepEqual(JSON.parse(saved), edited, 'the saved file is the edited world');

    await page.waitForTimeout(200);
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]');
    assert.deepEqual(JSON.parse(await page.evaluate(() => window.sonarmap.state.world.toJson())), edited, 'same world after reload');
    assert.equal(await page.inputValue('#world-select'), 'custom');

    // Load the saved file on a fresh start: the same world again; a broken one changes nothing.
    await page.selectOption('#world-select', 'bundled:loop.json');
    await page.waitForFunction(() => window.sonarmap.state.worldKey === 'bundled:loop.json');
    const file = join(dir, 'lab-edited.json');
    writeFileSync(file, saved);
    await page.setInputFiles('#import-world', file);
    await page.waitForFunction(() => window.sonarmap.state.world.name === 'lab edited');
    assert.deepEqual(JSON.parse(await page.evaluate(() => window.sonarmap.state.world.toJson())), edited);
    const bad = join(dir, 'bad.json');
    writeFileSync(bad, saved.replace('"units"', '"colour": 3, "units"'));
    await page.setInputFiles('#import-world', bad);
    await page.waitForSelector('#message:not([hidden])');
    assert.match(await page.textContent('#message-text'), /bad\.json.*colour.*Nothing was changed/s);
    assert.equal(await page.evaluate(() => window.sonarmap.state.world.name), 'lab edited');

    // The edited world can be explored; Stop keeps what was recorded so far.
    await page.fill('#sequences', '1000');
    await page.fill('#per-frame', '1');
    await page.check('input[name=speed][value=animated]');
    await page.click('#explore');
    await page.waitForFunction(() => window.sonarmap.state.explorer && window.sonarmap.state.explorer.recorded >= 5);
    await page.click('#stop');
    await idle(page, 10000);
    const n = await page.evaluate(() => window.sonarmap.state.dataset.length);
    assert.ok(n >= 5 && n < 1000, `stopped after ${n} sequences`);
    assert.match(await page.textContent('#summary-dataset'), /world=lab edited/);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});
