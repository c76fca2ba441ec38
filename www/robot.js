// The robot panel: a thin layer over the wasm RobotLink (wasm/src/serial.rs), which owns the
// transport (Web Serial or the in-page virtual robot), the protocol session (core's codec), the
// keepalive and the explore run (core's SequenceController, the simulator's behaviour). This file
// only fills the port list, wires the buttons and keys, draws what the link reports and moves
// each recorded sequence into the page's dataset (saved as it arrives, one sequence at a time).
// Sequences that do not fit the dataset on the page replace it only when the user agrees; until
// then they wait in the link.

const TURN_DEG = 30;
const STATUS_MS = 250;

// The panel's state: the page has one robot panel, set up once by initRobotPanel.
let app, wasm, panel, ring, supported, link;
let ports = [];
let virtualWorld = null; // name of the world the virtual robot lives in
let saving = Promise.resolve();
let statusTimer = null;
let dones = 0;
let kept = 0; // sequences moved into the dataset since the page loaded
let held = false; // the user kept a dataset the robot's sequences do not fit: they wait in the link
let caption = null; // what the ring said when last drawn
const $ = (id) => document.getElementById(id);

/**
 * Set up the panel. `shared` (kept as `app`) gives what the page shares: {wasm, getWorld, getDataset,
 * setDataset(dataset) (saves it whole), datasetGrew(from) (sequences from..: saves those),
 * confirm(text, ok, cancel) → Promise<boolean>, showMessage(text, kind), status(text),
 * exploreSettings(), showRobot(x, y, headingDeg, readings) | null}.
 */
export function initRobotPanel(shared) {
  app = shared;
  ({ wasm } = app);
  panel = $('robot-panel');
  ring = $('robot-ring');
  supported = wasm.serialSupported();
  link = new wasm.RobotLink((e) => onEvent(e));
  panel.addEventListener('keydown', onKey);
  wireButtons();
  watchSerial();
  $('robot-baud').value = String(wasm.defaultBaud());
  refreshPorts().catch((e) => console.warn('serial ports', e));
  drawRing();
  updateAll();
  return { link, refreshPorts, drawRing, idle: () => saving };
}

// ------------------------------------------------------------ ports

async function refreshPorts(select) {
  const sel = $('robot-port');
  const previous = select ?? sel.value;
  ports = supported ? Array.from(await wasm.grantedSerialPorts()) : [];
  sel.replaceChildren();
  sel.add(new Option('Virtual robot (demo)', 'virtual'));
  ports.forEach((p, i) => sel.add(new Option(`${wasm.serialPortLabel(p)} (allowed before)`, `port:${i}`)));
  if (supported) sel.add(new Option('Choose a serial port…', 'request'));
  const values = [...sel.options].map((o) => o.value);
  if (values.includes(previous)) sel.value = previous;
  else sel.value = ports.length ? 'port:0' : 'virtual';
  updateControls();
}

function choosePortOption(port) {
  const i = ports.indexOf(port);
  if (i >= 0) $('robot-port').value = `port:${i}`;
}

// ------------------------------------------------------------ connect

async function connect() {
  if (link.connected) return;
  const choice = $('robot-port').value;
  try {
    if (choice === 'virtual') {
      const world = app.getWorld();
      const s = app.exploreSettings();
      link.connectVirtual(world, { seed: s.seed, speed: Number($('robot-speed').value), sonar: s.sonar });
      virtualWorld = world.name;
    } else {
      let port;
      if (choice === 'request') {
        try {
          port = await wasm.requestSerialPort(); // needs this click: called before any await
        } catch (e) {
          app.status('no serial port chosen');
          return;
        }
        await refreshPorts();
        choosePortOption(port);
      } else {
        port = ports[Number(choice.slice(5))];
      }
      virtualWorld = null;
      setState('opening the port…');
      await link.connectSerial(port, Number($('robot-baud').value));
    }
  } catch (e) {
    app.showMessage(`Could not connect the robot: ${errorText(e)}`);
    setState('not connected');
  }
  updateAll();
}

async function disconnect() {
  await link.disconnect();
  updateAll();
}

