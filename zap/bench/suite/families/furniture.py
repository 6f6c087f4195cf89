"""Furniture families: tables and stools, bookcases, chests of drawers (millimetres).

Joints are cut by subtracting the inserted solid from the receiving one
(tenons, dowels, dados, grooves, drawer bays), so every joint fits exactly.
Gaps between parts that must *not* touch are ``clear``: about 0.8 % of the
assembly's diagonal, three times the 0.25 % contact tolerance.
"""

from __future__ import annotations

import numpy as np

from zap.bench.suite.csg import Solid, box, cylinder, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import key, pick

CLEAR = 0.008  # fraction of the estimated diagonal kept between parts that do not mate
#: A drawer's pull along the top of its front (mm): proud enough of the front for a 2F-85's
#: fingertips (19 mm past the pad) to stay off it, thin enough to close on; it runs the
#: drawer's width less ``PULL_INSET`` at each end, so grasp sampling finds it on a large part.
PULL_DEPTH, PULL_THICKNESS, PULL_INSET = 30.0, 12.0, 20.0


def _dowels(d: Design, solids: list[Solid], a: int, b: int, name: str = "dowel") -> None:
    for s in solids:
        p = d.add(s, name, "pin", {"+z": "peg", "-z": "peg"}, name)
        d.mate(p, a)
        d.mate(p, b)


