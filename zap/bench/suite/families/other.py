"""Other families: storage boxes, pinned trusses, interlocking tray puzzles, table lamps (mm)."""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from zap.bench.suite.csg import SEGMENTS, Solid, box, cylinder, tube, union
from zap.bench.suite.design import Design
from zap.bench.suite.families.common import FINGER_ROOM, grip_knob, key, pick, split
from zap.bench.suite.fasteners import Thread

CLEAR = 0.008  # fraction of the estimated diagonal kept between parts that do not mate


def storage_box(n: int, rng: np.random.Generator) -> Design:
    """A box with dividers in wall grooves, loose contents in the compartments, a lipped lid."""
    options = [(v, n - 2 - v) for v in range(0, 4) if 1 <= n - 2 - v <= 8 * (v + 1)]
    dividers, contents = pick(rng, options, "storage_box", n)
    length, width = float(rng.uniform(180.0, 260.0)), float(rng.uniform(120.0, 170.0))
    height, wall, floor, lip = float(rng.uniform(70.0, 95.0)), 6.0, 6.0, 8.0
    clear = CLEAR * float(np.linalg.norm([length, width, height]))
    d = Design("storage_box", "other",
               f"pack a box: {dividers} divider(s) into the wall grooves, {contents} item(s) into "
               "the compartments, then close the lid")
    inner = ((-length / 2 + wall, -width / 2 + wall), (length / 2 - wall, width / 2 - wall))
    shell = box((-length / 2, -width / 2, 0), (length / 2, width / 2, height))
    shell -= box((inner[0][0], inner[0][1], floor), (inner[1][0], inner[1][1], height + 1))
    lid = box((-length / 2, -width / 2, height), (length / 2, width / 2, height + 5.0))
    lid += box((inner[0][0], inner[0][1], height - lip), (inner[1][0], inner[1][1], height))
    lid -= box((inner[0][0] + 4, inner[0][1] + 4, height - lip - 1),
               (inner[1][0] - 4, inner[1][1] - 4, height))
    lid += grip_knob(0.0, 0.0, height + 5.0)
    top = height - lip - clear
    xs = [inner[0][0] + (inner[1][0] - inner[0][0]) * (i + 1) / (dividers + 1)
          for i in range(dividers)]
    panels = [box((x - 2.0, inner[0][1] - 3.0, floor), (x + 2.0, inner[1][1] + 3.0, top))
              for x in xs]
    for x in xs:  # grooves run to the rim so the dividers slide out upwards
        shell -= box((x - 2.0, inner[0][1] - 3.0, floor), (x + 2.0, inner[1][1] + 3.0, height + 1))
    bounds = [inner[0][0], *xs, inner[1][0]]
    per = split(contents, dividers + 1, rng)
    items: list[tuple[Solid, str]] = []
    for c, count in enumerate(per):
        if not count:
            continue
        x0 = bounds[c] + (2.0 if c else 0.0) + clear
        x1 = bounds[c + 1] - (2.0 if c < dividers else 0.0) - clear
        rows = int(np.ceil(count / 2))
        cols = 1 if count == 1 else 2
        cw, ch = (x1 - x0) / cols, (inner[1][1] - inner[0][1] - 2 * clear) / rows
        for i in range(count):
            cx = x0 + (i % cols + 0.5) * cw
            cy = inner[0][1] + clear + (i // cols + 0.5) * ch
            hw, hd = 0.5 * cw - FINGER_ROOM, 0.5 * ch - FINGER_ROOM
            if min(hw, hd) < 6.0:  # too tight a compartment for fingers: a smaller item
                hw = hd = 6.0
            h = float(rng.uniform(0.4, 1.0)) * (top - floor - clear)
            if rng.random() < 0.5:
                r = min(hw, hd)
                items.append((cylinder(r, (cx, cy, floor), h), "canister"))
            else:
                items.append((box((cx - hw, cy - hd, floor), (cx + hw, cy + hd, floor + h)),
                              "block"))
    bx = d.add(shell, "box", "base", {"+z": "socket", "-z": "flat"})
    d.mate(bx, d.add(lid, "lid", "cover", {"-z": "peg", "+z": "flat"}))
    for p in panels:
        d.mate(bx, d.add(p, "divider", "panel", {"+y": "peg", "-y": "peg", "-z": "flat"},
                         "divider"))
    for solid, name in items:
        d.mate(bx, d.add(solid, name, "other", {"-z": "flat"}))
    return d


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
    bw, bh, ps, depth, rp = 40.0, 50.0, 30.0, 25.0, 5.0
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
        pin = cylinder(rp, (xs[i], -bw / 2, bh - depth / 2), bw, axis="y")
        base -= pin
        post_solids[i] -= pin
        pins.append((pin, i, None))
    for i in top_at:
        s = next(k for k, m in enumerate(seg_posts) if i in m)
        pin = cylinder(rp, (xs[i], -bw / 2, z_top - depth / 2), bw, axis="y")
        seg_solids[s] -= pin
        post_solids[i] -= pin
        pins.append((pin, i, s))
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
        p = d.add(pin, "cross pin", "pin", {"+y": "peg", "-y": "peg"}, "pin")
        d.mate(p, post_ids[i])
        d.mate(p, bs if s is None else seg_ids[s])
    return d


def tray_puzzle(n: int, rng: np.random.Generator) -> Design:
    """Hooked pieces in the rows of a tray: each piece's tab locks the next, so order matters."""
    options = [(rows, lid) for rows in (1, 2, 3, 4) for lid in (0, 1)
               if 2 * rows <= n - 1 - lid <= 8 * rows]
    rows, lid = pick(rng, options, "tray_puzzle", n)
    per_row = split(n - 1 - lid, rows, rng)
    row_w, rib, wall, floor = 32.0, 6.0, 8.0, 6.0
    hc = float(rng.uniform(26.0, 34.0))
    tab, hook = 10.0, hc / 3
    cav_len = max(per_row) * float(rng.uniform(26.0, 34.0))
    cav_w = rows * row_w + (rows - 1) * rib
    rebate = 4.0 if lid else 0.0
    d = Design("tray_puzzle", "other",
               f"fill a puzzle tray: {sum(per_row)} hooked piece(s) in {rows} row(s), each tab "
               "over the notch of the next" + (", then the lid" if lid else ""))
    tray = box((-cav_len / 2 - wall, -cav_w / 2 - wall, 0),
               (cav_len / 2 + wall, cav_w / 2 + wall, floor + hc + rebate))
    lid_solid = None
    if lid:
        lid_solid = box((-cav_len / 2 - wall / 2, -cav_w / 2 - wall / 2, floor + hc),
                        (cav_len / 2 + wall / 2, cav_w / 2 + wall / 2, floor + hc + rebate))
        tray -= lid_solid
    top = floor + hc
    rows_solids = []
    for r, m in enumerate(per_row):
        y0 = -cav_w / 2 + r * (row_w + rib)
        widths = rng.uniform(0.7, 1.3, m)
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
            pieces.append(piece)
        tray -= box((-cav_len / 2, y0, floor), (cav_len / 2, y0 + row_w, top + 1.0))
        rows_solids.append(pieces)
    tr = d.add(tray, "tray", "base", {"+z": "socket", "-z": "flat"})
    lid_id = d.add(lid_solid, "lid", "cover", {"-z": "flat"}) if lid_solid is not None else None
    if lid_id is not None:
        d.mate(tr, lid_id)
    for pieces in rows_solids:
        ids = []
        for j, piece in enumerate(pieces):
            feats = {"-z": "flat"}
            if j < len(pieces) - 1:
                feats["+x"] = "peg"
            if j > 0:
                feats["-x"] = "slot"
            ids.append(d.add(piece, "puzzle piece", "other", feats))
            d.mate(tr, ids[-1])
            if lid_id is not None:
                d.mate(lid_id, ids[-1])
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
