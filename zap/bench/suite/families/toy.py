"""Toy families: stud-brick builds, wooden vehicles and trains, ring-stacking towers (mm)."""

from __future__ import annotations

import numpy as np

from zap.bench.suite.csg import Solid, box, cylinder, tube, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import key, pick, split

PITCH, BRICK_H, STUD_R, STUD_H = 8.0, 9.6, 2.4, 1.8
STUD_SEGMENTS = 16
#: How far (mm) an axle runs past its wheel or cap and a cabin peg stands proud of the
#: chassis: room for a 2F-85's 22 mm wide fingers to hold them while they go in.
AXLE_GRIP, PEG_GRIP = 12.0, 24.0
#: Radial interference of a stud in its cavity (mm): stud bricks hold by clutch, a press
#: fit the twin counts as fastened (an overhanging brick stays put, as a real one does).
CLUTCH = 0.08


def _studs(x0: int, x1: int, y0: int, y1: int, z: float, shrink: float = 0.0) -> list[Solid]:
    return [cylinder(STUD_R - shrink, ((i + 0.5) * PITCH, (j + 0.5) * PITCH, z), STUD_H,
                     segments=STUD_SEGMENTS) for i in range(x0, x1) for j in range(y0, y1)]


def _brick_rows(count: int, rng: np.random.Generator) -> list[tuple[int, int, int, int, int]]:
    """Brick cells (layer, x0, x1, y0, y1) in studs for a wall, tower or stepped pyramid."""
    style = ["wall", "tower", "steps"][int(rng.integers(3))]
    depth = int(rng.integers(1, 3))
    width = {"wall": int(rng.integers(8, 15)), "tower": int(rng.integers(3, 6)),
             "steps": int(rng.integers(8, 13))}[style]
    bricks: list[tuple[int, int, int, int, int]] = []
    layer = 0
    while len(bricks) < count:
        # Steps narrow by a stud a side per layer down to two studs, then rise as a tower:
        # every layer lies on the one below (bricks touching only side by side do not hold).
        inset = min(layer, (width - 2) // 2) if style == "steps" else 0
        lo, hi = inset, width - inset
        x = lo + (layer % 2)
        if x > lo:
            bricks.append((layer, lo, x + 1, 0, depth))
            x += 1
        while x < hi and len(bricks) < count:
            length = min(int(rng.integers(2, 5)), hi - x)
            if hi - x - length == 1:
                length += 1
            bricks.append((layer, x, x + length, 0, depth))
            x += length
        layer += 1
    return bricks[:count]


def brick_build(n: int, rng: np.random.Generator) -> Design:
    """Bricks with studs on top and matching cavities below, built up on a studded baseplate."""
    if n < 3:
        raise ValueError(f"family 'brick_build' cannot make an assembly of {n} parts")
    cells = _brick_rows(n - 1, rng)
    x_max = max(c[2] for c in cells) + 1
    y_max = max(c[4] for c in cells) + 1
    d = Design("brick_build", "toy",
               f"build a {n - 1}-brick structure on the baseplate, studs into cavities")
    plate = box((-PITCH, -PITCH, -3.2), (x_max * PITCH, y_max * PITCH, 0.0))
    plate += union(_studs(-1, x_max, -1, y_max, 0.0))
    bp = d.add(plate, "baseplate", "base", {"+z": "stud", "-z": "flat"})
    ids = []
    for layer, x0, x1, y0, y1 in cells:
        z = layer * BRICK_H
        body = box((x0 * PITCH, y0 * PITCH, z), (x1 * PITCH, y1 * PITCH, z + BRICK_H))
        body += union(_studs(x0, x1, y0, y1, z + BRICK_H))
        body -= union(_studs(x0, x1, y0, y1, z, shrink=CLUTCH))
        ids.append(d.add(body, f"brick {x1 - x0}x{y1 - y0}", "brick",
                         {"+z": "stud", "-z": "socket"}, key("brick", x1 - x0, y1 - y0)))
        if layer == 0:
            d.mate(bp, ids[-1])
    for i, a in enumerate(cells):
        for j in range(i + 1, len(cells)):
            b = cells[j]
            if (abs(a[0] - b[0]) <= 1 and a[1] <= b[2] and b[1] <= a[2] and a[3] <= b[4]
                    and b[3] <= a[4]):
                d.mate(ids[i], ids[j])
    return d


def toy_vehicle(n: int, rng: np.random.Generator) -> Design:
    """Wooden cars coupled into a train: axles through the chassis, wheels, caps, a cabin."""
    options = []
    for cars in (1, 2, 3):
        for axles in ([1, 2, 3] if cars == 1 else [2]):
            for capped in range(cars * axles + 1):
                for pegs in (0, 1, 2):
                    count = (cars * (1 + 3 * axles) + 2 * capped + (1 + pegs if pegs else 0)
                             + cars - 1)
                    if count == n:
                        options.append((cars, axles, capped, pegs))
    cars, axles, capped, pegs_n = pick(rng, options, "toy_vehicle", n)
    length = float(rng.uniform(120.0, 160.0))
    width, height = float(rng.uniform(56.0, 68.0)), float(rng.uniform(24.0, 30.0))
    rw, ww, ra, gap, gw = float(rng.uniform(17.0, 21.0)), 12.0, 3.5, 30.0, 4.0
    zc = rw - 6.0
    za = zc + height / 2
    d = Design("toy_vehicle", "toy",
               f"assemble a toy {'train of ' + str(cars) + ' cars' if cars > 1 else 'car'}: "
               "axles through the chassis, wheels on the axles"
               + (", axle caps" if capped else "") + (", a cabin on pegs" if pegs_n else "")
               + (", cars joined by couplers" if cars > 1 else ""))
    chassis_ids = []
    cap_len = 5.0
    for c in range(cars):
        x0 = c * (length + gap)
        chassis = box((x0, -width / 2, zc), (x0 + length, width / 2, zc + height))
        ax_x = [x0 + rw + 8.0 + (length - 2 * rw - 16.0) * i / max(axles - 1, 1)
                for i in range(axles)] if axles > 1 else [x0 + length / 2]
        caps_here = [c * axles + i < capped for i in range(axles)]
        halves = [width / 2 + gw + ww + (cap_len - 2.0 if cp else 2.0) + AXLE_GRIP
                  for cp in caps_here]
        axle_solids = [cylinder(ra, (x, -hf, za), 2 * hf, axis="y")
                       for x, hf in zip(ax_x, halves, strict=True)]
        chassis -= union(axle_solids)
        pegs, cab = [], None
        if pegs_n and c == 0:
            cx0, cx1 = x0 + 0.15 * length, x0 + 0.6 * length
            pegs = [cylinder(4.0, (x, 0.0, zc + height - 8.0), 8.0 + PEG_GRIP)
                    for x in [(cx0 + 15.0, cx1 - 15.0), ((cx0 + cx1) / 2,)][2 - pegs_n]]
            cab = box((cx0, -width / 2 + 6, zc + height), (cx1, width / 2 - 6, zc + height + 34))
            chassis -= union(pegs)
            cab -= union(pegs)
        if c > 0:
            bar = box((x0 - gap - 20.0, -8.0, zc + height), (x0 + 20.0, 8.0, zc + height + 6.0))
            hooks = [cylinder(3.5, (x, 0.0, zc + height - 8.0), 8.0) for x in (x0 - gap - 10.0,
                                                                                  x0 + 10.0)]
            chassis -= hooks[1]
            d.parts[chassis_ids[-1]].solid -= hooks[0]
            coupler = (bar, hooks)
        ch = d.add(chassis, "chassis", "base" if c == 0 else "body",
                   {"+y": "hole", "-y": "hole", "+z": "blind_hole" if pegs_n or cars > 1 else "flat"},
                   key("chassis", axles, float(c > 0)))
        if c > 0:
            bar, hooks = coupler
            cp = d.add(bar + union(hooks), "coupler", "connector", {"-z": "peg"}, "coupler")
            d.mate(cp, chassis_ids[-1])
            d.mate(cp, ch)
        chassis_ids.append(ch)
        for axle, half, has_caps in zip(axle_solids, halves, caps_here, strict=True):
            ax = d.add(axle, "axle", "shaft", {"+y": "peg", "-y": "peg"}, key("axle", half))
            d.mate(ax, ch)
            for side in (-1, 1):
                y_in = side * (width / 2 + gw)
                y0 = min(y_in, y_in + side * ww)
                xs = axle.bounding_box()
                x = (xs[0] + xs[3]) / 2
                wheel = tube(rw, ra, (x, y0, za), ww, axis="y")
                wh = d.add(wheel, "wheel", "wheel", {"+y": "hole", "-y": "hole"}, key("wheel", rw))
                d.mate(wh, ax)
                if has_caps:
                    yc = y_in + side * ww
                    cap = cylinder(6.0, (x, yc, za), side * cap_len, axis="y") - axle
                    cp = d.add(cap, "axle cap", "fastener",
                               {"+y": "hole", "-y": "hole"}, "cap")
                    d.mate(cp, ax)
                    d.mate(cp, wh)
        if cab is not None:
            cb = d.add(cab, "cabin", "cover", {"-z": "blind_hole"})
            d.mate(cb, ch)
            for pg in pegs:
                p = d.add(pg, "peg", "pin", {"+z": "peg", "-z": "peg"}, "peg")
                d.mate(p, ch)
                d.mate(p, cb)
    d.base = chassis_ids[0]
    return d


def stacking_toy(n: int, rng: np.random.Generator) -> Design:
    """Rings of decreasing size stacked on one to three poles, each pole optionally capped."""
    options = [(poles, caps) for poles in (1, 2, 3) for caps in range(poles + 1)
               if n - 1 - poles - caps >= poles and (n - 1 - poles - caps) / poles <= 9]
    poles, caps = pick(rng, options, "stacking_toy", n)
    rings = split(n - 1 - poles - caps, poles, rng)
    rp, ring_h = 6.0, float(rng.uniform(10.0, 14.0))
    r_big = float(rng.uniform(32.0, 40.0))
    spacing = 2 * r_big + 12.0
    hb = 15.0
    d = Design("stacking_toy", "toy",
               f"stack {sum(rings)} ring(s) largest first on {poles} pole(s) in the base"
               + (" and cap the poles" if caps else ""))
    xs = [(i - (poles - 1) / 2) * spacing for i in range(poles)]
    if poles == 1:
        base = cylinder(r_big + 10.0, (0, 0, 0), hb, segments=32)
    else:
        base = box((xs[0] - spacing / 2, -spacing / 2, 0), (xs[-1] + spacing / 2, spacing / 2, hb))
    pole_solids = []
    for x, m in zip(xs, rings, strict=True):
        top = hb + m * ring_h + 10.0
        pole_solids.append(cylinder(rp, (x, 0, hb - 10.0), top - hb + 10.0))
    base -= union(pole_solids)
    bs = d.add(base, "base", "base", {"+z": "blind_hole", "-z": "flat"})
    for j, (x, m, pole) in enumerate(zip(xs, rings, pole_solids, strict=True)):
        pl = d.add(pole, "pole", "shaft", {"-z": "peg", "+z": "peg"}, key("pole", m))
        d.mate(bs, pl)
        below = bs
        for i in range(m):
            ro = r_big - (r_big - rp - 6.0) * i / 9
            ring = tube(ro, rp, (x, 0, hb + i * ring_h), ring_h)
            rg = d.add(ring, "ring", "ring", {"+z": "hole", "-z": "hole"}, key("ring", ro))
            d.mate(rg, pl)
            d.mate(rg, below)
            below = rg
        if j < caps:
            z = hb + m * ring_h
            cap = cylinder(11.0, (x, 0, z), 16.0, segments=32) - pole
            cp = d.add(cap, "cap", "cover", {"-z": "blind_hole"}, "cap")
            d.mate(cp, pl)
            d.mate(cp, below)
    return d
