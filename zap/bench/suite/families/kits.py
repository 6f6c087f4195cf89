"""Flat-pack kits that trap a planner: panel kits with many identical screws, lidded crates.

Both reproduce failures seen on real furniture kits (issue 17), in millimetres:

* ``panel_kit`` — a step stool: two side frames joined by rails (short tenons in blind
  mortises), each rail end fixed by one identical screw through the side, a step in
  through-dados, a top on one dowel per side, small fittings (glides under the sides, a
  knob on the top). Every rail must be in before the second side closes on the tenons,
  and the screws of that side only after it: a planner that screws early and puts the
  second side on before the last rail spends its budget permuting identical screws.
* ``crate`` — a floor and a lid of the same footprint, each with a perimeter groove that
  takes the four walls, corner screws through the long walls into the short ones, loose
  contents on the floor and handles on the lid. The lid receives more parts than the floor
  (walls and handles), so it looks like the base; from the lid the contents can never get
  in (they touch only the floor, and the floor closes the box).
"""

from __future__ import annotations

import numpy as np

from zap.bench.suite.csg import box, cylinder, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import FINGER_ROOM, pick
from zap.verify.gripper import LINK_OUTER, PALM_HALF

CLEAR = 0.008  # fraction of the estimated diagonal kept between parts that do not mate

#: A screw's head (a knurled thumb screw's) stands this far out of the face it rests on (mm):
#: the 2F-85 holds a screw by its head while driving it, with PAD_ENGAGE of pad on it and its
#: fingertips short of the face by more than the contact tolerance. A 4 mm pan head left no
#: such grasp; an 8 mm head left too few of the sampled grasps (crate 14, seeds 0 and 2).
HEAD_LENGTH = 12.0

#: How far a rail's screws stand from the sides' front and back edges (mm): the 2F-85's
#: linkage reaches LINK_OUTER (about 62 mm) from the closing line, plus a margin.
EDGE_ROOM = round(LINK_OUTER[0] * 1e3) + 8.0
#: Room (mm) between a crate's end walls and its first and last items: the gripper's palm
#: (PALM_HALF, 37.5 mm beside the closing line) reaches down past the item's top.
END_ROOM = round(PALM_HALF[1] * 1e3) + 8.0

#: (y, z) corners of the rail positions, filled in this order (front-low first)
_RAIL_SLOTS = ("front-low", "back-low", "back-high", "front-high")


def _screw_x(x_face: float, inward: float, y: float, z: float, shank: float, r: float
             ) -> tuple:
    """A screw along x whose head rests on the face at ``x_face``; the shank points
    ``inward`` (+1 or -1) for ``shank`` mm. Returns (screw solid, shank solid)."""
    start = x_face - HEAD_LENGTH if inward > 0 else x_face
    head = cylinder(1.9 * r, (start, y, z), HEAD_LENGTH, axis="x")
    stem = cylinder(r, (x_face, y, z), inward * shank, axis="x")
    return head + stem, stem


