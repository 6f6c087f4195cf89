"""Gravity stability of a sub-assembly as a feasibility LP (HiGHS, through ``highspy``).

Model (docs/verifier.md, "Physics"): the fixed parts (the clamped base and any
held parts) take any wrench; every other part must be in static equilibrium
under its weight (uniform density, so the weight acts at the volume centroid)
and the contact forces its neighbours exert on it. Contact forces act only at
points sampled on the pair's real contact region, are compressive along the
surface normal, and stay inside a Coulomb cone of coefficient ``friction``
linearised as a polygon of ``edges`` generators (inscribed, so the model is
conservative by at most 1 - cos(pi / edges)). One generator is aligned with the
downhill direction of the contact plane, where sliding starts, so an incline
is exact. Fastened pairs (a screw motion joined them, or they start
interpenetrating: press fits, modelled threads) exchange an unconstrained
wrench. The LP is feasible iff some set of such forces balances every free part
(the "there exists a statically admissible force" test of ASAP and of
rigid-block equilibrium analysis; it does not model rolling or toppling
dynamics, only whether rest is possible).

Why it is organised as a :class:`StabilityModel` per orientation: the planner
asks about hundreds of sub-assemblies of one assembly. Moments are taken about
one reference point (not each body's centroid), so a contact's columns do not
depend on which bodies are free: they are built once per pair and orientation,
and a check only stacks the cached columns of the pairs inside the set. HiGHS is
called through one persistent ``highspy.Highs`` object: SciPy's ``linprog``
wrapper validated and converted the same arrays at every call and cost more
than the solve itself (benchmarks/verifier.py, docs/verifier.md).

Units are scaled (lengths by the assembly diagonal, forces by the total
weight) so that HiGHS sees numbers near 1.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from dataclasses import dataclass
from itertools import combinations

import highspy
import numpy as np
from networkx.utils import UnionFind
from scipy.spatial import cKDTree

from zap.verify.axes import mating_region
from zap.verify.samples import SurfaceSamples

#: Generators of each linearised friction cone (inscribed polygon).
CONE_EDGES = 8
#: Contact points kept per side of a pair (farthest-point subsample of the contact region).
PATCH_POINTS = 10
#: A region sample is a contact only where the partner's nearest surface faces it
#: (normals more than this many degrees apart from parallel are side faces that merely
#: lie within the contact tolerance, e.g. the walls beside a seat face).
OPPOSED_DEGREES = 45.0
#: Equilibrium residual HiGHS may leave (in units of the total weight).
LP_TOLERANCE = 1e-7


@dataclass(frozen=True)
class Body:
    """A part's mass (kg) and centre of mass (assembly frame, metres)."""

    mass: float
    centroid: np.ndarray


@dataclass(frozen=True)
class ContactPatch:
    """Sampled contact between ``on`` and ``by``: points on ``on``'s surface and its outward normals.

    ``by`` pushes on ``on`` along ``-normal`` (plus friction); ``on`` pushes back on ``by``.
    """

    on: str
    by: str
    points: np.ndarray  # (K, 3)
    normals: np.ndarray  # (K, 3), outward unit normals of ``on``


def _cone_generators(normals: np.ndarray, gravity: np.ndarray, friction: float) -> np.ndarray:
    """(K, E, 3) generators -n + mu * t_e of the force ``by`` exerts on ``on`` at each point.

    The tangents t_e start at the downhill direction of gravity in the contact plane
    (any tangent where gravity is normal to it), so the cone edge where sliding starts
    is exact.
    """
    if friction <= 0:
        return -normals[:, None, :]
    along = gravity[None, :] - (normals @ gravity)[:, None] * normals
    flat = np.linalg.norm(along, axis=1) < 1e-9
    if flat.any():
        helper = np.eye(3)[np.argmin(np.abs(normals[flat]), axis=1)]
        along[flat] = helper - np.einsum("ij,ij->i", helper, normals[flat])[:, None] * normals[flat]
    u = along / np.linalg.norm(along, axis=1, keepdims=True)
    v = np.cross(normals, u)
    angles = 2 * np.pi * np.arange(CONE_EDGES) / CONE_EDGES
    tangents = (np.cos(angles)[None, :, None] * u[:, None, :]
                + np.sin(angles)[None, :, None] * v[:, None, :])
    return -normals[:, None, :] + friction * tangents


@dataclass(frozen=True)
class _Link:
    """The LP columns one pair contributes: a (6, n) wrench block acting on ``a`` (``b`` gets
    its negative), and whether the columns are bounded below by zero (contact forces) or
    free (a fastening's wrench)."""

    a: str
    b: str
    wrenches: np.ndarray
    bounded: bool


