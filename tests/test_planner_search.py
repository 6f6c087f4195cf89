"""IDA's search against brute force, on random monotone blocking relations.

Real geometry cannot enumerate thousands of blocking structures, so these tests
draw them (hypothesis) and check the search properties that do not depend on
geometry: every method with backtracking finds a sequence iff one exists,
backjumping and memo never lose a solution, every returned sequence is valid,
and budgets end the run in FAILURE. The relation is a real verifier contract
implementation (per part, directions each blocked by a set of parts; contact
graph), not a stand-in for any ZAP module.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import combinations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zap.parser.schema import (
    Dossier,
    DossierSet,
    ImplicitManual,
    Interface,
    PhysProp,
    Relations,
    SemSum,
)
from zap.planner import METHODS, PlanBudget, Proposal, ProposalContext, Ranking, SearchOptions, plan
from zap.planner.methods import GUIDED


@dataclass(frozen=True)
class Verdict:
    feasible: bool
    reason: str
    part: str
    blockers: frozenset[str] = frozenset()
    insert_direction: tuple[float, float, float] | None = None
    screw: None = None
    path: list = field(default_factory=list)
    blocked_by: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"feasible": self.feasible, "reason": self.reason, "blockers": sorted(self.blockers)}


@dataclass
class BlockingRelation:
    """feasible(p, C) iff p touches C and some direction of p has no blocker in C."""

    touches: dict[str, set[str]]
    directions: dict[str, list[frozenset[str]]]
    calls: int = 0

    def check(self, part: str, placed) -> Verdict:
        self.calls += 1
        placed = frozenset(placed)
        if not (self.touches[part] & placed):
            return Verdict(False, "floating", part)
        hit = [d & placed for d in self.directions[part]]
        for i, h in enumerate(hit):
            if not h:
                return Verdict(True, "ok", part, insert_direction=(0.0, 0.0, float(i + 1)))
        return Verdict(False, "blocked", part, frozenset(min(h) for h in hit))


def solvable_from(rel: BlockingRelation, parts: list[str], base: str) -> bool:
    frontier = {frozenset({base})}
    for _ in range(len(parts) - 1):
        frontier = {c | {p} for c in frontier for p in parts if p not in c
                    and rel.check(p, c).feasible}
    return bool(frontier)


def dossiers_for(parts: list[str]) -> DossierSet:
    ds = []
    for p in parts:
        ds.append(Dossier(
            part_id=p,
            sem_sum=SemSum(name=f"part {p}", role="other", colour="grey", material="plastic",
                           description="a part", assembly_role="a part"),
            phys_prop=PhysProp(obb_dims=(0.1, 0.05, 0.02), obb_axes=((1, 0, 0), (0, 1, 0), (0, 0, 1)),
                               aabb_dims=(0.1, 0.05, 0.02), centroid=(0, 0, 0.01), volume=1e-4,
                               mass_kg=0.1, principal_axes=((1, 0, 0), (0, 1, 0), (0, 0, 1)),
                               elongation=5.0),
            interfaces=[Interface(direction=d, feature="none", size=0, confidence=0.5)
                        for d in ("+x", "-x", "+y", "-y", "+z", "-z")]))
    return DossierSet(assembly="synthetic", goal=None, backend="heuristic", dossiers=ds,
                      manual=ImplicitManual(summary="", relations=Relations()))


@st.composite
def relations(draw):
    n = draw(st.integers(3, 7))
    parts = [str(i) for i in range(n)]
    touches: dict[str, set[str]] = {p: set() for p in parts}
    for a, b in combinations(parts, 2):
        if draw(st.booleans()) or b == str(int(a) + 1):
            touches[a].add(b)
            touches[b].add(a)
    directions = {}
    for p in parts:
        others = [q for q in parts if q != p]
        k = draw(st.integers(1, 3))
        directions[p] = [frozenset(draw(st.lists(st.sampled_from(others), max_size=3)))
                         for _ in range(k)]
    return parts, BlockingRelation(touches, directions)


def valid(rel: BlockingRelation, order: list[str]) -> bool:
    return all(rel.check(p, order[:i]).feasible for i, p in enumerate(order) if i > 0)


OPTION_SETS = [SearchOptions(backjump=False, memo=False), SearchOptions(backjump=True, memo=False),
               SearchOptions(backjump=False, memo=True), SearchOptions(backjump=True, memo=True),
               SearchOptions(dead_end_check=True), SearchOptions(rerank=False), GUIDED,
               SearchOptions(learn_order=True, reuse_verdicts=True, restarts=True,
                             restart_unit=1)]


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(relations())
def test_every_search_variant_is_complete_and_sound(drawn) -> None:
    parts, rel = drawn
    dossiers = dossiers_for(parts)
    expected = solvable_from(rel, parts, "0")
    runs = [replace(METHODS[m], search=options) for options in OPTION_SETS
            for m in ("ida", "random-bj")]
    runs += [METHODS[m] for m in ("random", "ida-paper", "oracle-bfs")]
    for method in runs:
        result = plan(dossiers, rel, method=method, base="0", budget=PlanBudget(verifier_calls=None))
        assert result.success == expected, method
        if result.success:
            assert sorted(result.order) == sorted(parts)
            assert valid(rel, result.order)
        else:
            assert result.failure.kind == "exhausted"


@dataclass
class IdOrder:
    """A static candidate order (by id), so both searches see the same rankings."""

    name: str = "id-order"

    def rank(self, ctx: ProposalContext) -> Ranking:
        return Ranking([Proposal(p, 0.0, "id order") for p in ctx.available], self.name)

    def observe(self, *args) -> None:
        """Static: learns nothing."""


@pytest.mark.slow
@settings(max_examples=80, deadline=None)
@given(relations())
def test_backjumping_and_memo_never_cost_more_checks_for_the_same_order(drawn) -> None:
    """Backjumping skips only dead subtrees and memo only dead states, so with the same
    static order they check a subset of what chronological backtracking checks."""
    parts, rel = drawn
    dossiers = dossiers_for(parts)
    ida = METHODS["ida"]
    plain = plan(dossiers, rel, proposer=IdOrder(), base="0", budget=PlanBudget(None),
                 method=replace(ida, search=SearchOptions(backjump=False, memo=False, rerank=False)))
    for options in (SearchOptions(rerank=False), SearchOptions(memo=False, rerank=False),
                    SearchOptions(backjump=False, rerank=False)):
        full = plan(dossiers, rel, proposer=IdOrder(), base="0", budget=PlanBudget(None),
                    method=replace(ida, search=options))
        assert full.success == plain.success
        assert full.stats["verifier_calls"] <= plain.stats["verifier_calls"]


def test_budget_spent_is_a_failure_with_the_reason() -> None:
    parts = [str(i) for i in range(6)]
    touches = {p: set(parts) - {p} for p in parts}
    # "5" is blocked by everything, so the tree is exhausted only after many checks.
    directions = {p: [frozenset()] for p in parts} | {"5": [frozenset(parts[:5])]}
    rel = BlockingRelation(touches, directions)
    result = plan(dossiers_for(parts), rel, method="ida-paper", base="0",
                  budget=PlanBudget(verifier_calls=7))
    assert not result.success
    assert result.failure.kind == "budget"
    assert result.stats["verifier_calls"] == 7 == rel.calls


def test_backjump_skips_the_branches_the_blockers_doom() -> None:
    """2 must precede 1 (1 blocks its only direction): after 0,1 it is blocked by {1}."""
    parts = ["0", "1", "2", "3"]
    touches = {"0": {"1", "2", "3"}, "1": {"0"}, "2": {"0"}, "3": {"0"}}
    directions = {"0": [frozenset()], "1": [frozenset()], "2": [frozenset({"1"})],
                  "3": [frozenset()]}
    rel = BlockingRelation(touches, directions)
    result = plan(dossiers_for(parts), rel, method="ida", base="0")
    assert result.success and result.order.index("2") < result.order.index("1")
    events = [e["event"] for e in result.history.events]
    assert "backjump" in events
    jump = next(e for e in result.history.events if e["event"] == "backjump")
    assert jump["part"] == "2" and jump["blockers"] == ["1"]
