"""IDA (Algorithm 1): propose–verify–backtrack over sub-assemblies, plus three switchable gains.

The search is a depth-first walk of states (S, C): at each state the proposer
ranks the available parts, candidates are verified in rank order, the first
feasible one is placed, and a state where none passes is a dead end that sends
the search back to the last stable sub-assembly, which tries its next branch.

Beyond the paper (each in :class:`SearchOptions`, so the gain can be measured):

* ``backjump`` — conflict-directed backjumping. A part *blocked* (not merely
  floating) by a placed set B stays blocked by every superset of B (the
  verifier's monotonicity), so every state that holds B but not that part is
  dead. The search records the nogood (B, part), jumps back to just before the
  most recent member of B was placed, and never enters such a state again.
* ``memo`` — states are sets: a sub-assembly found dead along one order is never
  expanded again along another.
* ``rerank`` — when the search comes back to a state, the proposer ranks its untried
  parts again, now knowing the failures below (Algorithm 1 re-proposes at the state it
  reverted to; switch it off to keep each state's first ranking).
* ``dead_end_check`` — right after ranking a new state, check up to
  ``dead_end_limit`` parts the proposer (or the learned precedence) flagged
  ``at_risk``; a blocked one proves the state dead before any deeper work is spent on it.
* ``learn_order`` — every monotone rejection is a precedence fact
  (:mod:`zap.planner.precedence`); each ranking is reordered into a linear extension
  of the learned partial order (a part waits for the parts it was learned to follow),
  and parts whose learned blocker signature the placed set covers are ``at_risk``.
* ``reuse_verdicts`` — a verdict the run already has for (part, placed set) is not
  asked again (no verifier call is spent: the twin is deterministic). Two kinds of
  verdict also answer for other sets and for every cell, since they do not involve the
  table, the grasp or gravity: a part ``floating`` against a set touches none of its
  members, so it floats against any set of parts it was ever found floating against (in
  any cell), and a part ``blocked`` by a set with the table
  aside (:func:`~zap.verify.verdict.blockers_in_any_cell`) is a nogood under every base
  and orientation, not only the cell that found it.
* ``goal_check`` — before searching a (base, orientation) cell, ask the twin once whether
  the finished product can stand in it at all (every part above the table, the whole at
  rest with the holders: true of the last step of any plan there); a cell that fails is
  dead for one verifier call, not for the many a search spends before it meets the part
  below the table.
* ``unstable`` verdicts (with ``learn_order``) — a part found unstable on a placed set waits,
  below that set, until a part it likely mates with (the dossiers) has been placed since:
  nothing else placed can carry it, so asking again would most likely be wasted.
* ``restarts`` — :func:`zap.planner.entry.plan` splits the budget into Luby-length
  runs over the ranked bases (:mod:`zap.planner.restarts`); this search keeps what it
  learned between runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from zap.ids import natural_key
from zap.parser.schema import DossierSet
from zap.planner.budget import Meter
from zap.planner.history import HistoryLog
from zap.planner.precedence import GLOBAL, PrecedenceFacts
from zap.planner.proposal import (
    Failure,
    Proposal,
    ProposalContext,
    Proposer,
    complete_ranking,
)
from zap.planner.protocols import VerdictLike, VerifierLike
from zap.verify.verdict import Reason, blockers_in_any_cell


@dataclass(frozen=True)
class SearchOptions:
    backjump: bool = True
    memo: bool = True
    dead_end_check: bool = False
    dead_end_limit: int = 2
    rerank: bool = True
    learn_order: bool = False
    reuse_verdicts: bool = False
    restarts: bool = False
    #: verifier calls of a Luby unit; 0 means the number of parts
    restart_unit: int = 0
    goal_check: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"backjump": self.backjump, "memo": self.memo,
                "dead_end_check": self.dead_end_check, "dead_end_limit": self.dead_end_limit,
                "rerank": self.rerank, "learn_order": self.learn_order,
                "reuse_verdicts": self.reuse_verdicts, "restarts": self.restarts,
                "restart_unit": self.restart_unit, "goal_check": self.goal_check}


@dataclass(frozen=True)
class PlacedStep:
    """One transition of S: the part, the verdict that admitted it, and why it was proposed."""

    part: str
    verdict: VerdictLike
    proposal: Proposal


class FailureKind(StrEnum):
    """Why a search ended without a plan."""

    EXHAUSTED = "exhausted"  # every branch from every base tried is a dead end
    BUDGET = "budget"  # a budget ran out (``SearchFailure.budget`` says which)
    REJECTED = "rejected"  # greedy: the top proposal was rejected
    CUTOFF = "cutoff"  # a restart slice was spent without getting deeper (zap.planner.restarts)


@dataclass
class SearchFailure:
    """The ``failure`` of a plan: what ended the search and how far it got."""

    kind: FailureKind
    reason: str
    deepest_sequence: list[str] = field(default_factory=list)
    bases_tried: list[str] = field(default_factory=list)
    budget: str | None = None  # BUDGET: "verifier_calls" | "proposer_calls" | "wall_time_s"
    part: str | None = None  # REJECTED: the rejected proposal
    blockers: list[str] | None = None  # REJECTED: what blocked it
    orientations_tried: list[str] = field(default_factory=list)  # "base@up", cell modelled

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {"kind": self.kind.value, "reason": self.reason,
                                "deepest_sequence": list(self.deepest_sequence),
                                "bases_tried": list(self.bases_tried)}
        if self.orientations_tried:
            data["orientations_tried"] = list(self.orientations_tried)
        if self.budget is not None:
            data["budget"] = self.budget
        if self.kind is FailureKind.REJECTED:
            data.update(part=self.part, blockers=list(self.blockers or []))
        return data


@dataclass
class SearchOutcome:
    success: bool
    base: str
    steps: list[PlacedStep]
    failure: SearchFailure | None = None
    orientation: str | None = None


@dataclass
class _Node:
    id: int
    placed: frozenset[str]
    sequence: tuple[str, ...]
    step: PlacedStep | None
    ranking: list[Proposal] | None = None
    cursor: int = 0
    checked: dict[str, VerdictLike] = field(default_factory=dict)
    stale: bool = False  # the search came back here: what it learned below may re-rank


class Search:
    """One planning run's search state, shared by every base part it tries.

    Dead states and nogoods depend only on part sets (the verifier sees sets), so
    they stay valid when the run moves on to another base part, as long as the
    verifier ignores the cell. With the physical checks on (the verifier lists
    orientations) a verdict depends on the clamped base and the orientation too,
    so each (base, orientation) keeps its own dead states and nogoods.
    """

    def __init__(self, parts: Sequence[str], verifier: VerifierLike, proposer: Proposer,
                 dossiers: DossierSet | None, meter: Meter, history: HistoryLog,
                 options: SearchOptions, precedence: PrecedenceFacts | None = None):
        self.parts = tuple(parts)
        self.verifier = verifier
        self.proposer = proposer
        self.dossiers = dossiers
        self.meter = meter
        self.history = history
        self.options = options
        self._learned: dict[Any, tuple[set[frozenset[str]], list[tuple[frozenset[str], str]]]] = {}
        self.base: str | None = None
        self.orientation: str | None = None
        self.dead: set[frozenset[str]] = set()
        self.nogoods: list[tuple[frozenset[str], str]] = []
        self.failures: list[Failure] = []
        self.deepest: tuple[str, ...] = ()
        self.precedence = precedence if precedence is not None else PrecedenceFacts()
        self.scope = GLOBAL  # where table-dependent facts hold: the current (base, orientation)
        self.known: dict[tuple[str, frozenset[str], str | None, str | None], VerdictLike] = {}
        #: part -> the parts it was found to touch none of (floating verdicts, any cell),
        #: with one of those verdicts
        self.untouched: dict[str, tuple[frozenset[str], VerdictLike]] = {}
        #: nogoods from blocked verdicts that hold in every cell (physics on: per-cell
        #: nogoods are in ``self.nogoods``)
        self.cell_free_nogoods: list[tuple[frozenset[str], str]] = []
        #: (base, orientation) -> the twin's goal verdict (``goal_check``), asked once per cell
        self.goals: dict[tuple[str, str], Any] = {}
        #: (scope, part) -> the largest placed set the part was found unstable on
        self.unstable: dict[tuple[str, str], frozenset[str]] = {}
        self.mates = likely_mates(dossiers)

    def enter(self, base: str, orientation: str | None) -> None:
        """Search from ``base`` in ``orientation`` (None: the verifier ignores the cell)."""
        self.base, self.orientation = base, orientation
        self.scope = GLOBAL if orientation is None else f"{base}@{orientation}"
        key = None if orientation is None else (base, orientation)
        self.dead, self.nogoods = self._learned.setdefault(key, (set(), []))

    # -- the two searches -------------------------------------------------------------

    def ida(self, base: str, orientation: str | None = None, limit: int | None = None
            ) -> SearchOutcome:
        """Algorithm 1 from C0 = {base}; returns the sequence or why the tree is exhausted.

        ``limit`` (a restart slice) ends the run, with failure kind ``cutoff``, once it has
        spent that many verifier calls without reaching a deeper state than before: a run
        that keeps going deeper is not cut, one stuck in a dead subtree is. Its partial
        states are neither dead nor kept.
        """
        self.enter(base, orientation)
        goal = self._goal(base, orientation)
        if goal is not None and not goal.feasible:
            parts = ", ".join(sorted(goal.parts, key=natural_key))
            return SearchOutcome(False, base, [], self._failure(
                FailureKind.EXHAUSTED, f"the finished product on base {base} with {orientation} "
                                       f"up is {goal.reason}: {parts}"), orientation=orientation)
        stack = [self._node(None, frozenset({base}), (), None, base)]
        deepest, progress_at = 0, self.meter.verifier_calls
        while stack:
            self.meter.check_time()
            if len(stack) > deepest:
                deepest, progress_at = len(stack), self.meter.verifier_calls
            if limit is not None and self.meter.verifier_calls - progress_at >= limit:
                return SearchOutcome(False, base, [], self._failure(
                    FailureKind.CUTOFF, f"{limit} verifier calls under base {base} without "
                                        f"getting deeper than {deepest - 1} parts"))
            node = stack[-1]
            if len(node.placed) == len(self.parts):
                return SearchOutcome(True, base, [n.step for n in stack[1:] if n.step],
                                     orientation=orientation)
            if node.ranking is None:
                self._rank(node, base)
                if self.options.dead_end_check and self._precheck(stack, base):
                    continue
            elif node.stale and self.options.rerank:
                self._rerank(node, base)
            cand = self._next_candidate(node)
            if cand is None:
                self._dead_end(stack)
                continue
            verdict = node.checked.pop(cand, None)
            if verdict is None:
                verdict = self._verify(node, cand)
            if verdict.feasible:
                proposal = next(p for p in node.ranking or [] if p.part == cand)
                stack.append(self._node(node, node.placed | {cand}, node.sequence + (cand,),
                                        PlacedStep(cand, verdict, proposal), base))
            elif Reason(verdict.reason).monotone and self.options.backjump:
                self._backjump(stack, cand, verdict.blockers)
            elif Reason(verdict.reason) is Reason.FLOATING and self.options.learn_order:
                self._defer_twins(node, cand)
        where = f" built with {orientation} up" if orientation else ""
        return SearchOutcome(False, base, [], self._failure(
            FailureKind.EXHAUSTED, f"every branch from base {base}{where} is a dead end"),
            orientation=orientation)

    def greedy(self, base: str, orientation: str | None = None) -> SearchOutcome:
        """The paper's "w/o IDA": commit to the top proposal; a rejected proposal fails the plan."""
        self.enter(base, orientation)
        node = self._node(None, frozenset({base}), (), None, base)
        steps: list[PlacedStep] = []
        while len(node.placed) < len(self.parts):
            self.meter.check_time()
            self._rank(node, base)
            top = (node.ranking or [])[0]
            verdict = self._verify(node, top.part)
            if not verdict.feasible:
                return SearchOutcome(False, base, [], self._failure(
                    FailureKind.REJECTED, f"greedy: top proposal {top.part} was {verdict.reason}",
                    part=top.part, blockers=sorted(verdict.blockers)), orientation=orientation)
            steps.append(PlacedStep(top.part, verdict, top))
            node = self._node(node, node.placed | {top.part}, node.sequence + (top.part,),
                              steps[-1], base)
        return SearchOutcome(True, base, steps, orientation=orientation)

    # -- pieces -------------------------------------------------------------------------

    def _goal(self, base: str, orientation: str | None) -> Any:
        """The twin's verdict on the finished product in this cell (one verifier call, the
        first time a cell is entered); None when the method or the verifier has none."""
        ask = getattr(self.verifier, "check_goal", None)
        if not self.options.goal_check or orientation is None or not callable(ask):
            return None
        key = (base, orientation)
        if key not in self.goals:
            self.meter.spend_verifier_call()
            self.goals[key] = goal = ask(base, orientation)
            self.history.record("goal", base=base, orientation=orientation,
                                cell=f"{base}@{orientation}", call=self.meter.verifier_calls,
                                feasible=goal.feasible, reason=str(goal.reason),
                                parts=sorted(goal.parts, key=natural_key))
        return self.goals[key]

    def _node(self, parent: _Node | None, placed: frozenset[str], sequence: tuple[str, ...],
              step: PlacedStep | None, base: str) -> _Node:
        node_id = self.history.new_node(parent.id if parent else None, placed, sequence, base)
        if step is not None:
            self.history.record("step", node=node_id, part=step.part, depth=len(sequence))
        if len(sequence) > len(self.deepest):
            self.deepest = sequence
        return _Node(node_id, placed, sequence, step)

    def _rank(self, node: _Node, base: str) -> None:
        available = tuple(p for p in self.parts if p not in node.placed)
        ctx = ProposalContext(self.dossiers, base, node.sequence, node.placed, available,
                              tuple(self.failures), self._facts_in_words())
        self.meter.spend_proposer_call()
        ranking = self.proposer.rank(ctx)
        ranking.proposals = self._ordered(complete_ranking(ranking.proposals, available,
                                                           "not ranked by the proposer"), node)
        self.meter.tokens += ranking.tokens
        node.ranking = ranking.proposals
        self.history.record("proposal", node=node.id, **ranking.to_json())

    def _rerank(self, node: _Node, base: str) -> None:
        """Algorithm 1 re-proposes at the state it backtracked to: rank the untried parts again."""
        node.stale = False
        ranking = node.ranking or []
        untried = tuple(p.part for p in ranking[node.cursor:])
        if len(untried) < 2:
            return
        ctx = ProposalContext(self.dossiers, base, node.sequence, node.placed, untried,
                              tuple(self.failures), self._facts_in_words())
        self.meter.spend_proposer_call()
        fresh = self.proposer.rank(ctx)
        fresh.proposals = self._ordered(complete_ranking(fresh.proposals, untried,
                                                         "not ranked by the proposer"), node)
        self.meter.tokens += fresh.tokens
        node.ranking = ranking[: node.cursor] + fresh.proposals
        self.history.record("proposal", node=node.id, rerank=True, **fresh.to_json())

    def _facts_in_words(self) -> tuple[str, ...]:
        return tuple(self.precedence.describe(self.scope)) if self.options.learn_order else ()

    def _ordered(self, proposals: list[Proposal], node: _Node) -> list[Proposal]:
        """The ranking as a linear extension of the learned order, with the facts that
        moved or flagged a candidate named in its rationale."""
        if not self.options.learn_order:
            return proposals
        facts = self.precedence
        order, moved = facts.linear_extension([p.part for p in proposals], node.placed,
                                              self.scope)
        unsupported = {part: self.unstable[(self.scope, part)] for part in order
                       if self._awaits_support(part, node.placed)}
        order = [p for p in order if p not in unsupported] + [p for p in order if p in unsupported]
        by_part = {p.part: p for p in proposals}
        out = []
        for part in order:
            p = by_part[part]
            notes = []
            if part in moved:
                notes.append(f"waits for {', '.join(moved[part])} (learned order)")
            if part in unsupported:
                notes.append(f"was unstable on {len(unsupported[part])} of these parts; waits for "
                             f"a likely mate to carry it (learned)")
            risk = facts.at_risk(part, node.placed, self.scope)
            if risk is not None:
                notes.append(f"at risk: {risk.part} was {risk.reason} by "
                             f"{', '.join(sorted(risk.blockers))}")
            # the learned facts decide what the dead-end check looks at: they are specific
            # evidence, where the proposer's own flags would spend calls on every state
            p = Proposal(part, p.score, "; ".join([*notes, p.rationale]), risk is not None)
            out.append(p)
        return out

    def _awaits_support(self, part: str, placed: frozenset[str]) -> bool:
        """``part`` was unstable on a subset of ``placed`` and none of the parts placed
        since is a likely mate of it (without dossiers no part is known to be one)."""
        before = self.unstable.get((self.scope, part))
        return before is not None and before <= placed and not (placed - before) & self.mates.get(part, set())

    def _verify(self, node: _Node, part: str) -> VerdictLike:
        key = (part, node.placed, self.base, self.orientation)
        verdict = self._known_verdict(key) if self.options.reuse_verdicts else None
        if verdict is not None:
            self.history.record("verify", node=node.id, part=part, call=self.meter.verifier_calls,
                                feasible=verdict.feasible, reason=verdict.reason, known=True,
                                blockers=sorted(frozenset(verdict.blockers) & node.placed))
            return verdict
        self.meter.spend_verifier_call()
        verdict = check(self.verifier, part, node.placed, self.base, self.orientation)
        if self.options.reuse_verdicts:
            self._remember(key, verdict)
        blockers = frozenset(verdict.blockers) & node.placed
        reason = Reason(verdict.reason)
        self.proposer.observe(part, node.placed, verdict.feasible, reason, blockers)
        if not verdict.feasible:
            self.failures.append(Failure(part, node.placed, reason, blockers))
        if reason is Reason.UNSTABLE:
            before = self.unstable.get((self.scope, part), frozenset())
            if before <= node.placed:
                self.unstable[(self.scope, part)] = node.placed
        self.history.record("verify", node=node.id, part=part, call=self.meter.verifier_calls,
                            feasible=verdict.feasible, reason=reason.value,
                            blockers=sorted(blockers), verdict=verdict.to_json())
        if not verdict.feasible and self.options.learn_order:
            fact = self.precedence.learn(part, verdict.reason, blockers, self.scope,
                                         self.meter.verifier_calls)
            if fact is not None:
                self.history.record("learned", node=node.id, **fact.to_json())
        return verdict

    def _known_verdict(self, key: tuple[str, frozenset[str], str | None, str | None]
                       ) -> VerdictLike | None:
        """A verdict already in hand for (part, placed set, cell): asked before, or the part
        touches none of the set (each member was in a set it floated against, any cell)."""
        if key in self.known:
            return self.known[key]
        untouched, verdict = self.untouched.get(key[0], (frozenset(), None))
        return verdict if verdict is not None and key[1] <= untouched else None

    def _remember(self, key: tuple[str, frozenset[str], str | None, str | None],
                  verdict: VerdictLike) -> None:
        part, placed = key[0], key[1]
        self.known[key] = verdict
        reason = Reason(verdict.reason)
        if reason is Reason.FLOATING:
            untouched = self.untouched.get(part, (frozenset(), verdict))[0]
            self.untouched[part] = (untouched | placed, verdict)
        elif reason is Reason.BLOCKED and self.orientation is not None:
            blockers = blockers_in_any_cell(verdict.blocked_by)
            if blockers is not None:
                self.cell_free_nogoods.append((blockers & placed, part))

    def _defer_twins(self, node: _Node, part: str) -> None:
        """``part`` floated here: its identical twins (the dossiers' duplicate groups) go to
        the end of this state's untried candidates. A row of identical pins ranks as one
        block, and the first that touches nothing placed says the others probably do not
        either (they are tried still, after the rest: they sit elsewhere)."""
        twins = self.precedence.duplicates.get(part, frozenset()) - {part}
        rest = (node.ranking or [])[node.cursor:]
        later = [p for p in rest if p.part in twins]
        if not later or len(later) == len(rest):
            return
        node.ranking = ((node.ranking or [])[: node.cursor]
                        + [p for p in rest if p.part not in twins] + later)
        self.history.record("defer", node=node.id, part=part,
                            twins=sorted(p.part for p in later))

    def _next_candidate(self, node: _Node) -> str | None:
        """Advance the node's cursor past children already known to be dead."""
        ranking = node.ranking or []
        while node.cursor < len(ranking):
            part = ranking[node.cursor].part
            node.cursor += 1
            child = node.placed | {part}
            if self.options.memo and child in self.dead:
                self.history.record("skip", node=node.id, part=part, why="memo")
                continue
            nogood = self._nogood_for(child)
            if nogood is not None:
                self.history.record("skip", node=node.id, part=part, why="nogood",
                                    blocked=nogood[1], blockers=sorted(nogood[0]))
                continue
            return part
        return None

    def _nogood_for(self, placed: frozenset[str]) -> tuple[frozenset[str], str] | None:
        for blockers, part in (*self.nogoods, *self.cell_free_nogoods):
            if part not in placed and blockers <= placed:
                return blockers, part
        return None

    def _precheck(self, stack: list[_Node], base: str) -> bool:
        """Early dead-end detection; True when it proved the top state dead and moved the stack."""
        node = stack[-1]
        flagged = [p.part for p in (node.ranking or [])[1:] if p.at_risk]
        for part in flagged[: self.options.dead_end_limit]:
            verdict = self._verify(node, part)
            if not Reason(verdict.reason).monotone:
                if verdict.feasible:
                    node.checked[part] = verdict
                continue
            self.history.record("dead_end_detected", node=node.id, part=part,
                                blockers=sorted(frozenset(verdict.blockers) & node.placed))
            if self.options.backjump:
                self._backjump(stack, part, verdict.blockers)
            else:
                self._dead_end(stack)
            return True
        return False

    def _dead_end(self, stack: list[_Node]) -> None:
        node = stack.pop()
        self.dead.add(node.placed)
        self.history.record("dead_end", node=node.id, placed=sorted(node.placed))
        if stack:
            stack[-1].stale = True
            self.meter.backtracks += 1
            self.history.record("backtrack", node=node.id, to=stack[-1].id)

    def _backjump(self, stack: list[_Node], part: str, blockers: frozenset[str]) -> None:
        """Drop every state on the path that holds all of ``part``'s blockers.

        No blockers at all (the table or the part's own grasps rule it out in this
        cell) make every state without ``part`` dead: the whole (base, orientation) tree.
        """
        node = stack[-1]
        conflict = frozenset(blockers) & node.placed
        self.nogoods.append((conflict, part))
        popped = 0
        while stack and conflict <= stack[-1].placed:
            self.dead.add(stack.pop().placed)
            popped += 1
        self.history.record("backjump", node=node.id, to=stack[-1].id if stack else None,
                            part=part, blockers=sorted(conflict), levels=popped)
        if stack:
            stack[-1].stale = True
            self.meter.backtracks += 1

    def _failure(self, kind: FailureKind, reason: str, **extra: Any) -> SearchFailure:
        return SearchFailure(kind, reason, list(self.deepest), **extra)


def likely_mates(dossiers: DossierSet | None) -> dict[str, set[str]]:
    """Who likely mates with whom, from the implicit manual (empty without dossiers)."""
    mates: dict[str, set[str]] = {}
    if dossiers is None:
        return mates
    for m in dossiers.manual.relations.likely_mates:
        mates.setdefault(m.a, set()).add(m.b)
        mates.setdefault(m.b, set()).add(m.a)
    return mates


def check(verifier: VerifierLike, part: str, placed: frozenset[str], base: str | None,
          orientation: str | None) -> VerdictLike:
    """One verifier call; the cell (base, orientation) is passed only to verifiers that use it."""
    if orientation is None:
        return verifier.check(part, placed)
    return verifier.check(part, placed, base=base, orientation=orientation)  # type: ignore[call-arg]


def orientations_of(verifier: VerifierLike) -> list[str | None]:
    """The cell orientations a verifier distinguishes ([None] for a purely geometric one)."""
    listed = getattr(verifier, "orientations", None)
    return list(listed()) if callable(listed) else [None]