class StabilityModel:
    """The bodies, contacts and fastenings of one assembly in one orientation.

    Filled lazily by the verifier's physics (a pair is added the first time a set
    containing both is checked); every query names the set of parts it is about.
    """

    def __init__(self, gravity: np.ndarray, friction: float, scale: float, origin: np.ndarray):
        self.gravity = np.asarray(gravity, dtype=float)
        self.friction = friction
        self.scale = scale
        self.origin = np.asarray(origin, dtype=float)
        self.bodies: dict[str, Body] = {}
        self._links: dict[frozenset[str], list[_Link]] = {}
        self._neighbours: dict[str, set[str]] = {}
        self._rests: dict[tuple[frozenset[str], frozenset[str]], bool] = {}

    def knows(self, a: str, b: str) -> bool:
        return frozenset((a, b)) in self._links

    def add_body(self, part: str, body: Body) -> None:
        self.bodies[part] = body
        self._neighbours.setdefault(part, set())

    def add_pair(self, a: str, b: str, patches: list[ContactPatch], fastened: bool) -> None:
        """Record how ``a`` and ``b`` interact: by sampled contacts, by a fastening, or not at all."""
        links = []
        if fastened:
            links.append(self._fastening(a, b))
        else:
            links += [self._contact(p) for p in patches]
        self._links[frozenset((a, b))] = links
        if links:
            self._neighbours.setdefault(a, set()).add(b)
            self._neighbours.setdefault(b, set()).add(a)

    def _local(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points) - self.origin) / self.scale

    def _contact(self, patch: ContactPatch) -> _Link:
        forces = _cone_generators(patch.normals, self.gravity, self.friction).reshape(-1, 3)
        points = np.repeat(self._local(patch.points), len(forces) // len(patch.points), axis=0)
        wrenches = np.hstack([forces, np.cross(points, forces)]).T
        return _Link(patch.on, patch.by, wrenches, bounded=True)

    def _fastening(self, a: str, b: str) -> _Link:
        point = self._local(0.5 * (self.bodies[a].centroid + self.bodies[b].centroid))
        unit = np.eye(3)
        forces = np.vstack([unit, np.zeros((3, 3))])
        torques = np.vstack([np.cross(point, unit), unit])
        return _Link(a, b, np.hstack([forces, torques]).T, bounded=False)

    # ----- queries ----------------------------------------------------------------------

    def _links_within(self, parts: frozenset[str]) -> list[_Link]:
        found = []
        for a in parts:
            for b in self._neighbours.get(a, ()):
                if b in parts and a < b:
                    found += self._links[frozenset((a, b))]
        return found

    def equilibrium_possible(self, parts: frozenset[str], fixed: Iterable[str]) -> bool:
        """Is there an admissible set of contact forces that holds every non-fixed body of
        ``parts`` at rest?"""
        fixed = frozenset(fixed) & parts
        return all(self._group_rests(group, fixed) for group in self._groups(parts, fixed))

    def unstable_parts(self, parts: frozenset[str], fixed: Iterable[str]) -> frozenset[str]:
        """The free parts of every connected group (through non-fixed contacts) that cannot rest.

        A group infeasible on its own is listed whole (which of its parts would move
        first is a dynamics question the static LP does not answer).
        """
        fixed = frozenset(fixed) & parts
        moving: set[str] = set()
        for group in self._groups(parts, fixed):
            if not self._group_rests(group, fixed):
                moving |= group
        return frozenset(moving)

    def _groups(self, parts: frozenset[str], fixed: frozenset[str]) -> list[frozenset[str]]:
        """Free parts linked by contacts or fastenings between free parts.

        The LP is block diagonal over these groups (a fixed part passes no force on),
        so each is solved alone; and its answer depends only on the group and the fixed
        parts it touches, which lets a plan's checks reuse every group the new part
        did not join.
        """
        free = [p for p in parts if p not in fixed]
        touching = UnionFind(free)
        for a in free:
            for b in self._neighbours.get(a, ()):
                if b in parts and b not in fixed:
                    touching.union(a, b)
        groups: dict[str, set[str]] = {}
        for p in free:
            groups.setdefault(touching[p], set()).add(p)
        return [frozenset(g) for g in groups.values()]

    def _group_rests(self, group: frozenset[str], fixed: frozenset[str]) -> bool:
        supports = frozenset(b for a in group for b in self._neighbours.get(a, ()) if b in fixed)
        key = (group, supports)
        if key not in self._rests:
            self._rests[key] = self._solve(group, group | supports)
        return self._rests[key]

    def _solve(self, free: frozenset[str], parts: frozenset[str]) -> bool:
        """One LP: the bodies ``free`` at rest among ``parts`` (the others fixed)."""
        order = sorted(free)
        row = {b: 6 * k for k, b in enumerate(order)}
        total = sum(self.bodies[p].mass for p in order) or 1.0  # feasibility is scale-free
        rhs = np.zeros(6 * len(order))
        for body in order:
            weight = self.bodies[body].mass / total * self.gravity
            rhs[row[body]:row[body] + 3] = -weight
            rhs[row[body] + 3:row[body] + 6] = -np.cross(self._local(self.bodies[body].centroid),
                                                         weight)
        blocks, lower = [], []
        for link in self._links_within(parts):
            ends = [(row[x], s) for x, s in ((link.a, 1.0), (link.b, -1.0)) if x in row]
            if not ends:
                continue
            for first, sign in ends:
                blocks.append((first, sign, link.wrenches, len(lower)))
            lower.append((link.wrenches.shape[1], 0.0 if link.bounded else -np.inf))
        if not blocks:
            return bool(np.allclose(rhs, 0.0))
        return _feasible(blocks, lower, rhs)

    def smallest_holding_set(self, parts: frozenset[str], fixed: Iterable[str],
                             candidates: list[str], limit: int) -> tuple[str, ...] | None:
        """Fewest parts (at most ``limit``, from ``candidates`` in their given order) whose
        holding makes the rest stable; () when stable as is, None when no such set exists."""
        fixed = set(fixed)
        if self.equilibrium_possible(parts, fixed):
            return ()
        for size in range(1, min(limit, len(candidates)) + 1):
            for held in combinations(candidates, size):
                if self.equilibrium_possible(parts, fixed | set(held)):
                    return held
        return None


_local_solver = threading.local()


def _solver() -> highspy.Highs:
    """One HiGHS instance per thread, reused: creating one costs more than a small solve."""
    h = getattr(_local_solver, "highs", None)
    if h is None:
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", LP_TOLERANCE)
        # Presolve costs more than it saves on these small, dense-column LPs (measured: the
        # median check of a 30-part tower took half the time without it).
        h.setOptionValue("presolve", "off")
        _local_solver.highs = h
    return h


def _feasible(blocks: list[tuple[int, float, np.ndarray, int]], columns: list[tuple[int, float]],
              rhs: np.ndarray) -> bool:
    """Solve A x = rhs, x within bounds, for feasibility only (zero objective).

    ``blocks`` are (first row, sign, (6, n) wrench block, column group); column group k
    holds ``columns[k][0]`` columns with lower bound ``columns[k][1]``.
    """
    starts = np.cumsum([0] + [n for n, _ in columns])
    n_cols = int(starts[-1])
    rows, cols, vals = [], [], []
    for first, sign, wrenches, group in blocks:
        n = wrenches.shape[1]
        rows.append(np.tile(first + np.arange(6), n))
        cols.append(np.repeat(starts[group] + np.arange(n), 6))
        vals.append(sign * wrenches.T.ravel())
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    order = np.lexsort((r, c))
    r, c, v = r[order].astype(np.int32), c[order], v[order]
    a_start = np.searchsorted(c, np.arange(n_cols + 1)).astype(np.int32)
    lower = np.concatenate([np.full(n, lo) for n, lo in columns])
    h = _solver()
    h.clearModel()
    status = h.passModel(n_cols, len(rhs), len(v), int(highspy.MatrixFormat.kColwise),
                         int(highspy.ObjSense.kMinimize), 0.0, np.zeros(n_cols), lower,
                         np.full(n_cols, np.inf), rhs, rhs, a_start, r, v.astype(np.float64),
                         np.zeros(n_cols, dtype=np.int32))  # integrality: all continuous
    if status == highspy.HighsStatus.kError:
        raise RuntimeError(f"HiGHS refused the stability LP ({status})")
    h.run()
    return h.getModelStatus() == highspy.HighsModelStatus.kOptimal


def contact_patch(on: str, by: str, samples: SurfaceSamples, partner: SurfaceSamples,
                  partner_tree: cKDTree, reach: float) -> ContactPatch | None:
    """Contact points of ``on`` against ``by``: its samples within ``reach`` of the partner
    (the verifier's mating region) whose nearest partner sample faces them, thinned to
    :data:`PATCH_POINTS` by farthest-point sampling (extreme points set the support polygon)."""
    region = mating_region(samples, partner_tree, reach)
    if len(region) == 0:
        return None
    _, nearest = partner_tree.query(samples.points[region])
    facing = np.einsum("ij,ij->i", samples.normals[region], partner.normals[nearest])
    region = region[facing < -np.cos(np.radians(OPPOSED_DEGREES))]
    if len(region) == 0:
        return None
    points, normals = samples.points[region], samples.normals[region]
    span = float(np.ptp(points, axis=0).max()) or 1.0
    keys = np.hstack([points / span, 0.5 * normals])
    chosen = [int(np.argmax(np.linalg.norm(keys - keys.mean(axis=0), axis=1)))]
    dist = np.linalg.norm(keys - keys[chosen[0]], axis=1)
    while len(chosen) < min(PATCH_POINTS, len(points)):
        nxt = int(np.argmax(dist))
        if dist[nxt] <= 1e-12:
            break
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(keys - keys[nxt], axis=1))
    return ContactPatch(on, by, points[chosen], normals[chosen])