// ------------------------------------------------------------ events

function onEvent(e) {
  switch (e.type) {
    case 'opened':
      setState('connected, waiting for the robot’s HELLO…');
      startStatusTimer();
      break;
    case 'hello':
      break;
    case 'scan':
      drawRing();
      showOnWorld();
      break;
    case 'done':
      dones++;
      panel.dataset.dones = String(dones);
      $('robot-last-done').textContent = describeDone(e);
      break;
    case 'sequence':
      takeSequences();
      break;
    case 'explore-ended':
      takeSequences().then(() => {
        app.status(e.text);
        // While sequences are held, the message says why (the dataset kept, the run stopped).
        if (!held) app.showMessage(`Robot: ${e.text}.`, e.error ? 'error' : 'info');
      });
      break;
    case 'message':
      app.showMessage(`Robot: ${e.text}`, e.error ? 'error' : 'info');
      break;
    case 'lost':
      takeSequences().then(() => {
        const waiting = held && link.sequencesWaiting ? ` (${link.sequencesWaiting} more wait, not in the dataset)` : '';
        app.showMessage(`The robot was disconnected (${e.text}). The ${kept} sequences recorded so far are kept in the dataset${waiting}; reconnect to go on.`);
      });
      refreshPorts();
      break;
    case 'closed':
      break;
    default:
      break;
  }
  updateAll();
}

function describeDone(e) {
  const end = { C: 'completed', B: 'bumped', S: 'stopped', W: 'watchdog stop' }[e.end] || e.end;
  return `last move: ${e.distance_cm.toFixed(1)} cm, ${e.angle_deg.toFixed(1)}° (${end})`;
}

/** Move the recorded sequences into the page's dataset and save them, one batch at a time.
 * Sequences that do not fit a non-empty dataset replace it only when the user agrees. */
function takeSequences() {
  saving = saving.then(async () => {
    if (link.sequencesWaiting === 0 || held) return;
    const dataset = app.getDataset();
    if (dataset && link.fitsDataset(dataset)) {
      const from = dataset.length;
      kept += link.takeSequencesInto(dataset);
      await app.datasetGrew(from);
    } else {
      if (dataset && dataset.length > 0 && !(await agreeToReplace(dataset))) return;
      const fresh = link.newDataset();
      kept += link.takeSequencesInto(fresh);
      await app.setDataset(fresh);
    }
    panel.dataset.kept = String(kept);
  }).catch((err) => app.showMessage(`Recording the robot's sequences failed: ${errorText(err)}`));
  return saving;
}

/** Asks whether the robot's sequences may replace `dataset`; when not, stops the robot's run and
 * holds its sequences in the link (Explore on the robot asks again). */
async function agreeToReplace(dataset) {
  const layout = (s) => `${s.sensors} sonars × ${s.steps} steps of ${s.step_cm} cm, range ${s.max_range_cm} cm`;
  const robot = link.newDataset();
  const rs = robot.summary();
  robot.free();
  panel.dataset.asking = '1';
  const yes = await app.confirm(
    `The robot's sequences (${layout(rs)}) do not fit the dataset on the page (${dataset.length} sequences, ${layout(dataset.summary())}).\n\nReplace that dataset, and the map learned from it, with the robot's sequences? Export the dataset and the map first if you need them.`,
    'Replace the dataset', 'Keep the dataset');
  delete panel.dataset.asking;
  if (yes) return true;
  held = true;
  panel.dataset.held = '1';
  let stopped = false;
  try {
    if (link.status().exploring) {
      link.stop();
      stopped = true;
    }
  } catch (e) {
    console.warn('robot stop', e);
  }
  const run = stopped ? ', and the robot\'s run was stopped' : '';
  app.showMessage(`The dataset on the page is kept${run}. The robot's ${link.sequencesWaiting} sequences wait, not saved: press Explore on the robot to be asked again.`, 'info');
  return false;
}

// ------------------------------------------------------------ drawing and status