def panel_kit(n: int, rng: np.random.Generator) -> Design:
    """A step stool from a flat pack (see the module docstring); 8-21 parts."""
    options = [(rails, step, top, fittings)
               for rails in (2, 3, 4) for step in (0, 1) for top in (0, 1)
               for fittings in range(0, 4 if top else 3)
               if 2 + 3 * rails + step + 3 * top + fittings == n]
    rails, has_step, has_top, fittings = pick(rng, options, "panel_kit", n)
    w = float(rng.uniform(300.0, 380.0))  # inner width between the sides
    depth = float(rng.uniform(280.0, 340.0))
    h = float(rng.uniform(420.0, 520.0))
    t, tenon, rs = 18.0, 8.0, 3.0
    d = Design("panel_kit", "furniture",
               f"assemble a step stool: two side frames joined by {rails} rails, each rail end "
               "screwed through the side" + (", a step in the dados" if has_step else "")
               + (", a top on dowels" if has_top else ""))
    x0, x1 = -w / 2, w / 2
    sides = [box((x0 - t, 0, 0), (x0, depth, h)), box((x1, 0, 0), (x1 + t, depth, h))]
    rh, rw = 40.0, 22.0
    # The rails stand EDGE_ROOM in from the front and back edges: the stool is built lying on
    # an edge (its glides go in from below), and the gripper's linkage beside a screw head
    # must stay above the table.
    spots = {"front-low": (EDGE_ROOM, 90.0), "back-low": (depth - EDGE_ROOM, 90.0),
             "back-high": (depth - EDGE_ROOM, h - 80.0), "front-high": (EDGE_ROOM, h - 80.0)}
    rail_parts, screws = [], []
    for name in _RAIL_SLOTS[:rails]:
        y, z = spots[name]
        body = box((x0, y - rw / 2, z - rh / 2), (x1, y + rw / 2, z + rh / 2))
        tenons = union([box((x0 - tenon, y - 6.0, z - 10.0), (x0, y + 6.0, z + 10.0)),
                        box((x1, y - 6.0, z - 10.0), (x1 + tenon, y + 6.0, z + 10.0))])
        rail = body + tenons
        sides[0] -= tenons
        sides[1] -= tenons
        for side, (face, inward) in enumerate(((x0 - t, 1.0), (x1 + t, -1.0))):
            screw, stem = _screw_x(face, inward, y, z, t + 25.0, rs)
            rail -= stem
            sides[side] -= stem
            screws.append((screw, side))
        rail_parts.append(rail)
    step = None
    if has_step:
        zs = float(rng.uniform(0.45, 0.55)) * h
        step = box((x0 - tenon, 0, zs), (x1 + tenon, depth, zs + t))
        sides[0] -= step
        sides[1] -= step
    top = dowels = None
    if has_top:
        top = box((x0 - t, 0, h), (x1 + t, depth, h + t))
        dowels = [cylinder(4.0, (x0 - t / 2, depth / 2, h - 12.0), 12.0 + t / 2),
                  cylinder(4.0, (x1 + t / 2, depth / 2, h - 12.0), 12.0 + t / 2)]
        for i in range(2):
            sides[i] -= dowels[i]
            top -= dowels[i]
    glides = []
    for i in range(min(fittings, 2)):
        xc = (x0 - t / 2) if i == 0 else (x1 + t / 2)
        peg = cylinder(3.0, (xc, depth / 2, 0.0), 8.0)
        sides[i] -= peg
        glides.append((cylinder(12.0, (xc, depth / 2, -4.0), 4.0) + peg, i))
    knob = None
    if fittings == 3 and top is not None:
        peg = cylinder(4.0, (0.0, depth / 2, h + t - 8.0), 8.0)
        top -= peg
        knob = cylinder(15.0, (0.0, depth / 2, h + t), 10.0) + peg
    side_feats = [{"+x": "socket", "-x": "hole", "+z": "blind_hole" if has_top else "none",
                   "-z": "blind_hole" if fittings else "flat"},
                  {"-x": "socket", "+x": "hole", "+z": "blind_hole" if has_top else "none",
                   "-z": "blind_hole" if fittings > 1 else "flat"}]
    side_ids = [d.add(s, "side frame", role, f)
                for s, f, role in zip(sides, side_feats, ("base", "panel"), strict=True)]
    d.base = side_ids[0]
    rail_ids = []
    for rail in rail_parts:
        r = d.add(rail, "rail", "rail", {"+x": "peg", "-x": "peg"}, "rail")
        rail_ids.append(r)
        for s in side_ids:
            d.mate(r, s)
    for k, (screw, side) in enumerate(screws):
        direction = "+x" if side == 0 else "-x"
        sc = d.add(screw, "screw", "fastener", {direction: "peg"}, "screw")
        d.mate(sc, side_ids[side])
        d.mate(sc, rail_ids[k // 2])
    if step is not None:
        st = d.add(step, "step", "panel", {"+x": "peg", "-x": "peg", "+z": "flat"})
        for s in side_ids:
            d.mate(st, s)
    if top is not None and dowels is not None:
        tp = d.add(top, "top", "panel", {"-z": "blind_hole", "+z": "blind_hole" if knob
                                         else "flat"})
        for i, s in enumerate(side_ids):
            d.mate(tp, s)
            dw = d.add(dowels[i], "dowel", "pin", {"+z": "peg", "-z": "peg"}, "dowel")
            d.mate(dw, s)
            d.mate(dw, tp)
        if knob is not None:
            d.mate(tp, d.add(knob, "knob", "connector", {"-z": "peg"}))
    for glide, i in glides:
        d.mate(side_ids[i], d.add(glide, "glide", "connector", {"+z": "peg"}, "glide"))
    return d


def crate(n: int, rng: np.random.Generator) -> Design:
    """A lidded crate whose lid looks like a base (see the module docstring); 7-20 parts."""
    options = [(screws, contents, handles) for screws in (0, 4, 8) for contents in range(1, 5)
               for handles in range(0, 3) if 6 + screws + contents + handles == n]
    n_screws, n_contents, n_handles = pick(rng, options, "crate", n)
    length = float(rng.uniform(320.0, 420.0))
    width = float(rng.uniform(220.0, 300.0))
    hw = float(rng.uniform(150.0, 210.0))  # wall height above the floor's top face
    tf, tw, groove, rs = 14.0, 12.0, 5.0, 2.5
    clear = CLEAR * float(np.linalg.norm([length, width, hw + 2 * tf]))
    d = Design("crate", "other",
               "build a crate: four walls in the floor's groove"
               + (f", {n_screws} corner screws" if n_screws else "")
               + f", {n_contents} item(s) inside, the lid on the walls"
               + (f" and {n_handles} handle(s) on the lid" if n_handles else ""))
    z_lo, z_hi = tf - groove, tf + hw
    walls = [box((0, 0, z_lo), (length, tw, z_hi)),
             box((0, width - tw, z_lo), (length, width, z_hi)),
             box((0, tw, z_lo), (tw, width - tw, z_hi)),
             box((length - tw, tw, z_lo), (length, width - tw, z_hi))]
    rim = 10.0  # the grooves are closed on both sides: a wall goes in only along z
    floor = box((-rim, -rim, 0), (length + rim, width + rim, tf)) - union(walls)
    lid = box((-rim, -rim, z_hi - groove), (length + rim, width + rim, z_hi - groove + tf)) \
        - union(walls)
    screws = []
    heights = [tf + hw / 2] if n_screws == 4 else [tf + 0.3 * hw, tf + 0.7 * hw]
    if n_screws:
        for long_wall, (y_face, inward) in enumerate(((0.0, 1.0), (width, -1.0))):
            for short_wall, xc in ((2, tw / 2), (3, length - tw / 2)):
                for z in heights:
                    stem = cylinder(rs, (xc, y_face, z), inward * (tw + 20.0), axis="y")
                    head_start = ((xc, y_face - HEAD_LENGTH, z) if inward > 0
                                  else (xc, y_face, z))
                    screw = cylinder(1.9 * rs, head_start, HEAD_LENGTH, axis="y") + stem
                    walls[long_wall] -= stem
                    walls[short_wall] -= stem
                    screws.append((screw, long_wall, short_wall))
    # small loose items (a quarter of the floor's width at most), so none of them looks like
    # the base: the floor and the lid are the two candidates a planner must choose between.
    # They stand in a row down the middle, FINGER_ROOM apart and END_ROOM from the end walls,
    # so the gripper reaches each between the tall walls, closing across the crate's width.
    pitch = (length - 2 * tw - 2 * END_ROOM) / n_contents
    span = min(pitch - FINGER_ROOM, 0.25 * width)
    deep = 0.25 * width
    items = []
    for i in range(n_contents):
        xc = tw + END_ROOM + (i + 0.5) * pitch
        ih = float(rng.uniform(0.3, 0.6)) * (hw - groove - clear)
        if rng.random() < 0.5:
            items.append((cylinder(span / 2, (xc, width / 2, tf), ih), "canister"))
        else:
            items.append((box((xc - span / 2, width / 2 - deep / 2, tf),
                              (xc + span / 2, width / 2 + deep / 2, tf + ih)), "block"))
    handles = []
    lid_top = z_hi - groove + tf
    for i in range(n_handles):
        xc = length * (0.3 if i == 0 else 0.7)
        peg = cylinder(4.0, (xc, width / 2, lid_top - 8.0), 8.0)
        lid -= peg
        handles.append(box((xc - 25.0, width / 2 - 10.0, lid_top), (xc + 25.0, width / 2 + 10.0,
                                                                   lid_top + 18.0)) + peg)
    fl = d.add(floor, "floor", "base", {"+z": "socket", "-z": "flat"})
    lid_id = d.add(lid, "lid", "cover", {"-z": "socket",
                                         "+z": "blind_hole" if n_handles else "flat"})
    long_feats = [{"+y": "hole" if n_screws else "none", "-z": "peg", "+z": "peg"},
                  {"-y": "hole" if n_screws else "none", "-z": "peg", "+z": "peg"}]
    wall_ids = []
    for i, wall in enumerate(walls):
        if i < 2:
            feats, dup = long_feats[i], "long wall"
        else:
            feats = {"-z": "peg", "+z": "peg", "+y": "blind_hole" if n_screws else "flat",
                     "-y": "blind_hole" if n_screws else "flat"}
            dup = "short wall"
        wall_ids.append(d.add(wall, "long wall" if i < 2 else "short wall", "panel", feats, dup))
        d.mate(fl, wall_ids[-1])
        d.mate(lid_id, wall_ids[-1])
    for long_wall in (0, 1):
        for short_wall in (2, 3):
            d.mate(wall_ids[long_wall], wall_ids[short_wall])
    for screw, long_wall, short_wall in screws:
        direction = "+y" if long_wall == 0 else "-y"
        sc = d.add(screw, "screw", "fastener", {direction: "peg"}, "screw")
        d.mate(sc, wall_ids[long_wall])
        d.mate(sc, wall_ids[short_wall])
    for solid, name in items:
        d.mate(fl, d.add(solid, name, "other", {"-z": "flat"}))
    for handle in handles:
        d.mate(lid_id, d.add(handle, "handle", "connector", {"-z": "peg"}, "handle"))
    return d
