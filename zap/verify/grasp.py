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

from zap.verify.gripper import STROKE, Box, any_point_in_boxes, fingertip_reach, gripper_boxes, reach
from zap.verify.raycast import EPS
from zap.verify.sweep import PartGeometry

_REACH = reach()
#: Contact samples tried per part, approach directions per contact pair, grasps kept per part.
SEED_CONTACTS = 300
APPROACHES = 8
MAX_GRASPS = 96
#: How far (m) the gripper may stand back along the approach from the contacts' midpoint, so
#: that the part is held near the fingertips (a small part on a plate, a shaft's end): the
#: pads reach ~18 mm past their centre, and a grasp on a low part needs them to stop short.
TIP_OFFSETS = (0.0, 0.008, 0.014)
#: Own surface samples the self-collision test uses, at most.
SELF_POINTS = 4000
#: Narrowest jaw opening accepted (metres): thinner features are not held reliably.
MIN_WIDTH = 0.002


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
    def boxes(self) -> list[Box]:
        """The gripper's boxes at this grasp's opening (gripper frame)."""
        return gripper_boxes(self.width)

    @cached_property
    def corners(self) -> np.ndarray:
        """Corners of every box in the assembly frame at the part's assembled pose."""
        return np.vstack([b.corners() for b in self.boxes]) @ self.frame.T + self.center

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Assembly-frame points in this grasp's gripper frame."""
        return (np.asarray(points) - self.center) @ self.frame

    def to_json(self) -> dict:
        return {"center": [round(float(c), 6) for c in self.center],
                "closing_axis": [round(float(c), 6) for c in self.closing_axis],
                "approach": [round(float(c), 6) for c in self.approach],
                "width": round(float(self.width), 6)}


def antipodal_grasps(geom: PartGeometry, friction: float, clearance: float,
                     seed: int = 0) -> list[Grasp]:
    """Up to :data:`MAX_GRASPS` grasps, those nearest the centre of mass first.

    Each contact pair and approach is tried with the pads centred on the contacts and
    standing back by each of :data:`TIP_OFFSETS` that keeps the contacts on the pads; the
    grasp's ``center`` is the gripper's (between the pads' centres), not the contacts'.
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
    # The closing line is -n1 by construction; it must lie in the far contact's cone too.
    ok &= np.einsum("ij,ij->i", far_normals, inward) >= cos_cone - 1e-9
    ok &= (dist >= MIN_WIDTH) & (dist <= STROKE)
    centre_of_mass = np.asarray(geom.mesh.center_mass if geom.mesh.is_watertight
                                else geom.mesh.centroid, dtype=float)
    # The part's own samples for the self-check, thinned like the placed parts' (gripper.py).
    own = samples.points[::max(1, int(np.ceil(len(samples) / SELF_POINTS)))]
    found: list[tuple[float, Grasp]] = []
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    for k in np.flatnonzero(ok):
        width = float(dist[k])
        centre = points[k] + inward[k] * (0.5 * width)
        closing = inward[k]
        if any(np.linalg.norm(centre - c) < 0.25 * max(width, 0.01) and abs(closing @ u) > 0.95
               for c, u in seen):
            continue  # nearly the same grasp as one already kept
        seen.append((centre, closing))
        e1 = np.cross(closing, np.eye(3)[int(np.argmin(np.abs(closing)))])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(closing, e1)
        boxes = gripper_boxes(width)
        rel = own - centre
        offsets = [s for s in TIP_OFFSETS if s <= fingertip_reach(width)]
        reach = np.linalg.norm(rel, axis=1) <= _REACH + width + max(offsets)
        rel = rel[reach]
        along, u1, u2 = rel @ closing, rel @ e1, rel @ e2
        for phi in 2 * np.pi * np.arange(APPROACHES) / APPROACHES:
            approach = np.cos(phi) * e1 + np.sin(phi) * e2
            # Gripper-frame coordinates: x = closing, z = approach, y = z x x.
            z = np.cos(phi) * u1 + np.sin(phi) * u2
            y = np.sin(phi) * u1 - np.cos(phi) * u2
            for back in offsets:
                if any_point_in_boxes(np.column_stack([along, y, z + back]), boxes, clearance):
                    continue  # the gripper would cut into the part it holds
                grasp = Grasp(centre - back * approach, closing, approach, width)
                found.append((float(np.linalg.norm(centre - centre_of_mass)) + back, grasp))
    found.sort(key=lambda t: t[0])
    return [g for _, g in sorted(_spread(found, MAX_GRASPS), key=lambda t: t[0])]


def _spread(found: list[tuple[float, Grasp]], limit: int) -> list[tuple[float, Grasp]]:
    """At most ``limit`` grasps spread over the part and the approach directions.

    Farthest-point selection from the grasp nearest the centre of mass: which
    grasps the placed parts will block is unknown here, so the kept ones should
    differ as much as possible (not be 48 variants of the best one).
    """
    if len(found) <= limit:
        return found
    centres = np.array([g.center for _, g in found])
    size = float(np.ptp(centres, axis=0).max()) or 1.0
    keys = np.hstack([centres / size, np.array([g.approach for _, g in found]),
                      0.5 * np.array([g.closing_axis for _, g in found])])
    chosen = [0]
    dist = np.linalg.norm(keys - keys[0], axis=1)
    while len(chosen) < limit:
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(keys - keys[nxt], axis=1))
    return [found[k] for k in chosen]
