"""Solid-modelling helpers on manifold3d, so every generated part is a watertight solid.

All dimensions are metres. A peg and the hole it fits are made from the *same*
primitive (same radius, same number of segments, same position), so that after
the boolean difference their surfaces coincide exactly: the parts touch and do
not interpenetrate, which is what "exact fit" means for the verifier.
"""

from __future__ import annotations

from collections.abc import Iterable

import manifold3d as mf
import numpy as np
import trimesh

#: Segments around every circle: enough for a round look, few enough to keep
#: parts under a few thousand faces so the verifier and the renderer stay fast.
SEGMENTS = 24
#: Slices per helix turn of a thread; the chord error of the helix is then
#: eccentricity * (1 - cos(pi / SLICES_PER_TURN)), about 3.4 % of the eccentricity.
SLICES_PER_TURN = 24
#: Segments of the thread's lobe circle (it is swept along the helix, so it multiplies faces).
LOBE_SEGMENTS = 12

Solid = mf.Manifold


def box(lo: Iterable[float], hi: Iterable[float]) -> Solid:
    """Axis-aligned box between two corners."""
    lo_a, hi_a = np.asarray(list(lo), float), np.asarray(list(hi), float)
    return Solid.cube(tuple(hi_a - lo_a)).translate(tuple(lo_a))


def orient_z_to(solid: Solid, axis: str) -> Solid:
    """Rotate a solid built along +z so that it runs along +axis (x, y or z)."""
    if axis == "z":
        return solid
    if axis == "x":
        return solid.rotate((0.0, 90.0, 0.0))
    if axis == "y":
        return solid.rotate((-90.0, 0.0, 0.0))
    raise ValueError(f"unknown axis {axis}")


def cylinder(radius: float, start: Iterable[float], length: float, axis: str = "z",
             segments: int = SEGMENTS) -> Solid:
    """Cylinder from ``start`` running ``length`` along +axis (negative length: along -axis)."""
    solid = Solid.cylinder(abs(length), radius, radius, segments)
    if length < 0:
        solid = solid.translate((0.0, 0.0, length))
    return orient_z_to(solid, axis).translate(tuple(float(v) for v in start))


def tube(r_out: float, r_in: float, start: Iterable[float], length: float, axis: str = "z",
         segments: int = SEGMENTS) -> Solid:
    """Hollow cylinder (bearing, spacer, ring)."""
    start = list(start)
    return cylinder(r_out, start, length, axis, segments) - cylinder(r_in, start, length, axis,
                                                                    segments)


def gear(r_root: float, r_tip: float, teeth: int, r_bore: float, start: Iterable[float],
         width: float) -> Solid:
    """Spur-gear blank: trapezoid teeth on a root circle, a bore for the shaft, along +z."""
    pts = []
    for k in range(teeth):
        a0 = 2 * np.pi * k / teeth
        step = 2 * np.pi / teeth
        for frac, r in ((0.0, r_root), (0.2, r_tip), (0.5, r_tip), (0.7, r_root)):
            a = a0 + frac * step
            pts.append((r * np.cos(a), r * np.sin(a)))
    outline = mf.CrossSection([pts])
    body = Solid.extrude(outline, width)
    bore = Solid.cylinder(width, r_bore, r_bore, SEGMENTS)
    return (body - bore).translate(tuple(float(v) for v in start))


def helix(r_core: float, depth: float, pitch: float, start: Iterable[float], length: float,
          axis: str = "z") -> Solid:
    """A threaded rod: core cylinder united with a right-handed helical lobe.

    The lobe is an off-centre circle extruded with a twist of 360 degrees per
    ``pitch``; its outer edge reaches ``r_core + depth``. Subtracting this very
    solid from a nut or a tapped hole gives the matching internal thread, so the
    only clean way apart is the screw motion of that pitch and hand.
    """
    r_lobe = r_core * 0.75
    ecc = r_core + depth - r_lobe
    turns = length / pitch
    slices = max(2, int(np.ceil(turns * SLICES_PER_TURN)))
    lobe = Solid.extrude(mf.CrossSection.circle(r_lobe, LOBE_SEGMENTS).translate((ecc, 0.0)),
                         length, slices - 1, 360.0 * turns)
    core = Solid.cylinder(length, r_core, r_core, SEGMENTS)
    return orient_z_to(core + lobe, axis).translate(tuple(float(v) for v in start))


def union(solids: Iterable[Solid]) -> Solid:
    items = list(solids)
    return Solid.batch_boolean(items, mf.OpType.Add) if len(items) > 1 else items[0]


def to_trimesh(solid: Solid) -> trimesh.Trimesh:
    """Convert to trimesh, refusing anything that is not a single closed solid."""
    mesh = solid.to_mesh()
    tm = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3].astype(float),
                         np.asarray(mesh.tri_verts).astype(np.int64), process=True)
    if tm.is_empty or not tm.is_watertight:
        raise ValueError("CSG result is not a closed solid")
    return tm
