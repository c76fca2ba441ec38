// Navigate: the simulated robot goes to a goal on the learned map (wasm NavRun, the same
// Navigator as `sonarmap navigate`), one sequence per step, with its belief over states drawn on
// the world: a disc at each state's mean training position, its area proportional to the
// probability. The goal is a point clicked in the world (its nearby states) or a state picked in
// the state list / graph ("Go to selected state").

export class Navigation {
  /**
   * @param {object} app the page's pieces: { $, wasm, state, view(), showMessage, hideMessage,
   *   status, errorText, exploreSettings, setBusy, markDirty }
   */
  constructor(app) {
    this.app = app;
    this.run = null; // wasm NavRun
    this.picking = false;
    this.paused = false;
    this.belief = null;
    this.centroids = null;
    this.goalPoint = null;
    this.goalStates = [];
    this.lastStep = 0;
    this.result = null; // the last finished run's status, for tests
  }

  /** Whether the current map and dataset can navigate (a simulated dataset of this world). */
  available() {
    const { state } = this.app;
    if (!state.map || !state.dataset || !state.world) return false;
    const a = state.map.assignments();
    if (!a || a.length !== state.dataset.length) return false;
    return state.dataset.summary().has_poses;
  }

  refreshButtons() {
    const { $ } = this.app;
    const ok = this.available() && !this.app.state.busy;
    $('navigate').disabled = !ok && !this.run && !this.picking;
    $('navigate').title = ok
      ? 'Pick a goal (a point in the world or a state) and watch the robot go there on the learned map'
      : 'Explore and learn a map of this world first';
    $('navigate').textContent = this.run || this.picking ? 'Stop navigating' : 'Navigate';
    $('nav-go-state').disabled = !(this.picking && this.app.state.selected.length === 1);
  }

  /** The Navigate button: start picking a goal, or stop. */
  toggle() {
    if (this.run || this.picking) {
      this.stop('Navigation stopped.');
      return;
    }
    if (!this.available()) {
      this.app.showMessage('Navigate needs a map learned from a simulated dataset of this world: Explore, then Learn map.', 'info');
      return;
    }
    this.app.hideMessage();
    this.picking = true;
    this.app.$('nav-panel').hidden = false;
    this.app.$('world-canvas').classList.add('picking');
    this.say('Click a goal in the world, or pick one state in the State list and press “Go to selected state”. Esc cancels.');
    this.refreshButtons();
  }

  say(text) {
    this.app.$('nav-status').textContent = text;
  }

  /** A click on the world at (x, y) cm; true when navigation used it. */
  worldClick(x, y) {
    if (!this.picking) return false;
    this.start({ point: [x, y] }); // the goal radius is NavRun's default
    return true;
  }

  goToSelectedState() {
    const sel = this.app.state.selected;
    if (!this.picking || sel.length !== 1) return;
    this.start({ state: sel[0] });
  }

  start(goal) {
    const { $, wasm, state, errorText } = this.app;
    const options = {
      budget: Math.max(1, Math.min(10000, Number($('nav-budget').value) || state.defaults.navigate.budget)),
      seed: Number($('seed').value) || 0,
      explore: this.app.exploreSettings(),
    };
    let run;
    try {
      run = new wasm.NavRun(state.world, state.map, state.dataset, goal, options);
    } catch (e) {
      this.say(`Cannot navigate there: ${errorText(e)}`);
      return;
    }
    this.picking = false;
    $('world-canvas').classList.remove('picking');
    this.run = run;
    this.paused = false;
    this.centroids = run.centroids();
    const gp = run.goalPoint();
    this.goalPoint = gp.length ? gp : null;
    this.result = null;
    this.goalStates = run.status().goal_states;
    this.belief = run.belief();
    this.app.setBusy('navigate');
    this.app.view().showNavRun(run);
    this.app.markDirty();
    this.describe();
    this.refreshButtons();
  }

  stop(text) {
    const { $ } = this.app;
    if (this.run) {
      this.result = this.run.status();
      this.run.free();
      this.run = null;
      this.app.setBusy(null);
    }
    this.picking = false;
    $('world-canvas').classList.remove('picking');
    if (text) this.say(text);
    this.refreshButtons();
    this.app.markDirty();
  }

