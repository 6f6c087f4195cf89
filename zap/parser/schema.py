"""Structured Part Dossiers (paper §3.3): the planning-ready description of each part.

This schema is the contract between the parser, the planner and the VLMs that
fill it; ``docs/dossier.schema.json`` is exported from it. Everything in a
dossier comes from observations (or a VLM looking at them), never from meshes
or the labels of the assembly description. Frames: the staging ("table") frame in metres, z up.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from zap.mating import FACE_FACE, Feature, Role

#: Bumped to 2 when the implicit manual gained ``base_ranking`` (issue 11).
DOSSIERS_FORMAT = "zap.dossiers/2"
#: Bumped when the parser measures or detects differently (same format, other answers:
#: revision 2 measures large thin parts lying flat, revision 3 weighs a container by its
#: footprint in the base ranking), so that dossiers cached by older code are parsed again.
PARSER_REVISION = 3


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SemSum(Strict):
    """Functional affordance: what the part is and what it does for the goal."""

    name: str = Field(description="short descriptive name, e.g. 'long cylindrical leg'")
    role: Role
    colour: str = Field(description="dominant colour seen in the RGB crops")
    material: str = Field(description="apparent material, e.g. 'wood', 'metal', 'plastic'")
    description: str = Field(description="one sentence on shape and notable features")
    assembly_role: str = Field(description="its role relative to the goal text")


class PhysProp(Strict):
    """Metric geometric primitives from the deterministic geometric stream."""

    obb_dims: tuple[float, float, float] = Field(description="oriented box size, m, descending")
    obb_axes: tuple[tuple[float, float, float], ...] = Field(
        description="unit axes of the oriented box (rows), matching obb_dims; the part frame")
    obb_center: tuple[float, float, float] = Field(
        default=(0.0, 0.0, 0.0), description="centre of the oriented box, staging frame, m")
    aabb_dims: tuple[float, float, float] = Field(description="axis-aligned size on the table, m")
    centroid: tuple[float, float, float] = Field(description="centre in the staging frame, m")
    volume: float = Field(ge=0, description="volume estimate, m^3")
    mass_kg: float = Field(ge=0, description="mass estimate from volume and apparent material")
    principal_axes: tuple[tuple[float, float, float], ...] = Field(
        description="inertia axes of the carved solid (rows), largest spread first")
    elongation: float = Field(ge=0, description="largest / smallest box dimension")
    duplicate_group: int | None = Field(
        default=None, description="id shared by parts that look identical; null if unique")


class Interface(Strict):
    """The mating feature seen at one of the six extremities of the part frame."""

    direction: str = Field(description="one of +x, -x, +y, -y, +z, -z (part frame)")
    feature: Feature
    size: float = Field(ge=0, description="feature diameter or width, m (0 for flat/none)")
    depth: float = Field(default=0.0, ge=0, description="feature depth or height, m")
    position: tuple[float, float] = Field(
        default=(0.0, 0.0), description="feature centre on that face, face coordinates, m")
    count: int = Field(default=1, ge=0,
                       description="how many such features this face carries (e.g. 4 leg holes)")
    confidence: float = Field(ge=0, le=1)


class Dossier(Strict):
    part_id: str
    sem_sum: SemSum
    phys_prop: PhysProp
    interfaces: list[Interface] = Field(description="one entry per axial direction")

    def interface(self, direction: str) -> Interface | None:
        return next((i for i in self.interfaces if i.direction == direction), None)


class LikelyMate(Strict):
    """A plug/receiver pair whose sizes match (e.g. a peg that fits a hole).

    Oriented: ``a`` is the plug and goes into ``b``, the receiver (:mod:`zap.mating`);
    a ``face-face`` mate has no plug.
    """

    a: str
    a_direction: str
    b: str
    b_direction: str
    kind: str = Field(description="e.g. 'peg-hole', 'thread-hole', 'stud-socket', 'face-face'")
    score: float = Field(ge=0, le=1)

    @property
    def plug(self) -> str | None:
        """The part that plugs into the other (``a``), or None for a face-face mate."""
        return None if self.kind == FACE_FACE else self.a

    @property
    def receiver(self) -> str | None:
        return None if self.kind == FACE_FACE else self.b


class BaseCandidate(Strict):
    """One part in the implicit manual's ranking of base candidates, with the score's terms."""

    part: str
    named_base: bool = Field(description="the semantic stream named it base (named bases rank first)")
    score: float = Field(description="the base score, the sum of terms (higher: more likely)")
    terms: dict[str, float] = Field(
        default_factory=dict, description="the weighted terms of the score, by name")


class Relations(Strict):
    likely_mates: list[LikelyMate] = Field(default_factory=list)
    duplicate_groups: list[list[str]] = Field(default_factory=list)
    candidate_base: str | None = Field(default=None, description="the first of base_ranking")
    base_ranking: list[BaseCandidate] = Field(
        default_factory=list, description="every part, best base first; the planner tries bases in "
                                          "this order")


class ImplicitManual(Strict):
    """The 'implicit manual': a natural-language summary plus its relational JSON form."""

    summary: str
    relations: Relations


class DossierSet(Strict):
    """Everything the planner sees about an assembly: goal, dossiers, implicit manual."""

    format: Literal["zap.dossiers/2"] = DOSSIERS_FORMAT
    assembly: str
    goal: str | None
    backend: str = Field(description="who filled the semantic stream: 'heuristic' or a VLM spec")
    images_used: bool = True
    dossiers_used: bool = Field(
        default=True, description="false in the no-dossiers ablation: dossiers and manual empty")
    part_ids: list[str] = Field(default_factory=list, description="every observed part id")
    dossiers: list[Dossier]
    manual: ImplicitManual
    notes: list[str] = Field(default_factory=list,
                             description="what went wrong, e.g. a VLM answer replaced by rules")

    def by_id(self) -> dict[str, Dossier]:
        return {d.part_id: d for d in self.dossiers}



def schema_json() -> str:
    """The JSON Schema of :class:`DossierSet`, as committed in ``docs/dossier.schema.json``."""
    import json

    return json.dumps(DossierSet.model_json_schema(), indent=1) + "\n"
