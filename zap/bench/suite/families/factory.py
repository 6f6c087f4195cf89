"""Factory families: shaft stacks, bolted flanges, housings with covers, plates on dowels.

Dimensions are millimetres; the thread-bearing families (shaft stacks, flanges,
housings) use real helical threads from :mod:`zap.bench.suite.fasteners`.
"""

from __future__ import annotations

import numpy as np

from zap.bench.suite.csg import box, cylinder, gear, tube, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import (
    FINGER_ROOM,
    KNOB_RADIUS,
    grip_knob,
    key,
    pick,
    split,
    turning_reach,
)
from zap.bench.suite.fasteners import GRIP_HEAD, Thread, bolt_down, nut
from zap.verify.gripper import STROKE

THROUGH = {"+z": "hole", "-z": "hole"}
#: Height of a flange's weld neck (mm): a gasket's tab is held with the closing axis
#: vertical, and the 2F-85's linkage spans about 66 mm either side of the pads.
NECK = 70.0
#: Widest a part may be across where the robot must hold it (mm): the Robotiq 2F-85's
#: stroke, less a margin for the open fingers.
GRIP_SPAN = STROKE * 1e3 - 5.0


def shaft_stack(n: int, rng: np.random.Generator) -> Design:
    """Shafts in blind bores of a housing, gears/bearings/spacers slid on, a nut on each.

    Built for a 2F-85: every item is at least :data:`GRIP_HEAD` tall (held across its
    outside with the fingertips on the item below), and the shafts stand far enough apart
    that the fingers turning one nut clear the neighbouring stack.
    """
    if n < 3:
        raise ValueError(f"family 'shaft_stack' cannot make an assembly of {n} parts")
    shafts = 1 if n <= 10 else 2 if n <= 20 else 3
    per_shaft = split(n - 1 - 2 * shafts, shafts, rng)
    r = float(rng.uniform(5.0, 7.0))
    r_max = float(rng.uniform(18.0, 24.0))
    reach = turning_reach(1.8 * r)  # round the nut as it is turned on
    spacing = r_max + reach + 2.0
    hb = float(rng.uniform(14.0, 20.0))
    bore = 0.6 * hb
    d = Design("shaft_stack", "factory",
               f"assemble a gearbox stack: {shafts} shaft(s) in the housing with gears, bearings "
               "and spacers slid on, each retained by a screwed-on nut")
    xs = [(i - (shafts - 1) / 2) * spacing for i in range(shafts)]
    housing = box((xs[0] - spacing / 2, -spacing / 2, 0), (xs[-1] + spacing / 2, spacing / 2, hb))
    housing -= union([cylinder(r, (cx, 0, hb - bore), bore + 1.0) for cx in xs])
    base = d.add(housing, "housing", "base", {"+z": "blind_hole", "-z": "flat"})
    kinds = [("gear", "gear"), ("bearing", "ring"), ("spacer", "ring")]
    for cx, m in zip(xs, per_shaft, strict=True):
        z = hb
        items = []
        for _ in range(m):
            kind, role = kinds[int(rng.integers(3))]
            h = GRIP_HEAD + (float(rng.choice([0.0, 2.0, 4.0])) if kind != "spacer" else 0.0)
            if kind == "gear":
                ro = float(rng.uniform(0.6, 1.0)) * r_max
                ro = round(ro, 1)
                solid = gear(ro - 2.5, ro, max(12, int(ro)), r, (cx, 0, z), h)
                k = key("gear", ro, h)
            elif kind == "bearing":
                solid = tube(2 * r + 4, r, (cx, 0, z), h)
                k = key("bearing", h)
            else:
                solid = tube(r + 3, r, (cx, 0, z), h)
                k = key("spacer", h)
            items.append(d.add(solid, kind, role, dict(THROUGH), k))
            z += h
        thread = Thread(cx, 0.0, z, 1.6 * r + 2.0, r)
        shaft = cylinder(r, (cx, 0, hb - bore), z - hb + bore) + thread.solid()
        s = d.add(shaft, "shaft", "shaft", {"-z": "peg", "+z": "thread"}, key("shaft", z))
        nt = d.add(nut(thread, z, 1.6 * r), "retaining nut", "nut",
                   {"+z": "thread", "-z": "thread"}, "nut")
        below = [base, *items]
        for lo, hi in zip(below, [*items, nt], strict=True):
            d.mate(lo, hi)
        for p in [base, *items, nt]:
            d.mate(s, p)
    return d


