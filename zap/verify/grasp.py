"""Antipodal parallel-jaw grasps of one part, precomputed once per part in its assembled pose.

A grasp is two contact points whose connecting line lies inside both friction
cones (the classical antipodal condition for a two-finger force closure), no
wider than the gripper's stroke, plus an approach direction perpendicular to
the closing line along which the gripper's boxes (:mod:`zap.verify.gripper`)
do not cut into the part itself. Contact pairs come from the part's own
surface samples: a ray from a sample straight into the part exits at the
opposite contact, whose face normal is read from the same Embree scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from zap.verify.gripper import (
    FINGER_HALF_WIDTH,
    STROKE,
    Box,
    approaches_clear,
    fingertip_front,
    fingertip_reach,
    gripper_boxes,
)
from zap.verify.raycast import EPS
from zap.verify.sweep import PartGeometry

#: Bump when grasp sampling changes, so that grasps older code cached are not reused.
GRASP_FORMAT = 2
#: Contact samples tried per part, approach directions per contact pair, grasps kept per part.
SEED_CONTACTS = 300
APPROACHES = 8
MAX_GRASPS = 96
#: Own surface points the self-collision test uses, at most, and the spacing (m) its area
#: samples are thinned to: every gripper box is 19 mm thick or more, so material inside one
#: shows many points at this spacing, and denser points only cost time (a third of a
#: physical plan's on small parts, benchmarks/verifier.py).
SELF_POINTS = 4000
SELF_SPACING = 0.002
#: Narrowest jaw opening accepted (metres): thinner features are not held reliably.
MIN_WIDTH = 0.002
#: Seeds on the convex hull (flat-pad contacts) and how near the part's material must be
#: to a hull contact (metres) for the pad to bear on it (a thread's depth, a tooth's tip).
HULL_SEEDS = 150
TOUCH = 0.0015
#: Grasp depths per contact pair and approach: standing back as far as the contacts stay
#: on the pads (the fingertips farthest from whatever lies ahead: a peg held above the base
#: it goes into), and flush (the fingertips at the front of the held material, the most
#: pad on the part); each is a candidate grasp of its own.
DEPTHS = 2


@dataclass(frozen=True)
class Grasp:
    """A 2F-85 grasp in the assembly frame at the part's assembled pose (the contract of plan.json)."""

    center: np.ndarray
    closing_axis: np.ndarray  # unit, between the two pads
    approach: np.ndarray  # unit, the direction the gripper moves toward the part
    width: float  # jaw opening at contact

    @cached_property
    def frame(self) -> np.ndarray:
        """Rotation (columns x = closing, y, z = approach) of the gripper frame."""
        x, z = self.closing_axis, self.approach
        return np.column_stack([x, np.cross(z, x), z])

    @cached_property
    def boxes(self) -> tuple[Box, ...]:
        """The gripper's boxes at this grasp's opening (gripper frame)."""
        return gripper_boxes(self.width)

    @cached_property
    def corners(self) -> np.ndarray:
        """Corners of every box in the assembly frame at the part's assembled pose."""
        return np.vstack([b.corners() for b in self.boxes]) @ self.frame.T + self.center

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Assembly-frame points in this grasp's gripper frame."""
        return (np.asarray(points) - self.center) @ self.frame

    def translated(self, offset: np.ndarray) -> Grasp:
        """The same grasp of a copy of the part moved by ``offset`` (assembly frame)."""
        return Grasp(self.center + np.asarray(offset, dtype=float), self.closing_axis,
                     self.approach, self.width)

    def to_row(self) -> list[float]:
        """Full precision (the disk cache: a reloaded grasp gives the very same verdicts)."""
        return [float(c) for c in (*self.center, *self.closing_axis, *self.approach, self.width)]

    @classmethod
    def from_row(cls, row: list[float]) -> Grasp:
        values = np.asarray(row, dtype=float)
        return cls(values[0:3], values[3:6], values[6:9], float(values[9]))

    def to_json(self) -> dict:
        return {"center": [round(float(c), 6) for c in self.center],
                "closing_axis": [round(float(c), 6) for c in self.closing_axis],
                "approach": [round(float(c), 6) for c in self.approach],
                "width": round(float(self.width), 6)}


