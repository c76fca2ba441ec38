//! Nothing lost in the page, end to end in headless Chromium: a save that fails (IndexedDB's
//! `put` throws QuotaExceededError) is shown in the page while the data stays usable; robot
//! sequences of another layout replace the dataset only after the in-page dialog says so, and a
//! header-only CSV or a ring log too short for one sequence is refused, the dataset and its map
//! kept; a robot run saves each new batch of sequences as a chunk and a reload reassembles the very
//! same CSV; a version-1 database, written exactly as the store before version 2 wrote it, is
//! upgraded with the world, dataset, map and settings restored; a map of another layout is
//! refused; the ring says "connected, no scan yet" between Connect and the first scan.
//! Screenshots of the dialog and of the failed-save message go to target/screenshots/.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { serve, launch, open, idle, shot } from './helpers.mjs';

let server;
before(async () => {
  server = await serve();
});
after(async () => {
  await server.close();
});

const count = (page) => page.evaluate(() => (window.sonarmap.state.dataset ? window.sonarmap.state.dataset.length : 0));
const digest = (page) => page.evaluate(() => window.sonarmap.state.dataset.digest());
const csvRows = (csv) => csv.split('\n').filter((l) => /^\d/.test(l)).length;

async function reload(page) {
  await page.reload();
  await page.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
}

/** An instant exploration of `n` sequences of `steps` snapshots. */
async function exploreInstant(page, n, { steps = 4, seed = 7 } = {}) {
  await page.fill('#sequences', String(n));
  await page.fill('#steps', String(steps));
  await page.fill('#seed', String(seed));
  await page.check('#speed-instant');
  await page.click('#explore');
  await page.waitForFunction(([k, m]) => {
    const d = window.sonarmap.state.dataset;
    return d && d.length === k && d.summary().steps === m && !document.body.dataset.busy;
  }, [n, steps], { timeout: 60000 });
}

async function learn(page) {
  await page.click('#learn');
  await page.waitForFunction(() => /^\d+$/.test(document.getElementById('summary-states').textContent), null, { timeout: 120000 });
  await idle(page);
  return Number(await page.textContent('#summary-states'));
}

/** Everything in the app's database, read in the page: version, stores, state keys, chunks. */
const readDb = (page) => page.evaluate(() => new Promise((resolve, reject) => {
  const req = indexedDB.open('sonarmap');
  req.onerror = () => reject(req.error);
  req.onsuccess = () => {
    const db = req.result;
    const names = [...db.objectStoreNames];
    const out = { version: db.version, stores: names, state: {}, chunks: null };
    const t = db.transaction(names, 'readonly');
    const s = t.objectStore('state');
    const keys = s.getAllKeys();
    const values = s.getAll();
    t.oncomplete = () => {
      keys.result.forEach((k, i) => { out.state[k] = values.result[i]; });
      db.close();
      resolve(out);
    };
    t.onerror = () => reject(t.error);
    if (names.includes('dataset-chunks')) {
      const c = t.objectStore('dataset-chunks').getAll();
      c.onsuccess = () => { out.chunks = c.result; };
    }
  };
}));

/** Connect the virtual robot at 20× and record `n` sequences on it. */
async function robotExplore(page, n) {
  await page.click('#connect');
  await page.waitForSelector('#robot-panel:not([hidden])');
  await page.selectOption('#robot-port', 'virtual');
  await page.selectOption('#robot-speed', '20');
  await page.click('#robot-connect');
  await page.waitForSelector('#robot-hello[data-version="2"]', { timeout: 20000 });
  await page.fill('#robot-sequences', String(n));
  await page.click('#robot-explore');
}

async function download(page, button) {
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click(button)]);
  return readFileSync(await dl.path(), 'utf8');
}

/** Runs in the page before its scripts: IndexedDB's put throws QuotaExceededError while
 * sessionStorage.quota is '1' (as Chromium's does when the origin's quota is used up). */