/** The ring display and its caption (core's ring_caption: connected, no scan yet, …). */
function drawRing() {
  const s = link.status();
  caption = s.ring;
  ring.dataset.caption = s.ring;
  ring.setAttribute('aria-label', `sonar ring: ${s.ring}; the latest scan around the robot, forward up; arrow keys drive the robot`);
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.round((ring.clientWidth || 288) * dpr);
  const h = Math.round((ring.clientHeight || 288) * dpr);
  if (ring.width !== w || ring.height !== h) {
    ring.width = w;
    ring.height = h;
  }
  try {
    ring.getContext('2d').putImageData(link.renderRing(w, h), 0, 0);
  } catch (err) {
    console.warn('ring display', err);
  }
}

/** The virtual robot's odometry is the world frame: show it on the world view too. */
function showOnWorld() {
  const s = link.status();
  const world = app.getWorld();
  if (!s.odometry || !s.odometry_is_world || !world || world.name !== virtualWorld || !app.showRobot) return;
  app.showRobot(s.odometry[0], s.odometry[1], s.odometry[2], link.lastScan());
}

function setState(text) {
  $('robot-state').textContent = text;
}

function updateAll() {
  const s = link.status();
  panel.dataset.connected = s.connected ? '1' : '0';
  panel.dataset.transport = s.transport;
  panel.dataset.scans = String(s.scans);
  if (s.ring !== caption) drawRing();
  if (s.connected) {
    const via = s.transport === 'virtual' ? 'virtual robot' : 'serial port';
    setState(s.hello ? `connected (${via})${s.busy ? ` · ${s.busy}…` : ''}` : 'connected, waiting for the robot’s HELLO…');
  } else if (!$('robot-state').textContent.startsWith('opening')) {
    setState('not connected');
  }
  const hello = $('robot-hello');
  if (s.hello) {
    const h = s.hello;
    hello.textContent = `${h.name} · ${h.firmware} · protocol v${h.version} · ${h.sonars} sonars · range ${h.max_range_cm} cm · wheel base ${h.wheel_base_cm} cm`;
    hello.dataset.version = String(h.version);
    hello.dataset.sonars = String(h.sonars);
  } else {
    hello.textContent = s.connected ? 'Waiting for the robot to announce itself…' : 'No robot yet.';
    delete hello.dataset.version;
    delete hello.dataset.sonars;
  }
  const c = s.counters;
  $('robot-received').textContent = String(c.lines_received);
  $('robot-dropped').textContent = String(c.lines_dropped);
  $('robot-dropped').title = `${c.bad_checksum} bad checksum · ${c.malformed} malformed · ${c.overlong} overlong · ${c.bytes_discarded} bytes discarded`;
  $('robot-timeouts').textContent = String(c.commands_timed_out);
  $('robot-errors').textContent = String(c.robot_errors);
  $('robot-cut-short').textContent = String(c.motions_cut_short);
  $('robot-cut-short').title = `${c.sequences_dropped} partial sequences dropped${s.cut_short ? ` · last: ${s.cut_short}` : ''}`;
  $('robot-log').textContent = s.recent.join('\n');
  const ex = $('robot-explore-state');
  // A motion the robot cut short drops the sequence being recorded: say so while it matters.
  const cut = s.cut_short ? ` · ${s.cut_short}` : '';
  if (s.exploring) ex.textContent = `exploring on the robot: ${s.explore_recorded} of ${s.explore_target} sequences${cut}`;
  else if (kept) ex.textContent = `${kept} robot sequences in the dataset${cut}`;
  else ex.textContent = '';
  panel.dataset.exploring = s.exploring ? '1' : '0';
  updateControls(s);
  if (!s.connected) stopStatusTimer();
}

function updateControls(s = link.status()) {
  const ready = s.connected && !!s.hello;
  $('robot-connect').disabled = s.connected;
  $('robot-disconnect').disabled = !s.connected;
  $('robot-port').disabled = s.connected;
  $('robot-baud').disabled = s.connected || $('robot-port').value === 'virtual';
  $('robot-speed').disabled = s.connected || $('robot-port').value !== 'virtual';
  for (const b of panel.querySelectorAll('[data-teleop]')) {
    b.disabled = b.dataset.teleop === 'stop' ? !s.connected : !ready || s.exploring;
  }
  $('robot-explore').disabled = !ready || s.exploring;
  $('robot-stop').disabled = !s.exploring;
}

