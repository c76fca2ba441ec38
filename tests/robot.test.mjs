//! The robot panel end to end in headless Chromium. Chromium has navigator.serial here but no
//! port can be picked, so an init script injects a fake `navigator.serial` whose one port is
//! backed by the page's own wasm `VirtualRobot` (core's VirtualRobot<SimBody>) and can be
//! "unplugged" (its readable stream errors and `disconnect` fires). Pinned down: the hello is
//! shown; a teleoperated step ends with DONE and a new scan on the ring; garbage bytes are counted
//! as dropped and nothing breaks; Explore runs on the robot over the protocol; an unplug mid-run
//! keeps every sequence received (also after a reload); the granted port is offered again after
//! the reload; reconnecting continues the run; Learn map works on that data. And a browser
//! without Web Serial says so while the virtual robot still works. A screenshot of the panel goes
//! to target/screenshots/robot-panel.png.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { serve, launch, open, idle, shot } from './helpers.mjs';

let server;
before(async () => {
  server = await serve();
});
after(async () => {
  await server.close();
});

/** Runs in the page before its scripts: a fake Web Serial with one port on a virtual robot. */
function fakeSerial() {
  const serial = new EventTarget();
  const granted = [];
  const SPEED = 20; // the virtual robot moves 20× faster than real time, so 50 sequences are quick

  class FakePort extends EventTarget {
    constructor() {
      super();
      this.readable = null;
      this.writable = null;
      this.plugged = true;
      this.opened = false;
      this.robot = null;
      this.controller = null;
      this.timer = null;
      this.baud = null;
      this.opens = 0;
      this.sent = []; // {t, text} of every write from the page
    }

    getInfo() {
      return { usbVendorId: 0x2341, usbProductId: 0x0042 };
    }

    async open(options) {
      if (!this.plugged) throw new DOMException('The device has been lost.', 'NetworkError');
      if (this.opened) throw new DOMException('The port is already open.', 'InvalidStateError');
      const mod = await import(new URL('pkg/sonarmap_wasm.js', location.href).href);
      await mod.default();
      if (!this.robot) {
        const text = await (await fetch('pkg/worlds/corridors.json')).text();
        this.robot = new mod.VirtualRobot(mod.World.fromJson(text), { seed: 3, speed: SPEED });
      }
      const robot = this.robot;
      this.baud = options.baudRate;
      this.opens++;
      this.readable = new ReadableStream({
        start: (c) => { this.controller = c; },
        cancel: () => { this.controller = null; },
      });
      this.writable = new WritableStream({
        write: (chunk) => {
          const text = new TextDecoder().decode(chunk);
          this.sent.push({ t: performance.now(), text });
          if (this.sent.length > 2000) this.sent.splice(0, 1000);
          if (text.includes('$STOP,')) sessionStorage.setItem('fake-serial-stop', String(Date.now()));
          if (robot.isOpen) robot.receive(performance.now(), chunk);
        },
      });
      robot.open(performance.now());
      this.timer = setInterval(() => this.pump(), 10);
      this.opened = true;
    }

    pump() {
      this.robot.tick(performance.now());
      const out = this.robot.takeOutput();
      if (out.length && this.controller) this.controller.enqueue(out);
    }

    /** Bytes straight onto the line from the robot's side (garbage). */
    inject(bytes) {
      if (this.controller) this.controller.enqueue(new Uint8Array(bytes));
    }

    async close() {
      clearInterval(this.timer);
      if (this.robot) this.robot.close();
      try { if (this.controller) this.controller.close(); } catch { /* already errored */ }
      this.controller = null;
      this.readable = null;
      this.writable = null;
      this.opened = false;
    }

    unplug() {
      this.plugged = false;
      clearInterval(this.timer);
      if (this.robot) this.robot.close();
      if (this.controller) this.controller.error(new DOMException('The device has been lost.', 'NetworkError'));
      this.controller = null;
      this.opened = false;
      this.dispatchEvent(new Event('disconnect'));
      serial.dispatchEvent(new Event('disconnect'));
    }

    replug() {
      this.plugged = true;
      serial.dispatchEvent(new Event('connect'));
    }
  }

  const port = new FakePort();
  // The permission survives a reload, like Chromium's.
  if (sessionStorage.getItem('fake-serial-granted')) granted.push(port);
  serial.requestPort = async () => {
    if (!granted.includes(port)) granted.push(port);
    sessionStorage.setItem('fake-serial-granted', '1');
    return port;
  };
  serial.getPorts = async () => granted.slice();
  Object.defineProperty(Navigator.prototype, 'serial', { configurable: true, get: () => serial });
  window.fakeSerial = { serial, port };
}

