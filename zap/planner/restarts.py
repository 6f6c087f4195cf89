"""Restarts across bases: Luby-length runs, the better bases tried more often.

A depth-first search that commits to a bad base (a lid that looks like a base) or to a
bad early step can spend any budget below it. Restarting from the root with what was
learned (dead sub-assemblies, nogoods, precedence facts, known verdicts — all shared
by the runs) lets later runs avoid the early mistake, and giving each base only a
slice lets the search reach the base that works.

Run i (from 0) gets ``unit * luby(i)`` verifier calls (1, 1, 2, 1, 1, 2, 4, ...: Luby,
Sinclair & Zuckerman's universal schedule, within a log factor of the best fixed
cutoff). Its cell is chosen on two levels by the ruler sequence (0, 1, 0, 2, 0, 1, 0, 3,
...: the first gets every second turn, the next every fourth, ...): the base
``bases[ruler(i)]`` among the bases in rank order that have a live cell, then that base's
orientation ``ups[ruler(k)]`` among its live cells in the verifier's order, k counting the
runs this base has had. A (base, orientation) cell is live while its tree is not proved
dead. Two levels, not one ranked list of cells, because with the physical twin each base
has six orientations: in one list base-major, the second base's fifth orientation (a step
stool built on its side frame, on its side) sits eighth and gets one run in 256; here it
gets one in 4 x (a few, as the orientations before it die). A run ends once it has spent
its slice without reaching a deeper state (see ``Search.ida``); when a cell's tree is
proved dead the schedule starts over (i = 0, and k = 0 for its base) on the cells left.
"""

from __future__ import annotations

from dataclasses import dataclass

from zap.planner.budget import BudgetSpent
from zap.planner.history import HistoryLog
from zap.planner.ida import FailureKind, Search, SearchOutcome


def luby(i: int) -> int:
    """The i-th term (from 0) of the Luby sequence 1, 1, 2, 1, 1, 2, 4, 1, 1, 2, ..."""
    n = i + 1
    k = 1
    while (1 << k) - 1 < n:
        k += 1
    while n != (1 << k) - 1:  # n lies in the repeated prefix: drop the first half
        n -= (1 << (k - 1)) - 1
        k = 1
        while (1 << k) - 1 < n:
            k += 1
    return 1 << (k - 1)


def ruler(i: int) -> int:
    """Exponent of the largest power of two dividing i + 1: 0, 1, 0, 2, 0, 1, 0, 3, ..."""
    n = i + 1
    return (n & -n).bit_length() - 1


#: one tree of the search: a base part and a cell orientation (None: geometry only)
Cell = tuple[str, "str | None"]


@dataclass(frozen=True)
class RestartRun:
    """One slice of the schedule: which (base, orientation), how many calls without progress."""

    index: int
    cell: Cell
    limit: int

    @property
    def label(self) -> str:
        base, up = self.cell
        return base if up is None else f"{base}@{up}"


def next_run(index: int, live: list[Cell], unit: int, turns: dict[str, int]) -> RestartRun:
    """The ``index``-th run over the live cells (ranked best first), ``turns`` the runs each
    base has had since its last dead cell (the second level of the schedule)."""
    bases = list(dict.fromkeys(base for base, _ in live))
    base = bases[min(ruler(index), len(bases) - 1)]
    cells = [cell for cell in live if cell[0] == base]
    cell = cells[min(ruler(turns.get(base, 0)), len(cells) - 1)]
    return RestartRun(index, cell, unit * luby(index))


def run_with_restarts(search: Search, cells: list[Cell], unit: int, history: HistoryLog,
                      tried: list[str], cells_tried: list[str]) -> SearchOutcome:
    """Run ``search.ida`` along the schedule until a plan is found, every cell's tree is
    proved dead, or the meter's budget raises; ``tried`` collects the bases used and
    ``cells_tried`` the "base@up" cells (with orientations only).

    Every run is logged (``restart``: run, base, orientation, limit, calls before;
    ``restart_end``: calls spent and the result), which :func:`budget_split` sums up.
    """
    live = list(cells)
    index = number = 0  # position in the schedule, runs made
    turns: dict[str, int] = {}  # runs per base since its last dead cell
    seen: set[Cell] = set()
    outcome = SearchOutcome(False, live[0][0], [], None)
    while live:
        run = next_run(index, live, unit, turns)
        base, up = run.cell
        turns[base] = turns.get(base, 0) + 1
        if base not in tried:
            tried.append(base)
        if run.cell not in seen:
            seen.add(run.cell)
            history.record("base", base=base, orientation=up)
            if up is not None:
                cells_tried.append(run.label)
        before = search.meter.verifier_calls
        history.record("restart", run=number, base=base, orientation=up, limit=run.limit,
                       calls_before=before)
        try:
            outcome = search.ida(base, up, run.limit)
        except BudgetSpent:
            history.record("restart_end", run=number, base=base, cell=run.label,
                           spent=search.meter.verifier_calls - before, result="budget")
            raise
        failure = outcome.failure
        history.record("restart_end", run=number, base=base, cell=run.label,
                       spent=search.meter.verifier_calls - before,
                       result="success" if outcome.success else failure.kind.value)
        if outcome.success:
            return outcome
        if failure.kind is FailureKind.EXHAUSTED:
            # the schedule starts over on the remaining cells, so that the best of them,
            # not the second best, gets the next run
            live.remove(run.cell)
            index, turns[base] = 0, 0
        else:
            index += 1
        number += 1
    return outcome


def budget_split(history: HistoryLog) -> dict[str, object]:
    """Verifier calls per run and per (base[@orientation]) cell, from the ``restart_end`` events."""
    runs = [e for e in history.events if e["event"] == "restart_end"]
    per_cell: dict[str, int] = {}
    for e in runs:
        per_cell[e["cell"]] = per_cell.get(e["cell"], 0) + e["spent"]
    return {"runs": [{"run": e["run"], "cell": e["cell"], "spent": e["spent"],
                      "result": e["result"]} for e in runs], "per_cell": per_cell}
