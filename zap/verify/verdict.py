"""What a check answers: feasible or not, why, how the part goes in, and who is in the way.

Plain data with no mesh in sight, so the mesh-free planner may read the verdict
vocabulary (:class:`Reason`) from here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from zap.ids import natural_key

Vec3 = tuple[float, float, float]


class Reason(StrEnum):
    """Why a check said what it said; a ``str``, so JSON and comparisons see the plain value."""

    OK = "ok"
    BLOCKED = "blocked"  # every insertion tried cuts into a placed part
    FLOATING = "floating"  # the part touches none of the placed parts
    BELOW_TABLE = "below_table"  # every insertion free of placed parts passes below the table
    UNSTABLE = "unstable"  # with the part in, some parts cannot rest (even with the holders)
    NO_GRASP = "no_grasp"  # no 2F-85 grasp stays clear along any free insertion

    @property
    def monotone(self) -> bool:
        """A part rejected for this reason stays rejected for every superset of the placed
        parts, so the planner may learn a nogood from it (backjumping)."""
        return self in MONOTONE


#: Reasons that hold for every superset of the placed set (same base and orientation).
#: Floating does not (a later part may give the candidate something to touch), nor does
#: unstable (a later part can carry an earlier one).
MONOTONE = frozenset({Reason.BLOCKED, Reason.BELOW_TABLE, Reason.NO_GRASP})


@dataclass(frozen=True)
class Screw:
    """Helical insertion: travel along ``insert_direction`` while turning about the line through
    ``axis_point`` parallel to it by 2*pi per ``pitch`` of travel (metres), right-handed about
    ``insert_direction`` for a positive pitch (a right-hand thread)."""

    axis_point: Vec3
    pitch: float

    def to_json(self) -> dict:
        return {"axis_point": list(self.axis_point), "pitch": self.pitch,
                "handedness": "right" if self.pitch > 0 else "left"}


@dataclass
class Verdict:
    """Answer of ``Verifier.check(part, placed)``.

    ``blocked_by`` maps each insertion tried (named by its direction, e.g. '-z',
    'axis(0.259,0,-0.966)', or 'screw(...)') to the placed parts blocking it;
    ``blockers`` is an inclusion-minimal set of placed parts that together block
    every insertion tried (empty when feasible or floating). ``path`` holds
    waypoints of the part's centroid from a clear approach pose to the assembled
    pose. With the physical checks on (``VerifierConfig.table/stability/grasp``)
    ``grasp`` is the 2F-85 grasp used (``zap.verify.grasp.Grasp``), ``hold`` the
    parts the holders must keep in place once this part is released, ``moving``
    the parts that would move when the reason is ``unstable``, and
    ``orientation`` the cell's up axis the check assumed.
    """

    feasible: bool
    reason: Reason
    part: str
    insert_direction: Vec3 | None = None
    screw: Screw | None = None
    blocked_by: dict[str, frozenset[str]] = field(default_factory=dict)
    blockers: frozenset[str] = frozenset()
    path: list[Vec3] = field(default_factory=list)
    motion: str | None = None  # key of the chosen insertion
    #: Why the verdict may be wrong (a blocked verdict involving an open mesh names the part).
    warnings: tuple[str, ...] = ()
    grasp: Any = None  # zap.verify.grasp.Grasp
    hold: tuple[str, ...] = ()
    moving: frozenset[str] = frozenset()
    orientation: str | None = None

    def to_json(self) -> dict:
        return {
            "part": self.part,
            "feasible": self.feasible,
            "reason": Reason(self.reason).value,
            "motion": self.motion,
            "insert_direction": list(self.insert_direction) if self.insert_direction else None,
            "screw": self.screw.to_json() if self.screw else None,
            "blockers": sorted(self.blockers),
            "blocked_by": {k: sorted(v) for k, v in self.blocked_by.items()},
            "path": [list(p) for p in self.path],
            "warnings": list(self.warnings),
            "grasp": self.grasp.to_json() if self.grasp is not None else None,
            "hold": list(self.hold),
            "moving": sorted(self.moving),
            "orientation": self.orientation,
        }


@dataclass(frozen=True)
class GoalVerdict:
    """Answer of ``Verifier.check_goal(base, orientation)``: may the finished product stand in
    this cell at all? ``parts`` are the parts below the table (reason ``below_table``) or
    those that would move even with the holders (``unstable``); empty when feasible."""

    feasible: bool
    reason: Reason
    parts: frozenset[str] = frozenset()
    orientation: str | None = None

    def to_json(self) -> dict:
        return {"feasible": self.feasible, "reason": Reason(self.reason).value,
                "parts": sorted(self.parts, key=natural_key), "orientation": self.orientation}


def minimal_hitting_set(sets: list[frozenset[str]]) -> frozenset[str]:
    """An inclusion-minimal set meeting every set: greedy cover, then drop what is redundant."""
    chosen: list[str] = []
    uncovered = [s for s in sets if s]
    while uncovered:
        counts: dict[str, int] = {}
        for s in uncovered:
            for x in s:
                counts[x] = counts.get(x, 0) + 1
        pick = max(sorted(counts, key=natural_key), key=lambda x: counts[x])
        chosen.append(pick)
        uncovered = [s for s in uncovered if pick not in s]
    for x in list(chosen):
        rest = set(chosen) - {x}
        if all(s & rest for s in sets if s):
            chosen.remove(x)
    return frozenset(chosen)


#: The pseudo-part ``blocked_by`` names where the table is in an insertion's way.
TABLE = "table"


def blockers_in_any_cell(blocked_by: Mapping[str, Any]) -> frozenset[str] | None:
    """For a ``blocked`` verdict: placed parts that block every insertion tried by
    themselves, the table aside, so that the part stays blocked while they are placed
    whatever the clamped base and the orientation (the blocking relation knows no cell).

    ``blockers`` may leave out the insertions the table rules out in the verdict's
    cell, which another orientation frees of the table. None when some insertion has no
    part in its way (only the table): then nothing holds in every cell.
    """
    sets = [frozenset(parts) - {TABLE} for parts in blocked_by.values()]
    if not sets or not all(sets):
        return None
    return minimal_hitting_set(sets)
