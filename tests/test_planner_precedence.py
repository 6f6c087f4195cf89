"""Learned precedence (zap.planner.precedence) and restarts (zap.planner.restarts).

The facts are plain data learned from verdicts, so they are tested on verdict
sequences written out by hand; the search that uses them is tested against a
monotone blocking relation with a non-monotone ``unstable`` reason added, the case
issue 13 warns about: a part that is unstable alone but steady once a later part is in.
"""

from __future__ import annotations

from dataclasses import dataclass

from tests.test_planner_search import BlockingRelation, Verdict, dossiers_for, valid
from zap.planner import PlanBudget, plan
from zap.planner.precedence import PrecedenceFacts
from zap.planner.restarts import luby, next_run, ruler
from zap.verify.verdict import Reason


def test_a_single_blocker_is_an_edge_and_unstable_teaches_nothing() -> None:
    facts = PrecedenceFacts()
    assert facts.learn("2", "blocked", {"1"}, call=3) is not None
    assert facts.learn("4", "unstable", {"1"}) is None  # not monotone: never a fact
    assert facts.learn("4", "floating", set()) is None
    assert list(facts.order.edges) == [("2", "1")]
    assert facts.deferred_by("1", frozenset({"0"}), ["1", "2", "3"], "any") == ["2"]
    order, moved = facts.linear_extension(["1", "3", "2"], frozenset({"0"}), "any")
    assert order == ["3", "2", "1"] and moved == {"1": ["2"]}
    assert facts.describe() == ["2 before 1 (blocked by it)"]


def test_a_disjunction_becomes_a_fact_when_one_blocker_is_left() -> None:
    facts = PrecedenceFacts()
    facts.learn("5", "blocked", {"0", "3"})
    assert facts.must_precede("5", frozenset({"0"}), "any") == ["3"]
    assert facts.deferred_by("3", frozenset({"0"}), ["3", "5"], "any") == ["5"]
    assert facts.deferred_by("3", frozenset({"1"}), ["3", "5"], "any") == []
    assert facts.sealed("5", frozenset({"0", "3", "4"}), "any") is not None


def test_identical_parts_share_facts_and_wait_as_a_group() -> None:
    screws = frozenset({"s1", "s2", "s3"})
    facts = PrecedenceFacts(duplicates={s: screws for s in screws})
    facts.learn("side", "blocked", {"rail", "s1"})
    placed = frozenset({"base", "rail"})
    # any screw would complete the blocker signature {rail, one screw}: all wait for side
    for s in screws:
        assert facts.deferred_by(s, placed, ["side", *screws], "any") == ["side"]
    # a different screw in place of s1 covers the signature: side is at risk
    assert facts.at_risk("side", placed | {"s3"}, "any") is not None
    assert facts.at_risk("side", placed, "any") is None


def test_table_facts_are_kept_per_orientation() -> None:
    facts = PrecedenceFacts()
    facts.learn("leg", Reason.BELOW_TABLE, {"top"}, scope="up:+z")
    facts.learn("pin", "blocked", {"top"}, scope="up:+z")
    assert [c.part for c in facts.active("up:-z")] == ["pin"]
    assert [c.part for c in facts.active("up:+z")] == ["leg", "pin"]


def test_an_edge_that_would_close_a_cycle_is_refused() -> None:
    facts = PrecedenceFacts()
    facts.learn("a", "blocked", {"b"})
    facts.learn("b", "blocked", {"a"})
    assert list(facts.order.edges) == [("a", "b")] and facts.rejected_edges == [("b", "a")]


def test_luby_and_ruler_schedules() -> None:
    assert [luby(i) for i in range(15)] == [1, 1, 2, 1, 1, 2, 4, 1, 1, 2, 1, 1, 2, 4, 8]
    assert [ruler(i) for i in range(8)] == [0, 1, 0, 2, 0, 1, 0, 3]
    cells = [("a", None), ("b", None), ("c", "+z")]
    assert [next_run(i, cells[:2], 10, {}).label for i in range(4)] == ["a", "b", "a", "b"]
    assert next_run(3, cells, 10, {}).label == "c@+z" and next_run(6, cells, 10, {}).limit == 40
    # Two levels: the base by the ruler over bases, then its orientation by the ruler over
    # the runs that base has had (a second base's fifth orientation is not starved).
    ups = [(b, u) for b in "ab" for u in ("+z", "-z", "+x", "-x", "+y")]
    bases = [next_run(i, ups, 10, {}).cell[0] for i in range(8)]
    assert bases == ["a", "b", "a", "b", "a", "b", "a", "b"]
    assert [next_run(1, ups, 10, {"b": k}).label for k in range(4)] == \
        ["b@+z", "b@-z", "b@+z", "b@+x"]


@dataclass
class WithUnstable(BlockingRelation):
    """As BlockingRelation, but ``shaky`` is ``unstable`` unless ``steadier`` is placed."""

    shaky: str = ""
    steadier: str = ""

    def check(self, part: str, placed) -> Verdict:
        verdict = super().check(part, placed)
        if verdict.feasible and part == self.shaky and self.steadier not in placed:
            return Verdict(False, "unstable", part, frozenset())
        return verdict


def test_guided_search_learns_only_from_monotone_reasons() -> None:
    """2 is unstable until 3 is in, and 3 needs 2's neighbour 1: the only orders put 1, 3
    before 2. An ``unstable`` verdict must neither backjump nor become a fact."""
    parts = ["0", "1", "2", "3"]
    touches = {"0": {"1", "2"}, "1": {"0", "3"}, "2": {"0", "3"}, "3": {"1", "2"}}
    directions = {p: [frozenset()] for p in parts} | {"1": [frozenset({"3"})]}
    rel = WithUnstable(touches, directions, shaky="2", steadier="3")
    result = plan(dossiers_for(parts), rel, base="0", method="ida",
                  budget=PlanBudget(verifier_calls=None))
    assert result.success and valid(rel, result.order)
    assert result.order.index("3") < result.order.index("2")
    learned = result.to_log_json()["settings"]["learned"]["constraints"]
    assert all(c["reason"] == "blocked" for c in learned)
    unstable = [e for e in result.history.events if e["event"] == "verify"
                and e["reason"] == "unstable"]
    assert unstable, "the search should have met the unstable state"
    jumps = [e for e in result.history.events if e["event"] == "backjump"]
    assert all(j["part"] != "2" for j in jumps)


def test_restarts_record_the_budget_split() -> None:
    parts = [str(i) for i in range(6)]
    touches = {p: set(parts) - {p} for p in parts}
    # from base 0 the tree is dead (5 is blocked by 0 and 4); from base 5 all is free
    directions = {p: [frozenset()] for p in parts} | {"5": [frozenset({"0", "4"})]}
    rel = BlockingRelation(touches, directions)
    result = plan(dossiers_for(parts), rel, method="ida", budget=PlanBudget(400))
    assert result.success and valid(rel, result.order)
    split = result.to_log_json()["settings"]["budget_split"]
    assert sum(split["per_cell"].values()) == result.stats["verifier_calls"]
    assert [r["run"] for r in split["runs"]] == list(range(len(split["runs"])))
    assert split["runs"][-1]["result"] == "success"
