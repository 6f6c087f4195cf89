"""The assembly as the sweep sees it: sampled part geometry, pairwise contacts, tolerances.

Candidate motions and the blocking relation both ask the same questions of the
meshes (which parts touch, how deep a pair already overlaps, where a part's
surface samples lie); this object answers them once per part or pair.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from zap.assembly import Assembly, contact_graph
from zap.ids import natural_key
from zap.verify.config import VerifierConfig
from zap.verify.motions import Motion
from zap.verify.sweep import PartGeometry, blocks

#: A pair's contact: (distance, initial penetration) in the assembled state, metres.
Contact = tuple[float, float]
#: Share of the contact tolerance within which two parts' vertices and triangle centres
#: must coincide, after a translation, to count as the same shape (meshes written in single
#: precision differ by some 1e-9 m between copies).
SAME_SHAPE_SHARE = 0.01


def translation_between(a: trimesh.Trimesh, b: trimesh.Trimesh, tolerance: float) -> np.ndarray | None:
    """The translation taking mesh ``a`` onto mesh ``b`` if they are the same triangles up to
    one (a row of identical screws, a stack of identical plates), else None. Copies meshed
    differently are not recognised, which costs only the sharing."""
    if len(a.vertices) != len(b.vertices) or len(a.faces) != len(b.faces):
        return None
    offset = np.asarray(b.bounds[0], dtype=float) - np.asarray(a.bounds[0], dtype=float)
    if np.abs(np.asarray(b.extents) - np.asarray(a.extents)).max() > tolerance:
        return None
    for here, there in ((a.vertices, b.vertices), (a.triangles_center, b.triangles_center)):
        moved = np.asarray(here, dtype=float) + offset
        there = np.asarray(there, dtype=float)
        if (cKDTree(there).query(moved)[0].max() > tolerance
                or cKDTree(moved).query(there)[0].max() > tolerance):
            return None
    return offset


class SampledParts:
    """Sampled geometry per part and the contact map, built lazily; counts the sweeps it runs."""

    def __init__(self, assembly: Assembly, config: VerifierConfig):
        self.assembly = assembly
        self.config = config
        tolerances = config.tolerances()
        self.contact_tolerance = tolerances.contact(assembly.diagonal)
        self.penetration_tolerance = tolerances.penetration(assembly.diagonal)
        self.sagitta = config.chord_sagitta * self.penetration_tolerance
        #: set from the disk cache, else measured on first use
        self.contacts: dict[frozenset[str], Contact] | None = None
        self.contact_builds = 0
        self.sweeps = 0
        self._geometry: dict[str, PartGeometry] = {}
        self._shape_twins: dict[str, tuple[str, np.ndarray]] | None = None

    def geometry(self, pid: str) -> PartGeometry:
        if pid not in self._geometry:
            spacing = self.config.spacing_per_tolerance * self.penetration_tolerance
            self._geometry[pid] = PartGeometry.build(
                pid, self.assembly.parts[pid].mesh, spacing, self.config.min_samples,
                self.config.max_samples, self.config.seed)
        return self._geometry[pid]

    def shape_twin(self, pid: str) -> tuple[str, np.ndarray]:
        """The part whose per-shape results (grasps) ``pid`` shares, and the translation from
        it to ``pid``: the first part, in natural id order, that is ``pid``'s shape up to a
        translation (:func:`translation_between`); a fixed choice, so what is shared never
        depends on the order of the queries."""
        if self._shape_twins is None:
            self._shape_twins = {}
            owners: list[str] = []
            tolerance = SAME_SHAPE_SHARE * self.contact_tolerance
            for part in sorted(self.assembly.parts, key=natural_key):
                mesh = self.assembly.parts[part].mesh
                for owner in owners:
                    offset = translation_between(self.assembly.parts[owner].mesh, mesh, tolerance)
                    if offset is not None:
                        self._shape_twins[part] = (owner, offset)
                        break
                else:
                    owners.append(part)
                    self._shape_twins[part] = (part, np.zeros(3))
        return self._shape_twins[pid]

    def contact_map(self) -> dict[frozenset[str], Contact]:
        if self.contacts is None:
            self.contact_builds += 1
            graph = contact_graph(self.assembly, self.config.tolerances())
            self.contacts = {frozenset((c.a, c.b)): (c.distance, c.penetration)
                             for c in graph.pairs}
        return self.contacts

    def contact(self, a: str, b: str) -> Contact:
        return self.contact_map().get(frozenset((a, b)), (np.inf, 0.0))

    def touches(self, part: str, placed: frozenset[str]) -> bool:
        return any(self.contact(part, j)[0] <= self.contact_tolerance for j in placed)

    def partners(self, i: str) -> list[str]:
        """The parts ``i`` touches, in natural id order."""
        return sorted((next(iter(pair - {i})) for pair, (dist, _) in self.contact_map().items()
                       if i in pair and dist <= self.contact_tolerance), key=natural_key)

    def depth(self, i: str, j: str) -> float:
        """Allowed cut for the pair: the tolerance, or its initial overlap plus a sampling slack."""
        overlap = self.contact(i, j)[1]
        if overlap <= 0:
            return self.penetration_tolerance
        return max(self.penetration_tolerance, overlap + 0.25 * self.penetration_tolerance)

    def blocks(self, i: str, j: str, motion: Motion, count: bool = True) -> bool:
        """Does moving ``i`` along ``motion`` cut into ``j`` deeper than the pair allows?"""
        if count:
            self.sweeps += 1
        return blocks(self.geometry(i), self.geometry(j), motion, self.depth(i, j), self.sagitta)