def bolted_flange(n: int, rng: np.random.Generator) -> Design:
    """A blind flange on a flange's spigot, optional gasket, bolts into tapped holes or
    studs pressed into the lower flange with a nut on each.

    Built for a 2F-85, upright (everything goes on from above): the blind flange is held
    by a knob, so it may be wider than the stroke, the gasket by a tab past the rim (the
    lower flange stands on a weld neck so the fingers there clear the table); the bolt
    circle is large enough that the fingers turning one nut or bolt clear its neighbours,
    the knob and the spigot; nut and bolt heads are at least :data:`GRIP_HEAD` tall. (No
    washers: a 2 mm ring lying on a face leaves the fingertips nothing to close on.)
    """
    options = [(tapped, g, b) for tapped in (False, True) for g in (0, 1) for b in range(1, 15)
               if not (tapped and b > 4) and 2 + g + b * (1 if tapped else 2) == n
               and (b >= 2 or n == 3)]
    tapped, g, b = pick(rng, options, "bolted_flange", n)
    rb = float(rng.uniform(3.5, 4.5))
    head = 1.8 * rb  # nut and bolt head radius (bolt_down, nut)
    reach = turning_reach(head)
    apart = reach + head + 2.0  # nut to nut along the bolt circle
    need = max(KNOB_RADIUS + reach + 2.0, apart / (2 * np.sin(np.pi / b)) if b > 1 else 0.0)
    bolt_circle = max(float(rng.uniform(44.0, 56.0)), need)
    radius = bolt_circle + 2.6 * rb
    spigot = min(0.45 * bolt_circle, bolt_circle - reach - 2.0)
    t1 = float(rng.uniform(14.0, 18.0)) if tapped else float(rng.uniform(10.0, 13.0))
    tg = 2.5 * g
    t2 = float(rng.uniform(9.0, 12.0))
    top = t1 + tg + t2
    nut_h = max(1.6 * rb, GRIP_HEAD)
    depth = 0.6 * t1
    d = Design("bolted_flange", "factory",
               f"bolt a blind flange onto a flange with {b} "
               + ("bolt(s) screwed into tapped holes" if tapped else "stud(s) and nut(s)")
               + (" over a gasket" if g else ""))
    phase = float(rng.uniform(0, np.pi))
    pts = [(bolt_circle * np.cos(2 * np.pi * i / b + phase),
            bolt_circle * np.sin(2 * np.pi * i / b + phase)) for i in range(b)]
    fasteners = []  # (solid, its seat in the lower flange, thread of its nut or None)
    for x, y in pts:
        if tapped:
            solid, th = bolt_down(x, y, top, rb, tg + t2, depth)
            fasteners.append((solid, th.solid(), None))
        else:  # a stud pressed into a blind hole (a tapped one per stud costs too many faces)
            seat = cylinder(rb, (x, y, t1 - depth), depth)
            upper_th = Thread(x, y, top, nut_h + 2.0, rb)
            solid = seat + cylinder(rb, (x, y, t1), tg + t2) + upper_th.solid()
            fasteners.append((solid, seat, upper_th))
    holes = union([cylinder(rb, (x, y, -1.0), top + 2.0) for x, y in pts])
    locator = cylinder(spigot, (0, 0, t1), tg + 4.0, segments=32)  # into the blind flange
    # A weld neck lifts the flange clear of the table for the fingers holding the gasket.
    neck = tube(spigot + 4.0, 0.5 * spigot, (0, 0, -NECK), NECK)
    lower = cylinder(radius, (0, 0, 0), t1, segments=32) + locator + neck
    lower -= cylinder(0.5 * spigot, (0, 0, -NECK - 1.0), NECK + t1 + tg + 6.0)
    lower -= union([seat for _, seat, _ in fasteners])
    lo = d.add(lower, "lower flange", "base", {"+z": "peg", "-z": "flat"})
    upper = cylinder(radius, (0, 0, t1 + tg), t2, segments=32) - holes - locator
    upper += grip_knob(0.0, 0.0, top)
    up = d.add(upper, "blind flange", "cover", {"-z": "blind_hole", "+z": "flat"})
    if g:
        # A handle tab out past the rim: the only place fingers fit round a thin gasket.
        tab = box((radius - 4.0, -10.0, t1), (radius + 18.0, 10.0, t1 + tg))
        gasket = (cylinder(radius - 3.0, (0, 0, t1), tg, segments=32)
                  + tab.rotate((0.0, 0.0, float(np.degrees(phase + np.pi / b))))
                  - holes - cylinder(spigot, (0, 0, t1 - 1), tg + 2, segments=32))
        gs = d.add(gasket, "gasket", "other", dict(THROUGH))
        d.mate(lo, gs)
        d.mate(gs, up)
    d.mate(lo, up)
    for solid, _, upper_th in fasteners:
        name, feats = (("bolt", {"-z": "thread", "+z": "flat"}) if upper_th is None
                       else ("stud", {"-z": "peg", "+z": "thread"}))
        bt = d.add(solid, name, "fastener", feats, name)
        d.mate(bt, lo)
        d.mate(bt, up)
        if g:
            d.mate(bt, gs)
        if upper_th is not None:
            nt = d.add(nut(upper_th, top, nut_h), "nut", "nut",
                       {"+z": "thread", "-z": "thread"}, "nut")
            d.mate(nt, bt)
            d.mate(nt, up)
    return d


