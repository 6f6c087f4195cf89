"""Validity checks a generated assembly must pass before it is written.

Geometry first (cheap, no verifier): every part a closed solid with volume,
the declared mates exactly the pairs that touch (the contact graph of
:mod:`zap.assembly`, at the same 0.25 %-of-diagonal tolerance the verifier
uses), nothing interpenetrating beyond the penetration tolerance, and one
connected contact graph. Then solvability and non-triviality with the verifier.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx

from zap.assembly import Assembly, Tolerances, contact_graph
from zap.bench.suite.solvability import OrientedOracle, find_sequence, random_order_success

#: Medium and Hard assemblies are kept only if fewer random orders succeed than this.
MAX_RANDOM_SUCCESS = 0.5
RANDOM_TRIALS = 200
#: Verifier calls the physical reference search may spend per orientation (the greedy
#: disassembly usually needs about one per part; stability is not monotone, so the
#: depth-first fallback can need more than under geometry alone).
PHYSICAL_BUDGET = 800


@dataclass
class CheckResult:
    """What the checks found; ``problems`` is empty for a valid assembly."""

    problems: list[str] = field(default_factory=list)
    sequence: list[str] | None = None  # the physical reference answer
    orientation: str | None = None  # its up axis
    geometric_sequence: list[str] | None = None  # what geometry alone accepts
    random_success: float | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def declared_mates(assembly: Assembly) -> set[tuple[str, str]]:
    pairs = assembly.metadata.get("mates", [])
    return {tuple(sorted((str(a), str(b)))) for a, b in pairs}  # type: ignore[misc]


def geometry_problems(assembly: Assembly, tolerances: Tolerances | None = None) -> list[str]:
    """Watertightness, mates touching, no undeclared contact, no deep overlap, connectivity."""
    problems = []
    for pid, part in assembly.parts.items():
        if not part.mesh.is_watertight or part.volume <= 0:
            problems.append(f"part {pid} ({part.name}) is not a closed solid with volume")
    graph = contact_graph(assembly, tolerances)
    touching = {tuple(sorted((c.a, c.b))) for c in graph.contacts}
    mates = declared_mates(assembly)
    for a, b in sorted(mates - touching):
        gap = next((c.distance for c in graph.pairs if {c.a, c.b} == {a, b}), float("inf"))
        problems.append(f"mate {a}-{b} does not touch (gap {gap * 1000:.3f} mm, tolerance "
                        f"{graph.tolerance * 1000:.3f} mm)")
    for a, b in sorted(touching - mates):
        problems.append(f"parts {a} and {b} touch but are not a declared mate")
    for c in graph.contacts:
        if c.penetration > graph.penetration_tolerance:
            problems.append(f"parts {c.a} and {c.b} interpenetrate {c.penetration * 1000:.3f} mm "
                            f"(tolerance {graph.penetration_tolerance * 1000:.3f} mm)")
    if len(assembly) > 1 and not nx.is_connected(graph.graph(assembly.ids)):
        problems.append("the contact graph is not connected")
    return problems


def check_assembly(assembly: Assembly, tier: str | None, seed: int,
                   cache_dir: str | None = None) -> CheckResult:
    """All checks; the verifier runs only on geometrically valid assemblies.

    The reference answer is the physical twin's (table, gravity, grasp, in the first
    of the cell's orientations that admits a sequence from the declared base): the
    suite keeps only designs a UR5e with a 2F-85 could build, and non-triviality is
    judged against that same twin. ``geometric_sequence`` says whether round 1's
    geometry-only twin would have accepted the design too (for the report on what
    physics changed).
    """
    result = CheckResult(problems=geometry_problems(assembly))
    if not result.ok:
        return result
    from zap.verify import Verifier, VerifierConfig

    base = assembly.base_part or assembly.ids[0]
    neighbours: dict[str, set[str]] = {pid: set() for pid in assembly.ids}
    for a, b in declared_mates(assembly):
        neighbours[a].add(b)
        neighbours[b].add(a)
    geometric = Verifier(assembly, VerifierConfig().geometry_only(), cache_dir=cache_dir)
    result.geometric_sequence = find_sequence(geometric, assembly.ids, base, neighbours)
    geometric.save()
    if result.geometric_sequence is None:
        result.problems.append(f"no feasible assembly sequence from base part {base}")
        return result
    physical = Verifier(assembly, VerifierConfig(), cache_dir=cache_dir)
    for up in physical.orientations():
        oracle = OrientedOracle(physical, base, up)
        result.sequence = find_sequence(oracle, assembly.ids, base, neighbours,
                                        budget=PHYSICAL_BUDGET)
        if result.sequence is not None:
            result.orientation = up
            break
    if result.sequence is None:
        physical.save()
        result.problems.append(f"no physically feasible sequence from base part {base} in any "
                               f"orientation (table, gravity or grasp; geometry alone admits one)")
        return result
    result.random_success = random_order_success(oracle, assembly.ids, base, RANDOM_TRIALS, seed)
    physical.save()
    if tier in ("medium", "hard") and result.random_success >= MAX_RANDOM_SUCCESS:
        result.problems.append(f"too easy for its tier: {result.random_success:.0%} of random "
                               f"orders succeed (limit {MAX_RANDOM_SUCCESS:.0%})")
    return result
