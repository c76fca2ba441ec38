#!/usr/bin/env python3
"""Generate the held-out worlds: corridor networks the behaviour and the navigator are never tuned on.

Run from this folder: `python3 make_unseen.py` rewrites unseen-*.json. Each world is drawn from a
fixed seed: junction nodes on a jittered grid (multiples of 50 cm), a random spanning tree of
corridors between neighbouring nodes plus a few extra loops, corridor widths of 150-250 cm, and
rooms at some dead ends. Every passage is at least 150 cm wide. Regions (dead-end, T-junction,
cross, corner, room, corridor) are derived from the node degrees, so the navigation experiments
can name goals in them. The worlds were fixed (seeds and rules) before any tuning and are not to be
tuned on: change the seeds only to make new held-out worlds.
"""
import json
import os
import random
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from make_worlds import walls_of  # noqa: E402

GRID = 50


def snap_rect(r):
    """Grow a rectangle outwards to the 50 cm grid (never narrower than asked)."""
    x0, y0, x1, y1 = r
    lo = lambda v: (v // GRID) * GRID  # noqa: E731
    hi = lambda v: -((-v) // GRID) * GRID  # noqa: E731
    return (lo(x0), lo(y0), hi(x1), hi(y1))


def make(name, seed, cols, rows, spacing, extra_edges, room_share):
    rng = random.Random(seed)
    nodes = {}
    for i in range(cols):
        for j in range(rows):
            jx = rng.choice([-50, 0, 0, 50]) if 0 < i < cols - 1 else 0
            jy = rng.choice([-50, 0, 0, 50]) if 0 < j < rows - 1 else 0
            nodes[(i, j)] = (300 + i * spacing + jx, 300 + j * spacing + jy)
    # Random spanning tree on the grid graph (randomised Prim), then a few extra edges.
    edges = set()
    seen = {(0, 0)}
    frontier = [((0, 0), n) for n in [(1, 0), (0, 1)]]
    while frontier:
        a, b = frontier.pop(rng.randrange(len(frontier)))
        if b in seen:
            continue
        seen.add(b)
        edges.add(tuple(sorted([a, b])))
        for d in [(1, 0), (-1, 0), (0, 1), (0, -1)]:
            n = (b[0] + d[0], b[1] + d[1])
            if n in nodes and n not in seen:
                frontier.append((b, n))
    candidates = sorted(
        {tuple(sorted([(i, j), (i + di, j + dj)]))
         for (i, j) in nodes for (di, dj) in [(1, 0), (0, 1)]
         if (i + di, j + dj) in nodes} - edges)
    rng.shuffle(candidates)
    edges |= set(candidates[:extra_edges])
    # Corridors: axis-aligned rectangles; an L-shaped pair when the jittered nodes do not line up.
    rects = []
    width = {e: rng.choice([150, 150, 200, 250]) for e in sorted(edges)}
    node_w = {n: 150 for n in nodes}
    for (a, b), w in sorted(width.items()):
        node_w[a] = max(node_w[a], w)
        node_w[b] = max(node_w[b], w)
    for (a, b) in sorted(edges):
        (x0, y0), (x1, y1) = nodes[a], nodes[b]
        h = width[(a, b)] // 2
        # horizontal leg at y0 from x0 to x1, then vertical leg at x1 from y0 to y1
        rects.append((min(x0, x1) - h, y0 - h, max(x0, x1) + h, y0 + h))
        rects.append((x1 - h, min(y0, y1) - h, x1 + h, max(y0, y1) + h))
    for n, (x, y) in nodes.items():
        h = node_w[n] // 2
        rects.append((x - h, y - h, x + h, y + h))
    degree = {n: 0 for n in nodes}
    for a, b in edges:
        degree[a] += 1
        degree[b] += 1
    regions = []
    start = None
    for n in sorted(nodes):
        x, y = nodes[n]
        h = node_w[n] // 2
        d = degree[n]
        if d == 0:
            continue
        if d == 1 and rng.random() < room_share:
            r = rng.choice([150, 200])
            rects.append((x - r, y - r, x + r, y + r))
            regions.append(("room", (x - r, y - r, x + r, y + r)))
            continue
        label = {1: "dead-end", 2: "corner", 3: "T-junction", 4: "cross"}[d]
        if d == 2:
            nbrs = [m for m in nodes if tuple(sorted([n, m])) in edges]
            straight = nbrs[0][0] == nbrs[1][0] or nbrs[0][1] == nbrs[1][1]
            if straight:
                continue
        regions.append((label, (x - h, y - h, x + h, y + h)))
        if start is None and d >= 2:
            start = (x, y, 0)
    rects = [snap_rect(r) for r in rects]
    xs = [v for r in rects for v in (r[0], r[2])]
    ys = [v for r in rects for v in (r[1], r[3])]
    regions.append(("corridor", (min(xs), min(ys), max(xs), max(ys))))
    if start is None:
        start = (*nodes[(0, 0)], 0)
    return {
        "schema_version": 1,
        "name": name,
        "description": f"Held-out corridor network (make_unseen.py, seed {seed}): "
                       f"{len(edges)} corridors of 150-250 cm between {len(nodes)} nodes; "
                       "never used for tuning.",
        "units": "cm",
        "walls": walls_of(rects),
        "start": {"x_cm": start[0], "y_cm": start[1], "heading_deg": start[2]},
        "regions": [{"label": l, "polygon": [[r[0], r[1]], [r[2], r[1]], [r[2], r[3]], [r[0], r[3]]]}
                    for (l, r) in regions],
    }


WORLDS = [
    ("unseen-grid", 101, 4, 3, 400, 2, 0.0),
    ("unseen-rooms", 202, 3, 3, 450, 1, 0.6),
    ("unseen-long", 303, 5, 2, 350, 1, 0.3),
]

if __name__ == "__main__":
    for args in WORLDS:
        w = make(*args)
        with open(f"{w['name']}.json", "w") as f:
            text = json.dumps(w, indent=1)
            text = re.sub(r"\[\s+(-?[\d.]+),\s+(-?[\d.]+)\s+\]", r"[\1, \2]", text)
            f.write(text + "\n")
        print(w["name"], len(w["walls"]), "wall loops")