function noSerial() {
  delete Navigator.prototype.serial;
  if ('serial' in navigator) Object.defineProperty(Navigator.prototype, 'serial', { configurable: true, get: () => undefined });
}

const sequencesOnPage = (page) => page.evaluate(() => (window.sonarmap.state.dataset ? window.sonarmap.state.dataset.length : 0));

async function openPanel(page) {
  await page.click('#connect');
  await page.waitForSelector('#robot-panel:not([hidden])');
}

async function waitHello(page) {
  await page.waitForSelector('#robot-hello[data-version="2"]', { timeout: 20000 });
  assert.equal(await page.getAttribute('#robot-hello', 'data-sonars'), '12');
}

/** A digest of the ring canvas pixels. */
const ringDigest = (page) => page.evaluate(() => {
  const c = document.getElementById('robot-ring');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let h = 2166136261;
  for (let i = 0; i < d.length; i += 7) h = Math.imul(h ^ d[i], 16777619);
  return h >>> 0;
});

async function teleopStep(page) {
  const before = Number(await page.getAttribute('#robot-panel', 'data-scans'));
  const ringBefore = await ringDigest(page);
  const dones = Number((await page.getAttribute('#robot-panel', 'data-dones')) || 0);
  await page.click('[data-testid=teleop-forward]');
  await page.waitForFunction((n) => Number(document.getElementById('robot-panel').dataset.dones || 0) > n, dones, { timeout: 15000 });
  await page.waitForFunction((n) => Number(document.getElementById('robot-panel').dataset.scans) > n, before, { timeout: 15000 });
  assert.match(await page.textContent('#robot-last-done'), /last move: 19\.\d|last move: 20\.\d/);
  assert.match(await page.textContent('#robot-last-done'), /completed/);
  assert.notEqual(await ringDigest(page), ringBefore, 'the ring display changed after the step');
}

