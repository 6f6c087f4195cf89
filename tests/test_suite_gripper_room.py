"""The families whose parts the 2F-85 once could not hold build in the physical twin.

Each design is generated, then searched for a complete order with the physical verifier
(table, gravity, grasp clearance) in the cell orientation the family is built in: a
storage box's items and lid, a tray puzzle's flush pieces (held by their knobs), a
truss's cross pins (by their heads), a crate's items between its tall walls, a step
stool with glides (built upside down to take them from below).
A tray puzzle's rows still force their order: a piece cannot go in under the tab of the
piece before it.
"""

from __future__ import annotations

import pytest

from zap.bench.suite import generate
from zap.bench.suite.checks import declared_mates
from zap.bench.suite.solvability import OrientedOracle, find_sequence
from zap.verify import Verifier, VerifierConfig


def physical_order(assembly, up: str) -> list[str] | None:
    base = assembly.base_part or assembly.ids[0]
    neighbours: dict[str, set[str]] = {pid: set() for pid in assembly.ids}
    for a, b in declared_mates(assembly):
        neighbours[a].add(b)
        neighbours[b].add(a)
    oracle = OrientedOracle(Verifier(assembly, VerifierConfig()), base, up)
    return find_sequence(oracle, assembly.ids, base, neighbours, budget=400)


@pytest.mark.parametrize(("family", "n", "seed", "up"), [
    ("storage_box", 6, 1, "+z"), ("tray_puzzle", 6, 1, "+z"), ("truss", 5, 1, "+z"),
    ("crate", 13, 0, "+z"), ("panel_kit", 10, 1, "-z")])
def test_family_builds_with_the_gripper(family: str, n: int, seed: int, up: str) -> None:
    assembly = generate(family, n, seed)
    order = physical_order(assembly, up)
    assert order is not None and sorted(order) == sorted(assembly.ids)


def test_tray_puzzle_row_order_is_forced() -> None:
    tray = generate("tray_puzzle", 3, seed=0)  # the tray and one row of two pieces
    base = tray.base_part
    first, second = sorted((p for p in tray.ids if p != base),
                           key=lambda p: tray.parts[p].mesh.bounds[0][0])
    oracle = OrientedOracle(Verifier(tray, VerifierConfig()), base, "+z")
    assert oracle.check(second, [base]).feasible  # the piece under the tab first
    assert oracle.check(first, [base, second]).feasible
    assert not oracle.check(second, [base, first]).feasible