def antipodal_grasps(geom: PartGeometry, friction: float, clearance: float,
                     seed: int = 0) -> list[Grasp]:
    """Up to :data:`MAX_GRASPS` grasps spread over the part, those nearest the centre of mass first.

    Each contact pair and approach is a candidate at several depths along the approach:
    standing back as far as the contacts stay on the pads, and flush (the fingertips at
    the front of the held material, :func:`_flush_tips`);
    the grasp's ``center`` is the gripper's (its TCP, between the pads), not the
    contacts' midpoint.

    ``clearance`` shrinks the gripper's boxes for the self-check (pads touch the part).
    """
    samples = geom.samples
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(samples), size=min(SEED_CONTACTS, len(samples)), replace=False)
    points, normals = samples.points[pick], samples.normals[pick]
    inward = -normals
    prim, dist = geom.scene.first_hits(points + inward * EPS, inward, np.full(len(pick), STROKE))
    cos_cone = np.cos(np.arctan(max(friction, 0.0)))
    ok = prim >= 0
    far_normals = geom.scene.normals[np.where(ok, prim, 0)]
    hull = _hull_contacts(geom, rng, max(clearance, TOUCH))
    if hull is not None:
        points, inward, dist, far_normals = (np.vstack([points, hull[0]]),
                                             np.vstack([inward, hull[1]]),
                                             np.concatenate([dist, hull[2]]),
                                             np.vstack([far_normals, hull[3]]))
        ok = np.concatenate([ok, hull[4]])
    # The closing line is -n1 by construction; it must lie in the far contact's cone too.
    ok &= np.einsum("ij,ij->i", far_normals, inward) >= cos_cone - 1e-9
    ok &= (dist >= MIN_WIDTH) & (dist <= STROKE)
    half = np.where(ok, 0.5 * dist, 0.0)
    keep = _distinct_pairs(points + inward * half[:, None], inward, dist, ok)
    if len(keep) == 0:
        return []
    centre_of_mass = np.asarray(geom.mesh.center_mass if geom.mesh.is_watertight
                                else geom.mesh.centroid, dtype=float)
    centres = points[keep] + inward[keep] * (0.5 * dist[keep])[:, None]
    closings, widths = inward[keep], dist[keep]
    e1 = np.cross(closings, np.eye(3)[np.argmin(np.abs(closings), axis=1)])
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(closings, e1)
    phis = 2 * np.pi * np.arange(APPROACHES) / APPROACHES
    # Every (contact pair, approach, depth) candidate, nearest the centre of mass first.
    # Which depth the placed parts leave free (a peg's fingertips above the base it goes
    # into) is decided by the grasp check, so each depth is a grasp of its own.
    depths = DEPTHS
    per_pair = APPROACHES * depths
    pair = np.repeat(np.arange(len(keep)), per_pair)
    approach_index = np.tile(np.repeat(np.arange(APPROACHES), depths), len(keep))
    depth_index = np.tile(np.arange(depths), APPROACHES * len(keep))
    phi = phis[approach_index]
    approaches = np.cos(phi)[:, None] * e1[pair] + np.sin(phi)[:, None] * e2[pair]
    near_com = np.linalg.norm(centres[pair] - centre_of_mass, axis=1) + 1e-6 * depth_index
    order = np.argsort(near_com, kind="stable")
    pair, approaches, near_com = pair[order], approaches[order], near_com[order]
    approach_index, depth_index = approach_index[order], depth_index[order]
    own = _self_points(geom)

    shifts: dict[int, np.ndarray] = {}

    def holds_clear(k: int) -> np.ndarray:
        """Which candidates of contact pair ``k`` (in candidate order) have a gripper that
        cuts nothing of the part it holds: all approaches and depths are tested at once."""
        basis = np.column_stack([closings[k], e1[k], e2[k]])
        local = own @ basis - centres[k] @ basis
        width = float(widths[k])
        flush = _flush_tips(local, width, phis, max(clearance, TOUCH))
        shifts[k] = np.array([np.full(len(phis), -fingertip_reach(width)), flush])
        clear = approaches_clear(local[:, 0], local[:, 1], local[:, 2], np.tile(phis, DEPTHS),
                                 gripper_boxes(width), clearance,
                                 z_offset=-shifts[k].ravel()).reshape(DEPTHS, -1)
        members = np.flatnonzero(pair == k)
        return clear[depth_index[members], approach_index[members]]

    size = float(np.ptp(centres, axis=0).max()) or 1.0
    keys = np.hstack([centres[pair] / size, approaches, 0.5 * closings[pair],
                      0.5 * depth_index[:, None] / max(depths - 1, 1)])
    chosen = _spread(keys, MAX_GRASPS, pair, holds_clear)
    found = [(float(near_com[c]),
              Grasp(centres[pair[c]]
                    + shifts[int(pair[c])][depth_index[c], approach_index[c]] * approaches[c],
                    closings[pair[c]], approaches[c], float(widths[pair[c]]))) for c in chosen]
    return [g for _, g in sorted(found, key=lambda t: t[0])]


def _self_points(geom: PartGeometry) -> np.ndarray:
    """The part's own points for the self-check: its vertices (they catch sharp features)
    and its area samples thinned to one per :data:`SELF_SPACING` cell, at most
    :data:`SELF_POINTS` in all (evenly strided beyond that, like the placed parts')."""
    corners = len(geom.mesh.vertices)
    area = geom.samples.points[corners:]
    cells = np.floor(area / SELF_SPACING).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    points = np.vstack([geom.samples.points[:corners], area[np.sort(first)]])
    return points[::max(1, int(np.ceil(len(points) / SELF_POINTS)))]