function startStatusTimer() {
  if (!statusTimer) statusTimer = setInterval(updateAll, STATUS_MS);
}

function stopStatusTimer() {
  if (statusTimer) clearInterval(statusTimer);
  statusTimer = null;
}

// ------------------------------------------------------------ commands

function teleop(what) {
  const stepCm = app.exploreSettings().step_cm || 20;
  try {
    if (what === 'forward') link.step(stepCm);
    else if (what === 'back') link.step(-stepCm);
    else if (what === 'left') link.turn(TURN_DEG);
    else if (what === 'right') link.turn(-TURN_DEG);
    else if (what === 'scan') link.scan();
    else if (what === 'stop') link.stop();
  } catch (e) {
    app.status(`robot: ${errorText(e)}`);
  }
  updateAll();
}

async function explore() {
  if (held) {
    // The sequences held from the last run first: the user keeps the dataset again or not.
    held = false;
    delete panel.dataset.held;
    await takeSequences();
    if (held) return;
  }
  const s = app.exploreSettings();
  try {
    link.explore({
      sequences: Math.max(1, Math.round(Number($('robot-sequences').value) || 1)),
      steps: s.steps,
      step_cm: s.step_cm,
      seed: s.seed,
    });
  } catch (e) {
    app.showMessage(`Cannot explore on the robot: ${errorText(e)}`);
  }
  updateAll();
}

const KEYS = { ArrowUp: 'forward', ArrowDown: 'back', ArrowLeft: 'left', ArrowRight: 'right', ' ': 'stop', s: 'scan' };

/** The panel's keys: arrows drive, space stops, s scans. */
function onKey(e) {
  const what = KEYS[e.key];
  if (!what || e.altKey || e.ctrlKey || e.metaKey) return;
  const t = e.target;
  if (t instanceof HTMLInputElement || t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement) return;
  if (t instanceof HTMLButtonElement && e.key === ' ') return; // space presses the focused button
  e.preventDefault();
  teleop(what);
}

/** The buttons, the ring's focus and the stop when the page goes away. */
function wireButtons() {
  $('connect').disabled = false;
  $('connect').onclick = () => {
    panel.hidden = !panel.hidden;
    $('connect').setAttribute('aria-expanded', String(!panel.hidden));
    if (!panel.hidden) {
      drawRing();
      panel.scrollIntoView({ block: 'nearest' });
      (link.connected ? ring : $('robot-port')).focus();
    }
  };
  $('robot-connect').onclick = connect;
  $('robot-disconnect').onclick = disconnect;
  $('robot-port').onchange = () => updateControls();
  for (const b of panel.querySelectorAll('[data-teleop]')) b.onclick = () => teleop(b.dataset.teleop);
  $('robot-explore').onclick = explore;
  $('robot-stop').onclick = () => teleop('stop');
  ring.addEventListener('pointerdown', () => ring.focus());
  // The robot must stop when the page goes away (the protocol's watchdog is the backstop).
  const stopOnExit = () => { if (link.connected) link.stopNow(); };
  window.addEventListener('pagehide', stopOnExit);
  window.addEventListener('beforeunload', stopOnExit);
}

/** Says whether this browser has Web Serial; with it, follows ports plugged in and out. */
function watchSerial() {
  if (!supported) {
    const note = $('robot-support');
    note.textContent = 'This browser has no Web Serial (Firefox before 151, Safari and mobile browsers lack it), so real robots need Chrome, Edge or Opera on a desktop. The virtual robot works here.';
    note.hidden = false;
    panel.dataset.serial = 'unsupported';
  } else {
    panel.dataset.serial = 'supported';
    // A robot plugged back in shows up again in the list.
    const serial = navigator.serial;
    serial.addEventListener('connect', () => refreshPorts());
    serial.addEventListener('disconnect', () => setTimeout(() => refreshPorts(), 0));
  }
}

function errorText(e) {
  return e && e.message ? e.message : String(e);
}
