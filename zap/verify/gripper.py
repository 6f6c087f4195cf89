"""The Robotiq 2F-85 as a few boxes, and what such boxes sweep into when they move with a part.

Why boxes: the grasp check runs thousands of times per plan and needs only "does
the gripper cut into a placed part or the table"; four boxes per side (fingertip,
finger, linkage) plus the palm bound the real gripper's volume, and point-in-box
tests on the placed parts' surface samples are a few vector operations.

Where the numbers come from: measured once on the gripper model the robot cell
uses (``zap/execute/assets/robotiq_2f85``, robosuite 1.5.2's 2F-85 MJCF) by
sweeping its ``finger_joint`` over 0-0.8 rad and bounding, in the TCP frame, the
convex hulls MuJoCo collides (a mesh geom collides as its hull). The inner finger
and its pad *translate* as the gripper opens (the linkage is a parallelogram),
dipping toward the palm on an arc (:data:`PAD_TRACK`); the knuckles and outer
fingers swing outward. Every box carries :data:`MARGIN` beyond the measured hull
except the pad's inner face, which is the contact. ``tests/test_execute_gripper.py``
checks that these boxes contain the model's collision geoms at several openings,
so the planner's grasps are ones the real fingers (the fingertips reach ~18 mm past
the pad centre) can make.

Gripper frame (the TCP of the cell, ``zap.execute.robot``): origin at the grasp
centre (between the pads), x along the closing axis, z along the approach (the
fingers point along +z, the palm lies at negative z), y = z x x.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

STROKE = 0.085
#: Clearance (m) every box keeps beyond the measured collision hull (not on the pad face).
MARGIN = 0.0005
#: ``finger_joint`` angle (rad) -> the left pad's contact point (x = half the opening, z) in
#: the TCP frame (m), measured on the MJCF linkage; the pads close at 0.8 rad.
FINGER_ANGLES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)
PAD_TRACK = ((0.04300, -0.01468), (0.03852, -0.01114), (0.03371, -0.00806), (0.02861, -0.00548),
             (0.02329, -0.00343), (0.01778, -0.00191), (0.01215, -0.00096), (0.00646, -0.00057),
             (0.00075, -0.00075))
#: The translating finger (pad + inner finger hull), relative to its pad's contact point,
#: x outward from the pad face: the fingertip above TIP_SPLIT, the thicker finger below it.
TIP_SPLIT = -0.005
TIP_TOP = 0.0187  # the pad's end, 18.7 mm past its contact point along the approach
TIP_THICKNESS = 0.0192  # hull of the inner finger above TIP_SPLIT
FINGER_BOTTOM = -0.0384
FINGER_THICKNESS = 0.0312
FINGER_HALF_WIDTH = 0.011  # the pad, along y (the inner finger is 15 mm wide)
#: Pad length (m) a fingertip grasp keeps beyond its contacts toward the pad's end.
PAD_ENGAGE = 0.003
#: The swinging linkage (outer knuckle, outer finger, inner knuckle) of one side.
LINK_TOP = -0.0195  # below the pad's contact point
LINK_BOTTOM = -0.1002  # in the TCP frame
LINK_INNER = 0.0067  # the inner knuckle's closest approach to the centre line (m)
LINK_OUTER = (0.0614, 0.3012)  # outer x = a + b * (pad x)
LINK_HALF_WIDTH = 0.0195  # the inner knuckle, along y
#: The palm (hand base), fixed in the TCP frame: half extents in x and y, z range.
PALM_HALF = (0.0425, 0.0375)
PALM_Z = (-0.1478, -0.0550)


#: Which corner of a box takes the high end on each axis (x slowest, z fastest).
CORNER_PICK = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=bool)


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in the gripper frame."""

    lo: np.ndarray
    hi: np.ndarray

    def corners(self) -> np.ndarray:
        """(8, 3): corner ``4 i + 2 j + k`` takes hi on x if i, on y if j, on z if k."""
        return np.where(CORNER_PICK, self.hi, self.lo)


def pad_contact(width: float) -> tuple[float, float]:
    """Where the left pad's contact point is (x, z in the gripper frame) at opening ``width``:
    x is half the opening, z follows the linkage's arc (:data:`PAD_TRACK`)."""
    xs, zs = np.array(PAD_TRACK).T
    half = 0.5 * float(width)
    return half, float(np.interp(half, xs[::-1], zs[::-1]))


def fingertip_reach(width: float) -> float:
    """How far along the approach (m) the contacts may lie past the grasp centre and still be
    on the pads at opening ``width``, :data:`PAD_ENGAGE` of pad to spare (a fingertip grasp)."""
    return pad_contact(width)[1] + TIP_TOP - PAD_ENGAGE


def fingertip_front(width: float) -> float:
    """How far (m) the fingertips reach past the contacts along the approach, at opening
    ``width``, when the grasp centre is at the contacts' midpoint."""
    return pad_contact(width)[1] + TIP_TOP + MARGIN


