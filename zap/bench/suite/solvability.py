"""Is a generated assembly solvable from its base, and how often does a random order work?

Both questions go to the verifier ``G_contact`` (:class:`zap.verify.Verifier`),
the same oracle the planners are judged by, so "solvable" here means solvable
for them.

The sequence is found by disassembly: from the full assembly, repeatedly take
out a part the verifier lets back in (``check(part, rest)``) whose removal
keeps the rest connected. Blocking only shrinks as parts leave (the verifier's
monotonicity) and a connected rest means every part still touches something,
so this greedy pass rarely dead-ends; when it does, a depth-first search over
placed sets with memoised dead ends takes over, within a call budget.
"""

from __future__ import annotations

import numpy as np

from zap.planner import VerifierLike
from zap.verify import Verdict, Verifier


class OrientedOracle:
    """The physical verifier with the cell fixed: ``base`` clamped, ``up`` the cell's up axis.

    The searches here ask ``check(part, placed)`` only; this pins what the physical
    checks also depend on, so that every answer is about the same cell.
    """

    def __init__(self, verifier: Verifier, base: str, up: str | None):
        self.verifier, self.base, self.up = verifier, base, up

    def check(self, part: str, placed: list[str]) -> Verdict:
        return self.verifier.check(part, list(placed), base=self.base if placed else None,
                                   orientation=self.up)


def _connected(parts: set[str], neighbours: dict[str, set[str]]) -> bool:
    if not parts:
        return True
    start = next(iter(parts))
    seen, todo = {start}, [start]
    while todo:
        for q in neighbours.get(todo.pop(), set()) & parts:
            if q not in seen:
                seen.add(q)
                todo.append(q)
    return seen == parts


def disassemble(oracle: VerifierLike, ids: list[str], base: str,
                neighbours: dict[str, set[str]]) -> list[str] | None:
    """Greedy disassembly keeping the rest connected; the reversed removals are an order."""
    rest = set(ids)
    removed: list[str] = []
    while len(rest) > 1:
        pick = next((p for p in ids if p in rest and p != base
                     and _connected(rest - {p}, neighbours)
                     and oracle.check(p, sorted(rest - {p})).feasible), None)
        if pick is None:
            return None
        rest.discard(pick)
        removed.append(pick)
    return [base, *reversed(removed)]


def find_sequence(oracle: VerifierLike, ids: list[str], base: str,
                  neighbours: dict[str, set[str]] | None = None,
                  budget: int = 20000) -> list[str] | None:
    """A complete feasible order starting at ``base``, or None if none was found.

    ``neighbours`` (part -> parts it touches) enables the disassembly pass; the
    depth-first search is the fallback and the whole method without it.
    """
    if not oracle.check(base, []).feasible:
        return None
    if neighbours is not None:
        order = disassemble(oracle, ids, base, neighbours)
        if order is not None:
            return order
    dead: set[frozenset[str]] = set()
    calls = 0

    def extend(order: list[str]) -> list[str] | None:
        nonlocal calls
        placed = frozenset(order)
        if len(order) == len(ids):
            return order
        if placed in dead or calls >= budget:
            return None
        for pid in ids:
            if pid in placed:
                continue
            calls += 1
            if oracle.check(pid, order).feasible:
                found = extend([*order, pid])
                if found is not None:
                    return found
        dead.add(placed)
        return None

    return extend([base])


def random_order_success(oracle: VerifierLike, ids: list[str], base: str, trials: int,
                         seed: int) -> float:
    """Share of uniformly random orders (base first) whose every step the verifier accepts."""
    rng = np.random.default_rng(seed)
    rest = [p for p in ids if p != base]
    wins = 0
    for _ in range(trials):
        order = [base]
        ok = True
        for pid in (rest[int(i)] for i in rng.permutation(len(rest))):
            if not oracle.check(pid, order).feasible:
                ok = False
                break
            order.append(pid)
        wins += ok
    return wins / trials if trials else 0.0
