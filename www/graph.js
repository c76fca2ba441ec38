// The transition graph as a node-link view on a Canvas 2D (text labels are needed here, so this
// one view is drawn in JS). Nodes are states (area ~ members, colour = the state palette used by
// every figure); an arrow s -> s' is drawn when some action a has Pr(s, a, s') >= minP, its width
// growing with the largest such probability. The layout is a deterministic force-directed one.

export function layout(n, edges, width, height) {
  // Start on a circle (deterministic), then a few hundred iterations of springs + repulsion.
  const pos = [];
  const cx = width / 2, cy = height / 2, r0 = Math.min(width, height) * 0.4;
  for (let i = 0; i < n; i++) {
    const a = (2 * Math.PI * i) / Math.max(1, n);
    pos.push([cx + r0 * Math.cos(a), cy + r0 * Math.sin(a)]);
  }
  if (n < 2) return pos;
  const k = Math.sqrt((width * height) / n) * 0.75;
  let temp = Math.min(width, height) / 8;
  const iters = n > 150 ? 150 : 300;
  for (let it = 0; it < iters; it++) {
    const disp = pos.map(() => [0, 0]);
    for (let i = 0; i < n; i++) {
      for (let j = i + 1; j < n; j++) {
        let dx = pos[i][0] - pos[j][0], dy = pos[i][1] - pos[j][1];
        let d2 = dx * dx + dy * dy;
        if (d2 < 0.01) { dx = 0.1 * ((i % 3) - 1) + 0.05; dy = 0.1; d2 = dx * dx + dy * dy; }
        const f = (k * k) / d2;
        disp[i][0] += dx * f; disp[i][1] += dy * f;
        disp[j][0] -= dx * f; disp[j][1] -= dy * f;
      }
    }
    for (const e of edges) {
      if (e.from === e.to) continue;
      const a = pos[e.from], b = pos[e.to];
      const dx = a[0] - b[0], dy = a[1] - b[1];
      const d = Math.sqrt(dx * dx + dy * dy) + 1e-9;
      const f = (d / k) * (0.5 + e.p);
      disp[e.from][0] -= dx * f; disp[e.from][1] -= dy * f;
      disp[e.to][0] += dx * f; disp[e.to][1] += dy * f;
    }
    for (let i = 0; i < n; i++) {
      // Gravity keeps disconnected parts on the canvas.
      disp[i][0] += (cx - pos[i][0]) * 0.05 * k / 50;
      disp[i][1] += (cy - pos[i][1]) * 0.05 * k / 50;
      const d = Math.hypot(disp[i][0], disp[i][1]) + 1e-9;
      const step = Math.min(d, temp);
      pos[i][0] = Math.min(width - 20, Math.max(20, pos[i][0] + (disp[i][0] / d) * step));
      pos[i][1] = Math.min(height - 20, Math.max(20, pos[i][1] + (disp[i][1] / d) * step));
    }
    temp *= 0.985;
  }
  return pos;
}

/** Collapse per-action edges to one arrow per (from, to) with the largest probability. */
export function collapse(edges, selfLoops) {
  const best = new Map();
  for (const e of edges) {
    if (!selfLoops && e.from === e.to) continue;
    const key = e.from * 100000 + e.to;
    const cur = best.get(key);
    if (!cur || e.p > cur.p) best.set(key, { from: e.from, to: e.to, p: e.p, action: e.action });
  }
  return [...best.values()];
}

export function draw(ctx, { states, palette, edges, pos, selected, actionLabels }) {
  const { width, height } = ctx.canvas;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, width, height);
  const maxMembers = Math.max(1, ...states.map((s) => s.members));
  const radius = (s) => 5 + 13 * Math.sqrt(s.members / maxMembers);
  const color = (i, a = 1) => `rgba(${palette[4 * i]},${palette[4 * i + 1]},${palette[4 * i + 2]},${a})`;
  const sel = new Set(selected);
  ctx.lineCap = 'round';
  for (const e of edges) {
    const a = pos[e.from], b = pos[e.to];
    const hot = sel.size === 0 || sel.has(e.from);
    ctx.strokeStyle = hot ? color(e.from, 0.25 + 0.6 * e.p) : 'rgba(150,150,150,0.12)';
    ctx.lineWidth = 0.6 + 3.5 * e.p;
    if (e.from === e.to) {
      const r = radius(states[e.from]);
      ctx.beginPath();
      ctx.arc(a[0] + r, a[1] - r, r * 0.7, 0, 2 * Math.PI);
      ctx.stroke();
      continue;
    }
    const dx = b[0] - a[0], dy = b[1] - a[1];
    const d = Math.hypot(dx, dy) || 1;
    const ux = dx / d, uy = dy / d;
    // Bend a little so that s->t and t->s do not overlap.
    const mx = (a[0] + b[0]) / 2 - uy * d * 0.12, my = (a[1] + b[1]) / 2 + ux * d * 0.12;
    const rb = radius(states[e.to]) + 2;
    const ex = b[0] - ux * rb, ey = b[1] - uy * rb;
    ctx.beginPath();
    ctx.moveTo(a[0], a[1]);
    ctx.quadraticCurveTo(mx, my, ex, ey);
    ctx.stroke();
    if (hot) {
      const tx = ex - mx, ty = ey - my, tl = Math.hypot(tx, ty) || 1;
      const hx = tx / tl, hy = ty / tl, s = 4 + 4 * e.p;
      ctx.fillStyle = ctx.strokeStyle;
      ctx.beginPath();
      ctx.moveTo(ex, ey);
      ctx.lineTo(ex - hx * s * 1.6 - hy * s, ey - hy * s * 1.6 + hx * s);
      ctx.lineTo(ex - hx * s * 1.6 + hy * s, ey - hy * s * 1.6 - hx * s);
      ctx.closePath();
      ctx.fill();
    }
  }
  ctx.font = '11px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  states.forEach((s, i) => {
    const [x, y] = pos[i];
    const r = radius(s);
    ctx.beginPath();
    ctx.arc(x, y, r, 0, 2 * Math.PI);
    ctx.fillStyle = color(i);
    ctx.fill();
    ctx.lineWidth = sel.has(i) ? 3 : 1;
    ctx.strokeStyle = sel.has(i) ? '#111' : 'rgba(0,0,0,0.5)';
    ctx.stroke();
    ctx.fillStyle = '#111';
    ctx.fillText(String(s.id), x, y + r + 8);
  });
  ctx.textAlign = 'left';
  ctx.fillStyle = '#444';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(`${states.length} states, ${edges.length} arrows (largest Pr over the ${actionLabels.length} actions)`, 10, 14);
}

/** The state under canvas pixel (x, y), or -1. */
export function hit(pos, states, x, y) {
  const maxMembers = Math.max(1, ...states.map((s) => s.members));
  for (let i = states.length - 1; i >= 0; i--) {
    const r = 5 + 13 * Math.sqrt(states[i].members / maxMembers);
    if (Math.hypot(pos[i][0] - x, pos[i][1] - y) <= r + 2) return i;
  }
  return -1;
}
