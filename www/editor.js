// The world editor: edits a raw world spec (the JSON shape of worlds/*.json) with the pointer.
// Tools: move (drag a vertex or the start; drag elsewhere pans), add wall (click points, finish
// with a double-click, Enter or "Finish shape"), add obstacle (the same, at least 3 points),
// delete (click a wall or obstacle), set start (press at the position, drag toward the heading).
// Coordinates snap to 5 cm. The spec is checked by core (checkWorldSpec) after every change; only
// a valid one can be used.

const SNAP_CM = 5;
const PICK_PX = 9;

const snap = (v) => Math.round(v / SNAP_CM) * SNAP_CM;
const same = (a, b) => a && b && a[0] === b[0] && a[1] === b[1];

function segDistPx(p, a, b) {
  const dx = b[0] - a[0], dy = b[1] - a[1];
  const l2 = dx * dx + dy * dy;
  const t = l2 > 0 ? Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2)) : 0;
  return Math.hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

export function emptyRoom(name = 'my room') {
  return {
    schema_version: 1,
    name,
    description: 'drawn in the browser editor',
    units: 'cm',
    walls: [[[0, 0], [600, 0], [600, 400], [0, 400], [0, 0]]],
    obstacles: [],
    start: { x_cm: 100, y_cm: 100, heading_deg: 0 },
  };
}

export class Editor {
  constructor(spec) {
    this.spec = structuredClone(spec);
    this.spec.obstacles = this.spec.obstacles || [];
    this.tool = 'move';
    this.drawing = null; // {kind: 'wall'|'obstacle', points}
    this.selected = [];
    this.drag = null;
    this.hover = null; // world point under the pointer while drawing
  }

  /** The spec including the shape being drawn (for the picture). */
  preview() {
    if (!(this.drawing && this.drawing.points.length)) return this.spec;
    const pts = [...this.drawing.points];
    if (this.hover) pts.push(this.hover);
    return { ...this.spec, walls: [...this.spec.walls, pts.length >= 2 ? pts : [pts[0], pts[0]]] };
  }

  pick(view, x, y) {
    const start = this.spec.start;
    const s = view.worldToPx(start.x_cm, start.y_cm);
    if (Math.hypot(s[0] - x, s[1] - y) <= Math.max(PICK_PX, 20 / view.cmPerPx)) return [2, 0, 0];
    let best = null, bestD = PICK_PX;
    const lists = [this.spec.walls, this.spec.obstacles];
    lists.forEach((list, kind) => list.forEach((poly, i) => poly.forEach((p, j) => {
      const q = view.worldToPx(p[0], p[1]);
      const d = Math.hypot(q[0] - x, q[1] - y);
      if (d <= bestD) { bestD = d; best = [kind, i, j]; }
    })));
    return best;
  }

  pickShape(view, x, y) {
    let best = null, bestD = PICK_PX;
    const lists = [this.spec.walls, this.spec.obstacles];
    lists.forEach((list, kind) => list.forEach((poly, i) => {
      const px = poly.map((p) => view.worldToPx(p[0], p[1]));
      const n = kind === 1 ? px.length : px.length - 1;
      for (let j = 0; j < n; j++) {
        const d = segDistPx([x, y], px[j], px[(j + 1) % px.length]);
        if (d <= bestD) { bestD = d; best = [kind, i]; }
      }
    }));
    return best;
  }

  /** Returns true when the editor used the press (otherwise the view pans). */
  pointerDown(view, x, y) {
    const w = view.pxToWorld(x, y);
    const p = [snap(w[0]), snap(w[1])];
    switch (this.tool) {
      case 'move': {
        const hit = this.pick(view, x, y);
        this.selected = hit || [];
        if (!hit) return false;
        const [kind, i, j] = hit;
        let closed = false;
        if (kind === 0) {
          const poly = this.spec.walls[i];
          closed = poly.length > 2 && same(poly[0], poly[poly.length - 1]) && (j === 0 || j === poly.length - 1);
        }
        this.drag = { kind, i, j, closed };
        return true;
      }
      case 'wall':
      case 'obstacle':
        if (!this.drawing || this.drawing.kind !== this.tool) this.drawing = { kind: this.tool, points: [] };
        if (!same(this.drawing.points[this.drawing.points.length - 1], p)) this.drawing.points.push(p);
        return true;
      case 'delete': {
        const hit = this.pickShape(view, x, y);
        if (!hit) return false;
        const [kind, i] = hit;
        (kind === 0 ? this.spec.walls : this.spec.obstacles).splice(i, 1);
        this.selected = [];
        return true;
      }
      case 'start':
        this.spec.start.x_cm = p[0];
        this.spec.start.y_cm = p[1];
        this.selected = [2, 0, 0];
        this.drag = { kind: 3 };
        return true;
      default:
        return false;
    }
  }

  /** Returns true when the picture changed. */
  pointerMove(view, x, y) {
    const w = view.pxToWorld(x, y);
    const p = [snap(w[0]), snap(w[1])];
    if (this.drawing) {
      this.hover = p;
      return true;
    }
    if (!this.drag) return false;
    const d = this.drag;
    if (d.kind === 2) {
      this.spec.start.x_cm = p[0];
      this.spec.start.y_cm = p[1];
    } else if (d.kind === 3) {
      const s = this.spec.start;
      if (Math.hypot(w[0] - s.x_cm, w[1] - s.y_cm) > 5) {
        const deg = (Math.atan2(w[1] - s.y_cm, w[0] - s.x_cm) * 180) / Math.PI;
        s.heading_deg = Math.round(deg / 5) * 5;
      }
    } else {
      const poly = (d.kind === 0 ? this.spec.walls : this.spec.obstacles)[d.i];
      poly[d.j] = p;
      if (d.closed) {
        if (d.j === 0) poly[poly.length - 1] = [...p];
        else poly[0] = [...p];
      }
    }
    return true;
  }

  pointerUp() {
    const had = !!this.drag;
    this.drag = null;
    return had;
  }

  /** Finish the wall or obstacle being drawn (dropped when it has too few points). */
  finish() {
    const d = this.drawing;
    this.drawing = null;
    this.hover = null;
    if (!d) return false;
    if (d.kind === 'wall' && d.points.length >= 2) this.spec.walls.push(d.points);
    if (d.kind === 'obstacle' && d.points.length >= 3) this.spec.obstacles.push(d.points);
    return true;
  }

  setTool(tool) {
    this.finish();
    this.tool = tool;
  }
}
