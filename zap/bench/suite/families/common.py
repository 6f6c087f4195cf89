"""Helpers shared by the family modules: picking a layout that has exactly ``n`` parts, and
the grasp features that let a Robotiq 2F-85 hold a part lying flush among others."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from zap.bench.suite.csg import Solid, cylinder
from zap.verify.gripper import FINGER_HALF_WIDTH, TIP_THICKNESS

#: Grasp features, so that a Robotiq 2F-85 (85 mm stroke, fingertips about 19 mm thick
#: outside each pad) can hold a part that lies flush in a box: a knob on a lid wider than
#: the stroke, room for the fingers around loose items.
KNOB_RADIUS, KNOB_HEIGHT = 12.0, 22.0
FINGER_ROOM = round(TIP_THICKNESS * 1e3 + 5.0)  # a fingertip's thickness and a margin (mm)


def turning_reach(radius: float) -> float:
    """How far (mm) the fingertips reach from the axis of a part held across ``radius`` as it
    is screwed in (the corner of a pad's box: FINGER_ROOM out, FINGER_HALF_WIDTH along):
    neighbours and knobs standing as high must keep outside it."""
    return float(np.hypot(radius + FINGER_ROOM, FINGER_HALF_WIDTH * 1e3))


def grip_knob(x: float, y: float, z: float, radius: float = KNOB_RADIUS,
              height: float = KNOB_HEIGHT) -> Solid:
    """A round knob standing on a face at height ``z``: what the gripper holds a part by
    (fingers need :data:`FINGER_ROOM` beside it, at its height, along the closing axis)."""
    return cylinder(radius, (x, y, z), height)


def pick(rng: np.random.Generator, options: Iterable[tuple], family: str, n: int) -> tuple:
    """One of the layouts whose part count is ``n``; ValueError when the family has none."""
    found: Sequence[tuple] = list(options)
    if not found:
        raise ValueError(f"family '{family}' cannot make an assembly of {n} parts")
    return found[int(rng.integers(len(found)))]


def split(total: int, bins: int, rng: np.random.Generator) -> list[int]:
    """Split ``total`` into ``bins`` near-equal integers, the remainder placed at random."""
    base = [total // bins] * bins
    for i in rng.permutation(bins)[: total % bins]:
        base[int(i)] += 1
    return base


def key(*values: float | str) -> str:
    """Duplicate-group key: parts with equal keys are the same shape up to a rigid motion."""
    return "|".join(f"{v:.3f}" if isinstance(v, float) else str(v) for v in values)