def _ring(hx: float, hy: float, pitch: float) -> list[tuple[float, float]]:
    """Spots on the rectangle of half sides ``hx``, ``hy`` (corners included), in order round
    it, evenly spaced along each side and no closer than ``pitch``."""
    a, b = int(2 * hx // pitch), int(2 * hy // pitch)
    xs = [-hx + 2 * hx * i / a for i in range(a)]
    ys = [-hy + 2 * hy * i / b for i in range(b)]
    return ([(x, -hy) for x in xs] + [(hx, y) for y in ys] + [(-x, hy) for x in xs]
            + [(-hx, -y) for y in ys])


def housing_cover(n: int, rng: np.random.Generator) -> Design:
    """A pocketed housing holding cartridges in floor sockets, a knobbed cover on dowel pins,
    and cap screws round the rim.

    Built for a 2F-85: each cartridge stands :data:`FINGER_ROOM` clear of its neighbours
    and of the pocket's walls (fingers fit beside it, closing along either axis), the
    cover is held by a knob, and the cap screws keep their heads and the knob out of the
    circle the fingertips sweep as a screw is turned in. Large sizes take a larger
    housing, not cartridges packed tighter (at most 4 screws: each tapped hole costs the
    housing about a thousand faces).
    """
    options = [(s, p, c) for s in range(1, 5) for p in (0, 2) for c in range(0, 13)
               if 2 + s + p + c == n and (s >= 2 or n <= 4)]
    screws, pins, contents = pick(rng, options, "housing_cover", n)
    wall, floor, tc, rs = 10.0, 8.0, 6.0, 2.8
    head = 1.8 * rs  # the cap screw's head radius (bolt_down)
    reach = turning_reach(head)
    pitch = head + reach
    rc = float(rng.uniform(8.0, 11.0))
    rows = 1 if contents <= 3 else 2 if contents <= 8 else 3
    cols = -(-contents // rows)
    step = 2 * rc + FINGER_ROOM  # cartridge to cartridge: a fingertip fits between
    half_pocket = [(k - 1) / 2 * step + rc + FINGER_ROOM + 1.0 for k in (max(cols, 1), rows)]
    length = max(float(rng.uniform(90.0, 140.0)), 2 * (half_pocket[0] + wall))
    width = max(float(rng.uniform(70.0, 100.0)), 2 * (half_pocket[1] + wall))
    hy = width / 2 - wall / 2

    def ring() -> list[tuple[float, float]]:
        return [sp for sp in _ring(length / 2 - wall / 2, hy, pitch)
                if np.hypot(*sp) >= KNOB_RADIUS + reach + 1.0]

    while len(ring()) < screws + pins:  # a short housing has no room for them all
        length += pitch
    height = float(rng.uniform(40.0, 55.0))
    d = Design("housing_cover", "factory",
               f"close a housing: place {contents} cartridge(s) in the pocket, locate the cover"
               + (" on dowel pins" if pins else "") + f" and fix it with {screws} cap screw(s)")
    housing = box((-length / 2, -width / 2, 0), (length / 2, width / 2, height))
    housing -= box((-length / 2 + wall, -width / 2 + wall, floor),
                   (length / 2 - wall, width / 2 - wall, height + 1))
    cover = box((-length / 2, -width / 2, height), (length / 2, width / 2, height + tc))
    cover += grip_knob(0.0, 0.0, height + tc)
    spots = ring()
    chosen = [spots[int(i * len(spots) / (screws + pins))] for i in range(screws + pins)]
    pin_spots = chosen[:: max(1, (screws + pins) // 2)][:pins]  # two spots across the ring
    fixings = []
    for x, y in (sp for sp in chosen if sp not in pin_spots):
        solid, th = bolt_down(x, y, height + tc, rs, tc, 6.0, hex_head=False)
        housing -= th.solid()
        cover -= cylinder(rs, (x, y, height - 1), tc + 2)
        fixings.append(("cap screw", "fastener", solid, {"-z": "thread", "+z": "flat"}, "screw"))
    for x, y in pin_spots:
        pin = cylinder(2.5, (x, y, height - 6.0), 10.0)
        housing -= pin
        cover -= pin
        fixings.append(("dowel pin", "pin", pin, {"+z": "peg", "-z": "peg"}, "pin"))
    hc = height - floor - 4.0
    items = []
    for i in range(contents):
        cx = (i % cols - (cols - 1) / 2) * step
        cy = (i // cols - (rows - 1) / 2) * step
        cart = cylinder(rc, (cx, cy, floor - 3.0), hc + 3.0)
        housing -= cart
        items.append(cart)
    hs = d.add(housing, "housing", "base", {"+z": "socket", "-z": "flat"})
    cv = d.add(cover, "cover", "cover", {"-z": "flat", "+z": "hole"})
    d.mate(hs, cv)
    for name, role, solid, feats, dup in fixings:
        f = d.add(solid, name, role, feats, dup)
        d.mate(f, hs)
        d.mate(f, cv)
    for cart in items:
        c = d.add(cart, "cartridge", "body", {"-z": "peg", "+z": "flat"}, key("cartridge", rc))
        d.mate(c, hs)
    return d


def dowel_plates(n: int, rng: np.random.Generator) -> Design:
    """A stepped stack of plates, each located on the one below by dowel pins (standing
    out of the plate below far enough for the 2F-85 to hold them)."""
    if n < 3:
        raise ValueError(f"family 'dowel_plates' cannot make an assembly of {n} parts")
    layers = int(rng.integers(-(-(n - 1) // 5), (n - 1) // 2 + 1))
    pins = [c - 1 for c in split(n - 1, layers, rng)]
    size = float(rng.uniform(120.0, 160.0))
    # Narrow enough across y for the gripper to hold each plate by its long sides.
    width = float(rng.uniform(0.8, 1.0)) * GRIP_SPAN
    shrink = min(float(rng.uniform(6.0, 12.0)), (width / 2 - 18.0) / layers)
    # A pin stands well out of its plate, its centre of mass (where grasps are sought
    # first) high enough for the 2F-85's fingertips to stop above the face; a plate takes
    # the pins from below and, higher up, those of the next plate from above.
    rise, sunk = GRIP_HEAD + 4.0, 4.0
    t = rise + sunk + float(rng.uniform(2.0, 5.0))
    rp = float(rng.uniform(2.5, 3.5))
    d = Design("dowel_plates", "factory",
               f"stack {layers} plate(s) on the base plate, each located by dowel pins")
    plates = [box((-size / 2, -width / 2, 0), (size / 2, width / 2, t))]
    pin_sets = []
    for i, count in enumerate(pins):
        hx, hy = size / 2 - shrink * (i + 1), width / 2 - shrink * (i + 1)
        z = t * (i + 1)
        plates.append(box((-hx, -hy, z), (hx, hy, z + t)))
        ix, iy = hx - 8.0 - 4.0 * (i % 2), hy - 8.0 - 2.0 * (i % 2)
        corners = [(ix, iy), (-ix, -iy), (-ix, iy), (ix, -iy)]
        pts = corners[:count]
        solids = [cylinder(rp, (x, y, z - sunk), sunk + rise) for x, y in pts]
        plates[i] -= union(solids)
        pin_sets.append(solids)
    for i in range(len(pins)):
        plates[i + 1] -= union(pin_sets[i])
    ids = [d.add(plates[0], "base plate", "base", {"+z": "blind_hole", "-z": "flat"})]
    for i in range(len(pins)):
        ids.append(d.add(plates[i + 1], f"plate {i + 1}", "panel",
                         {"-z": "blind_hole", "+z": "blind_hole" if i + 1 < len(pins) else "flat"}))
        d.mate(ids[i], ids[i + 1])
    for i, solids in enumerate(pin_sets):
        for s in solids:
            p = d.add(s, "dowel pin", "pin", {"+z": "peg", "-z": "peg"}, key("pin", rp))
            d.mate(p, ids[i])
            d.mate(p, ids[i + 1])
    return d
