"""Contact graph: which parts touch in the assembled state (within a size-relative tolerance)."""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import networkx as nx

from zap.assembly.geometry import pair_proximity, surface_points
from zap.assembly.model import Assembly
from zap.assembly.tolerances import Tolerances


@dataclass(frozen=True)
class Contact:
    a: str
    b: str
    distance: float  # metres; 0 when the parts overlap
    penetration: float  # deepest point of one part inside the other, metres


@dataclass
class ContactGraph:
    """All pairs closer than the query margin, and the subset that are in contact."""

    tolerance: float
    penetration_tolerance: float
    pairs: list[Contact] = field(default_factory=list)

    @property
    def contacts(self) -> list[Contact]:
        return [c for c in self.pairs if c.distance <= self.tolerance]

    def edges(self) -> set[tuple[str, str]]:
        return {(c.a, c.b) for c in self.contacts}

    def graph(self, ids: list[str]) -> nx.Graph:
        g = nx.Graph()
        g.add_nodes_from(ids)
        g.add_edges_from((c.a, c.b, {"distance": c.distance}) for c in self.contacts)
        return g

    def neighbours(self, part: str) -> set[str]:
        return {c.b if c.a == part else c.a for c in self.contacts if part in (c.a, c.b)}


def contact_graph(assembly: Assembly, tolerances: Tolerances | None = None) -> ContactGraph:
    """Measure every pair whose boxes come within 4x the contact tolerance of each other."""
    tol = tolerances or Tolerances()
    diag = assembly.diagonal
    contact_tol = tol.contact(diag)
    margin = 4 * contact_tol
    points = {pid: surface_points(p.mesh) for pid, p in assembly.parts.items()}
    result = ContactGraph(tolerance=contact_tol, penetration_tolerance=tol.penetration(diag))
    for a, b in combinations(assembly.ids, 2):
        prox = pair_proximity(assembly.parts[a].mesh, assembly.parts[b].mesh, margin,
                              points[a], points[b])
        if prox.distance <= margin:
            result.pairs.append(Contact(a, b, prox.distance, prox.penetration))
    return result
