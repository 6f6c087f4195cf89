"""Search the pitch and handedness of a screw motion about a fitted mating axis.

Coarse to fine. Every candidate is scored by how far the part runs along the
screw before a sample path cuts deeper than the allowed depth (a subsample of
the points near the mating region, both ways): at a slightly wrong pitch a
thread runs free for a while and then jams, the later the closer the pitch.

1. coarse: the pitch fitted to the region's flanks, and a log-spaced grid of
   pitches of both hands relative to the mating radius, on a small subsample;
2. fine: golden-section search in log |pitch| between the best coarse pitch's
   grid neighbours, on a larger subsample (a tight thread is free only within a
   fraction of a percent of its pitch), stopping at the first pitch that clears;
3. centring: the interval of pitches still free at a quarter of the allowed
   depth is bisected on both sides and its centre taken, which is the thread's
   own pitch when the thread has clearance;
4. the result is confirmed with every sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zap.verify.axes import MatingAxis
from zap.verify.motions import Motion
from zap.verify.sweep import PartGeometry, blocks, free_travel, pair_travel, path_hits

#: Subsample sizes (points each way) for the coarse and the fine passes.
COARSE_POINTS = 400
FINE_POINTS = 1500
GOLDEN = (np.sqrt(5) - 1) / 2


@dataclass(frozen=True)
class ScrewSearch:
    """Outcome of one search: the free screw (if any), its cost, and the best pitch tried
    with the share of the travel it ran free."""

    motion: Motion | None
    evaluations: int
    best_pitch: float
    best_reach: float


class _Scorer:
    """Hit counts of screws about one axis, on fixed subsamples per (depth, size)."""

    def __init__(self, moving: PartGeometry, fixed: PartGeometry, axis: MatingAxis, sign: float,
                 sagitta: float, seed: int):
        self.moving, self.fixed, self.axis, self.sagitta = moving, fixed, axis, sagitta
        self.direction = tuple(float(c) for c in sign * axis.direction)
        self.point = tuple(float(c) for c in axis.point)
        self.seed = seed
        self.evaluations = 0
        self._subsets: dict[tuple[float, int], tuple[np.ndarray, np.ndarray]] = {}

    def motion(self, pitch: float) -> Motion:
        return Motion(self.direction, self.point, float(pitch))

    def _subset(self, points: np.ndarray, depth: float, size: int) -> np.ndarray:
        rel = points - self.axis.point
        along = rel @ self.axis.direction
        radial = np.linalg.norm(rel - np.outer(along, self.axis.direction), axis=1)
        near = points[radial <= self.axis.radius + 2 * depth]
        if len(near) > size:
            rng = np.random.default_rng(self.seed)
            near = near[rng.choice(len(near), size, replace=False)]
        return near

    def _points(self, depth: float, size: int) -> tuple[np.ndarray, np.ndarray]:
        key = (round(depth, 9), size)
        if key not in self._subsets:
            self._subsets[key] = (self._subset(self.moving.eroded(depth), depth, size),
                                  self._subset(self.fixed.eroded(depth), depth, size))
        return self._subsets[key]

    def reach(self, pitch: float, depth: float, size: int) -> float:
        """Share of the travel the screw runs free (1.0: it clears the fixed part)."""
        self.evaluations += 1
        motion = self.motion(pitch)
        travel = pair_travel(self.moving, self.fixed, motion)
        if travel is None:
            return 1.0
        own, other = self._points(depth, size)
        run = free_travel(own, motion, travel, self.fixed, self.sagitta, depth)
        if run > 0:
            run = min(run, free_travel(other, motion.reversed(), run, self.moving, self.sagitta,
                                       depth))
        return run / travel

    def hits(self, pitch: float, depth: float, size: int, limit: int | None = None) -> int:
        self.evaluations += 1
        own, other = self._points(depth, size)
        motion = self.motion(pitch)
        travel = pair_travel(self.moving, self.fixed, motion)
        if travel is None:
            return 0
        count = path_hits(own, motion, travel, self.fixed, self.sagitta, depth, limit)
        if limit is not None and count >= limit:
            return count
        rest = None if limit is None else limit - count
        return count + path_hits(other, motion.reversed(), travel, self.moving, self.sagitta,
                                 depth, rest)


def search_screw(moving: PartGeometry, fixed: PartGeometry, axis: MatingAxis, sign: float,
                 depth: float, sagitta: float, *, pitch_min_rel: float, pitch_max_rel: float,
                 coarse: int, refine: int, seed: int) -> ScrewSearch:
    """Find a screw along ``sign * axis.direction`` that frees ``moving`` from ``fixed``."""
    score = _Scorer(moving, fixed, axis, sign, sagitta, seed)
    radius = max(axis.radius, depth)
    grid = np.geomspace(pitch_min_rel * radius, pitch_max_rel * radius, coarse)
    ratio = float(grid[1] / grid[0]) if len(grid) > 1 else 1.5
    candidates = [p for p in [axis.pitch_estimate] if p is not None]
    candidates += [h * g for g in grid for h in (1.0, -1.0)]
    coarse_reach = [score.reach(p, depth, COARSE_POINTS) for p in candidates]
    if max(coarse_reach) <= 0.0:  # jams at once at every pitch: not a thread
        return ScrewSearch(None, score.evaluations, float(candidates[0]), 0.0)
    best = float(candidates[int(np.argmax(coarse_reach))])
    hand = float(np.sign(best))

    def fine(x: float) -> float:
        """Negated reach, to minimise."""
        return -score.reach(hand * float(np.exp(x)), depth, FINE_POINTS)

    lo, hi = np.log(abs(best) / ratio), np.log(abs(best) * ratio)
    x, f = np.log(abs(best)), fine(np.log(abs(best)))
    x1, x2 = hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo)
    f1, f2 = fine(x1), fine(x2)
    for _ in range(refine):
        if min(f, f1, f2) <= -1.0:
            break
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - GOLDEN * (hi - lo)
            f1 = fine(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + GOLDEN * (hi - lo)
            f2 = fine(x2)
    x, f = min([(x, f), (x1, f1), (x2, f2)], key=lambda t: t[1])
    if f > -1.0:
        return ScrewSearch(None, score.evaluations, hand * float(np.exp(x)), -f)
    centre = _centre(score, hand, x, depth / 4, np.log(ratio), max(1, refine // 3))
    for log_pitch in (centre, x):
        motion = score.motion(hand * float(np.exp(log_pitch)))
        score.evaluations += 1
        if not blocks(moving, fixed, motion, depth, sagitta):
            return ScrewSearch(motion, score.evaluations, float(motion.pitch), 1.0)
    return ScrewSearch(None, score.evaluations, hand * float(np.exp(x)), 1.0)


def _centre(score: _Scorer, hand: float, x: float, depth: float, reach: float,
            steps: int) -> float:
    """Centre (log |pitch|) of the interval around ``x`` that stays free at ``depth``."""
    if score.hits(hand * float(np.exp(x)), depth, FINE_POINTS, limit=1):
        return x
    bounds = []
    for step in (-1.0, 1.0):
        inner, outer = x, x + step * reach
        for _ in range(steps):
            mid = 0.5 * (inner + outer)
            if score.hits(hand * float(np.exp(mid)), depth, FINE_POINTS, limit=1) == 0:
                inner = mid
            else:
                outer = mid
        bounds.append(inner)
    return 0.5 * (bounds[0] + bounds[1])
