//! Navigate in the page: after Explore + Learn map, click a goal in the world (or pick a state),
//! the simulated robot goes there on the learned map with its belief drawn; the same seed gives
//! the same run; a goal nobody explored is refused with a message.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { serve, launch, open, idle, shot, decodePng } from './helpers.mjs';

let server;
before(async () => {
  server = await serve();
});
after(async () => {
  await server.close();
});

/** Click the world canvas at world point (x, y) cm. */
async function clickWorld(page, x, y) {
  const [px, py] = await page.evaluate(([x, y]) => window.sonarmap.view.worldToPx(x, y), [x, y]);
  const box = await page.locator('#world-canvas').boundingBox();
  const dpr = await page.evaluate(() => Math.min(window.devicePixelRatio || 1, 2));
  await page.mouse.click(box.x + px / dpr, box.y + py / dpr);
}

/** Run a navigation to a world point; returns the final status. */
async function navigateTo(page, x, y) {
  await page.click('#navigate');
  await page.waitForSelector('#nav-panel:not([hidden])');
  await page.evaluate(() => { delete document.body.dataset.navResult; });
  await clickWorld(page, x, y);
  await page.waitForFunction(() => document.body.dataset.busy === 'navigate' || document.body.dataset.navResult, null, { timeout: 10000 });
  await idle(page, 120000);
  return page.evaluate(() => ({ result: document.body.dataset.navResult, status: window.sonarmap.nav.result, text: document.getElementById('nav-status').textContent }));
}

test('Navigate: click a goal, the robot goes there with its belief shown; same seed, same run', async () => {
  const { page, errors, close } = await launch();
  try {
    await open(page, server.url);
    await page.selectOption('#world-select', 'bundled:corridors.json');
    await page.waitForFunction(() => window.sonarmap.state.worldKey === 'bundled:corridors.json');
    assert.equal(await page.isDisabled('#navigate'), true, 'nothing to navigate on before a map');
    await page.fill('#seed', '7');
    await page.fill('#sequences', '6000');
    await page.fill('#steps', '3');
    await page.check('#speed-instant');
    await page.click('#explore');
    await page.waitForFunction(() => window.sonarmap.state.dataset && window.sonarmap.state.dataset.length === 6000, null, { timeout: 120000 });
    await idle(page);
    await page.click('#learn');
    await page.waitForFunction(() => window.sonarmap.state.map, null, { timeout: 120000 });
    await idle(page);
    assert.equal(await page.isDisabled('#navigate'), false, 'Navigate is offered once the map is learned');
    await page.evaluate(() => { document.getElementById('nav-delay').value = '0'; });

    // A goal where nobody has been is refused with a message, and the page waits for another.
    await page.click('#navigate');
    await page.waitForSelector('#nav-panel:not([hidden])');
    await page.evaluate(() => window.sonarmap.nav.worldClick(-5000, -5000));
    assert.match(await page.textContent('#nav-status'), /Cannot navigate there: no training sequence starts within 60 cm/);
    assert.equal(await page.evaluate(() => window.sonarmap.nav.picking), true);
    await page.click('#navigate'); // stop picking
    assert.equal(await page.evaluate(() => window.sonarmap.nav.picking), false);

    // The goal: the centre of the first dead end of the world file.
    const goal = await page.evaluate(() => {
      const w = JSON.parse(window.sonarmap.state.world.toJson());
      const r = w.regions.find((g) => g.label === 'dead-end');
      const n = r.polygon.length;
      return [r.polygon.reduce((s, p) => s + p[0], 0) / n, r.polygon.reduce((s, p) => s + p[1], 0) / n];
    });
    const first = await navigateTo(page, goal[0], goal[1]);
    console.log(`# navigate corridors dead-end (m = 3, 6000 sequences, seed 7): ${first.result} after ${first.status.sequences} sequences`);
    assert.ok(['reached', 'declared', 'budget'].includes(first.result), `run ended: ${JSON.stringify(first)}`);
    assert.ok(first.status.sequences > 0, 'the robot moved');
    assert.ok(first.status.goal_states.length > 0, 'the goal has states');
    assert.match(first.text, /Reached the goal in \d+ sequences|Arrived \(declared, belief \d\.\d\d\) after \d+ sequences|Not reached within the budget/);
    assert.equal(first.status.declared, first.result === 'declared');
    // The picture: the path, the robot, red belief discs and the green goal.
    const s = await shot(page.locator('#world-canvas'), 'navigate-world');
    assert.ok(s.colors > 20, 'world view drawn');
    const buf = await page.locator('#world-canvas').screenshot();
    const { rgba } = decodePng(buf);
    let red = 0, green = 0;
    for (let i = 0; i < rgba.length; i += 4) {
      const [r, g, b] = [rgba[i], rgba[i + 1], rgba[i + 2]];
      if (r > 180 && g < 150 && b < 150 && r - g > 60) red++;
      if (g > 130 && r < 90 && b < 90) green++;
    }
    assert.ok(red > 50, `belief discs drawn (${red} reddish pixels)`);
    assert.ok(green > 20, `goal drawn (${green} green pixels)`);
    await shot(page.locator('body'), 'navigate-page');

    // The same seed reproduces the run exactly.
    const again = await navigateTo(page, goal[0], goal[1]);
    assert.equal(again.result, first.result);
    assert.equal(again.status.sequences, first.status.sequences);
    assert.equal(again.status.believed_state, first.status.believed_state);

    // A state goal: pick one state in the list, then "Go to selected state".
    await page.click('#navigate');
    await page.click('.tabs button[data-tab=states]');
    await page.locator('.state-chip').nth(3).click();
    assert.equal(await page.isDisabled('#nav-go-state'), false);
    await page.evaluate(() => { delete document.body.dataset.navResult; });
    await page.click('#nav-go-state');
    await idle(page, 120000);
    const byState = await page.evaluate(() => ({ result: document.body.dataset.navResult, status: window.sonarmap.nav.result }));
    console.log(`# navigate to state ${byState.status.goal_states}: ${byState.result} after ${byState.status.sequences} sequences`);
    assert.ok(['reached', 'declared', 'budget'].includes(byState.result));
    assert.equal(byState.status.goal_states.length, 1);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});