test('robot panel over an injected serial port: hello, teleop, garbage, explore, unplug, reload, reconnect', async () => {
  const { context, page, errors, close } = await launch();
  try {
    await context.addInitScript(fakeSerial);
    await open(page, server.url);
    assert.equal(await page.isDisabled('#connect'), false);
    await openPanel(page);
    assert.equal(await page.getAttribute('#robot-panel', 'data-serial'), 'supported');
    assert.equal(await page.isHidden('#robot-support'), true);
    const options = await page.locator('#robot-port option').allTextContents();
    assert.deepEqual(options, ['Virtual robot (demo)', 'Choose a serial port…']);
    assert.equal(await page.inputValue('#robot-baud'), '115200');

    // Connect the (injected) port picked by the user.
    await page.selectOption('#robot-port', 'request');
    await page.click('#robot-connect');
    await waitHello(page);
    assert.equal(await page.evaluate(() => window.fakeSerial.port.baud), 115200);
    assert.match(await page.textContent('#robot-hello'), /sonarmap-virtual .* 12 sonars · range 250 cm/);
    assert.equal(await page.getAttribute('#robot-panel', 'data-transport'), 'serial');

    // Keepalives while idle: the page never stays silent for 500 ms.
    await page.waitForTimeout(1600);
    const gap = await page.evaluate(() => {
      const ts = window.fakeSerial.port.sent.map((w) => w.t).filter((t) => t > performance.now() - 1500);
      return Math.max(...ts.slice(1).map((t, i) => t - ts[i]));
    });
    assert.ok(gap > 0 && gap < 500, `longest silence between writes ${gap} ms`);

    // Disconnect sends STOP (in version 2, with its CRC-16) and closes the port; the granted port then connects again.
    await page.click('#robot-disconnect');
    await page.waitForSelector('#robot-panel[data-connected="0"]');
    assert.equal(await page.evaluate(() => window.fakeSerial.port.opened), false);
    assert.match(await page.evaluate(() => window.fakeSerial.port.sent.at(-1).text), /^\$STOP,\d+\*[0-9A-F]{4}\n$/);
    assert.equal(await page.inputValue('#robot-port'), 'port:0');
    await page.click('#robot-connect');
    await waitHello(page);
    assert.equal(await page.evaluate(() => window.fakeSerial.port.opens), 2);

    // Teleop a step: DONE arrives, the ring shows the new scan. Then the arrow key does it too.
    await teleopStep(page);
    const dones = Number(await page.getAttribute('#robot-panel', 'data-dones'));
    await page.focus('#robot-ring');
    await page.keyboard.press('ArrowLeft');
    await page.waitForFunction((n) => Number(document.getElementById('robot-panel').dataset.dones) > n, dones, { timeout: 15000 });
    assert.match(await page.textContent('#robot-last-done'), /, 30\.\d°|, 29\.\d°/);

    // Garbage on the line: counted as dropped, shown, nothing breaks.
    await page.evaluate(() => {
      const junk = [];
      for (let i = 0; i < 500; i++) junk.push((i * 37 + 11) % 256);
      const enc = new TextEncoder();
      window.fakeSerial.port.inject([...junk, ...enc.encode('\n$SONAR,1,2,3*00\n$DONE,1,2*ZZ\n$'), ...new Array(300).fill(65), 10]);
    });
    await page.waitForFunction(() => Number(document.getElementById('robot-dropped').textContent) >= 3, null, { timeout: 10000 });
    await teleopStep(page);

    // Explore 50 sequences on the robot; unplug the cable part-way.
    await page.fill('#robot-sequences', '50');
    await page.click('#robot-explore');
    await page.waitForFunction(() => (window.sonarmap.state.dataset ? window.sonarmap.state.dataset.length : 0) >= 12, null, { timeout: 120000 });
    assert.equal(await page.getAttribute('#robot-panel', 'data-exploring'), '1');
    const panelShot = await shot(page.locator('#robot-panel'), 'robot-panel');
    assert.ok(panelShot.colors > 30 && panelShot.nonBackground > 0.05, `robot panel looks blank: ${JSON.stringify(panelShot)}`);
    await shot(page.locator('#world-canvas'), 'robot-world');
    await page.evaluate(() => window.fakeSerial.port.unplug());
    await page.waitForSelector('#robot-panel[data-connected="0"]', { timeout: 10000 });
    await page.evaluate(() => window.sonarmap.state.robot.idle());
    await page.waitForSelector('#message:not([hidden])');
    assert.match(await page.textContent('#message-text'), /disconnected.*kept in the dataset/);
    const kept = await sequencesOnPage(page);
    assert.ok(kept > 0 && kept < 50, `kept ${kept} sequences`);
    assert.equal(await page.textContent('#robot-timeouts'), '0');
    const summary = await page.textContent('#summary-dataset');
    // Over a serial port the page cannot know the robot is simulated: no ground-truth poses.
    assert.match(summary, /robot sonarmap-virtual firmware core-/);

    // Reload: the sequences are still there and the port granted before is offered.
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
    assert.equal(await sequencesOnPage(page), kept);
    await openPanel(page);
    await page.waitForFunction(() => document.querySelectorAll('#robot-port option').length === 3);
    assert.equal(await page.inputValue('#robot-port'), 'port:0');
    assert.match(await page.textContent('#robot-port option[value="port:0"]'), /USB 2341:0042/);

    // Reconnect and continue to 50.
    await page.click('#robot-connect');
    await waitHello(page);
    await page.fill('#robot-sequences', String(50 - kept));
    await page.click('#robot-explore');
    await page.waitForFunction(() => document.getElementById('robot-panel').dataset.exploring === '0'
      && (window.sonarmap.state.dataset ? window.sonarmap.state.dataset.length : 0) >= 50, null, { timeout: 180000 });
    await page.evaluate(() => window.sonarmap.state.robot.idle());
    assert.equal(await sequencesOnPage(page), 50);
    assert.equal(await page.textContent('#robot-timeouts'), '0');
    // Keepalives kept every motion going: none was cut short, none said so.
    assert.equal(await page.textContent('#robot-cut-short'), '0');
    assert.doesNotMatch(await page.textContent('#robot-explore-state'), /cut short/);
    const s = await page.evaluate(() => window.sonarmap.state.dataset.summary());
    // Each explore run starts an episode, and so does a sequence recorded after one was ended
    // early and dropped (as in the simulator): the episode column never goes back, and the two
    // runs share none.
    const episodes = await page.evaluate(() => window.sonarmap.state.dataset.toCsv().split('\n')
      .filter((l) => /^\d+,/.test(l)).map((l) => Number(l.split(',')[0])));
    assert.equal(episodes.length, 50);
    assert.ok(episodes.every((e, i) => i === 0 || e >= episodes[i - 1]), `episodes ${episodes}`);
    assert.ok(episodes[kept - 1] < episodes[kept], `runs share an episode: ${episodes}`);
    assert.equal(s.episodes, new Set(episodes).size);
    assert.ok(s.episodes >= 2);
    assert.equal(s.dims, 48);

    // Leaving the page while connected sends STOP (pagehide).
    await page.evaluate(() => sessionStorage.removeItem('fake-serial-stop'));
    await page.reload();
    await page.waitForSelector('body[data-ready="1"]', { timeout: 30000 });
    assert.ok(await page.evaluate(() => sessionStorage.getItem('fake-serial-stop')), 'STOP written on pagehide');
    assert.equal(await sequencesOnPage(page), 50);

    // Learn map as usual on the robot's data.
    await page.click('#learn');
    await page.waitForFunction(() => /^\d+$/.test(document.getElementById('summary-states').textContent), null, { timeout: 120000 });
    await idle(page);
    assert.ok(Number(await page.textContent('#summary-states')) >= 1);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});

test('without Web Serial the panel says so, and the virtual robot still works', async () => {
  const { context, page, errors, close } = await launch();
  try {
    await context.addInitScript(noSerial);
    await open(page, server.url);
    assert.equal(await page.evaluate(() => 'serial' in navigator && !!navigator.serial), false);
    await openPanel(page);
    assert.equal(await page.getAttribute('#robot-panel', 'data-serial'), 'unsupported');
    assert.equal(await page.isVisible('#robot-support'), true);
    assert.match(await page.textContent('#robot-support'), /no Web Serial.*virtual robot works here/);
    assert.deepEqual(await page.locator('#robot-port option').allTextContents(), ['Virtual robot (demo)']);
    await page.selectOption('#robot-speed', '20');
    await page.click('#robot-connect');
    await waitHello(page);
    assert.equal(await page.getAttribute('#robot-panel', 'data-transport'), 'virtual');
    await teleopStep(page);
    await page.fill('#robot-sequences', '5');
    await page.click('#robot-explore');
    await page.waitForFunction(() => document.getElementById('robot-panel').dataset.exploring === '0'
      && (window.sonarmap.state.dataset ? window.sonarmap.state.dataset.length : 0) >= 5, null, { timeout: 60000 });
    assert.equal(await sequencesOnPage(page), 5);
    await shot(page.locator('#robot-panel'), 'robot-panel-virtual');
    // The virtual robot's odometry is the world frame: its sequences carry poses and the world
    // view shows it where it went.
    const sv = await page.evaluate(() => window.sonarmap.state.dataset.summary());
    assert.equal(sv.has_poses, true);
    assert.match(sv.source, /virtual robot world=corridors seed=7/);
    const w = await shot(page.locator('#world-canvas'), 'robot-world-virtual');
    assert.ok(w.colors > 20, `world view looks blank: ${JSON.stringify(w)}`);
    // The rest of the page works: a simulated exploration appends nothing but runs.
    await page.click('#robot-disconnect');
    await page.fill('#sequences', '20');
    await page.check('#speed-instant');
    await page.click('#explore');
    await page.waitForFunction(() => document.getElementById('summary-dataset').dataset.sequences === '20', null, { timeout: 60000 });
    await idle(page);
    assert.deepEqual(errors, []);
  } finally {
    await close();
  }
});
