"""Does moving part ``i`` along a motion cut into fixed part ``j`` deeper than allowed?

The test, for one ordered pair and one motion, both ways:

* samples of ``i`` eroded by ``depth`` travel along the motion; if one crosses
  into ``j``, a point of ``j`` gets more than ``depth`` inside ``i``;
* samples of ``j`` eroded by ``depth`` travel along the reverse motion in ``i``'s
  frame; if one crosses into ``i``, a point of ``i`` gets more than ``depth``
  inside ``j``. This direction catches thin fins of ``i`` slicing through ``j``.

Translations cast one ray per sample over the whole travel; screws follow
each sample's helix by chords whose sagitta stays below a share of the
tolerance. The travel ends where the moving part clears the fixed part's box
(for screws: its extent along the axis), which is enough because blocking by a
set of parts is the union of blocking by each.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from zap.verify.motions import Motion, box_overlap_interval, screw_clear_travel
from zap.verify.raycast import RayScene
from zap.verify.samples import SurfaceSamples, eroded_points, surface_samples

#: Rays in the probe cast first, so that a clearly blocked pair stops early.
FIRST_CHUNK = 512
#: Chords of a screw path handled at once.
WINDOW = 24


@dataclass
class PartGeometry:
    """What the sweep needs of one part: its BVH, samples and cached eroded samples."""

    id: str
    mesh: trimesh.Trimesh
    samples: SurfaceSamples
    scene: RayScene
    bounds: np.ndarray
    vertices: np.ndarray
    _eroded: dict[float, np.ndarray] = field(default_factory=dict)

    @classmethod
    def build(cls, pid: str, mesh: trimesh.Trimesh, spacing: float, lo: int, hi: int,
              seed: int) -> PartGeometry:
        count = int(np.clip(mesh.area / spacing**2, lo, hi))
        return cls(pid, mesh, surface_samples(mesh, count, seed), RayScene(mesh),
                   np.asarray(mesh.bounds, dtype=float), np.asarray(mesh.vertices, dtype=float))

    def eroded(self, depth: float) -> np.ndarray:
        key = round(depth, 9)
        if key not in self._eroded:
            self._eroded[key] = eroded_points(self.samples, self.scene, depth)
        return self._eroded[key]


def pair_travel(moving: PartGeometry, fixed: PartGeometry, motion: Motion) -> float | None:
    """Travel until ``moving`` clears ``fixed``'s box; None when their swept boxes never meet."""
    if motion.is_screw:
        travel = screw_clear_travel(moving.vertices, fixed.vertices, motion)
        return travel if travel > 0 else None
    span = box_overlap_interval(moving.bounds, fixed.bounds, motion.r)
    return None if span is None else span[1]


def chord_travels(points: np.ndarray, motion: Motion, travel: float, sagitta: float) -> np.ndarray:
    """Travel values whose chords follow every point's helix within ``sagitta``."""
    if not motion.is_screw:
        return np.array([0.0, travel])
    rel = points - np.asarray(motion.axis_point)
    radial = rel - np.outer(rel @ motion.r, motion.r)
    radius = max(float(np.linalg.norm(radial, axis=1).max(initial=0.0)), sagitta)
    step_angle = min(2 * np.arccos(max(-1.0, 1 - sagitta / radius)), np.pi / 4)
    turns = travel / abs(motion.pitch)
    steps = max(1, int(np.ceil(2 * np.pi * turns / step_angle)))
    return np.linspace(0.0, travel, steps + 1)


def _near_ray_target(points: np.ndarray, r: np.ndarray, travel: float, box: np.ndarray,
                     margin: float) -> np.ndarray:
    """Points whose straight path (length ``travel`` along ``r``) meets ``box`` (slab test)."""
    lo, hi = np.zeros(len(points)), np.full(len(points), travel)
    for k in range(3):
        if abs(r[k]) < 1e-12:
            inside = (points[:, k] >= box[0, k] - margin) & (points[:, k] <= box[1, k] + margin)
            hi = np.where(inside, hi, -1.0)
            continue
        t0 = (box[0, k] - margin - points[:, k]) / r[k]
        t1 = (box[1, k] + margin - points[:, k]) / r[k]
        lo, hi = np.maximum(lo, np.minimum(t0, t1)), np.minimum(hi, np.maximum(t0, t1))
    return points[lo <= hi]