function quotaExceeded() {
  const put = IDBObjectStore.prototype.put;
  IDBObjectStore.prototype.put = function (...args) {
    if (sessionStorage.getItem('quota') === '1') {
      window.failedPuts = (window.failedPuts || 0) + 1;
      throw new DOMException('The quota has been exceeded.', 'QuotaExceededError');
    }
    return put.apply(this, args);
  };
}

test('a failed save is shown in the page and the data stays usable', async () => {
  const { context, page, errors, close } = await launch();
  try {
    await context.addInitScript(quotaExceeded);
    await open(page, server.url);
    await exploreInstant(page, 100, { seed: 3 });
    await learn(page);
    const savedDigest = await digest(page);
    assert.equal(await page.isHidden('#message'), true);

    // The quota is used up: a new exploration cannot be saved.
    await page.evaluate(() => sessionStorage.setItem('quota', '1'));
    await exploreInstant(page, 150, { seed: 4 });
    await page.waitForSelector('#message:not([hidden])');
    const msg = await page.textContent('#message-text');
    assert.match(msg, /^Saving the dataset failed \(QuotaExceededError: The quota has been exceeded\.\)/);
    assert.match(msg, /kept here until you close or reload the tab: export it/);
    assert.equal(await page.getAttribute('#message', 'data-kind'), 'error');
    assert.match(await page.textContent('#status'), /· not saved$/);
    assert.ok(await page.evaluate(() => window.failedPuts) >= 1);
    const s = await shot(page.locator('#message'), 'save-failed-message');
    assert.ok(s.colors > 10 && s.nonBackground > 0.02, `the message looks blank: ${JSON.stringify(s)}`);
    await page.screenshot({ path: s.path.replace(/message\.png$/, 'page.png') });

    // The dataset is on the page and works: shown, learnt from, exported.
    assert.equal(await page.getAttribute('#summary-dataset', 'data-sequences'), '150');
    const states = await learn(page);
    assert.ok(states >= 1);
    assert.match(await page.textContent('#message-text'), /^Saving the map failed \(QuotaExceededError/);
    const csv = await download(page, '#export-csv');
    assert.equal(csvRows(csv), 150);
    assert.equal(csv, await page.evaluate(() => window.sonarmap.state.datasetCsv));

    // The failed write changed nothing saved: a reload brings back the dataset saved before.
    await page.evaluate(() => sessionStorage.setItem('quota', '0'));
    await reload(page);
    assert.equal(await count(page), 100);
    assert.equal(await digest(page), savedDigest);
    assert.equal(await page.isHidden('#message'), true);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('robot sequences of another layout replace the dataset only when the user says so', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    await exploreInstant(page, 200, { steps: 4 });
    const states = await learn(page);
    const before = await digest(page);
    const mapJson = await page.evaluate(() => window.sonarmap.state.map.toJson());

    // The robot records 3-snapshot sequences: they do not fit the 4-step dataset.
    await page.fill('#steps', '3');
    await page.dispatchEvent('#steps', 'change');
    await robotExplore(page, 4);
    await page.waitForSelector('#confirm[open]', { timeout: 30000 });
    const text = await page.textContent('#confirm-text');
    assert.match(text, /The robot's sequences \(12 sonars × 3 steps of 20 cm, range 250 cm\) do not fit the dataset on the page \(200 sequences, 12 sonars × 4 steps/);
    assert.match(text, /Replace that dataset, and the map learned from it/);
    assert.equal(await page.textContent('#confirm-ok'), 'Replace the dataset');
    assert.equal(await page.textContent('#confirm-cancel'), 'Keep the dataset');
    const d = await shot(page.locator('#confirm'), 'confirm-dialog');
    assert.ok(d.colors > 10 && d.nonBackground > 0.03, `the dialog looks blank: ${JSON.stringify(d)}`);
    await page.screenshot({ path: d.path.replace(/dialog\.png$/, 'page.png') });
    // Nothing is replaced while the question is open.
    assert.equal(await digest(page), before);

    await page.click('#confirm-cancel');
    await page.waitForSelector('#robot-panel[data-held="1"]');
    await page.waitForSelector('#robot-panel[data-exploring="0"]', { timeout: 20000 });
    await page.evaluate(() => window.sonarmap.state.robot.idle());
    // The run is stopped if it was still going when the user answered (a 4-sequence run at 20x
    // may already have ended).
    assert.match(await page.textContent('#message-text'), /^The dataset on the page is kept(, and the robot's run was stopped)?\. The robot's \d+ sequences wait, not saved/);
    assert.equal(await digest(page), before);
    assert.equal(await page.textContent('#summary-states'), String(states));
    assert.equal(await page.evaluate(() => window.sonarmap.state.map.toJson()), mapJson);
    await page.waitForTimeout(300); // a late save would land now
    const db = await readDb(page);
    assert.equal(db.state.map, mapJson, 'the saved map is kept');
    assert.equal(csvRows(db.state.dataset) + db.chunks.reduce((n, c) => n + csvRows(c), 0), 200);

    // Explore on the robot again asks again; Replace gives the robot's sequences, the map goes.
    await page.click('#robot-explore');
    await page.waitForSelector('#confirm[open]');
    await page.click('#confirm-ok');
    await page.waitForFunction(() => window.sonarmap.state.dataset.summary().steps === 3, null, { timeout: 20000 });
    assert.equal(await page.textContent('#summary-states'), '–');
    await page.click('#robot-stop');
    await page.waitForSelector('#robot-panel[data-exploring="0"]', { timeout: 20000 });
    await page.evaluate(() => window.sonarmap.state.robot.idle());
    const robotCsv = await page.evaluate(() => window.sonarmap.state.datasetCsv);
    await reload(page);
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), robotCsv);
    assert.equal(await page.evaluate(() => window.sonarmap.state.map), null);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('a header-only CSV and a ring log too short for one sequence are refused; the dataset and map stay', async () => {
  const { page, errors, close } = await launch();
  const dir = mkdtempSync(join(tmpdir(), 'sonarmap-refused-'));
  try {
    await open(page, server.url);
    await exploreInstant(page, 200);
    const states = await learn(page);
    const before = await digest(page);
    const mapJson = await page.evaluate(() => window.sonarmap.state.map.toJson());
    const kept = async (what) => {
      assert.equal(await digest(page), before, `${what}: the dataset is kept`);
      assert.equal(await page.textContent('#summary-states'), String(states), `${what}: the map is kept`);
      const db = await readDb(page);
      assert.equal(db.state.map, mapJson, `${what}: the saved map is kept`);
      assert.equal(db.state.dataset, await page.evaluate(() => window.sonarmap.state.datasetCsv), `${what}: the saved dataset is kept`);
    };

    const headerOnly = join(dir, 'header-only.csv');
    const csv = await page.evaluate(() => window.sonarmap.state.datasetCsv);
    writeFileSync(headerOnly, csv.split('\n').slice(0, 2).join('\n') + '\n');
    await page.setInputFiles('#import-csv', headerOnly);
    await page.waitForSelector('#message:not([hidden])');
    assert.equal(await page.textContent('#message-text'), 'header-only.csv has a header but no sequences, so it was not imported. Nothing was changed.');
    await page.waitForTimeout(200);
    await kept('header-only CSV');

    // The UCI layout (the import defaults): 24 ranges in metres and OUTPUT; 3 rows, 4 per sequence.
    const cols = Array.from({ length: 24 }, (_, i) => `S${i + 1}`);
    const row = (k) => [...cols.map((_, i) => (0.5 + 0.1 * ((i + k) % 7)).toFixed(3)), 'Move-Forward'].join(',');
    const short = join(dir, 'short-log.csv');
    writeFileSync(short, [[...cols, 'OUTPUT'].join(','), row(0), row(1), row(2)].join('\n') + '\n');
    await page.setInputFiles('#import-ringlog', short);
    await page.waitForFunction(() => /short-log/.test(document.getElementById('message-text').textContent));
    assert.equal(await page.textContent('#message-text'), 'short-log.csv gives no sequence: it has 3 usable rows, fewer than the 4 snapshots of one sequence (steps). Nothing was changed.');
    await page.waitForTimeout(200);
    await kept('short ring log');
    await reload(page);
    assert.equal(await digest(page), before);
    assert.equal(await page.textContent('#summary-states'), String(states));
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('a robot run saves each new batch as a chunk, and a reload reassembles the same CSV', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    await exploreInstant(page, 30);
    const base = await page.evaluate(() => window.sonarmap.state.datasetCsv);
    await robotExplore(page, 6);
    await page.waitForFunction(() => document.getElementById('robot-panel').dataset.exploring === '0'
      && window.sonarmap.state.dataset.length >= 36, null, { timeout: 60000 });
    await page.evaluate(() => window.sonarmap.state.robot.idle());
    assert.equal(await count(page), 36);
    const csv = await page.evaluate(() => window.sonarmap.state.datasetCsv);
    const sum = await digest(page);
    assert.ok(csv.startsWith(base.slice(0, base.lastIndexOf('\n', base.length - 2))), 'the robot appended to the explored dataset');

    // The saved dataset was not written again: the 6 robot sequences are in chunks after it.
    const db = await readDb(page);
    assert.equal(db.version, 2);
    assert.equal(db.state.dataset, base);
    assert.ok(db.chunks.length >= 2, `${db.chunks.length} chunks`);
    assert.equal(db.chunks.reduce((n, c) => n + csvRows(c), 0), 6);
    const header = base.split('\n').slice(0, 2).join('\n');
    for (const c of db.chunks) assert.ok(c.startsWith(header), 'each chunk carries the dataset header');

    await reload(page);
    assert.equal(await count(page), 36);
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), csv);
    assert.equal(await digest(page), sum);
    assert.equal(await download(page, '#export-csv'), csv);
    // Learn works on the reassembled dataset, and a new whole dataset drops the chunks.
    assert.ok(await learn(page) >= 1);
    await exploreInstant(page, 20, { seed: 9 });
    await page.waitForTimeout(200);
    const after = await readDb(page);
    assert.deepEqual(after.chunks, []);
    assert.equal(csvRows(after.state.dataset), 20);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

/** Runs on a same-origin page that is not the app: writes the database exactly as the store of
 * version 1 did (one object store `state`, string keys), from a world, dataset and map made with
 * the wasm module; resolves to what was written. */
async function writeVersion1() {
  const mod = await import(new URL('pkg/sonarmap_wasm.js', location.href).href);
  await mod.default();
  const d = mod.defaults();
  const spec = JSON.parse(await (await fetch('pkg/worlds/lab.json')).text());
  spec.name = 'migrated lab';
  const world = mod.World.fromJson(JSON.stringify(spec));
  const explore = { ...d.explore, seed: 23, sequences: 300 };
  const explorer = new mod.Explorer(world, explore);
  explorer.runAll(() => {}, 1000);
  const dataset = explorer.dataset();
  const map = mod.learnMap(dataset, d.learn);
  const out = {
    settings: { explore, learn: d.learn, speed: 'instant', perFrame: 9 },
    world: world.toJson(),
    worldKey: 'custom',
    dataset: dataset.toCsv(),
    map: map.toJson(),
  };
  const states = map.stateCount;
  await new Promise((resolve, reject) => {
    const req = indexedDB.open('sonarmap', 1);
    req.onupgradeneeded = () => req.result.createObjectStore('state');
    req.onerror = () => reject(req.error);
    req.onsuccess = () => {
      const db = req.result;
      const t = db.transaction('state', 'readwrite');
      for (const [k, v] of Object.entries(out)) t.objectStore('state').put(v, k);
      t.oncomplete = () => { db.close(); resolve(); };
      t.onerror = () => reject(t.error);
    };
  });
  return { ...out, states };
}

test('a version-1 database is upgraded to version 2 with world, dataset, map and settings restored', async () => {
  const { page, errors, close } = await launch();
  try {
    // A page of the origin that does not run the app (its favicon request would be a 404).
    await page.route('**/favicon.ico', (r) => r.fulfill({ status: 204, body: '' }));
    await page.goto(`${server.url}style.css`);
    const v1 = await page.evaluate(writeVersion1);
    assert.equal(csvRows(v1.dataset), 300);
    const db1 = await readDb(page);
    assert.equal(db1.version, 1);
    assert.deepEqual(db1.stores, ['state']);

    await open(page, server.url);
    assert.equal(await page.evaluate(() => window.sonarmap.state.world.toJson()), v1.world);
    assert.equal(await page.inputValue('#world-select'), 'custom');
    assert.match(await page.textContent('#world-select option[value="custom"]'), /migrated lab/);
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), v1.dataset);
    assert.equal(await page.getAttribute('#summary-dataset', 'data-sequences'), '300');
    assert.equal(await page.evaluate(() => window.sonarmap.state.map.toJson()), v1.map);
    assert.equal(await page.textContent('#summary-states'), String(v1.states));
    assert.equal(await page.inputValue('#seed'), '23');
    assert.equal(await page.inputValue('#per-frame'), '9');
    assert.equal(await page.isChecked('#speed-instant'), true);
    assert.equal(await page.isHidden('#message'), true);

    const db2 = await readDb(page);
    assert.equal(db2.version, 2);
    assert.deepEqual(db2.stores.sort(), ['dataset-chunks', 'state']);
    assert.deepEqual(db2.chunks, []);
    assert.equal(db2.state.dataset, v1.dataset);
    assert.equal(db2.state.map, v1.map);
    // And it stays usable: a reload restores the same again.
    await reload(page);
    assert.equal(await page.evaluate(() => window.sonarmap.state.datasetCsv), v1.dataset);
    assert.equal(await page.textContent('#summary-states'), String(v1.states));
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('a map of another layout is refused with a message; the map on the page stays', async () => {
  const { page, errors, close } = await launch();
  const dir = mkdtempSync(join(tmpdir(), 'sonarmap-map-'));
  try {
    await open(page, server.url);
    await exploreInstant(page, 300, { steps: 3 });
    await learn(page);
    const other = join(dir, 'three-steps-map.json');
    writeFileSync(other, await download(page, '#export-map'));

    await exploreInstant(page, 300, { steps: 4 });
    const states = await learn(page);
    const mapJson = await page.evaluate(() => window.sonarmap.state.map.toJson());
    await page.setInputFiles('#import-map', other);
    await page.waitForSelector('#message:not([hidden])');
    const msg = await page.textContent('#message-text');
    assert.match(msg, /^Could not use three-steps-map\.json: .*steps.*\(300 sequences\)\. Nothing was changed\.$/);
    assert.equal(await page.evaluate(() => window.sonarmap.state.map.toJson()), mapJson);
    assert.equal(await page.textContent('#summary-states'), String(states));
    await reload(page);
    assert.equal(await page.evaluate(() => window.sonarmap.state.map.toJson()), mapJson);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('between Connect and the first scan the ring says connected, no scan yet', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    await page.click('#connect');
    await page.waitForSelector('#robot-panel:not([hidden])');
    assert.equal(await page.getAttribute('#robot-ring', 'data-caption'), 'no robot connected');
    // Every caption the ring shows, with what the panel said at that moment.
    await page.evaluate(() => {
      window.captions = [];
      const ring = document.getElementById('robot-ring');
      const note = () => window.captions.push({
        caption: ring.dataset.caption,
        connected: document.getElementById('robot-panel').dataset.connected,
        state: document.getElementById('robot-state').textContent,
        label: ring.getAttribute('aria-label'),
      });
      new MutationObserver(note).observe(ring, { attributes: true, attributeFilter: ['data-caption'] });
    });
    await page.selectOption('#robot-port', 'virtual');
    await page.selectOption('#robot-speed', '1');
    await page.click('#robot-connect');
    await page.waitForSelector('#robot-hello[data-version]', { timeout: 20000 });
    await page.waitForFunction(() => document.getElementById('robot-ring').dataset.caption === 'connected, no scan yet');
    await page.click('[data-teleop="scan"]');
    await page.waitForFunction(() => Number(document.getElementById('robot-panel').dataset.scans) >= 1, null, { timeout: 20000 });
    await page.waitForFunction(() => /scan 1$/.test(document.getElementById('robot-ring').dataset.caption));
    const seen = await page.evaluate(() => window.captions);
    const captions = seen.map((c) => c.caption);
    assert.ok(captions.includes('connected, no scan yet'), `captions ${JSON.stringify(captions)}`);
    assert.equal(captions.at(-1), '12 sonars · scan 1');
    for (const c of seen.filter((x) => x.connected === '1')) {
      assert.match(c.caption, /^connected|sonars · scan/, `while connected the ring said ${c.caption}`);
      assert.match(c.state, /^connected/);
      assert.ok(c.label.includes(c.caption));
    }
    await page.click('#robot-disconnect');
    await page.waitForSelector('#robot-panel[data-connected="0"]');
    // Disconnected, the ring no longer says connected (the link forgets the robot's HELLO).
    await page.waitForFunction(() => /^(no robot connected|not connected( · last scan \d+ of 12 sonars)?)$/.test(document.getElementById('robot-ring').dataset.caption));
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('an older tab blocking the upgrade is waited for with a message; a database upgraded elsewhere stops the saves, said', async () => {
  const { context, page, errors, close } = await launch();
  try {
    // An old tab: the version-1 database, still open (as main's store kept it, no onversionchange).
    // A page of the origin that does not run the app (its favicon request would be a 404).
    await page.route('**/favicon.ico', (r) => r.fulfill({ status: 204, body: '' }));
    await page.goto(`${server.url}style.css`);
    const v1 = await page.evaluate(writeVersion1);
    await page.evaluate(() => new Promise((resolve) => {
      const req = indexedDB.open('sonarmap', 1);
      req.onsuccess = () => { window.oldDb = req.result; resolve(); };
    }));
    const app = await context.newPage();
    const appErrors = [];
    app.on('pageerror', (e) => appErrors.push(e.message));
    await app.goto(server.url);
    await app.waitForSelector('#message[data-storage="blocked"]:not([hidden])', { timeout: 30000 });
    assert.match(await app.textContent('#message-text'), /Another sonarmap tab keeps the saved data open in an older format: close or reload that tab/);
    assert.equal(await app.getAttribute('body', 'data-ready'), null, 'the page waits for its data');
    // The old tab goes: the upgrade runs, the message goes, everything is restored.
    await page.evaluate(() => window.oldDb.close());
    await app.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
    assert.equal(await app.isHidden('#message'), true);
    assert.equal(await app.evaluate(() => window.sonarmap.state.datasetCsv), v1.dataset);
    assert.equal(await app.evaluate(() => window.sonarmap.state.map.toJson()), v1.map);

    // A newer version opened elsewhere: this tab closes its database and says it no longer saves.
    await page.evaluate(() => new Promise((resolve, reject) => {
      const req = indexedDB.open('sonarmap', 3);
      req.onsuccess = () => { req.result.close(); resolve(); };
      req.onerror = () => reject(req.error);
      req.onblocked = () => reject(new Error('blocked: the app tab did not close its database'));
    }));
    await app.waitForSelector('#message[data-storage="closed"]:not([hidden])');
    assert.match(await app.textContent('#message-text'), /upgraded elsewhere \(another sonarmap tab\), so this tab no longer saves: reload it/);
    // A save now fails visibly; the data stays on the page.
    await app.fill('#seed', '99');
    await app.dispatchEvent('#seed', 'change');
    await app.waitForFunction(() => /^Saving the settings failed/.test(document.getElementById('message-text').textContent));
    assert.equal(await app.getAttribute('#summary-dataset', 'data-sequences'), '300');
    assert.deepEqual(appErrors, []);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});
