#!/usr/bin/env python3
"""Generate the bundled grid-aligned worlds from unions of free rectangles.

Run from this folder: `python3 make_worlds.py` rewrites corridors.json, loop.json and office.json
(lab.json is written by hand). Free space is the union of axis-aligned rectangles (cm, multiples of
the 50 cm grid); walls are the boundary of that union, traced into closed polylines. Regions are
listed most specific first: the first region containing a point gives its label.
"""
import json
import re

GRID = 50


def walls_of(rects):
    cells = set()
    for (x0, y0, x1, y1) in rects:
        for x in range(x0, x1, GRID):
            for y in range(y0, y1, GRID):
                cells.add((x, y))
    # directed boundary edges with free space on the left (counter-clockwise around free cells)
    edges = {}
    for (x, y) in cells:
        g = GRID
        if (x, y - g) not in cells:
            edges[(x, y)] = (x + g, y)
        if (x + g, y) not in cells:
            edges[(x + g, y)] = (x + g, y + g)
        if (x, y + g) not in cells:
            edges[(x + g, y + g)] = (x, y + g)
        if (x - g, y) not in cells:
            edges[(x, y + g)] = (x, y)
    loops = []
    while edges:
        start, nxt = next(iter(sorted(edges.items())))
        loop = [start]
        cur = start
        while True:
            n = edges.pop(cur)
            loop.append(n)
            cur = n
            if cur == start:
                break
        # drop collinear points
        simple = []
        pts = loop[:-1]
        for i, p in enumerate(pts):
            a, c = pts[i - 1], pts[(i + 1) % len(pts)]
            if (p[0] - a[0]) * (c[1] - p[1]) - (p[1] - a[1]) * (c[0] - p[0]) != 0:
                simple.append(p)
        simple.append(simple[0])
        loops.append([list(p) for p in simple])
    return loops


def rect(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def world(name, description, rects, start, regions, obstacles=()):
    return {
        "schema_version": 1,
        "name": name,
        "description": description,
        "units": "cm",
        "walls": walls_of(rects),
        **({"obstacles": [rect(*o) for o in obstacles]} if obstacles else {}),
        "start": {"x_cm": start[0], "y_cm": start[1], "heading_deg": start[2]},
        "regions": [{"label": l, "polygon": rect(*r)} for (l, r) in regions],
    }


def corridors():
    rects = [
        (100, 100, 1300, 250),   # A: bottom corridor
        (100, 550, 1000, 700),   # B: middle corridor, dead end at x=1000
        (100, 100, 250, 700),    # C: left corridor (L corners with A and B)
        (550, 100, 700, 900),    # D: central corridor (T with A, cross with B, into the room)
        (1150, 100, 1300, 550),  # E: right corridor, dead end at the top
        (400, 900, 1000, 1200),  # the room
        (100, 1000, 400, 1150),  # F: corridor leaving the room, dead end at x=100
    ]
    regions = [
        ("corner", (100, 100, 250, 250)),
        ("corner", (100, 550, 250, 700)),
        ("corner", (1150, 100, 1300, 250)),
        ("T-junction", (550, 100, 700, 250)),
        ("cross", (550, 550, 700, 700)),
        ("dead-end", (850, 550, 1000, 700)),
        ("dead-end", (1150, 400, 1300, 550)),
        ("dead-end", (100, 1000, 250, 1150)),
        ("room", (400, 900, 1000, 1200)),
        ("corridor", (250, 100, 1150, 250)),
        ("corridor", (250, 550, 850, 700)),
        ("corridor", (100, 250, 250, 550)),
        ("corridor", (550, 250, 700, 550)),
        ("corridor", (550, 700, 700, 900)),
        ("corridor", (1150, 250, 1300, 400)),
        ("corridor", (250, 1000, 400, 1150)),
    ]
    return world(
        "corridors",
        "Like the paper's Fig. 4: 150 cm corridors with a T and a cross intersection, L corners, "
        "three dead ends and a room; 12 m x 11 m.",
        rects, (325, 175, 0), regions)


def loop():
    rects = [
        (0, 0, 900, 150), (0, 550, 900, 700), (0, 0, 150, 700), (750, 0, 900, 700),
    ]
    regions = [
        ("corner", (0, 0, 150, 150)), ("corner", (750, 0, 900, 150)),
        ("corner", (0, 550, 150, 700)), ("corner", (750, 550, 900, 700)),
        ("corridor", (0, 0, 900, 700)),
    ]
    return world(
        "loop",
        "A rectangular ring corridor (150 cm wide) around a solid block: four L corners joined "
        "by straight corridors; 9 m x 7 m.",
        rects, (450, 75, 0), regions)


def office():
    # rooms joined to the corridor by 100-150 cm doors
    rects = [
        (0, 300, 1200, 450),
        (0, 0, 350, 250), (150, 250, 250, 300),          # room 1 + door
        (450, 0, 800, 250), (550, 250, 700, 300),        # room 2 + door
        (300, 500, 750, 800), (450, 450, 600, 500),      # room 3 + door
    ]
    regions = [
        ("dead-end", (1050, 300, 1200, 450)),
        ("dead-end", (0, 300, 150, 450)),
        ("T-junction", (150, 300, 250, 450)),
        ("T-junction", (550, 300, 700, 450)),
        ("T-junction", (450, 300, 600, 450)),
        ("room", (0, 0, 350, 300)),
        ("room", (450, 0, 800, 300)),
        ("room", (300, 450, 750, 800)),
        ("corridor", (0, 300, 1200, 450)),
    ]
    return world(
        "office",
        "An office floor: a 150 cm corridor with two dead ends and three rooms off it through "
        "doors (T-junctions at the doors); 12 m x 8 m.",
        rects, (900, 375, 180), regions)


if __name__ == "__main__":
    for w in (corridors(), loop(), office()):
        with open(f"{w['name']}.json", "w") as f:
            text = json.dumps(w, indent=1)
            text = re.sub(r"\[\s+(-?[\d.]+),\s+(-?[\d.]+)\s+\]", r"[\1, \2]", text)
            f.write(text + "\n")
        print(w["name"], len(w["walls"]), "wall loops")