def _near_screw_target(points: np.ndarray, motion: Motion, travel: float, target: PartGeometry,
                       margin: float) -> np.ndarray:
    """Points whose helix can reach ``target``: within its radius and axial span (cheap prune)."""
    c, r = np.asarray(motion.axis_point), motion.r

    def cylinder(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rel = p - c
        along = rel @ r
        return along, np.linalg.norm(rel - np.outer(along, r), axis=1)

    t_along, t_radius = cylinder(target.vertices)
    along, radius = cylinder(points)
    keep = (radius <= t_radius.max() + margin) & (along + travel >= t_along.min() - margin)
    keep &= along <= t_along.max() + margin
    return points[keep]


def path_hits(points: np.ndarray, motion: Motion, travel: float, target: PartGeometry,
              sagitta: float, margin: float, limit: int | None) -> int:
    """Count sample paths that cross into ``target`` (stops once ``limit`` is reached).

    Screw paths are walked in windows of chords from the assembled pose outward:
    collisions mostly happen early, and memory stays bounded on long travels.
    """
    if motion.is_screw:
        points = _near_screw_target(points, motion, travel, target, margin)
    else:
        points = _near_ray_target(points, motion.r, travel, target.bounds, margin)
    if len(points) == 0:
        return 0
    s = chord_travels(points, motion, travel, sagitta)
    hits = 0
    for w in range(0, len(s) - 1, WINDOW):
        path = motion.positions(points, s[w:w + WINDOW + 1])
        # No box test per chord: Embree's own BVH culls rays that miss the part faster.
        origins = path[:-1].reshape(-1, 3)
        vec = path[1:].reshape(-1, 3) - origins
        lengths = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        dirs = vec / np.maximum(lengths, 1e-15)[:, None]
        if limit is not None and len(origins) > 4 * FIRST_CHUNK:
            # A spread-out probe first: a clearly blocked pair stops here.
            stride = len(origins) // FIRST_CHUNK
            probe = target.scene.entering(origins[::stride], dirs[::stride], lengths[::stride])
            if hits + int(probe.sum()) >= limit:
                return hits + int(probe.sum())
        hits += int(target.scene.entering(origins, dirs, lengths).sum())
        if limit is not None and hits >= limit:
            return hits
    return hits


def free_travel(points: np.ndarray, motion: Motion, travel: float, target: PartGeometry,
                sagitta: float, margin: float) -> float:
    """How far the sample paths get before the first one crosses into ``target``.

    A graded score for screws: at a slightly wrong pitch a thread runs free for
    a while and then jams, the later the closer the pitch.
    """
    if motion.is_screw:
        points = _near_screw_target(points, motion, travel, target, margin)
    if len(points) == 0:
        return travel
    s = chord_travels(points, motion, travel, sagitta)
    for w in range(0, len(s) - 1, WINDOW):
        path = motion.positions(points, s[w:w + WINDOW + 1])
        origins = path[:-1].reshape(-1, 3)
        vec = path[1:].reshape(-1, 3) - origins
        lengths = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        hit = target.scene.entering(origins, vec / np.maximum(lengths, 1e-15)[:, None], lengths)
        if hit.any():
            return float(s[w + np.flatnonzero(hit)[0] // len(points)])
    return travel


def sweep_hits(moving: PartGeometry, fixed: PartGeometry, motion: Motion, depth: float,
               sagitta: float, limit: int | None = 1, travel: float | None = None) -> int:
    """Number of sample paths (both ways) cutting deeper than ``depth``; 0 means free.

    With ``limit=1`` this is the blocking test; ``limit=None`` counts all hits,
    a graded score for the pitch search.
    """
    if travel is None:
        travel = pair_travel(moving, fixed, motion)
    if travel is None:
        return 0
    margin = depth
    hits = path_hits(moving.eroded(depth), motion, travel, fixed, sagitta, margin, limit)
    if limit is not None and hits >= limit:
        return hits
    rest = None if limit is None else limit - hits
    hits += path_hits(fixed.eroded(depth), motion.reversed(), travel, moving, sagitta, margin,
                     rest)
    return hits


def blocks(moving: PartGeometry, fixed: PartGeometry, motion: Motion, depth: float,
           sagitta: float) -> bool:
    return sweep_hits(moving, fixed, motion, depth, sagitta, limit=1) > 0


def penetration_depth(moving: PartGeometry, fixed: PartGeometry, motion: Motion, sagitta: float,
                      resolution: float, ceiling: float) -> float:
    """Smallest erosion depth at which the motion is free: the path's penetration, to ``resolution``.

    Returns ``ceiling`` when even that depth is cut (the part goes right through).
    """
    if not blocks(moving, fixed, motion, ceiling, sagitta):
        lo, hi = 0.0, ceiling
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            if blocks(moving, fixed, motion, mid, sagitta):
                lo = mid
            else:
                hi = mid
        return hi
    return ceiling