  /** Called every animation frame: one sequence every `nav-delay` ms. */
  frame(now) {
    if (!this.run || this.paused) return;
    const delay = Number(this.app.$('nav-delay').value);
    if (now - this.lastStep < delay) return;
    this.lastStep = now;
    try {
      this.run.step();
    } catch (e) {
      this.stop(`Navigation failed: ${this.app.errorText(e)}`);
      return;
    }
    this.belief = this.run.belief();
    this.app.view().showNavRun(this.run);
    this.app.markDirty();
    const s = this.describe();
    if (s.done) {
      // core's RunStatus: a declared arrival ends the run too; `reached` says whether it was right.
      const text = s.declared
        ? `Arrived (declared, belief ${s.goal_belief.toFixed(2)}) after ${s.sequences} sequences, ${s.reached ? 'inside the goal' : 'but not at the goal'}.`
        : s.reached
          ? `Reached the goal in ${s.sequences} sequences.`
          : `Not reached within the budget of ${s.budget} sequences.`;
      this.keepPicture = true;
      this.stop(`${text} Press Navigate for another goal.`);
      document.body.dataset.navResult = s.declared ? 'declared' : s.reached ? 'reached' : 'budget';
    }
  }

  describe() {
    const s = this.run.status();
    const turn = (d) => (d === null || d === undefined ? '–' : `${d > 0 ? '+' : ''}${d}°`);
    const goal = this.goalPoint
      ? `point (${this.goalPoint[0].toFixed(0)}, ${this.goalPoint[1].toFixed(0)}) cm, states ${this.goalStates.join(', ')}`
      : `state ${this.goalStates.join(', ')}`;
    this.say(
      `Goal: ${goal}. Sequence ${s.sequences}/${s.budget}. ` +
      `Belief: state ${s.believed_state} (p = ${s.believed_p.toFixed(2)}); nearest state ${s.nearest_state ?? '–'}; ` +
      `expected ${Number.isFinite(s.expected_to_goal) ? s.expected_to_goal.toFixed(1) : '∞'} sequences to go. ` +
      `Last turn: asked ${turn(s.requested_deg)}, did ${turn(s.executed_deg)}${s.avoided ? ' (avoidance)' : ''}.`,
    );
    document.body.dataset.navSequences = String(s.sequences);
    return s;
  }

  /** Drawn over the world picture: the belief discs and the goal. */
  drawOverlay(ctx) {
    if (!this.belief || !this.centroids || (!this.run && !this.keepPicture)) return;
    const view = this.app.view();
    const pxPerCm = 1 / view.cmPerPx;
    const maxR = 40 * pxPerCm;
    ctx.save();
    for (let s = 0; s < this.belief.length; s++) {
      const p = this.belief[s];
      const x = this.centroids[2 * s];
      const y = this.centroids[2 * s + 1];
      if (!(p > 0.002) || !Number.isFinite(x)) continue;
      const [px, py] = view.worldToPx(x, y);
      const r = Math.max(2, maxR * Math.sqrt(p));
      ctx.beginPath();
      ctx.arc(px, py, r, 0, 2 * Math.PI);
      ctx.fillStyle = 'rgba(214, 39, 40, 0.35)';
      ctx.fill();
      ctx.strokeStyle = 'rgba(150, 20, 20, 0.8)';
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    ctx.strokeStyle = '#2ca02c';
    ctx.lineWidth = 2.5;
    if (this.goalPoint) {
      const [gx, gy] = view.worldToPx(this.goalPoint[0], this.goalPoint[1]);
      ctx.beginPath();
      ctx.arc(gx, gy, this.goalPoint[2] * pxPerCm, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(gx - 6, gy); ctx.lineTo(gx + 6, gy);
      ctx.moveTo(gx, gy - 6); ctx.lineTo(gx, gy + 6);
      ctx.stroke();
    }
    for (const g of this.goalStates) {
      const x = this.centroids[2 * g];
      const y = this.centroids[2 * g + 1];
      if (!Number.isFinite(x)) continue;
      const [px, py] = view.worldToPx(x, y);
      ctx.strokeRect(px - 5, py - 5, 10, 10);
    }
    ctx.restore();
  }

  /** Forget the picture (a new world, dataset or map). */
  reset() {
    this.stop('');
    this.keepPicture = false;
    this.belief = null;
    this.centroids = null;
    this.goalPoint = null;
    this.goalStates = [];
    this.app.$('nav-panel').hidden = true;
    this.refreshButtons();
  }
}
