"""The Robotiq 2F-85 as a few boxes, and what such boxes sweep into when they move with a part.

Why boxes: the grasp check runs thousands of times per plan and needs only "does
the gripper cut into a placed part or the table"; three boxes per side (pad,
finger, palm) bound the real gripper's volume near the part, and point-in-box
tests on the placed parts' surface samples are a few vector operations.

Dimensions (metres) from the 2F-85 datasheet: 85 mm stroke (jaw opening
0-85 mm), 22 mm wide finger pads; the pad length, finger thickness and the palm
box are rounded up from the product drawing so the model over- rather than
under-approximates. They are named constants, in one place.

Gripper frame: origin at the grasp centre (between the pads), x along the
closing axis, z along the approach (the fingers point along +z, the palm lies
at negative z), y = z x x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STROKE = 0.085
PAD_WIDTH = 0.022  # along y
PAD_HALF_WIDTH = 0.5 * PAD_WIDTH
PAD_THICKNESS = 0.008  # along x, outside each contact
PAD_TIP = 0.003  # how far the pad reaches past the contact points along the approach
PAD_LENGTH = 0.038  # along z
FINGER_THICKNESS = 0.014  # the linkage behind each pad, along x
FINGER_LENGTH = 0.045  # along z, from the pad's back end to the palm
PALM_HALF = (0.045, 0.030)  # half extents along x and y
PALM_LENGTH = 0.080  # along z, behind the fingers


@dataclass(frozen=True)
class Box:
    """Axis-aligned box in the gripper frame."""

    lo: np.ndarray
    hi: np.ndarray

    def corners(self) -> np.ndarray:
        return np.array([[(self.lo, self.hi)[i][0], (self.lo, self.hi)[j][1],
                          (self.lo, self.hi)[k][2]]
                         for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def fingertip_front(width: float) -> float:
    """How far (m) the fingertips reach past the contacts along the approach, at opening
    ``width``, when the grasp centre is at the contacts' midpoint."""
    return PAD_TIP


def fingertip_reach(width: float) -> float:
    """How far (m) the gripper may stand back along the approach from the contacts'
    midpoint and still hold them on the pads, at opening ``width``."""
    return PAD_TIP


def gripper_boxes(width: float) -> list[Box]:
    """Pads, fingers and palm at jaw opening ``width`` (the pads' inner faces at +-width/2)."""
    half = 0.5 * width
    pad_z = (PAD_TIP - PAD_LENGTH, PAD_TIP)
    finger_z = (pad_z[0] - FINGER_LENGTH, pad_z[0])
    palm_z = (finger_z[0] - PALM_LENGTH, finger_z[0])
    boxes = []
    for side in (1.0, -1.0):
        for thick, (z0, z1) in ((PAD_THICKNESS, pad_z), (FINGER_THICKNESS, finger_z)):
            x = sorted((side * half, side * (half + thick)))
            boxes.append(Box(np.array([x[0], -PAD_WIDTH / 2, z0]),
                             np.array([x[1], PAD_WIDTH / 2, z1])))
    px = max(PALM_HALF[0], half + FINGER_THICKNESS)
    boxes.append(Box(np.array([-px, -PALM_HALF[1], palm_z[0]]),
                     np.array([px, PALM_HALF[1], palm_z[1]])))
    return boxes


def swept_hits(local: np.ndarray, step: np.ndarray, boxes: list[Box], shrink: float) -> np.ndarray:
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


def any_point_in_boxes(local: np.ndarray, boxes: list[Box], shrink: float) -> bool:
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
                     boxes: list[Box], shrink: float,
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
    clear = np.ones(len(phis), dtype=bool)
    c, s = np.cos(phis)[:, None], np.sin(phis)[:, None]
    offset = np.zeros((len(phis), 1)) if z_offset is None else np.asarray(z_offset)[:, None]
    # Turning about x keeps a point's distance to the x axis, so a point farther than
    # that from every box at every approach is skipped (the palm, for small parts).
    radius = np.sqrt(u1**2 + u2**2)
    reach_lo, reach_hi = float(offset.min()), float(offset.max())
    for box in boxes:
        lo, hi = box.lo + shrink, box.hi - shrink
        z_span = (lo[2] - reach_hi, hi[2] - reach_lo)
        nearest = float(np.hypot(np.clip(0.0, lo[1], hi[1]), np.clip(0.0, *z_span)))
        slab = (along > lo[0]) & (along < hi[0]) & (radius >= nearest)
        if not slab.any():
            continue
        a, b = u1[slab][None, :], u2[slab][None, :]
        z = c * a + s * b + offset
        y = s * a - c * b
        clear &= ~np.any((y > lo[1]) & (y < hi[1]) & (z > lo[2]) & (z < hi[2]), axis=1)
    return clear
