"""The cell's physics for the verifier: table clearance, grasp clearance and gravity stability.

Each check is kept monotone where the physics is: what blocks a motion or a
grasp is decided per (moving part, fixed part) pair, or against the table over
the whole path until the part has left the *whole* assembly's box, so adding
parts can only add blockers (the planner learns nogoods from these). Stability
is a property of the resulting set and is not monotone. See docs/verifier.md,
"Physics".
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from zap.ids import natural_key
from zap.verify import cache
from zap.verify.cell import Orientation, Table
from zap.verify.grasp import GRASP_FORMAT, Grasp, antipodal_grasps
from zap.verify.gripper import Box, any_point_in_boxes, swept_hits
from zap.verify.motions import Motion, box_corners, box_overlap_interval, screw_clear_travel
from zap.verify.stability import Body, ContactPatch, StabilityModel, contact_patch

if TYPE_CHECKING:
    from zap.verify.verifier import Verifier

#: A pair that starts more than this share of the penetration tolerance deep counts as
#: fastened (press fit, modelled thread); shallower readings are sampling noise of a touch.
FASTEN_SHARE = 0.1
#: Placed parts' surface samples used for the gripper test, at most, per part.
GRIP_POINTS = 4000
#: Corner pairs (indices into :meth:`Box.corners`) that are a box's twelve edges.
EDGE_FROM, EDGE_TO = np.array([(a, b) for a in range(8) for b in range(a + 1, 8)
                               if bin(a ^ b).count("1") == 1]).T
#: Poses per screw turn at which the gripper is tested along a screw path.
SCREW_POSES_PER_TURN = 16


class Physics:
    """Per-assembly caches of the physical checks; owned by one :class:`Verifier`."""

    def __init__(self, verifier: Verifier):
        self.v = verifier
        self.config = verifier.config
        self._bodies: dict[str, Body] = {}
        self._patches: dict[frozenset[str], list[ContactPatch]] = {}
        self._grasps: dict[str, list[Grasp]] = {}
        self.grasp_file = verifier.cache_file.with_name(verifier.cache_file.stem + "-grasps.json")
        self._disk_grasps: dict[str, list[list[float]]] | None = None
        self._new_grasps = False
        self._grasp_orders: dict[tuple[str, str | None], list[int]] = {}
        self._grip_points: dict[str, np.ndarray] = {}
        self._grip_mask: dict[tuple[str, str, int], tuple[int, int]] = {}
        self._corner_cache: dict[tuple[str, int], np.ndarray] = {}
        self._envelopes: dict[tuple[str, int], np.ndarray] = {}
        self._hulls: dict[str, np.ndarray] = {}
        self._table_motion: dict[tuple[str, str, str, int], bool] = {}
        self._table_grip: dict[tuple[str, str, str, int], int] = {}
        self._stable: dict[tuple[str, str, frozenset[str]], tuple[tuple[str, ...] | None,
                                                                   frozenset[str]]] = {}
        self._tables: dict[tuple[str, str], Table] = {}
        self._models: dict[str, StabilityModel] = {}
        self._partners: dict[str, list[str]] = {}
        self._travels: dict[tuple[str, str], float] = {}
        self._assembly_box: np.ndarray | None = None
        self.stability_checks = 0
        self.stability_seconds = 0.0
        self.grasp_checks = 0
        self.grasp_seconds = 0.0

    # ----- the table ------------------------------------------------------------------

    def table(self, base: str, orientation: Orientation) -> Table:
        key = (base, orientation.up)
        if key not in self._tables:
            self._tables[key] = Table.under(self.v.parts.geometry(base).vertices, orientation,
                                            self.config.fixture_height)
        return self._tables[key]

    def _full_travel(self, part: str, motion: Motion) -> float:
        """Travel until the part has left the whole assembly's box (set-independent)."""
        from zap.verify.verifier import APPROACH_MARGIN

        key = (part, motion.key)
        if key not in self._travels:
            if self._assembly_box is None:
                self._assembly_box = np.asarray(self.v.assembly.bounds, dtype=float)
            self._travels[key] = (self.v._clear_travel(part, motion, self._assembly_box)
                                  + APPROACH_MARGIN * self.v.contact_tolerance)
        return self._travels[key]

    def _path_samples(self, motion: Motion, travel: float) -> np.ndarray:
        if not motion.is_screw:
            return np.array([0.0, travel])
        steps = int(np.clip(np.ceil(SCREW_POSES_PER_TURN * travel / abs(motion.pitch)), 2, 400))
        return np.linspace(0.0, travel, steps + 1)

    def motion_below_table(self, part: str, k: int, base: str, orientation: Orientation) -> bool:
        """Does removal motion ``k`` of ``part`` (hence its insertion) pass below the table?"""
        key = (orientation.up, base, part, k)
        if key not in self._table_motion:
            motion = self.v.relation.motions(part)[k]
            hull = self._hull(part)
            s = self._path_samples(motion, self._full_travel(part, motion))
            moved = motion.positions(hull, s).reshape(-1, 3)
            depth = self.table(base, orientation).depth_below(moved)
            self._table_motion[key] = depth > self.v.penetration_tolerance
        return self._table_motion[key]

    def below_table(self, part: str, base: str, orientation: Orientation) -> bool:
        """Does ``part`` in its assembled pose reach below the table under ``base``? Then no
        insertion of it can end clear of the table in this cell, whatever is placed."""
        depth = self.table(base, orientation).depth_below(self._hull(part))
        return depth > self.v.penetration_tolerance

    def _hull(self, part: str) -> np.ndarray:
        if part not in self._hulls:
            mesh = self.v.assembly.parts[part].mesh
            try:
                self._hulls[part] = np.asarray(mesh.convex_hull.vertices, dtype=float)
            except Exception:  # noqa: BLE001 - a degenerate hull: every vertex is a candidate
                self._hulls[part] = np.asarray(mesh.vertices, dtype=float)
        return self._hulls[part]

    # ----- grasps ---------------------------------------------------------------------

    def grasps(self, part: str) -> list[Grasp]:
        """The part's grasps: from the disk cache when a run before computed them (the
        precompute is most of a physical plan's cost), else computed (seeded, so the same)
        once per shape: a part the same as another up to a translation takes that part's
        grasps, moved (a grasp is a property of the shape; eight identical screws cost one)."""
        if part not in self._grasps:
            stored = self._stored_grasps().get(part)
            owner, offset = self.v.parts.shape_twin(part)
            if stored is not None:
                self._grasps[part] = [Grasp.from_row(row) for row in stored]
            elif owner != part:
                self._grasps[part] = [g.translated(offset) for g in self.grasps(owner)]
                self._new_grasps = True
            else:
                self._grasps[part] = antipodal_grasps(self.v.parts.geometry(part),
                                                      self.config.friction,
                                                      self.v.contact_tolerance, self.config.seed)
                self._new_grasps = True
        return self._grasps[part]

    def _stored_grasps(self) -> dict[str, list[list[float]]]:
        if self._disk_grasps is None:
            data = cache.load(self.grasp_file, self.v.digest, self.config.cache_key())
            current = data is not None and data.get("grasp_format") == GRASP_FORMAT
            rows = data.get("grasps") if current else None
            self._disk_grasps = rows if isinstance(rows, dict) else {}
        return self._disk_grasps

    def save(self) -> bool:
        """Write the grasps computed in this run beside the relation's cache file."""
        if not self._new_grasps:
            return False
        rows = {**self._stored_grasps(),
                **{p: [g.to_row() for g in gs] for p, gs in self._grasps.items()}}
        cache.save(self.grasp_file, {"digest": self.v.digest, "config": self.config.cache_key(),
                                     "grasp_format": GRASP_FORMAT, "grasps": rows})
        self._disk_grasps, self._new_grasps = rows, False
        return True

    def _points(self, part: str) -> np.ndarray:
        if part not in self._grip_points:
            pts = self.v.parts.geometry(part).samples.points
            stride = max(1, int(np.ceil(len(pts) / GRIP_POINTS)))
            self._grip_points[part] = pts[::stride]
        return self._grip_points[part]

    def _grip_blocked(self, part: str, other: str, k: int, n: int) -> bool:
        """Does grasp ``n`` of ``part``, riding along motion ``k``, cut ``other``? Answered per
        grasp and cached as two bitmasks per (part, other, motion): which grasps are known,
        and which of those are blocked; the grasp check asks only what it needs."""
        key = (part, other, k)
        known, bad = self._grip_mask.get(key, (0, 0))
        if known >> n & 1:
            return bool(bad >> n & 1)
        blocked = self._sweep_blocked(part, other, k, n)
        self._grip_mask[key] = (known | 1 << n, bad | (int(blocked) << n))
        return blocked

    def _sweep_blocked(self, part: str, other: str, k: int, n: int) -> bool:
        fixed = self.v.parts.geometry(other)
        envelope = self._envelopes_of(part, k)[n]
        if np.any(fixed.bounds[0] > envelope[1]) or np.any(fixed.bounds[1] < envelope[0]):
            return False
        motion = self.v.relation.motions(part)[k]
        grasp = self.grasps(part)[n]
        travel = self._pair_travel(part, fixed, motion, grasp.corners)
        if travel is None:
            return False
        shrink = self.v.contact_tolerance
        swept = self._swept_corners(motion, grasp.corners, travel)
        points = self._points(other)
        near = np.all((points >= swept.min(axis=0) - shrink)
                      & (points <= swept.max(axis=0) + shrink), axis=1)
        if near.any() and self._sweep_hits(grasp, grasp.boxes, motion, travel, points[near],
                                           shrink):
            return True
        return self._edges_cross(part, n, motion, travel, fixed)

    def _edges_cross(self, part: str, n: int, motion: Motion, travel: float, fixed) -> bool:
        """Do the gripper boxes' edges cross ``fixed``'s surface anywhere on the path?

        The sample test above misses material thinner than the sample spacing passing
        through a box (an 18 mm rail through a finger, with samples 20 mm apart on a large
        carcass); such material must cross a box edge, at a pose on the path or along a
        corner's trajectory between poses. One Embree query answers all the edges.
        """
        corners = self._shrunk_corners(part, n)  # (boxes, 8, 3)
        if len(corners) == 0:
            return False
        poses = self._path_samples(motion, travel)
        moved = motion.positions(corners.reshape(-1, 3), poses).reshape(len(poses), -1, 8, 3)
        origins = np.concatenate([moved[:, :, EDGE_FROM].reshape(-1, 3),
                                  moved[:-1].reshape(-1, 3)])  # edges; corners pose to pose
        targets = np.concatenate([moved[:, :, EDGE_TO].reshape(-1, 3), moved[1:].reshape(-1, 3)])
        delta = targets - origins
        lengths = np.linalg.norm(delta, axis=1)
        keep = lengths > 0
        dirs = delta[keep] / lengths[keep, None]
        return bool(fixed.scene.any_hit(origins[keep], dirs, lengths[keep]).any())

    def _shrunk_corners(self, part: str, n: int) -> np.ndarray:
        """Corners (boxes, 8, 3) of grasp ``n``'s boxes in the assembly frame, shrunk by the
        contact tolerance like every gripper test (touching is allowed)."""
        key = (part, n)
        if key not in self._corner_cache:
            grasp, shrink = self.grasps(part)[n], self.v.contact_tolerance
            boxes = [Box(b.lo + shrink, b.hi - shrink) for b in grasp.boxes
                     if np.all(b.lo + shrink < b.hi - shrink)]
            local = np.array([b.corners() for b in boxes]).reshape(-1, 3)
            self._corner_cache[key] = (local @ grasp.frame.T + grasp.center).reshape(-1, 8, 3)
        return self._corner_cache[key]

    def _swept_corners(self, motion: Motion, corners: np.ndarray, travel: float) -> np.ndarray:
        return motion.positions(corners, self._path_samples(motion, travel)).reshape(-1, 3)

    def _envelopes_of(self, part: str, k: int) -> np.ndarray:
        """(grasps, 2, 3) boxes around each grasp's gripper swept along motion ``k`` over the
        whole path: a placed part outside one can block none of that grasp (most pairs)."""
        key = (part, k)
        if key not in self._envelopes:
            motion = self.v.relation.motions(part)[k]
            travel = self._full_travel(part, motion)
            swept = [self._swept_corners(motion, g.corners, travel) for g in self.grasps(part)]
            self._envelopes[key] = np.array([(p.min(axis=0), p.max(axis=0))
                                             for p in swept]).reshape(-1, 2, 3)
        return self._envelopes[key]

    def _pair_travel(self, part: str, fixed, motion: Motion, corners: np.ndarray) -> float | None:
        """Travel until part and gripper clear ``fixed``'s box; None if they never meet it."""
        moving = np.vstack([self._hull(part) if motion.is_screw else
                            box_corners(self.v.parts.geometry(part).bounds), corners])
        margin = self.v.contact_tolerance
        if motion.is_screw:
            travel = screw_clear_travel(moving, fixed.vertices, motion)
            return travel + margin
        box = np.array([moving.min(axis=0), moving.max(axis=0)])
        span = box_overlap_interval(box, fixed.bounds, motion.r, margin)
        return None if span is None else span[1] + margin

    def _sweep_hits(self, grasp: Grasp, boxes: Sequence[Box], motion: Motion, travel: float,
                    points: np.ndarray, shrink: float) -> bool:
        if not motion.is_screw:
            # Relative to the gripper, the fixed points move by -travel * r.
            step = (-travel * motion.r) @ grasp.frame
            return bool(swept_hits(grasp.to_local(points), step, boxes, shrink).any())
        for s in self._path_samples(motion, travel):
            rel = motion.positions(points, np.array([-s]))[0]
            if any_point_in_boxes(grasp.to_local(rel), boxes, shrink):
                return True
        return False

    def grip_below_table(self, part: str, k: int, base: str, orientation: Orientation) -> int:
        """Bitmask of grasps whose gripper goes below the table along motion ``k`` (whole path)."""
        key = (orientation.up, base, part, k)
        if key not in self._table_grip:
            motion = self.v.relation.motions(part)[k]
            s = self._path_samples(motion, self._full_travel(part, motion))
            table = self.table(base, orientation)
            grasps = self.grasps(part)
            mask = 0
            if grasps:  # every grasp's corners at every pose in one call
                corners = np.stack([g.corners for g in grasps])  # (grasps, corners, 3)
                moved = motion.positions(corners.reshape(-1, 3), s).reshape(len(s), len(grasps),
                                                                            -1, 3)
                depth = table.height - table.orientation.heights(moved)
                below = (depth > self.v.penetration_tolerance).any(axis=(0, 2))
                mask = sum(1 << int(n) for n in np.flatnonzero(below))
            self._table_grip[key] = mask
        return self._table_grip[key]

    def choose_grasp(self, part: str, placed: frozenset[str], free: list[int], base: str,
                     orientation: Orientation | None) -> tuple[int, Grasp] | None:
        """The first free motion (in the caller's preference order) with a clear grasp, and
        its first clear grasp (most from above, then nearest the centre of mass).

        Grasp by grasp, and for each grasp the placed parts one by one until one is in the
        way: the usual answer is that one of the first grasps is clear, so asking each
        grasp of every placed part (all pair masks cold) would do most of the work for
        nothing. A part found in the way is asked first of the next grasp (a wall beside
        the part blocks most of its grasps), which also leaves :meth:`grasp_blockers` a
        small set to report.
        """
        started = time.perf_counter()
        self.grasp_checks += 1
        try:
            grasps = self.grasps(part)
            others = self._nearest_first(part, placed)
            for k in free:
                bad = (self.grip_below_table(part, k, base, orientation)
                       if orientation is not None and self.config.table else 0)
                for n in self._grasp_order(part, orientation):
                    if bad >> n & 1:
                        continue
                    hit = next((j for j in others if self._grip_blocked(part, j, k, n)), None)
                    if hit is None:
                        return k, grasps[n]
                    others.remove(hit)
                    others.insert(0, hit)
            return None
        finally:
            self.grasp_seconds += time.perf_counter() - started

    def _nearest_first(self, part: str, placed: frozenset[str]) -> list[str]:
        """Placed parts nearest ``part`` in the assembled state first: the likeliest to be in
        its gripper's way (distance from the contact graph, which the check has built)."""
        return sorted(placed, key=lambda j: (self.v.parts.contact(part, j)[0], natural_key(j)))

    def _grasp_order(self, part: str, orientation: Orientation | None) -> list[int]:
        """The part's grasps, those whose gripper comes most from above in the cell first
        (in steps of 0.1 of the approach's downward component; nearest the centre of mass
        within a step). An arm over the table reaches down most easily, and a part lying
        at the staging area is picked from above: a side or upward approach that the
        verifier also accepts makes the robot regrasp or fail (docs/cell.md)."""
        key = (part, orientation.up if orientation is not None else None)
        if key not in self._grasp_orders:
            grasps = self.grasps(part)
            if orientation is None or not grasps:
                self._grasp_orders[key] = list(range(len(grasps)))
            else:
                down = -(np.array([g.approach for g in grasps]) @ orientation.rotation.T)[:, 2]
                bucket = np.round(-down * 10.0)
                self._grasp_orders[key] = [int(n) for n in np.lexsort((np.arange(len(grasps)),
                                                                       bucket))]
        return self._grasp_orders[key]

    def grasp_blockers(self, part: str, placed: frozenset[str], free: list[int], base: str,
                       orientation: Orientation | None) -> list[frozenset[str]]:
        """For every (free motion, grasp) not already ruled out by the table, placed parts
        known to be in the gripper's way: the sets a no_grasp verdict's blockers must hit.

        Each set holds what the pair masks already know (after :meth:`choose_grasp` failed,
        at least one blocker of every grasp), else the first blocker found nearest first.
        A set may miss true blockers, never hold a false one, so a hitting set of these sets
        meets every grasp's true blockers: the verdict stays sound (removing none of its
        blockers frees a grasp), at a cost of sometimes naming more parts than the fewest.
        Asking every grasp of every placed part instead cost a 30-part plan a third of its
        physics time (benchmarks/verifier.py).
        """
        others = self._nearest_first(part, placed)
        cases = []
        for k in free:
            table_bad = (self.grip_below_table(part, k, base, orientation)
                         if orientation is not None and self.config.table else 0)
            cases += [(k, n) for n in range(len(self.grasps(part))) if not table_bad >> n & 1]
        suspects: list[str] = []
        for k, n in cases:
            if not any(self._known_blocked(part, j, k, n) for j in suspects):
                hit = next((j for j in others if self._grip_blocked(part, j, k, n)), None)
                if hit is not None:
                    suspects.append(hit)
        return [frozenset(j for j in suspects if self._grip_blocked(part, j, k, n))
                for k, n in cases]

    def _known_blocked(self, part: str, other: str, k: int, n: int) -> bool:
        known, bad = self._grip_mask.get((part, other, k), (0, 0))
        return bool((known & bad) >> n & 1)

    # ----- stability ------------------------------------------------------------------

    def body(self, part: str) -> Body:
        if part not in self._bodies:
            mesh = self.v.assembly.parts[part].mesh
            solid = mesh if mesh.is_watertight else mesh.convex_hull
            volume = abs(float(solid.volume))
            self._bodies[part] = Body(self.config.density * volume,
                                      np.asarray(solid.center_mass, dtype=float))
        return self._bodies[part]

    def patches(self, a: str, b: str) -> list[ContactPatch]:
        key = frozenset((a, b))
        if key not in self._patches:
            reach = 2 * self.v.contact_tolerance + self.v.contact(a, b)[1]
            found = []
            for on, by in ((a, b), (b, a)):
                g_on, g_by = self.v.parts.geometry(on), self.v.parts.geometry(by)
                patch = contact_patch(on, by, g_on.samples, g_by.samples,
                                      cKDTree(g_by.samples.points), reach)
                if patch is not None:
                    found.append(patch)
            self._patches[key] = found
        return self._patches[key]

    def fastened(self, a: str, b: str) -> bool:
        """Joined so that the pair takes any wrench: it starts interpenetrating, or a screw of
        one about the other was found (a tightened thread)."""
        if self.v.contact(a, b)[1] > FASTEN_SHARE * self.v.penetration_tolerance:
            return True
        for i in (a, b):
            self.v.relation.motions(i)  # the screw search runs with the motions
        return any(j in self.v.relation.screw_partners(i) for i, j in ((a, b), (b, a)))

    def model(self, parts: frozenset[str], orientation: Orientation) -> StabilityModel:
        """The orientation's stability model, holding every body and touching pair of ``parts``."""
        model = self._models.get(orientation.up)
        if model is None:
            origin = np.asarray(self.v.assembly.bounds, dtype=float).mean(axis=0)
            model = StabilityModel(orientation.gravity, self.config.friction,
                                   self.v.assembly.diagonal, origin)
            self._models[orientation.up] = model
        for p in parts:
            if p not in model.bodies:
                model.add_body(p, self.body(p))
        for a in parts:
            if a not in self._partners:
                self._partners[a] = self.v.parts.partners(a)
            for b in self._partners[a]:
                if b in parts and not model.knows(a, b):
                    fastened = self.fastened(a, b)
                    model.add_pair(a, b, [] if fastened else self.patches(a, b), fastened)
        return model

    def stability(self, parts: frozenset[str], base: str,
                  orientation: Orientation) -> tuple[tuple[str, ...] | None, frozenset[str]]:
        """(parts to hold, or None when even ``holders`` held parts do not suffice; the parts
        that would move unheld)."""
        key = (orientation.up, base, parts)
        if key in self._stable:
            return self._stable[key]
        started = time.perf_counter()
        self.stability_checks += 1
        model = self.model(parts, orientation)
        moving = model.unstable_parts(parts, {base})
        if not moving:
            result: tuple[tuple[str, ...] | None, frozenset[str]] = ((), frozenset())
        else:
            others = sorted(parts - {base} - moving, key=natural_key)
            candidates = sorted(moving, key=natural_key) + others
            held = model.smallest_holding_set(parts, {base}, candidates, self.config.holders)
            result = (held, moving)
        self._stable[key] = result
        self.stability_seconds += time.perf_counter() - started
        return result