def table(n: int, rng: np.random.Generator) -> Design:
    """A top on legs (round tenons in sockets), aprons hung under the top on vertical dowels."""
    slots = {2: 1, 3: 0, 4: 4, 6: 6}
    options = [(legs, rails, dow) for legs, most in slots.items() for rails in range(most + 1)
               for dow in range(rails, 3 * rails + 1) if 1 + legs + rails + dow == n]
    legs, rails, dowel_count = pick(rng, options, "table", n)
    t = float(rng.uniform(20.0, 26.0))
    hl = float(rng.uniform(380.0, 460.0))
    kind = {2: "bench", 3: "stool", 4: "table", 6: "long table"}[legs]
    d = Design("table", "furniture",
               f"assemble a {kind} with {legs} legs in sockets under the top"
               + (f" and {rails} apron rail(s) on dowels" if rails else ""))
    if legs == 3:
        radius = float(rng.uniform(150.0, 190.0))
        top = cylinder(radius, (0, 0, hl), t, segments=32)
        rl = float(rng.uniform(15.0, 19.0))
        feet = []
        for i in range(3):
            a = 2 * np.pi * i / 3 + np.pi / 2
            x, y = 0.62 * radius * np.cos(a), 0.62 * radius * np.sin(a)
            tenon = cylinder(0.55 * rl, (x, y, hl - 1.0), t / 2 + 1.0)
            top -= tenon
            feet.append(cylinder(rl, (x, y, 0), hl) + tenon)
        tp = d.add(top, "seat", "base", {"-z": "blind_hole", "+z": "none"})
        for f in feet:
            d.mate(tp, d.add(f, "leg", "leg", {"+z": "peg", "-z": "flat"}, "leg"))
        return d
    lx = float(rng.uniform(700.0, 1000.0)) * (1.4 if legs == 6 else 1.0)
    ly = float(rng.uniform(420.0, 600.0)) if legs != 2 else float(rng.uniform(280.0, 360.0))
    clear = CLEAR * float(np.linalg.norm([lx, ly, hl]))
    s = float(rng.uniform(36.0, 46.0))
    top = box((-lx / 2, -ly / 2, hl), (lx / 2, ly / 2, hl + t))
    inset = s / 2 + float(rng.uniform(20.0, 40.0))
    leg_solids, leg_feet = [], []
    if legs == 2:
        for sx in (-1, 1):
            x = sx * (lx / 2 - inset - 30)
            slab = box((x - 15, -ly / 2 + 30, 0), (x + 15, ly / 2 - 30, hl))
            tenons = union([cylinder(7.0, (x, y, hl - 1.0), t / 2 + 1.0)
                            for y in (-ly / 4, ly / 4)])
            leg_solids.append(slab + tenons)
            leg_feet.append(tenons)
        xs = [-(lx / 2 - inset - 30), lx / 2 - inset - 30]
        spans = [((xs[0] + 15 + clear, 0.0), (xs[1] - 15 - clear, 0.0), "x")]
    else:
        xs = [-lx / 2 + inset, lx / 2 - inset] if legs == 4 else [-lx / 2 + inset, 0.0,
                                                                   lx / 2 - inset]
        ys = [-ly / 2 + inset, ly / 2 - inset]
        for x in xs:
            for y in ys:
                tenon = cylinder(0.3 * s, (x, y, hl - 1.0), t / 2 + 1.0)
                leg_solids.append(box((x - s / 2, y - s / 2, 0), (x + s / 2, y + s / 2, hl))
                                  + tenon)
                leg_feet.append(tenon)
        spans = []
        for y in ys:
            for x0, x1 in zip(xs, xs[1:], strict=False):
                spans.append(((x0 + s / 2 + clear, y), (x1 - s / 2 - clear, y), "x"))
        for x in (xs[0], xs[-1]):
            spans.append(((x, ys[0] + s / 2 + clear), (x, ys[1] - s / 2 - clear), "y"))
    top -= union(leg_feet)
    chosen = [spans[int(i)] for i in sorted(rng.choice(len(spans), rails, replace=False))]
    per_rail = [1] * rails
    for _ in range(dowel_count - rails):
        free = [i for i in range(rails) if per_rail[i] < 3]
        per_rail[free[int(rng.integers(len(free)))]] += 1
    hr, wr = float(rng.uniform(60.0, 80.0)), 20.0
    rail_parts = []
    for (p0, p1, axis), k in zip(chosen, per_rail, strict=True):
        if axis == "x":
            rail = box((p0[0], p0[1] - wr / 2, hl - hr), (p1[0], p0[1] + wr / 2, hl))
            centres = [(p0[0] + (p1[0] - p0[0]) * (i + 1) / (k + 1), p0[1]) for i in range(k)]
        else:
            rail = box((p0[0] - wr / 2, p0[1], hl - hr), (p0[0] + wr / 2, p1[1], hl))
            centres = [(p0[0], p0[1] + (p1[1] - p0[1]) * (i + 1) / (k + 1)) for i in range(k)]
        dowels = [cylinder(5.0, (x, y, hl - 20.0), 20.0 + t / 2) for x, y in centres]
        rail -= union(dowels)
        top -= union(dowels)
        rail_parts.append((rail, dowels, key("rail", abs(p1[0] - p0[0]) + abs(p1[1] - p0[1]), k)))
    tp = d.add(top, "top", "base", {"-z": "socket", "+z": "none"})
    for leg in leg_solids:
        lg = d.add(leg, "leg", "leg", {"+z": "peg", "-z": "flat"}, "slab" if legs == 2 else "leg")
        d.mate(tp, lg)
    for rail, dowels, k in rail_parts:
        r = d.add(rail, "apron rail", "rail", {"+z": "blind_hole"}, k)
        d.mate(tp, r)
        _dowels(d, dowels, tp, r)
    return d