@lru_cache(maxsize=4096)
def gripper_boxes(width: float) -> tuple[Box, ...]:
    """Fingertips, fingers, linkage and palm at jaw opening ``width`` (pad faces at +-width/2).

    Cached: a contact pair's grasps share one opening, and a part asks for it per grasp."""
    half, zp = pad_contact(width)
    m = MARGIN
    # (x from the centre line: inner, outer), half width along y, (z low, z high)
    side_boxes = [
        ((half, half + TIP_THICKNESS + m), FINGER_HALF_WIDTH + m, (zp + TIP_SPLIT, zp + TIP_TOP + m)),
        ((half, half + FINGER_THICKNESS + m), FINGER_HALF_WIDTH + m,
         (zp + FINGER_BOTTOM - m, zp + TIP_SPLIT)),
        ((min(half, LINK_INNER) - m, LINK_OUTER[0] + LINK_OUTER[1] * half + m), LINK_HALF_WIDTH + m,
         (LINK_BOTTOM - m, zp + LINK_TOP + m)),
    ]
    boxes = []
    for side in (1.0, -1.0):
        for (x0, x1), hy, (z0, z1) in side_boxes:
            x = sorted((side * x0, side * x1))
            boxes.append(Box(np.array([x[0], -hy, z0]), np.array([x[1], hy, z1])))
    boxes.append(Box(np.array([-PALM_HALF[0] - m, -PALM_HALF[1] - m, PALM_Z[0] - m]),
                     np.array([PALM_HALF[0] + m, PALM_HALF[1] + m, PALM_Z[1] + m])))
    return tuple(boxes)


def swept_hits(local: np.ndarray, step: np.ndarray, boxes: Sequence[Box], shrink: float) -> np.ndarray:
    """Mask of points (gripper frame) whose segment ``p + t * step``, t in [0, 1], meets a box.

    The slab test, vectorised over points; boxes are shrunk by ``shrink`` so that
    touching (a pad on its own part's neighbour, a palm resting on a face) is allowed.
    """
    hit = np.zeros(len(local), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for box in boxes:
            lo, hi = box.lo + shrink, box.hi - shrink
            t0 = np.zeros(len(local))
            t1 = np.ones(len(local))
            for k in range(3):
                if abs(step[k]) < 1e-15:
                    inside = (local[:, k] > lo[k]) & (local[:, k] < hi[k])
                    t1 = np.where(inside, t1, -1.0)
                    continue
                a = (lo[k] - local[:, k]) / step[k]
                b = (hi[k] - local[:, k]) / step[k]
                t0 = np.maximum(t0, np.minimum(a, b))
                t1 = np.minimum(t1, np.maximum(a, b))
            hit |= t0 < t1
    return hit


def any_point_in_boxes(local: np.ndarray, boxes: Sequence[Box], shrink: float) -> bool:
    """Is any gripper-frame point strictly inside a (shrunk) box? Axis by axis on the points
    still in question, so the usual answer (few points near the gripper) costs little."""
    for box in boxes:
        lo, hi = box.lo + shrink, box.hi - shrink
        pts = local
        for k in range(3):
            pts = pts[(pts[:, k] > lo[k]) & (pts[:, k] < hi[k])]
            if len(pts) == 0:
                break
        else:
            return True
    return False


def approaches_clear(along: np.ndarray, u1: np.ndarray, u2: np.ndarray, phis: np.ndarray,
                     boxes: Sequence[Box], shrink: float,
                     z_offset: np.ndarray | None = None) -> np.ndarray:
    """For each approach angle, is no point strictly inside a (shrunk) box?

    The points are given by their coordinate ``along`` the closing axis (the gripper's
    x) and two coordinates ``u1``, ``u2`` across it; approach ``phi`` puts the gripper's z
    at cos(phi) u1 + sin(phi) u2 and its y at sin(phi) u1 - cos(phi) u2. The x test and
    the distance to the grasp centre do not depend on the approach, so each box first
    keeps the points within its x slab and at least as far as its nearest point (few,
    usually: the part lies between the pads, short of the palm) and only those are turned.
    ``z_offset`` (per approach) moves the points along z, i.e. the gripper back along its
    approach by that much.
    """
    lo = np.array([box.lo for box in boxes]) + shrink  # (boxes, 3)
    hi = np.array([box.hi for box in boxes]) - shrink
    c, s = np.cos(phis)[:, None], np.sin(phis)[:, None]
    offset = np.zeros((len(phis), 1)) if z_offset is None else np.asarray(z_offset)[:, None]
    # Turning about x keeps a point's distance to the x axis, so a point farther than
    # that from every box at every approach is skipped (the palm, for small parts).
    radius = np.sqrt(u1**2 + u2**2)
    z_lo, z_hi = lo[:, 2] - float(offset.max()), hi[:, 2] - float(offset.min())
    nearest = np.hypot(np.clip(0.0, lo[:, 1], hi[:, 1]), np.clip(0.0, z_lo, z_hi))
    # All boxes at once (one pass over the points, not one per box): the (box, point)
    # pairs still in question, then every approach of each.
    box, point = np.nonzero((along > lo[:, :1]) & (along < hi[:, :1])
                            & (radius >= nearest[:, None]))
    if len(point) == 0:
        return np.ones(len(phis), dtype=bool)
    a, b = u1[point][None, :], u2[point][None, :]
    z = c * a + s * b + offset
    y = s * a - c * b
    inside = (y > lo[box, 1]) & (y < hi[box, 1]) & (z > lo[box, 2]) & (z < hi[box, 2])
    return ~inside.any(axis=1)