def _flush_tips(local: np.ndarray, width: float, phis: np.ndarray, touch: float) -> np.ndarray:
    """How far (metres, <= 0) to move each approach's grasp along its approach so that the
    fingertips stop at the front of the material the pads hold, not past it (as far as
    the contacts stay on the pads: :func:`~zap.verify.gripper.fingertip_reach`).

    ``local`` are the part's points as (along the closing axis, u1, u2) from the contact
    centre. A real grasp sets its depth this way: a thin part lying on another is held
    by its upper edge with the fingertips just clear of what is under it. Where the
    held material reaches past the tips anyway (a long shaft), nothing moves.
    """
    band = np.abs(np.abs(local[:, 0]) - 0.5 * width) <= touch
    if not band.any():
        return np.zeros(len(phis))
    a, b = local[band, 1][None, :], local[band, 2][None, :]
    c, s = np.cos(phis)[:, None], np.sin(phis)[:, None]
    z, y = c * a + s * b, s * a - c * b
    on_pad = np.abs(y) < FINGER_HALF_WIDTH
    front = np.where(on_pad, z, -np.inf).max(axis=1)
    shift = np.clip(front - fingertip_front(width), -fingertip_reach(width), 0.0)
    return np.where(np.isfinite(front), shift, 0.0)


def _hull_contacts(geom: PartGeometry, rng: np.random.Generator, touch: float):
    """Flat-pad contacts: pairs of opposite faces of the part's convex hull.

    A 2F-85 pad is flat, so it rests on the part's supporting plane, not on the
    surface normal under one point: a thread is held by its crests, a gear by its
    tooth tips, although no surface point of their flanks is antipodal to another.
    A seed on a hull face is kept only where the part's own material lies within
    ``touch`` of it (so the pad does not bridge a gap it would sink into); the opposite
    contact is where the closing line leaves the hull, and needs material too.
    Returns (points, closing directions, widths, far normals, valid) or None.
    """
    try:
        hull = geom.mesh.convex_hull
    except Exception:  # noqa: BLE001 - a degenerate hull: the surface seeds alone
        return None
    if len(hull.faces) == 0:
        return None
    points, faces = trimesh.sample.sample_surface(hull, HULL_SEEDS, seed=int(rng.integers(1 << 31)))
    normals = hull.face_normals
    inward = -normals[faces]
    offsets = np.einsum("ij,ij->i", normals, hull.triangles[:, 0])
    along = inward @ normals.T  # (seeds, faces): > 0 where the line leaves through the face
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(along > 1e-9, (offsets[None, :] - points @ normals.T) / along, np.inf)
    t[t <= EPS] = np.inf
    exit_face = np.argmin(t, axis=1)
    width = t[np.arange(len(points)), exit_face]
    far = points + inward * np.where(np.isfinite(width), width, 0.0)[:, None]
    tree = cKDTree(geom.samples.points)
    near_here, _ = tree.query(points, distance_upper_bound=touch)
    near_there, _ = tree.query(far, distance_upper_bound=touch)
    valid = np.isfinite(width) & np.isfinite(near_here) & np.isfinite(near_there)
    return points, inward, np.where(valid, width, np.inf), normals[exit_face], valid


def _distinct_pairs(centres: np.ndarray, closings: np.ndarray, widths: np.ndarray,
                    ok: np.ndarray) -> np.ndarray:
    """Indices of the valid contact pairs, dropping one nearly the same as an earlier kept one
    (centre within a quarter of its width, at least 2.5 mm, closing axes within about 18
    degrees)."""
    valid = np.flatnonzero(ok)
    if len(valid) == 0:
        return valid
    radius = 0.25 * np.maximum(widths[valid], 0.01)
    tree = cKDTree(centres[valid])
    near = tree.query_ball_point(centres[valid], radius)
    kept = np.zeros(len(valid), dtype=bool)
    for n, others in enumerate(near):
        if not any(kept[m] and abs(float(closings[valid[m]] @ closings[valid[n]])) > 0.95
                   for m in others if m < n):
            kept[n] = True
    return valid[kept]


def _spread(keys: np.ndarray, limit: int, groups: np.ndarray, judge) -> list[int]:
    """At most ``limit`` acceptable candidates spread over the part and the approach directions.

    Farthest-point selection from the first candidate (the caller sorts them, nearest
    the centre of mass first): which grasps the placed parts will block is unknown
    here, so the kept ones should differ as much as possible (not be 48 variants of the
    best one). ``judge(g)`` (the self-collision test, the costly part) says which
    candidates of group ``g`` (a contact pair; ``groups`` per candidate) are acceptable,
    in candidate order; it is asked only of the groups the selection reaches, and their
    refused candidates are struck out at once, so the result is the farthest-point
    selection over the acceptable candidates alone.
    """
    alive = np.ones(len(keys), dtype=bool)
    judged = np.zeros(len(keys), dtype=bool)
    dist = np.full(len(keys), np.inf)
    chosen: list[int] = []
    while len(chosen) < limit and alive.any():
        nxt = (int(np.flatnonzero(alive)[0]) if not chosen
               else int(np.argmax(np.where(alive, dist, -1.0))))
        if not judged[nxt]:
            members = np.flatnonzero(groups == groups[nxt])
            judged[members] = True
            alive[members[~judge(int(groups[nxt]))]] = False
            if not alive[nxt]:
                continue
        alive[nxt] = False
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(keys - keys[nxt], axis=1))
    return chosen