def bookcase(n: int, rng: np.random.Generator) -> Design:
    """Bottom, two sides (in dados or on dowels), shelves in grooves, back panel, doweled top."""
    options = []
    for ks in range(0, 5):
        for top in (0, 1):
            for kt in (range(1, 5) if top else [0]):
                for back in (0, 1):
                    shelves = n - 3 - 2 * ks - top * (1 + 2 * kt) - back
                    if 0 <= shelves <= 10:
                        options.append((ks, top, kt, back, shelves))
    ks, has_top, kt, back, shelves = pick(rng, options, "bookcase", n)
    b = float(rng.uniform(17.0, 20.0))
    w = float(rng.uniform(600.0, 900.0))
    depth = float(rng.uniform(260.0, 340.0))
    pitch = min(float(rng.uniform(260.0, 330.0)), 1900.0 / (shelves + 1))
    h = b + pitch * (shelves + 1)
    clear = CLEAR * float(np.linalg.norm([w, depth, h]))
    groove = b / 3
    d = Design("bookcase", "furniture",
               f"assemble a bookcase: two sides on the bottom board, {shelves} shelf/shelves "
               "slid into grooves" + (", a back panel in grooves" if back else "")
               + (", and a top on dowels" if has_top else ""))
    bottom = box((-w / 2, 0, 0), (w / 2, depth, b))
    z_side = b - groove if ks == 0 else b
    sides = [box((sx * w / 2 - (b if sx > 0 else 0), 0, z_side),
                 (sx * w / 2 + (0 if sx > 0 else b), depth, h)) for sx in (-1, 1)]
    if ks == 0:
        bottom -= union(sides)
    inner = w / 2 - b + groove
    back_panel = None
    if back:
        back_panel = box((-inner, depth - 15.0, b - 6.0), (inner, depth - 9.0, h))
        bottom -= back_panel
        sides = [sd - back_panel for sd in sides]
    shelf_end = depth - 15.0 - clear if back else depth
    shelf_solids = []
    for i in range(shelves):
        z = b + pitch * (i + 1) - b / 2
        shelf = box((-inner, 0, z), (inner, shelf_end, z + b))
        shelf_solids.append(shelf)
        sides = [sd - shelf for sd in sides]
    ys = lambda k: [depth * (i + 1) / (k + 1) for i in range(k)]  # noqa: E731
    side_dowels = [[cylinder(4.0, (sx * (w / 2 - b / 2), y, b - 12.0), 24.0) for y in ys(ks)]
                   for sx in (-1, 1)]
    top_board = box((-w / 2, 0, h), (w / 2, depth, h + b)) if has_top else None
    top_dowels = [[cylinder(4.0, (sx * (w / 2 - b / 2), y, h - 12.0), 24.0) for y in ys(kt)]
                  for sx in (-1, 1)]
    for i in range(2):
        if ks:
            bottom -= union(side_dowels[i])
            sides[i] -= union(side_dowels[i])
        if has_top:
            sides[i] -= union(top_dowels[i])
            top_board -= union(top_dowels[i])
    bt = d.add(bottom, "bottom board", "base", {"+z": "slot" if ks == 0 or back else "blind_hole",
                                                "-z": "flat"})
    side_ids = []
    for i, sx in enumerate((-1, 1)):
        inner_side = "-x" if sx > 0 else "+x"
        sd = d.add(sides[i], "side panel", "panel",
                   {inner_side: "slot" if shelves or back else "none",
                    "-z": "flat" if ks == 0 else "blind_hole",
                    "+z": "blind_hole" if has_top else "none"},
                   None if back else "side")  # mirror images unless the back groove is absent
        side_ids.append(sd)
        d.mate(bt, sd)
        _dowels(d, side_dowels[i], bt, sd)
    for shelf in shelf_solids:
        sh = d.add(shelf, "shelf", "panel", {"+x": "peg", "-x": "peg"}, "shelf")
        for sd in side_ids:
            d.mate(sh, sd)
    if back_panel is not None:
        bk = d.add(back_panel, "back panel", "panel",
                   {"+x": "peg", "-x": "peg", "-z": "peg", "+z": "flat" if has_top else "none"})
        for p in (bt, *side_ids):
            d.mate(bk, p)
    if top_board is not None:
        tp = d.add(top_board, "top board", "cover", {"-z": "blind_hole"})
        for i, sd in enumerate(side_ids):
            d.mate(tp, sd)
            _dowels(d, top_dowels[i], sd, tp)
        if back_panel is not None:
            d.mate(tp, bk)
    return d


