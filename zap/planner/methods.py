"""Planning methods as data: one frozen :class:`Method` per name, in one registry.

A method is search options x search loop x proposer x what the parser is asked for
(images, dossiers). ``zap plan --method``, ``zap bench run --methods``, the flow
(:mod:`zap.pipeline.flow`) and docs/planner.md all read :data:`METHODS`; adding a
method is adding one entry (tests check the docs list every one).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from zap.errors import ZapError
from zap.planner.ida import SearchOptions

#: issue 17's guidance: learned precedence, verdict reuse, restarts over (base, orientation)
#: cells, and a goal check per cell (its finished product above the table and at rest).
#: Not the early dead-end check: with the physical twin its checks of at-risk parts
#: cost more calls than the dead ends they found (Hard tier, median calls per part 4.73
#: with it, 3.82 without, every tier's cases solved as well or better; docs/planner.md).
GUIDED = SearchOptions(learn_order=True, reuse_verdicts=True, restarts=True, goal_check=True)


class Loop(StrEnum):
    """The search a method runs."""

    IDA = "ida"  # propose-verify-backtrack (Algorithm 1 and its gains)
    GREEDY = "greedy"  # the top proposal or FAILURE at every step, from the top base only
    DISASSEMBLY = "disassembly"  # ASAP-style removal order from geometric heuristics
    BREADTH_FIRST = "breadth-first"  # exhaustive, verifier only (zap.planner.oracle)


class ProposerKind(StrEnum):
    """Who ranks the candidates."""

    HEURISTIC = "heuristic"  # dossier facts and verdicts (or a VLM with it as fallback)
    RANDOM = "random"  # a seeded shuffle
    GEOMETRY = "geometry"  # the disassembly loop's own mesh-derived priority
    NONE = "none"  # the breadth-first loop asks no one: a seeded id-hash order


class BaseOrder(StrEnum):
    """In which order a method tries base parts (all of them, until one succeeds)."""

    RANKED = "ranked"  # the dossiers' base ranking (a seeded id hash without dossiers)
    RANDOM = "random"  # a seeded shuffle (the paper's Random Permutation)
    GEOMETRY = "geometry"  # largest volume first (ASAP)


@dataclass(frozen=True)
class Method:
    """One planning method; ``summary`` is the line the CLI and the docs show."""

    name: str
    summary: str
    loop: Loop = Loop.IDA
    search: SearchOptions = field(default_factory=SearchOptions)
    proposer: ProposerKind = ProposerKind.HEURISTIC
    bases: BaseOrder = BaseOrder.RANKED
    #: parse options: the parser (and a VLM proposer) see the images / write dossiers
    images: bool = True
    dossiers: bool = True

    @property
    def needs_geometry(self) -> bool:
        """Plans from a mesh-derived :class:`~zap.planner.GeometrySummary` (asap-heur)."""
        return self.loop is Loop.DISASSEMBLY

    def with_switches(self, **changes: Any) -> Method:
        """The same method with some search switches changed (benchmark ablations)."""
        return replace(self, search=replace(self.search, **changes))


METHODS: dict[str, Method] = {m.name: m for m in (
    Method("ida", "IDA with backjumping and memo, guided by learned precedence, verdict reuse "
           "and Luby restarts over (base, orientation) cells; heuristic or VLM proposer (the "
           "default)", search=GUIDED),
    Method("ida-r1", "round 1's ida: backjumping and memo, no learned guidance"),
    Method("ida-paper", "Algorithm 1 exactly as the paper states it (chronological backtracking)",
           search=SearchOptions(backjump=False, memo=False)),
    Method("ida-nobj", "IDA without backjumping", search=SearchOptions(backjump=False, memo=True)),
    Method("ida-nomemo", "IDA without the memo of dead sub-assemblies",
           search=SearchOptions(backjump=True, memo=False)),
    Method("ida-dead", "IDA plus early dead-end detection", search=SearchOptions(dead_end_check=True)),
    Method("greedy", "the paper's \"w/o IDA\": the top proposal or FAILURE, at every step",
           loop=Loop.GREEDY),
    # A fresh random order on return is no better than the old one: no re-ranking.
    Method("random", "the paper's Random Permutation: random base, random order, chronological "
           "backtracking, same verifier and budget; no nogoods, no memo, no dossiers",
           search=SearchOptions(backjump=False, memo=False, rerank=False),
           proposer=ProposerKind.RANDOM, bases=BaseOrder.RANDOM, dossiers=False),
    Method("random-bj", "random order inside ida's search (backjumping, memo, the dossiers' "
           "base ranking)", proposer=ProposerKind.RANDOM),
    Method("asap-heur", "ASAP-style disassembly with geometric heuristics (reads mesh geometry)",
           loop=Loop.DISASSEMBLY, proposer=ProposerKind.GEOMETRY, bases=BaseOrder.GEOMETRY),
    Method("no-image", "ida whose parser and proposer get no images", search=GUIDED, images=False),
    Method("no-dossier", "ida whose parser writes no dossiers: proposer and base see ids only",
           search=GUIDED, dossiers=False),
    Method("oracle-bfs", "exhaustive breadth-first search with the verifier alone: solvable "
           "within the budget at all?", loop=Loop.BREADTH_FIRST, proposer=ProposerKind.NONE,
           dossiers=False),
)}


def get_method(method: str | Method) -> Method:
    """The registered method of that name (a :class:`Method` is returned as it is)."""
    if isinstance(method, Method):
        return method
    if method not in METHODS:
        raise ZapError(f"unknown planning method '{method}'", fix=f"use one of {', '.join(METHODS)}")
    return METHODS[method]


def markdown_table() -> str:
    """The registry as the Markdown table docs/planner.md carries (a test keeps them equal)."""
    rows = ["| method | loop | backjump, memo, dead-end check | learned order, verdict reuse, restarts, "
            "goal check | proposer | images | dossiers | what it is |",
            "|---|---|---|---|---|---|---|---|"]
    for m in METHODS.values():
        s = m.search
        switches, guidance = (", ".join("on" if x else "off" for x in flags) if m.loop is Loop.IDA
                              else "-" for flags in ((s.backjump, s.memo, s.dead_end_check),
                                                     (s.learn_order, s.reuse_verdicts, s.restarts,
                                                      s.goal_check)))
        rows.append(f"| `{m.name}` | {m.loop.value} | {switches} | {guidance} | {m.proposer.value} | "
                    f"{'yes' if m.images else 'no'} | {'yes' if m.dossiers else 'no'} | {m.summary} |")
    return "\n".join(rows)
