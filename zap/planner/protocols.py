"""What the planner needs from the outside world, as structural types.

The planner must stay mesh-free by construction, so it never imports the verifier
itself (only the verdict vocabulary, :class:`zap.verify.verdict.Reason`): anything with
``check(part, placed) -> verdict`` whose verdict carries these fields is a verifier here
(the real one is ``zap.verify.Verifier``). This is the one verifier protocol: the
planner, re-validation (:mod:`zap.pipeline.revalidate`) and the suite's solvability
check (:mod:`zap.bench.suite.solvability`) all take a ``VerifierLike``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

from zap.verify.verdict import Reason


@runtime_checkable
class ScrewLike(Protocol):
    """A helical insertion: turn about the line through ``axis_point`` by 2π per ``pitch``."""

    @property
    def axis_point(self) -> Sequence[float]: ...

    @property
    def pitch(self) -> float: ...


@runtime_checkable
class VerdictLike(Protocol):
    """One answer of the digital twin G_contact for one candidate part."""

    @property
    def feasible(self) -> bool: ...

    @property
    def reason(self) -> Reason: ...  # a plain str equal to a Reason value will do

    @property
    def insert_direction(self) -> Sequence[float] | None: ...

    @property
    def screw(self) -> ScrewLike | None: ...

    @property
    def blockers(self) -> frozenset[str]: ...

    @property
    def blocked_by(self) -> Mapping[str, Iterable[str]]: ...  # per insertion tried: who is in its way

    @property
    def path(self) -> Sequence[Sequence[float]]: ...

    def to_json(self) -> dict[str, Any]: ...


@runtime_checkable
class VerifierLike(Protocol):
    """G_contact: may ``part`` be inserted into the sub-assembly ``placed``?

    The planner relies on one property: blocking is monotone (a part blocked by
    ``placed`` is blocked by every superset), which makes backjumping sound.
    """

    def check(self, part: str, placed: Iterable[str]) -> VerdictLike: ...
