"""Grasps: the plan's contract, the TCP pose they imply, and a small candidate routine.

A grasp (``docs/formats.md``, plan step ``grasp``) is given in the part's mesh frame:
``center`` between the pads, ``closing_axis`` the line between the pads, ``approach``
the direction the fingers move toward the part, ``width`` the opening at contact.
The TCP frame of the 2F-85 (:mod:`zap.execute.robot`) has z along the fingers and
x along the closing line, so a grasp *is* a TCP pose in the part frame.

:func:`candidate_grasps` proposes grasps for a regrasp (and for tests that build
plans before the planner writes grasps): the part's oriented bounding box, closing
across every box axis the 85 mm stroke spans, approaching along each other box axis
in both directions; then, for parts no box axis fits (a lamp hood, a shell), antipodal
point pairs found by casting rays inward from sampled surface points (normals
opposed within 15 degrees, closer than the stroke), approached perpendicular to
the closing line. Which of them is usable is decided in the cell by collision
checks, never here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import trimesh

from zap.errors import ZapError
from zap.execute.robot import GRIPPER
from zap.verify.gripper import (
    FINGER_HALF_WIDTH,
    TIP_SPLIT,
    TIP_TOP,
    fingertip_reach,
    pad_contact,
)

#: The pads close this far past the part's width (m): how tightly the part is squeezed.
SQUEEZE = 0.002
#: Extra opening beyond the grasp width while the fingers approach or leave (m), as far as
#: the stroke allows.
OPEN_MARGIN = 0.012
#: The least extra opening (m) a proposed grasp leaves: a 77.7 mm ring is approached with
#: the gripper fully open (85 mm), 3.6 mm to spare each side; collisions decide the rest.
MIN_OPEN_MARGIN = 0.004


def spans(width: float) -> bool:
    """Can the open gripper straddle a part ``width`` across, with :data:`MIN_OPEN_MARGIN`?"""
    return width <= GRIPPER.stroke - MIN_OPEN_MARGIN


@dataclass(frozen=True)
class Grasp:
    center: tuple[float, float, float]
    closing_axis: tuple[float, float, float]
    approach: tuple[float, float, float]
    width: float

    @classmethod
    def from_json(cls, data: dict, where: str) -> Grasp:
        try:
            g = cls(tuple(map(float, data["center"])), tuple(map(float, data["closing_axis"])),
                    tuple(map(float, data["approach"])), float(data["width"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ZapError(f"{where}: grasp needs center, closing_axis, approach and width ({exc})",
                           fix="write the grasp as docs/formats.md describes") from exc
        x, z = np.array(g.closing_axis), np.array(g.approach)
        if abs(np.linalg.norm(x) - 1) > 1e-3 or abs(np.linalg.norm(z) - 1) > 1e-3 or abs(x @ z) > 1e-3:
            raise ZapError(f"{where}: grasp closing_axis and approach must be orthogonal unit vectors",
                           fix="normalise them")
        return g

    def to_json(self) -> dict:
        return {"center": [round(c, 6) for c in self.center],
                "closing_axis": [round(c, 6) for c in self.closing_axis],
                "approach": [round(c, 6) for c in self.approach], "width": round(self.width, 6)}

    def tcp_in_part(self) -> np.ndarray:
        """The TCP pose (4x4, read-only) in the part's mesh frame."""
        return self._tcp

    @cached_property
    def _tcp(self) -> np.ndarray:
        # computed once: a regrasp graph tests each grasp at dozens of poses
        z = np.array(self.approach) / np.linalg.norm(self.approach)
        x = np.array(self.closing_axis) - (np.array(self.closing_axis) @ z) * z
        x /= np.linalg.norm(x)  # exactly orthonormal: the IK rejects poses that are not
        t = np.eye(4)
        t[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        t[:3, 3] = self.center
        t.setflags(write=False)
        return t

    @property
    def open_width(self) -> float:
        return min(GRIPPER.stroke, self.width + OPEN_MARGIN)

    @property
    def closed_width(self) -> float:
        return max(0.0, self.width - SQUEEZE)


#: Gap (m) the fingertips of a grasp from above keep to the surface the part lies on.
TABLE_GAP = 0.0005
#: Tilts (rad) from the vertical of the slanted grasps from above, and their contacts' depth
#: below the top (m): the grasps that can stand a flat part (a wheel) up on its rim, or lay
#: a standing pin down and stand it on its other end, at a regrasp.
TILTS, TILT_DEPTH = np.radians((45.0, 30.0, 20.0, 60.0, 70.0)), 0.0015
#: Where along the tilt a slanted grasp holds the part: its footprint's middle, or this far
#: (m) inside either end (a pin stood on its end is held near its top, clear of the table).
END_INSET = 0.004
#: Surface samples that measure what lies between the pads of a slanted grasp, and the
#: narrowest width (m) held.
ENGAGE_SAMPLES, MIN_WIDTH = 2000, 0.003


def grasps_from_above(mesh: trimesh.Trimesh, pose: np.ndarray,
                      hull: Callable[[float], np.ndarray]) -> list[Grasp]:
    """Grasps straight down on the part lying at ``pose`` (cell frame), in its mesh frame.

    Why: the candidates of :func:`candidate_grasps` know nothing of how a part lies, and a
    part lying flat (a 7 mm axle) is only picked from above, by the fingertips: the
    pads close across each horizontal axis of its footprint that the stroke spans, on
    the contacts at mid-height (at most 15 mm below the top), the gripper standing back
    so the fingertips stop :data:`TABLE_GAP` above the part's lowest point, as long as
    the contacts stay on the pads (:func:`zap.verify.gripper.fingertip_reach`); the footprint
    is that of the part above the fingertips (on a tall part, its top). Then the
    same closings slanted about the closing line (:func:`_slanted`): set down on its
    side, such a grasp is slanted, not level with the part's centre (a level grasp of a
    40 mm wheel on its rim puts the palm into the table). ``hull(width)`` gives the
    gripper's collision-hull vertices in the TCP frame at an opening
    (:func:`zap.execute.regrasp.gripper_points`).
    """
    rot, shift = np.asarray(pose)[:3, :3], np.asarray(pose)[:3, 3]
    verts = np.asarray(mesh.vertices) @ rot.T + shift
    low, top = float(verts[:, 2].min()), float(verts[:, 2].max())
    contact = max((low + top) / 2, top - 0.015)
    # the fingers straddle only what lies above their tips (at most TIP_TOP below the
    # contacts): a tall part wider below (a lamp base's foot under its neck) is held there
    verts = verts[verts[:, 2] >= contact - TIP_TOP]
    flat = verts[:, :2] - verts[:, :2].mean(axis=0)
    _, _, axes = np.linalg.svd(flat, full_matrices=False)  # the footprint's principal axes
    closings = [axes[0], axes[1]]
    narrow = float(np.ptp(flat @ axes[1]))
    for phi in np.radians(np.arange(15.0, 180.0, 15.0)):  # a round footprint: any direction
        d = np.cos(phi) * axes[0] + np.sin(phi) * axes[1]
        if np.ptp(flat @ d) <= 1.02 * narrow:
            closings.append(d)
    surface = None
    out, tilted = [], []
    principal = closings[:2]
    for d in sorted(closings, key=lambda d: float(np.ptp(flat @ d))):
        along = flat @ d
        width = float(np.ptp(along))
        if not spans(width):
            continue
        tip = pad_contact(max(0.0, width - SQUEEZE))[1] + TIP_TOP  # the closed pads' end
        back = max(0.0, low + TABLE_GAP + tip - contact)
        mid = verts[:, :2].mean(axis=0) + d * (along.min() + along.max()) / 2
        closing = np.array([*d, 0.0])
        if back <= fingertip_reach(width):  # else the contacts would be off the pads' ends
            centre = np.array([*mid, contact + back])
            out.append(Grasp(tuple(rot.T @ (centre - shift)), tuple(rot.T @ closing),
                             tuple(rot.T @ np.array([0.0, 0.0, -1.0])), width))
        if surface is None:
            points = trimesh.sample.sample_surface(mesh, ENGAGE_SAMPLES, seed=0)[0]
            surface = np.asarray(points) @ rot.T + shift
        tilted += [Grasp(tuple(rot.T @ (c - shift)), tuple(rot.T @ closing), tuple(rot.T @ a), w)
                   for c, a, w in _slanted(surface, closing, mid, low, top, width, hull,
                                           full=any(d is c for c in principal))]
    return out + tilted


def _slanted(surface: np.ndarray, closing: np.ndarray, mid: np.ndarray, low: float, top: float,
             width: float, hull: Callable[[float], np.ndarray], full: bool = True,
             ) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(TCP centre, approach, width) of the grasps across ``closing`` slanted about it by each
    of :data:`TILTS`, both ways, held by the fingertips just below the top of the part (points
    ``surface``, cell frame) at its middle or near either end along the slant.

    Why the lower tilts and the ends: slanted by 45 deg, the 22 mm wide fingertips reach
    8 mm below their contacts, into the table under a part 10 mm tall (a lying pin); and
    a pin is stood on its end only by a grasp near that end's opposite. Each grasp is
    raised until the gripper's collision hulls, open and closed, stay :data:`TABLE_GAP`
    above the table; its width is what of the part lies between the pads there (the
    surface samples inside the pads' outline), and it is centred on that: a lamp base
    held near its top closes on its 28 mm neck, not on its 44 mm foot, which the pads
    would not touch. Not ``full`` (a round footprint's other closings, which only turn
    the gripper about the vertical): the first tilt at the middle only, so that the
    graph does not grow by dozens of grasps per closing."""
    down = np.array([0.0, 0.0, -1.0])
    side = np.cross(down, closing)
    slant = (surface - np.array([*mid, 0.0])) @ side
    ends = (0.5 * (slant.min() + slant.max()), slant.min() + END_INSET, slant.max() - END_INSET)
    ends, tilts = (ends, TILTS) if full else (ends[:1], TILTS[:1])
    out = []
    for tilt in tilts:
        for sign in (1.0, -1.0):
            approach = np.cos(tilt) * down + sign * np.sin(tilt) * side
            frame = np.column_stack([closing, np.cross(approach, closing), approach])
            for s in dict.fromkeys(ends):
                high = np.array([*mid, max((low + top) / 2, top - TILT_DEPTH)]) + s * side
                centre, w = high - fingertip_reach(width) * approach, width
                for _ in range(2):  # the width between the pads moves them along the arc
                    open_w, closed_w = min(GRIPPER.stroke, w + OPEN_MARGIN), max(0.0, w - SQUEEZE)
                    lowest = min(float((hull(x) @ frame.T)[:, 2].min()) for x in (open_w, closed_w))
                    centre[2] += max(0.0, low + TABLE_GAP - lowest - centre[2])
                    local = (surface - centre) @ frame  # the part in the TCP frame
                    z_pad = pad_contact(closed_w)[1]
                    held = local[(np.abs(local[:, 1]) <= FINGER_HALF_WIDTH)
                                 & (local[:, 2] >= z_pad + TIP_SPLIT) & (local[:, 2] <= z_pad + TIP_TOP), 0]
                    if len(held) < 2:
                        break
                    w = float(np.ptp(held))
                    centre = centre + closing * 0.5 * (held.max() + held.min())
                else:
                    if w >= MIN_WIDTH and spans(w):
                        out.append((centre, approach, w))
    return out


#: Surface samples tried for antipodal grasps, and the most antipodal pairs kept.
ANTIPODAL_SAMPLES, ANTIPODAL_KEEP = 400, 6


def candidate_grasps(mesh: trimesh.Trimesh) -> list[Grasp]:
    """Box-axis grasps the stroke can span (narrowest closing first), then antipodal ones."""
    return _box_grasps(mesh) + _antipodal_grasps(mesh)


def _antipodal_grasps(mesh: trimesh.Trimesh) -> list[Grasp]:
    points, faces = trimesh.sample.sample_surface_even(mesh, ANTIPODAL_SAMPLES, seed=0)
    normals = mesh.face_normals[faces]
    origins = points - normals * 1e-5
    hits, rays, tri = mesh.ray.intersects_location(origins, -normals, multiple_hits=False)
    pairs = []
    for loc, r, t in zip(hits, rays, tri, strict=True):
        width = float(np.linalg.norm(loc - points[r]))
        if width > 0.003 and spans(width) and normals[r] @ mesh.face_normals[t] < -0.966:
            pairs.append((width, points[r], loc, normals[r]))
    pairs.sort(key=lambda p: p[0])
    out: list[Grasp] = []
    centroid = np.asarray(mesh.centroid)
    for width, p, q, n in pairs[:ANTIPODAL_KEEP]:
        closing = -n / np.linalg.norm(n)
        center = (p + q) / 2
        outward = center - centroid
        outward -= (outward @ closing) * closing
        if np.linalg.norm(outward) < 1e-6:  # on the axis: any direction across the closing line
            outward = np.cross(closing, [1.0, 0.0, 0.0] if abs(closing[0]) < 0.9 else [0.0, 1.0, 0.0])
        a = outward / np.linalg.norm(outward)
        for approach in (-a, np.cross(closing, a), -np.cross(closing, a)):
            out.append(Grasp(tuple(center), tuple(closing), tuple(approach), width))
    return out


def _box_grasps(mesh: trimesh.Trimesh) -> list[Grasp]:
    box = mesh.bounding_box_oriented
    axes = np.asarray(box.primitive.transform)[:3, :3].T  # rows: box axes
    center = np.asarray(box.primitive.transform)[:3, 3]
    extents = np.asarray(box.primitive.extents)
    out: list[Grasp] = []
    for k in np.argsort(extents):
        if not spans(extents[k]):
            continue
        for j in range(3):
            if j == k:
                continue
            for sign in (1.0, -1.0):
                approach = sign * axes[j]
                # the TCP 15 mm inside the face (pads fully on the part), but the fingertips,
                # which reach up to ~18 mm past the TCP, not beyond the opposite face
                inside = min(0.015, max(0.005, extents[j] - 0.02))
                c = center - approach * (extents[j] / 2 - inside)
                out.append(Grasp(tuple(c), tuple(axes[k]), tuple(approach), float(extents[k])))
    return out