def chest(n: int, rng: np.random.Generator) -> Design:
    """A carcass with drawer bays, drawers sliding in, knobs on pegs, a doweled top and feet."""
    options = []
    for drawers in range(1, 9):
        for knobs in range(drawers, 2 * drawers + 1):
            for kt in (0, 2, 3, 4):
                for feet in (0, 4):
                    if 1 + drawers + knobs + (1 + kt if kt else 0) + feet == n:
                        options.append((drawers, knobs, kt, feet))
    drawers, knobs, kt, feet = pick(rng, options, "chest", n)
    cols = 1 if drawers <= 4 else 2
    rows = -(-drawers // cols)
    f = 18.0
    bay_w = float(rng.uniform(380.0, 520.0)) / cols
    bay_h = float(rng.uniform(120.0, 170.0))
    depth = float(rng.uniform(380.0, 460.0))
    width = cols * bay_w + (cols + 1) * f
    zc = 60.0 if feet else 0.0
    height = rows * bay_h + (rows + 1) * f
    clear = CLEAR * float(np.linalg.norm([width, depth, height + zc]))
    d = Design("chest", "furniture",
               f"assemble a chest of {drawers} drawer(s): slide the drawers into the carcass, "
               "fit the knobs" + (", the top on dowels" if kt else "")
               + (" and the feet" if feet else ""))
    carcass = box((-width / 2, 0, zc), (width / 2, depth, zc + height))
    bays = []
    for i in range(drawers):
        c, r = i % cols, i // cols
        x0 = -width / 2 + f + c * (bay_w + f)
        z0 = zc + f + r * (bay_h + f)
        bays.append(((x0, 0.0, z0), (x0 + bay_w, depth - f, z0 + bay_h)))
    carcass -= union([box((lo[0], -1.0, lo[2]), hi) for lo, hi in bays])
    overlay = max(0.0, f / 2 - clear)
    per = [1] * drawers
    for i in rng.permutation(drawers)[: knobs - drawers]:
        per[int(i)] = 2
    drawer_parts = []
    for (lo, hi), k in zip(bays, per, strict=True):
        outer = box(lo, hi)
        wall = 12.0
        hollow = box((lo[0] + wall, lo[1] + wall, lo[2] + wall),
                     (hi[0] - wall, hi[1] - wall, hi[2] + 1))
        front = box((lo[0] - overlay, -wall, lo[2] - overlay), (hi[0] + overlay, 0.0,
                                                                hi[2] + overlay))
        zk = (lo[2] + hi[2]) / 2
        xk = [(lo[0] + hi[0]) / 2] if k == 1 else [lo[0] + (hi[0] - lo[0]) * q for q in
                                                   (0.25, 0.75)]
        pegs = [cylinder(4.0, (x, -wall + 6.0, zk), -16.0, axis="y") for x in xk]
        knob_solids = [cylinder(12.0, (x, -wall - 10.0, zk), -18.0, axis="y") + pg
                       for x, pg in zip(xk, pegs, strict=True)]
        # A pull along the front's top edge: a drawer fills its bay, so the only place a
        # gripper can hold it is something proud of the front (knobs come later).
        top = hi[2] + overlay
        pull = box((lo[0] + PULL_INSET, -wall - PULL_DEPTH, top - PULL_THICKNESS),
                   (hi[0] - PULL_INSET, -wall, top))
        drawer = (outer - hollow + front + pull) - union(pegs)
        drawer_parts.append((drawer, knob_solids, key("drawer", k)))
    dowels = []
    top = None
    if kt:
        top = box((-width / 2 - 15, -15.0, zc + height), (width / 2 + 15, depth, zc + height + 22))
        xs = [(-width / 2 + f / 2, depth * q) for q in (0.3, 0.7)] + [
            (width / 2 - f / 2, depth * q) for q in (0.3, 0.7)]
        dowels = [cylinder(4.0, (x, y, zc + height - 12.0), 22.0) for x, y in xs[:kt]]
        carcass -= union(dowels)
        top -= union(dowels)
    foot_solids = []
    if feet:
        for sx in (-1, 1):
            for y in (60.0, depth - 60.0):
                x = sx * (width / 2 - 40.0)
                foot = cylinder(22.0, (x, y, 0), zc) + cylinder(6.0, (x, y, zc), 12.0)
                foot_solids.append(foot)
        carcass -= union(foot_solids)
    cs = d.add(carcass, "carcass", "base", {"-y": "socket", "+z": "blind_hole" if kt else "none",
                                             "-z": "blind_hole" if feet else "flat"})
    for drawer, knob_solids, k in drawer_parts:
        dr = d.add(drawer, "drawer", "body", {"+y": "flat", "-y": "blind_hole", "+z": "socket"}, k)
        d.mate(cs, dr)
        for ks in knob_solids:
            kn = d.add(ks, "knob", "connector", {"+y": "peg"}, "knob")
            d.mate(kn, dr)
    if top is not None:
        tp = d.add(top, "top", "cover", {"-z": "blind_hole"})
        d.mate(cs, tp)
        _dowels(d, dowels, cs, tp)
    for foot in foot_solids:
        d.mate(cs, d.add(foot, "foot", "leg", {"+z": "peg"}, "foot"))
    return d
