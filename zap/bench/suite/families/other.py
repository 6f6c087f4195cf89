"""Other families: storage boxes, pinned trusses, interlocking tray puzzles, table lamps (mm)."""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from zap.bench.suite.csg import SEGMENTS, Solid, box, cylinder, tube, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import FINGER_ROOM, grip_knob, key, pick, split
from zap.bench.suite.fasteners import Thread

CLEAR = 0.008  # fraction of the estimated diagonal kept between parts that do not mate
HANDLE = (120.0, 20.0, 30.0)  # a carry handle's longest length, width (the grasp's), height
PROUD = (20.0, 45.0)  # how far a storage box's items stand above its rim (mm)


def carry_handle(z: float, length: float, width: float) -> Solid:
    """A bar handle centred on a ``length`` x ``width`` lid's top face at height ``z``, along
    its longer side: the grasp sampler seeds contacts by area, and a knob is too small a
    share of a deep lid's skin to be sampled reliably; the bar's long faces are an easy pair
    across its width."""
    along = min(HANDLE[0], 0.7 * max(length, width))
    half = (along / 2, HANDLE[1] / 2) if length >= width else (HANDLE[1] / 2, along / 2)
    return box((-half[0], -half[1], z), (half[0], half[1], z + HANDLE[2]))


def storage_box(n: int, rng: np.random.Generator) -> Design:
    """A box with dividers in wall grooves, items standing proud of the rim, a deep lid.

    Why this shape: a 2F-85 holds an item by its top with the fingertips beside it and
    the linkage and palm above it, so an item must stand above the rim and the dividers
    (the lid, a cover whose skirt stands on the rim, takes their tops), and items stand
    :data:`FINGER_ROOM` apart. The lid is held by a carry handle (:func:`carry_handle`).
    What stays a puzzle: the lid closes the box, and a divider's gripper would hit the
    taller items beside its groove, so the dividers go in first.
    """
    options = [(v, n - 2 - v) for v in range(0, 4) if 1 <= n - 2 - v <= 9 * (v + 1)]
    dividers, contents = pick(rng, options, "storage_box", n)
    per = split(contents, dividers + 1, rng)
    rows = 2 if max(per) <= 6 else 3
    # a cell per item, FINGER_ROOM wider than the item: the fingertips fit between items
    px, py = float(rng.uniform(55.0, 70.0)), float(rng.uniform(55.0, 70.0))
    wall, floor, panel = 6.0, 6.0, 4.0
    rim = float(rng.uniform(45.0, 65.0))
    lengths = [max(1, -(-k // rows)) * px for k in per]
    inner_l, inner_w = sum(lengths) + dividers * panel, rows * py
    length, width = inner_l + 2 * wall, inner_w + 2 * wall
    d = Design("storage_box", "other",
               f"pack a box: {dividers} divider(s) into the wall grooves, {contents} item(s) into "
               "the compartments, then put the lid over them")
    shell = box((-length / 2, -width / 2, 0), (length / 2, width / 2, rim))
    shell -= box((-inner_l / 2, -inner_w / 2, floor), (inner_l / 2, inner_w / 2, rim + 1))
    xs, x = [], -inner_l / 2
    for span in lengths[:-1]:
        x += span
        xs.append(x + panel / 2)
        x += panel
    clear = CLEAR * float(np.linalg.norm([length, width, rim + PROUD[1]]))
    panels = [box((c - panel / 2, -inner_w / 2 - 3.0, floor), (c + panel / 2, inner_w / 2 + 3.0,
                                                               rim - clear)) for c in xs]
    for c in xs:  # grooves run to the rim so the dividers slide in from above
        shell -= box((c - panel / 2, -inner_w / 2 - 3.0, floor), (c + panel / 2, inner_w / 2 + 3.0,
                                                                 rim + 1))
    items: list[tuple[Solid, str]] = []
    tallest, x0 = rim, -inner_l / 2
    for span, count in zip(lengths, per, strict=True):
        cells = rng.permutation(rows * max(1, -(-count // rows)))[:count]
        for cell in cells:
            cx = x0 + (int(cell) // rows + 0.5) * px
            cy = -inner_w / 2 + (int(cell) % rows + 0.5) * py
            hw = 0.5 * float(rng.uniform(0.75, 1.0)) * (px - FINGER_ROOM)
            hd = 0.5 * float(rng.uniform(0.75, 1.0)) * (py - FINGER_ROOM)
            top = rim + float(rng.uniform(*PROUD))  # held above the rim
            tallest = max(tallest, top)
            if rng.random() < 0.5:
                items.append((cylinder(min(hw, hd), (cx, cy, floor), top - floor), "canister"))
            else:
                items.append((box((cx - hw, cy - hd, floor), (cx + hw, cy + hd, top)), "block"))
        x0 += span + panel
    ceiling = tallest + clear
    lid = box((-length / 2, -width / 2, rim), (length / 2, width / 2, ceiling + 5.0))
    lid -= box((-inner_l / 2, -inner_w / 2, rim - 1.0), (inner_l / 2, inner_w / 2, ceiling))
    lid += carry_handle(ceiling + 5.0, length, width)
    bx = d.add(shell, "box", "base", {"+z": "socket", "-z": "flat"})
    d.mate(bx, d.add(lid, "lid", "cover", {"-z": "socket", "+z": "flat"}))
    for p in panels:
        d.mate(bx, d.add(p, "divider", "panel", {"+y": "peg", "-y": "peg", "-z": "flat"},
                         "divider"))
    for solid, name in items:
        d.mate(bx, d.add(solid, name, "other", {"-z": "flat"}))
    return d


#: A cross pin's head (clevis pin), outside the beam's face: a pin flush in its hole leaves
#: the fingers nothing to hold, the head is what the gripper holds while pushing it in.
PIN_HEAD_RADIUS, PIN_HEAD_LENGTH = 8.0, 14.0


def _headed(shank: Solid, x: float, y_face: float, z: float) -> Solid:
    """The pin: its shank and a head resting on the face at ``y_face`` (the pin goes in +y)."""
    return shank + cylinder(PIN_HEAD_RADIUS, (x, y_face - PIN_HEAD_LENGTH, z), PIN_HEAD_LENGTH,
                            axis="y")


def truss(n: int, rng: np.random.Generator) -> Design:
    """Posts in mortises of a base beam and of top chord segments, locked by cross pins."""
    options = []
    for posts in range(1, 9):
        for segs in range(0, posts + 1):
            if segs and segs < -(-posts // 3):
                continue
            rest = n - 1 - posts - segs
            for bottom in range(0, posts + 1):
                top = rest - bottom
                if 0 <= top <= (posts if segs else 0):
                    options.append((posts, segs, bottom, top))
    posts, segs, n_bottom, n_top = pick(rng, options, "truss", n)
    spacing = float(rng.uniform(110.0, 150.0))
    hp = float(rng.uniform(140.0, 220.0))
    # the beam stands tall enough that the gripper's palm (PALM_HALF beside the closing line)
    # clears the table while it pushes in a bottom cross pin
    bw, bh, ps, depth, rp = 40.0, 65.0, 30.0, 25.0, 5.0
    length = (posts + 1) * spacing
    clear = CLEAR * float(np.linalg.norm([length, bw, hp + 2 * bh]))
    d = Design("truss", "other",
               f"erect a truss: {posts} post(s) in the base beam"
               + (f", {segs} top chord segment(s)" if segs else "") + ", locked with cross pins")
    base = box((-length / 2, -bw / 2, 0), (length / 2, bw / 2, bh))
    xs = [-length / 2 + spacing * (i + 1) for i in range(posts)]
    z_top = bh + hp
    post_solids = [box((x - ps / 2, -ps / 2, bh - depth), (x + ps / 2, ps / 2, z_top)) for x in xs]
    base -= union(post_solids)
    groups = split(posts, segs, rng) if segs else []
    seg_solids, seg_posts, start = [], [], 0
    ext = min(45.0, (spacing - 2 * clear) / 2)
    for g in groups:
        members = list(range(start, start + g))
        start += g
        seg = box((xs[members[0]] - ext, -bw / 2, z_top - depth),
                  (xs[members[-1]] + ext, bw / 2, z_top - depth + bh))
        seg -= union([post_solids[i] for i in members])
        seg_solids.append(seg)
        seg_posts.append(members)
    bottom_at = sorted(int(i) for i in rng.choice(posts, n_bottom, replace=False))
    covered = [i for m in seg_posts for i in m]
    top_at = sorted(int(covered[i]) for i in rng.choice(len(covered), n_top, replace=False))
    pins = []
    for i in bottom_at:
        shank = cylinder(rp, (xs[i], -bw / 2, bh - depth / 2), bw, axis="y")
        base -= shank
        post_solids[i] -= shank
        pins.append((_headed(shank, xs[i], -bw / 2, bh - depth / 2), i, None))
    for i in top_at:
        s = next(k for k, m in enumerate(seg_posts) if i in m)
        shank = cylinder(rp, (xs[i], -bw / 2, z_top - depth / 2), bw, axis="y")
        seg_solids[s] -= shank
        post_solids[i] -= shank
        pins.append((_headed(shank, xs[i], -bw / 2, z_top - depth / 2), i, s))
    bs = d.add(base, "base beam", "base", {"+z": "socket", "+y": "hole", "-y": "hole"})
    post_ids = []
    for i, solid in enumerate(post_solids):
        feats = {"-z": "peg", "+z": "peg" if i in covered else "none"}
        if i in bottom_at or i in top_at:
            feats.update({"+y": "hole", "-y": "hole"})
        post_ids.append(d.add(solid, "post", "leg", feats,
                              key("post", float(i in bottom_at), float(i in top_at))))
        d.mate(bs, post_ids[-1])
    seg_ids = []
    for solid, members in zip(seg_solids, seg_posts, strict=True):
        seg_ids.append(d.add(solid, "top chord", "rail", {"-z": "socket", "+y": "hole",
                                                          "-y": "hole"}))
        for i in members:
            d.mate(seg_ids[-1], post_ids[i])
    for pin, i, s in pins:
        p = d.add(pin, "cross pin", "pin", {"+y": "peg", "-y": "flat"}, "pin")
        d.mate(p, post_ids[i])
        d.mate(p, bs if s is None else seg_ids[s])
    return d


#: A tray puzzle piece's peg knob (a wooden peg puzzle's), and the rib between two rows: wide
#: enough that a fingertip and finger beside one row's knob miss the next row's knobs.
PEG_KNOB_RADIUS, PEG_KNOB_HEIGHT = 5.0, 20.0
ROW_RIB = 14.0


def tray_puzzle(n: int, rng: np.random.Generator) -> Design:
    """Hooked pieces in the rows of a tray: each piece's tab locks the next, so order matters.

    Each piece carries a peg knob, as on a wooden peg puzzle: the pieces lie flush in
    their rows, so the 2F-85 holds a piece by its knob, its fingertips above the tray
    and the knobs of the next row (:data:`ROW_RIB` apart) outside its fingers. The lid
    is a cap over the knobs resting on the rim, held by a knob of its own.
    """
    options = [(rows, lid) for rows in (1, 2, 3, 4) for lid in (0, 1)
               if 2 * rows <= n - 1 - lid <= 8 * rows]
    rows, lid = pick(rng, options, "tray_puzzle", n)
    per_row = split(n - 1 - lid, rows, rng)
    row_w, wall, floor = 32.0, 8.0, 6.0
    hc = float(rng.uniform(26.0, 34.0))
    tab, hook = 10.0, hc / 3
    cav_len = max(per_row) * float(rng.uniform(36.0, 44.0))
    cav_w = rows * row_w + (rows - 1) * ROW_RIB
    d = Design("tray_puzzle", "other",
               f"fill a puzzle tray: {sum(per_row)} hooked piece(s) with peg knobs in {rows} "
               "row(s), each tab over the notch of the next" + (", then the lid" if lid else ""))
    top = floor + hc
    tray = box((-cav_len / 2 - wall, -cav_w / 2 - wall, 0), (cav_len / 2 + wall, cav_w / 2 + wall,
                                                             top))
    rows_solids = []
    for r, m in enumerate(per_row):
        y0 = -cav_w / 2 + r * (row_w + ROW_RIB)
        widths = rng.uniform(0.8, 1.2, m)
        edges = list(-cav_len / 2 + cav_len * np.concatenate([[0.0], np.cumsum(widths)])
                     / widths.sum())
        tabs = [box((edges[j + 1], y0, top - hook), (edges[j + 1] + tab, y0 + row_w, top))
                for j in range(m - 1)]
        pieces = []
        for j in range(m):
            piece = box((edges[j], y0, floor), (edges[j + 1], y0 + row_w, top))
            if j < m - 1:
                piece += tabs[j]
            if j > 0:
                piece -= tabs[j - 1]
            # the knob stands on the piece's own top, clear of the notch the last tab covers
            x_knob = 0.5 * (edges[j] + (tab if j else 0.0) + edges[j + 1])
            piece += cylinder(PEG_KNOB_RADIUS, (x_knob, y0 + row_w / 2, top), PEG_KNOB_HEIGHT)
            pieces.append(piece)
        tray -= box((-cav_len / 2, y0, floor), (cav_len / 2, y0 + row_w, top + 1.0))
        rows_solids.append(pieces)
    lid_solid = None
    if lid:
        clear = CLEAR * float(np.linalg.norm([cav_len, cav_w, hc]))
        ceiling = top + PEG_KNOB_HEIGHT + clear
        lid_solid = box((-cav_len / 2 - wall, -cav_w / 2 - wall, top),
                        (cav_len / 2 + wall, cav_w / 2 + wall, ceiling + 5.0))
        lid_solid -= box((-cav_len / 2 - clear, -cav_w / 2 - clear, top - 1.0),
                         (cav_len / 2 + clear, cav_w / 2 + clear, ceiling))
        lid_solid += grip_knob(0.0, 0.0, ceiling + 5.0)
    tr = d.add(tray, "tray", "base", {"+z": "socket", "-z": "flat"})
    if lid_solid is not None:
        d.mate(tr, d.add(lid_solid, "lid", "cover", {"-z": "socket", "+z": "flat"}))
    for pieces in rows_solids:
        ids = []
        for j, piece in enumerate(pieces):
            feats = {"-z": "flat", "+z": "peg"}
            if j < len(pieces) - 1:
                feats["+x"] = "peg"
            if j > 0:
                feats["-x"] = "slot"
            ids.append(d.add(piece, "puzzle piece", "other", feats))
            d.mate(tr, ids[-1])
            if j:
                d.mate(ids[j - 1], ids[j])
    return d


def _revolve(profile: list[tuple[float, float]], z: float) -> Solid:
    return Solid.revolve(mf.CrossSection([profile]), SEGMENTS).translate((0.0, 0.0, z))


def lamp(n: int, rng: np.random.Generator) -> Design:
    """A base with a tapped hole, a threaded stem, collars, a socket, a screw-in bulb, a shade."""
    options = [(m, bulb, shade) for m in range(0, 7) for bulb in (0, 1) for shade in (0, 1)
               if 3 + m + bulb + shade == n]
    collars, bulb, shade = pick(rng, options, "lamp", n)
    rb, hb = float(rng.uniform(55.0, 75.0)), 22.0
    rs = 6.0
    stem_len = float(rng.uniform(120.0, 200.0)) + collars * 10.0
    d = Design("lamp", "other",
               "assemble a table lamp: screw the stem into the base"
               + (f", slide on {collars} collar(s)" if collars else "") + ", fit the socket"
               + (", drop on the shade" if shade else "") + (", screw in the bulb" if bulb else ""))
    stem_thread = Thread(0.0, 0.0, hb - 14.0, 14.0, rs)
    base = cylinder(rb, (0, 0, 0), hb, segments=32) - stem_thread.solid()
    z_top = hb + stem_len
    stem = stem_thread.solid() + cylinder(rs, (0, 0, hb), stem_len)
    socket_r, socket_h, flange_r, flange_h = 14.0, 34.0, 22.0, 5.0
    z_sock = z_top - 12.0
    socket = cylinder(socket_r, (0, 0, z_sock), socket_h) + cylinder(flange_r, (0, 0, z_sock),
                                                                     flange_h)
    socket -= cylinder(rs, (0, 0, z_sock - 1.0), 13.0)
    bulb_thread = Thread(0.0, 0.0, z_sock + socket_h - 12.0, 12.0, 8.0)
    socket -= bulb_thread.solid()
    bs = d.add(base, "lamp base", "base", {"+z": "thread", "-z": "flat"})
    st = d.add(stem, "stem", "shaft", {"-z": "thread", "+z": "peg"})
    sk = d.add(socket, "socket", "connector", {"-z": "blind_hole", "+z": "thread"})
    d.mate(bs, st)
    d.mate(st, sk)
    below, z = bs, hb
    for _ in range(collars):
        h = 10.0
        c = d.add(tube(rs + 8.0, rs, (0, 0, z), h), "collar", "ring", {"+z": "hole", "-z": "hole"},
                  "collar")
        d.mate(c, st)
        d.mate(c, below)
        below, z = c, z + h
    if shade:
        z_f = z_sock + flange_h
        profile = [(socket_r, 0.0), (socket_r + 20.0, 0.0), (90.0, 70.0), (86.0, 70.0),
                   (socket_r + 17.0, 3.0), (socket_r, 3.0)]
        sh = d.add(_revolve(profile, z_f), "shade", "cover", {"-z": "hole"})
        d.mate(sh, sk)
    if bulb:
        z_b = z_sock + socket_h
        globe = Solid.sphere(24.0, SEGMENTS).translate((0.0, 0.0, z_b + 6.0 + 22.0))
        body = bulb_thread.solid() + cylinder(8.0, (0, 0, z_b), 8.0) + globe
        bl = d.add(body, "bulb", "other", {"-z": "thread"})
        d.mate(bl, sk)
    return d
