"""The digital twin ``G_contact``: may ``part`` be added to the parts already placed?

A small facade over three pieces: :mod:`zap.verify.candidates` (which motions a
part may leave by), :mod:`zap.verify.relation` (which placed part blocks which
motion, lazily built and cached on disk) and :mod:`zap.verify.motions` (travel and
path of the chosen insertion). A check ORs the placed parts' bitmasks; the motion
chosen among the free ones is the shortest to clear the placed parts.

The disk cache is written by :meth:`Verifier.save`, once per run, by whoever
built the verifier (the ``zap plan`` flow, ``zap verify``, the suite builder).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

import numpy as np
from rich.progress import Progress

from zap.assembly import Assembly
from zap.errors import ZapError
from zap.ids import natural_key
from zap.verify import cache
from zap.verify.cell import Orientation, orientations
from zap.verify.config import VerifierConfig
from zap.verify.motions import Motion, box_exit_travels, clear_travel, insertion_path
from zap.verify.parts import SampledParts
from zap.verify.physics import Physics
from zap.verify.relation import BlockingRelation
from zap.verify.sweep import penetration_depth
from zap.verify.verdict import TABLE, GoalVerdict, Reason, Screw, Verdict, minimal_hitting_set

#: How far past the placed parts' box the approach pose of a path starts (x contact tolerance).
APPROACH_MARGIN = 4.0
#: Travels within this many contact tolerances count as equally short when choosing a motion.
TRAVEL_TIE = 1.0


class Verifier:
    """Collision-free insertion checks against an assembly's meshes (the only reader of them)."""

    def __init__(self, assembly: Assembly, config: VerifierConfig | None = None,
                 cache_dir: str | Path | None = None):
        self.assembly = assembly
        self.config = config or VerifierConfig()
        self.parts = SampledParts(assembly, self.config)
        #: Parts whose mesh is not closed (the loader's repair failed, or the assembly was built
        #: without it): their internal or stray faces read as material, so a blocked verdict they
        #: take part in may be false. Each is named once here and on every such verdict.
        self.open_parts = frozenset(pid for pid, p in assembly.parts.items() if not p.mesh.is_watertight)
        self.warnings = [f"part {pid}: mesh is open (not one closed solid); insertions it takes part in "
                         f"may read blocked where they are free (zap validate says why it was not "
                         f"repaired)" for pid in sorted(self.open_parts, key=natural_key)]
        folder = Path(cache_dir) if cache_dir is not None else cache.default_cache_dir()
        self.digest = assembly.mesh_digest()  # hashed once: the twin's meshes never change
        self.cache_file = cache.cache_path(folder, self.digest, self.config.cache_key())
        self.relation = BlockingRelation(self.parts, self.config, self.cache_file, self.digest)
        self.physics = Physics(self)
        self.calls = 0
        self.cache_hits = 0
        self.compute_seconds = 0.0

    @property
    def contact_tolerance(self) -> float:
        return self.parts.contact_tolerance

    @property
    def penetration_tolerance(self) -> float:
        return self.parts.penetration_tolerance

    @property
    def stats(self) -> dict:
        """``calls``: checks asked (one candidate part each); ``cache_hits``: answered without
        any new geometry (relation already known from an earlier call, precompute or disk)."""
        ph = self.physics
        return {"calls": self.calls, "cache_hits": self.cache_hits, "sweeps": self.parts.sweeps,
                "compute_seconds": round(self.compute_seconds, 4),
                "stability_checks": ph.stability_checks,
                "stability_seconds": round(ph.stability_seconds, 4),
                "grasp_checks": ph.grasp_checks, "grasp_seconds": round(ph.grasp_seconds, 4)}

    def reset_stats(self) -> None:
        self.calls = self.cache_hits = self.parts.sweeps = 0
        self.compute_seconds = 0.0

    def orientations(self) -> list[str | None]:
        """Up axes the product may be built in, the assembled up first; [None] when no check
        depends on the cell (geometry only)."""
        if not self.config.physical:
            return [None]
        return [o.up for o in orientations(self.assembly.up)]

    def orientation_json(self, up: str | None) -> dict | None:
        """The plan's ``orientation`` record (docs/formats.md) for an up axis."""
        if up is None:
            return None
        o = Orientation(up)
        return {"up": o.up, "rotation": [[float(c) + 0.0 for c in r] for r in o.rotation],
                "fixture_height": self.config.fixture_height}

    def check(self, part_id: str, placed: Iterable[str], base: str | None = None,
              orientation: str | None = None) -> Verdict:
        """May ``part_id`` be inserted into the assembled parts ``placed`` (all in final pose)?

        ``base`` is the part clamped on the fixture (default: the first of ``placed`` when it
        is a list or tuple, else the assembly's declared base if placed, else the first id in
        natural order) and ``orientation`` the cell's up axis (default: the assembled up);
        both matter only with the physical checks on.
        """
        part = self._id(part_id)
        listed = [self._id(p) for p in placed]
        others = frozenset(listed)
        if part in others:
            raise ZapError(f"part '{part}' is both the candidate and among the placed parts",
                           fix="leave the candidate out of the placed set")
        if base is not None and self._id(base) not in others:
            raise ZapError(f"base '{base}' is not among the placed parts",
                           fix="list the base part among --placed")
        if base is None and listed:
            declared = self.assembly.base_part
            base = (listed[0] if isinstance(placed, list | tuple) else
                    declared if declared in others else min(others, key=natural_key))
        base = base or part
        up = orientation or (self.orientations()[0] if self.config.physical else None)
        self.calls += 1
        work_before = self.relation.work
        started = time.perf_counter()
        verdict = self._check(part, others, base, Orientation(up) if up else None)
        if self.relation.work == work_before:
            self.cache_hits += 1
        else:
            self.compute_seconds += time.perf_counter() - started
        return verdict

    def check_goal(self, base: str, orientation: str | None = None) -> GoalVerdict:
        """May the finished product, clamped by ``base`` with ``orientation`` up, stand in the
        cell: every part above the table, and the whole at rest with the cell's holders?

        Both are true of the last step of any plan in this cell (its sub-assembly is the
        product, its part in its assembled pose), so a cell failing here has no plan at
        all. One check says so, where a search would find it out part by part, often
        only after placing most of them (a chest's feet below the carcass it stands on).
        """
        base = self._id(base)
        up = orientation or self.orientations()[0]
        if up is None:
            return GoalVerdict(True, Reason.OK)
        cell = Orientation(up)
        self.calls += 1
        ids = sorted(self.assembly.ids, key=natural_key)
        if self.config.table:
            under = frozenset(p for p in ids if p != base and self.physics.below_table(p, base, cell))
            if under:
                return GoalVerdict(False, Reason.BELOW_TABLE, under, up)
        if self.config.stability:
            held, moving = self.physics.stability(frozenset(ids), base, cell)
            if held is None:
                return GoalVerdict(False, Reason.UNSTABLE, moving, up)
        return GoalVerdict(True, Reason.OK, orientation=up)

    def check_sequence(self, order: list[str], orientation: str | None = None) -> list[Verdict]:
        """Check every step of an assembly order; the first id is the base (placed empty)."""
        ids = [self._id(p) for p in order]
        if len(set(ids)) != len(ids):
            raise ZapError("the order names a part twice", fix="list each part id once")
        return [self.check(pid, ids[:k], base=ids[0] if k else None, orientation=orientation)
                for k, pid in enumerate(ids)]

    def precompute(self, progress: bool = True) -> None:
        """Fill the whole relation now (instead of lazily), showing progress."""
        ids = self.assembly.ids
        started = time.perf_counter()
        work_before = self.relation.work
        with Progress(disable=not progress, transient=True) as bar:
            task = bar.add_task(f"verifier: {self.assembly.name}", total=len(ids))
            for i in ids:
                for j in ids:
                    if j != i:
                        self.relation.bits(i, j)
                bar.advance(task)
        if self.relation.work != work_before:
            self.compute_seconds += time.perf_counter() - started

    def save(self) -> bool:
        """Write what was computed to the disk cache (once per run); False when nothing new."""
        relation = self.relation.save()
        return self.physics.save() or relation

    def motions(self, part_id: str) -> list[Motion]:
        """Candidate removal motions of a part (translations, then screws found for it)."""
        return list(self.relation.motions(self._id(part_id)))

    def sweep(self, part_id: str, other_id: str, motion: Motion) -> bool:
        """Uncached: does moving ``part_id`` along ``motion`` cut into ``other_id``?

        The per-pair test the relation is built from; benchmarks use it as the
        naive baseline (one sweep per placed part and motion at every check).
        """
        return self.parts.blocks(self._id(part_id), self._id(other_id), motion, count=False)

    def penetration(self, part_id: str, other_id: str, motion: Motion,
                    resolution: float = 2e-5, ceiling: float = 5e-3) -> float:
        """Deepest cut (metres) of ``part_id`` removed along ``motion`` past ``other_id``.

        For reports: the smallest allowed depth at which the motion would be free.
        """
        return penetration_depth(self.parts.geometry(self._id(part_id)),
                                 self.parts.geometry(self._id(other_id)), motion,
                                 self.parts.sagitta, resolution, ceiling)

    def contact(self, a: str, b: str) -> tuple[float, float]:
        """(distance, initial penetration) of two parts in the assembled state, metres."""
        return self.parts.contact(self._id(a), self._id(b))

    # ----- the check itself -------------------------------------------------------------

    def _check(self, part: str, placed: frozenset[str], base: str,
               orientation: Orientation | None) -> Verdict:
        up = orientation.up if orientation else None
        if not placed:
            return replace(self._base_verdict(part), orientation=up)
        if not self.parts.touches(part, placed):
            return Verdict(feasible=False, reason=Reason.FLOATING, part=part, orientation=up)
        motions = self.relation.motions(part)
        masks = {j: self.relation.bits(part, j) for j in placed}
        combined = 0
        for mask in masks.values():
            combined |= mask
        screw_of = self.relation.screw_axis_translation(part)
        tried = [k for k in range(len(motions))
                 if k not in screw_of or combined >> screw_of[k] & 1]
        keys = self.relation.table(part).keys
        blocked_by = {keys[k]: frozenset(j for j, mask in masks.items() if mask >> k & 1)
                      for k in tried}
        under = set()
        if orientation is not None and self.config.table:
            under = {k for k in tried if self.physics.motion_below_table(part, k, base, orientation)}
            for k in under:
                blocked_by[keys[k]] = blocked_by[keys[k]] | {TABLE}
        clear = [k for k in tried if not combined >> k & 1]
        free = [k for k in clear if k not in under]
        if not free:
            reason = Reason.BELOW_TABLE if clear else Reason.BLOCKED
            blockers = minimal_hitting_set([blocked_by[keys[k]] for k in tried if k not in under])
            suspect = sorted(({part} | blockers) & self.open_parts, key=natural_key)
            warnings = (f"blocked with an open mesh in part {', '.join(suspect)}: the verdict "
                        f"may be false",) if suspect else ()
            return Verdict(feasible=False, reason=reason, part=part, blocked_by=blocked_by,
                           blockers=blockers, warnings=warnings, orientation=up)
        box = self._union_box(placed)
        rank = self._preferences(part, free, box)
        ordered = [free[n] for n in np.argsort(rank, kind="stable")]
        grasp = None
        if self.config.grasp:
            chosen = self.physics.choose_grasp(part, placed, ordered, base, orientation)
            if chosen is None:
                sets = [blocked_by[keys[k]] for k in tried if k not in under and k not in free]
                sets += self.physics.grasp_blockers(part, placed, ordered, base, orientation)
                return Verdict(feasible=False, reason=Reason.NO_GRASP, part=part,
                               blocked_by=blocked_by, blockers=minimal_hitting_set(sets),
                               orientation=up)
            best, grasp = chosen
        else:
            best = ordered[0]
        hold: tuple[str, ...] = ()
        if self.config.stability and orientation is not None:
            held, moving = self.physics.stability(placed | {part}, base, orientation)
            if held is None:
                return Verdict(feasible=False, reason=Reason.UNSTABLE, part=part,
                               blocked_by=blocked_by, moving=moving, orientation=up)
            hold = held
        verdict = self._feasible(part, motions[best], box, blocked_by)
        return replace(verdict, grasp=grasp, hold=hold, orientation=up)

    def _preferences(self, part: str, free: list[int], box: np.ndarray) -> np.ndarray:
        """Rank of each free motion: shortest clearing travel, then axis-aligned, then translation."""
        table = self.relation.table(part)
        motions = self.relation.motions(part)
        idx = np.asarray(free)
        travel = box_exit_travels(np.asarray(self.assembly.parts[part].mesh.bounds), box,
                                  table.dirs[idx])
        for n, k in enumerate(free):
            if table.screw[k]:
                travel[n] = self._clear_travel(part, motions[k], box)
        bucket = np.round(travel / (TRAVEL_TIE * self.contact_tolerance))
        order = np.lexsort((idx, table.screw[idx], ~table.aligned[idx], bucket))
        rank = np.empty(len(free), dtype=int)
        rank[order] = np.arange(len(free))
        return rank

    def _clear_travel(self, part: str, motion: Motion, box: np.ndarray) -> float:
        mesh = self.assembly.parts[part].mesh
        return clear_travel(np.asarray(mesh.bounds), np.asarray(mesh.vertices), motion, box)

    def _feasible(self, part: str, motion: Motion, box: np.ndarray,
                  blocked_by: dict[str, frozenset[str]]) -> Verdict:
        travel = self._clear_travel(part, motion, box) + APPROACH_MARGIN * self.contact_tolerance
        centroid = np.asarray(self.assembly.parts[part].mesh.centroid, dtype=float)
        screw = Screw(tuple(float(c) for c in motion.axis_point), float(motion.pitch)) \
            if motion.is_screw else None
        return Verdict(feasible=True, reason=Reason.OK, part=part,
                       insert_direction=motion.insert_direction, screw=screw,
                       blocked_by=blocked_by, path=insertion_path(motion, centroid, travel),
                       motion=motion.key)

    def _base_verdict(self, part: str) -> Verdict:
        """Nothing placed: the part is set down from above (insertion -z)."""
        mesh = self.assembly.parts[part].mesh
        return self._feasible(part, Motion((0.0, 0.0, 1.0)), np.asarray(mesh.bounds, dtype=float), {})

    def _union_box(self, placed: Iterable[str]) -> np.ndarray:
        bounds = np.array([self.assembly.parts[j].mesh.bounds for j in placed])
        return np.array([bounds[:, 0].min(axis=0), bounds[:, 1].max(axis=0)])

    def _id(self, part_id: object) -> str:
        pid = str(part_id)
        if pid not in self.assembly.parts:
            self.assembly.part(pid)  # raises the ZapError listing the known ids
        return pid
