"""From plan steps to robot motions: pick, (regrasp), transfer, insert, release, per step.

For each step the insertion is solved first, because it is the most constrained:
the TCP poses of the plan's grasp along the verified path (dense, turning for a
screw) are tracked on one IK branch, starting from each IK solution of the
pre-insertion pose (or of the first path pose the arm reaches) in turn (nearest to
the arm's current joints first), until a branch follows the whole path without a
collision the motion does not allow. When wrist 3 reaches its limit in a screw
the gripper lets go, backs off, turns back a
full revolution and grasps again at the same place (a wrist regrasp). Then the pick:
the same grasp at the registered staging pose, checked with the gripper open (no
finger into the table or the part) along the approach. If the plan's grasp cannot be
used at the pick, the part is regrasped: set down on the regrasp spot in one or more
stable poses, each time by another grasp, until the plan's grasp is free on it (the
shortest chain in the regrasp graph, :mod:`zap.execute.regrasp`), and picked again.
Transfers between these are planned by OMPL with the part attached.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from functools import partial

import mujoco
import numpy as np
import trimesh

from zap.execute import robot
from zap.execute.cell import CellConfig, CellModel
from zap.execute.grasps import Grasp, candidate_grasps, grasps_from_above
from zap.execute.motions import (
    Carry,
    CellState,
    first_collision,
    format_contacts,
    pair,
    plan_transfer,
    track,
)
from zap.execute.plan_input import PlanStep
from zap.execute.regrasp import Broken, RegraspGraph, SetDown, find_chain, gripper_points
from zap.execute.symmetry import descriptions
from zap.execute.timing import time_movej, time_movel

HOME = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
#: Distance (m) the TCP keeps along the approach axis before a pick and after a release.
STANDOFF = 0.08
#: Lengths (m) of the straight lead-in onto the insertion path, longest tried first.
LEAD_IN = (0.05, 0.02)
#: Lift (m) straight up after a pick and before a set-down.
LIFT = 0.08
#: Contact depth (m) of the closed gripper on its part beyond the squeeze: fingers in the part.
PINCH_DEPTH = 0.004
#: Height (m) above the table the elbow and the wrists keep on a preferred IK branch.
ARM_CLEARANCE = 0.05
#: |wrist 3| (rad) beyond which a broken screw path is taken as wrist 3 at its limit.
WRIST_LIMIT_NEAR = 2 * np.pi - 0.6


@dataclass
class Segment:
    """One robot command: a joint move (``movej``), a Cartesian move (``movel``) or a gripper action."""

    kind: str
    label: str
    q: np.ndarray  # (N, 6) joint samples; one row for a gripper action
    t: np.ndarray  # (N,) times from the segment's start
    width: float  # gripper opening during the segment (m)
    carry: Carry | None = None
    allowed: set = field(default_factory=set)

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


GRIPPER_SECONDS = 0.8  # a 2F-85 closes its full stroke in about 0.6 s at full speed


@dataclass
class StepMotions:
    step: int
    part: str
    grasp: Grasp
    hold: tuple[str, ...]
    segments: list[Segment] = field(default_factory=list)
    pick_grasp: Grasp | None = None
    regrasps: list[str] = field(default_factory=list)
    set_downs: list[SetDown] = field(default_factory=list)  # a regrasp's chain through stable poses
    failure: str | None = None
    path_skipped: float = 0.0  # m of the verified path's far end out of reach, left to the transfer
    planning_seconds: float = 0.0
    transfer_seconds: float = 0.0

    @property
    def reachable(self) -> bool:
        return self.failure is None


class StepFailure(Exception):
    """A step cannot be executed; the message is the report's one line."""


class MotionPlanner:
    """Turns plan steps into segments, keeping the cell's state (which parts are where)."""

    def __init__(self, cell: CellModel, config: CellConfig, asm_pose: np.ndarray,
                 meshes: dict[str, trimesh.Trimesh], mates: set[frozenset[str]],
                 staging: dict[str, np.ndarray], transfer_timeout: float = 10.0,
                 replace_grasps: bool = False):
        self.cell = cell
        self.config = config
        self.mount = config.mount
        self.asm_pose = asm_pose
        self.meshes = meshes
        self.mates = mates
        self.state = CellState(cell, self.mount)
        self.poses = dict(staging)  # where each part is now (cell frame)
        self.q = HOME.copy()
        self.width = robot.GRIPPER.stroke
        self.transfer_timeout = transfer_timeout
        self.replace_grasps = replace_grasps  # try other grasps when the plan's cannot insert
        self.transfer_seconds = 0.0  # OMPL time so far, all steps
        self.place_failure = "no IK solution at the set-down pose"
        self._arm_bodies = [cell.model.body(f"arm/{b}").id
                            for b in ("forearm_link", "wrist_1_link", "wrist_2_link")]

    # ----- scene -------------------------------------------------------------------------

    def _apply_poses(self) -> None:
        for pid, pose in self.poses.items():
            self.cell.set_part(pid, pose)

    def _allowed_mates(self, part: str) -> set[frozenset[str]]:
        return {pair(f"part:{a}", f"part:{b}") for a, b in (tuple(m) for m in self.mates) if part in (a, b)}

    # ----- primitives --------------------------------------------------------------------

    def _line(self, poses: list[np.ndarray], q0: np.ndarray, label: str, width: float,
              carry: Carry | None, allowed: set) -> Segment:
        samples, reached = track(poses, self.mount, q0)
        if reached < len(poses):
            raise StepFailure(f"{label}: no continuous IK solution past sample {reached} of {len(poses)}")
        hit = first_collision(self.state, samples, width, carry, allowed)
        if hit is not None:
            raise StepFailure(f"{label}: collision {format_contacts(hit[1])}")
        tool = np.array([p[:3, 3] for p in poses])
        return Segment("movel", label, samples, time_movel(samples, tool), width, carry, allowed)

    @staticmethod
    def _reversed(seg: Segment) -> Segment:
        return Segment(seg.kind, seg.label, seg.q[::-1].copy(), seg.t[-1] - seg.t[::-1], seg.width,
                       seg.carry, seg.allowed)

    def _transfer(self, q0: np.ndarray, q1: np.ndarray, label: str, width: float,
                  carry: Carry | None, allowed: set) -> Segment:
        result = plan_transfer(self.state, q0, q1, width, carry, allowed, timeout=self.transfer_timeout)
        self.transfer_seconds += result.seconds
        if result.vertices is None:
            raise StepFailure(f"{label}: {result.reason}")
        return Segment("movej", label, result.vertices, time_movej(result.vertices), width, carry, allowed)

    @staticmethod
    def _gripper(label: str, q: np.ndarray, width: float, carry: Carry | None = None,
                 allowed: set | None = None) -> Segment:
        return Segment("gripper", label, q[None, :], np.array([GRIPPER_SECONDS]), width, carry,
                       allowed or set())

    def _ik_candidates(self, tcp: np.ndarray, q_ref: np.ndarray) -> list[np.ndarray]:
        """IK branches at ``tcp``: those that keep the arm clear first (no elbow, wrist 1 or
        wrist 2 lower than :data:`ARM_CLEARANCE` above the table, elbow above wrist 1), then
        the nearest to ``q_ref``. Why: a branch with the elbow or the wrist down may reach
        the pose but sweeps the forearm through the table or the fixture on the way."""
        sols = robot.ik_solutions(tcp, self.mount, q_ref)
        sols.sort(key=lambda q: (*self._posture(q), float(np.abs(q - q_ref).max())))
        return sols

    def _posture(self, q: np.ndarray) -> tuple[bool, bool]:
        """(a joint lower than ARM_CLEARANCE, the elbow below wrist 1) for joints ``q``."""
        self.cell.set_arm(q)
        mujoco.mj_kinematics(self.cell.model, self.cell.data)
        elbow, wrist1, wrist2 = (float(self.cell.data.xpos[b][2]) for b in self._arm_bodies)
        return min(elbow, wrist1, wrist2) < ARM_CLEARANCE, elbow < wrist1

    @staticmethod
    def _offset(tcp: np.ndarray, along: np.ndarray, distance: float, n: int = 8) -> list[np.ndarray]:
        out = []
        for f in np.linspace(0.0, 1.0, n + 1):
            p = tcp.copy()
            p[:3, 3] = tcp[:3, 3] + along * distance * f
            out.append(p)
        return out

    # ----- pick and place ----------------------------------------------------------------

    def _pick(self, part: str, grasp: Grasp, label: str) -> tuple[list[Segment], np.ndarray] | str:
        """Segments from the arm's current joints to the part lifted in ``grasp``, or why not.

        A symmetric part is tried in each equivalent description of where it lies
        (:mod:`zap.execute.symmetry`), the one in which ``grasp`` comes most from above
        first; the one picked becomes the part's pose, so that it rides in the gripper
        with the grasp's offset and reaches the verified path in the frame it was planned in."""
        lying = self.poses[part]
        first_why = ""
        for pose in descriptions(self.meshes[part], lying, grasp):
            self.poses[part] = pose
            picked = self._pick_at(part, grasp, label)
            if not isinstance(picked, str):
                return picked
            first_why = first_why or picked
        self.poses[part] = lying
        self._apply_poses()
        return first_why

    def _pick_at(self, part: str, grasp: Grasp, label: str) -> tuple[list[Segment], np.ndarray] | str:
        """:meth:`_pick` with the part's pose as it is described now."""
        self._apply_poses()
        tcp = self.poses[part] @ grasp.tcp_in_part()
        back = -tcp[:3, 2]
        failures: list[tuple[int, str]] = [(0, "no IK solution")]
        for q_pick in self._ik_candidates(tcp, self.q):
            hits = self.state.collisions(q_pick, grasp.open_width, None, set())
            if hits:
                failures.append((1, f"the open gripper collides at the pick: {format_contacts(hits)}"))
                continue
            # closed, the pads squeeze the part by SQUEEZE; deeper means fingers cutting into
            # it; closing moves the pads along the approach, so they must stay out of the rest
            held = {pair("gripper", f"part:{part}")}
            hits = self.state.collisions(q_pick, grasp.closed_width, None, held)
            if hits:
                failures.append((1, f"the closed gripper collides at the pick: {format_contacts(hits)}"))
                continue
            hits = self.state.collisions(q_pick, grasp.closed_width, None, set(), depth=PINCH_DEPTH)
            if hits:
                failures.append((1, f"the closed fingers cut into the part: {format_contacts(hits)}"))
                continue
            carry = Carry(part, np.linalg.inv(grasp.tcp_in_part()))
            try:
                approach = self._reversed(self._line(self._offset(tcp, back, STANDOFF), q_pick,
                                                     f"{label} approach", grasp.open_width, None, set()))
                grip_allowed = {pair("gripper", f"part:{part}")}
                lift_allowed = grip_allowed | {pair(f"part:{part}", "table")}
                up = np.array([0.0, 0.0, 1.0])
                lift = self._line(self._offset(tcp, up, LIFT), q_pick, f"{label} lift",
                                  grasp.closed_width, carry, lift_allowed)
            except StepFailure as exc:
                failures.append((2, str(exc)))
                continue
            transfer = self._transfer_to(approach.q[0], f"{label} transfer to pick", grasp.open_width)
            if isinstance(transfer, str):
                failures.append((3, transfer))
                continue
            close = self._gripper(f"{label} close", q_pick, grasp.closed_width, None,
                                  {pair("gripper", f"part:{part}")})
            return [*transfer, approach, close, lift], lift.q[-1]
        return max(failures, key=lambda f: f[0])[1]

    def _transfer_to(self, q_goal: np.ndarray, label: str, width: float) -> list[Segment] | str:
        self._apply_poses()  # a carried-part check may have moved a part in the model
        result = plan_transfer(self.state, self.q, q_goal, self.width, None, set(),
                               timeout=self.transfer_timeout)
        self.transfer_seconds += result.seconds
        if result.vertices is None:
            return f"{label}: {result.reason}"
        segs = [Segment("movej", label, result.vertices, time_movej(result.vertices), self.width)]
        if abs(width - self.width) > 1e-6:
            segs.append(self._gripper(f"{label}: open", q_goal, width))
        return segs

    # ----- one plan step -----------------------------------------------------------------

    def plan_step(self, step: PlanStep) -> StepMotions:
        started, ompl_before = time.perf_counter(), self.transfer_seconds
        motions = StepMotions(step.step, step.part, step.grasp, step.hold)
        try:
            self._plan_step(step, motions)
        except StepFailure as exc:
            motions.failure = str(exc)
        motions.planning_seconds = time.perf_counter() - started
        motions.transfer_seconds = self.transfer_seconds - ompl_before
        return motions

    def _plan_step(self, step: PlanStep, motions: StepMotions) -> None:
        part = step.part
        label = f"step {step.step} (part {part})"
        final = self.asm_pose
        part_poses = [final @ off for off in step.insertion_offsets()]
        insert_allowed = {pair("gripper", f"part:{part}")} | self._allowed_mates(part)
        # 1. the insertion: one IK branch along the whole path, split at wrist regrasps
        staged = self.poses.pop(part)
        self._apply_poses()
        grasps = [step.grasp]
        if self.replace_grasps:
            # the plan's grasp first, then those that pick the part as it lies, then the
            # other candidates nearest the plan's approach
            others = candidate_grasps(self.meshes[part])
            others.sort(key=lambda g: -float(np.dot(g.approach, step.grasp.approach)))
            hull = partial(gripper_points, self.cell)
            grasps += grasps_from_above(self.meshes[part], staged, hull) + others
        first_why, segs = "", None
        for grasp in grasps:
            tcp_path = [p @ grasp.tcp_in_part() for p in part_poses]
            carry = Carry(part, np.linalg.inv(grasp.tcp_in_part()))
            self.poses.pop(part, None)
            self._apply_poses()
            entry = self._path_entry(tcp_path)
            if entry is None:
                first_why = first_why or (f"{label}: no IK solution at the pre-insertion pose nor anywhere "
                                          f"along the insertion path (out of the arm's reach?)")
                continue
            insertion, why = self._insertion(tcp_path[entry:], part_poses[entry:], grasp, carry,
                                             insert_allowed, label)
            if insertion is None:
                first_why = first_why or why
                continue
            # 2. the pick with this grasp, else (the plan's grasp) a regrasp through a stable pose
            self.poses[part] = staged
            picked = self._pick(part, grasp, f"{label} pick")
            if not isinstance(picked, str):
                segs = picked[0]
                break
            if grasp is step.grasp:
                try:
                    segs = self._regrasp(part, grasp, label, picked, motions)
                    break
                except StepFailure as exc:
                    first_why = first_why or str(exc)
                    if not self.replace_grasps:
                        raise
            first_why = first_why or picked
        if segs is None:
            raise StepFailure(first_why)
        if grasp is not step.grasp:
            motions.grasp = grasp
            motions.regrasps.append(f"the plan's grasp was replaced ({first_why})")
        motions.path_skipped = float(np.linalg.norm(part_poses[entry][:3, 3] - part_poses[0][:3, 3]))
        q_pre = insertion[0].q[0]
        motions.pick_grasp = motions.pick_grasp or grasp
        q_lifted = segs[-1].q[-1]
        # 3. transfer with the part to the insertion's first pose
        self.poses.pop(part)
        self._apply_poses()
        transfer = self._transfer(q_lifted, q_pre, f"{label} transfer", grasp.closed_width, carry,
                                  {pair("gripper", f"part:{part}")})
        # 4. release and back off along the approach
        q_end = insertion[-1].q[-1]
        self.poses[part] = part_poses[-1]
        self._apply_poses()
        # the part rests in its assembled pose against its mates while the fingers open, as
        # at the end of the insertion (a closed hole fit overlaps as convex pieces there)
        release = self._gripper(f"{label} release", q_end, grasp.open_width, None, insert_allowed)
        retreat = self._line(self._offset(tcp_path[-1], -tcp_path[-1][:3, 2], STANDOFF), q_end,
                             f"{label} retreat", grasp.open_width, None, {pair("gripper", f"part:{part}")})
        motions.segments.extend([*segs, transfer, *insertion, release, retreat])
        self.q = retreat.q[-1]
        self.width = grasp.open_width

    def _path_entry(self, tcp_path: list[np.ndarray]) -> int | None:
        """Index of the first TCP pose of the insertion the arm reaches (0: the pre-insertion
        pose), or None when it reaches none. Why: the verified path starts where the part is
        clear of the product's bounding box, which above a tall product (furniture, 0.4-1 m)
        is beyond the UR5e's reach; the path's far end is free space, so the collision-checked
        transfer carries the part to the first pose in reach instead, and the insertion follows
        the verified path from there."""
        return next((k for k, tcp in enumerate(tcp_path) if robot.ik_solutions(tcp, self.mount)), None)

    def _insertion(self, tcp_path: list[np.ndarray], part_poses: list[np.ndarray], grasp: Grasp,
                   carry: Carry, allowed: set, label: str) -> tuple[list[Segment] | None, str]:
        branches = self._ik_candidates(tcp_path[0], self.q)
        failures: list[str] = []
        for q0 in branches:
            segs: list[Segment] = []
            start, q = 0, q0
            try:
                while True:
                    samples, reached = track(tcp_path[start:], self.mount, q)
                    hit = first_collision(self.state, samples, grasp.closed_width, carry, allowed)
                    if hit is not None:
                        raise StepFailure(f"{label} insertion: collision {format_contacts(hit[1])}")
                    tool = np.array([p[:3, 3] for p in tcp_path[start:start + len(samples)]])
                    segs.append(Segment("movel", f"{label} insert", samples, time_movel(samples, tool),
                                        grasp.closed_width, carry, allowed))
                    end = start + reached
                    if end >= len(tcp_path):
                        lead_in = self._lead_in(tcp_path[0], part_poses, q0, grasp, carry, label)
                        return [*lead_in, *segs], ""
                    if reached < 2 or abs(samples[-1][5]) < WRIST_LIMIT_NEAR:
                        raise StepFailure(f"{label} insertion: the IK branch breaks at sample {end} of "
                                          f"{len(tcp_path)} (singularity or joint limit)")
                    segs.extend(self._wrist_regrasp(tcp_path[end - 1], samples[-1], part_poses[end - 1],
                                                    grasp, carry, label))
                    start, q = end - 1, segs[-1].q[-1]
            except StepFailure as exc:
                failures.append(str(exc).removeprefix(f"{label} insertion: "))
            finally:
                self.cell.set_part(carry.part, part_poses[-1])
        if len(failures) == 1:
            return None, f"{label} insertion: {failures[0]}"
        counted = "; ".join(f"{n} x {why}" if n > 1 else why
                            for why, n in Counter(failures).most_common(3))
        into_table = all("robot / table" in f for f in failures)
        hint = "" if not into_table else (
            " -- the arm goes into the table on every branch: this grasp and path need "
            "another grasp (--replace-grasps) or the fixture elsewhere (--fixture-xy)")
        return None, f"{label} insertion: none of the {len(failures)} IK branches works ({counted}){hint}"

    def _lead_in(self, tcp: np.ndarray, part_poses: list[np.ndarray], q: np.ndarray, grasp: Grasp,
                 carry: Carry, label: str) -> list[Segment]:
        """A straight move of the part onto the path's start along the path's first direction
        (the longest of :data:`LEAD_IN` that is free and on ``q``'s branch), or none.

        Why: the transfer is a joint move, and its last stretch swings the part sideways
        onto the pre-insertion pose, often no more than a few millimetres from the product;
        a robot lines a part up with its hole from further back, as the pick's approach does."""
        if len(part_poses) < 2:
            return []
        away = part_poses[0][:3, 3] - part_poses[1][:3, 3]
        if np.linalg.norm(away) < 1e-9:
            return []
        away /= np.linalg.norm(away)
        gripped = {pair("gripper", f"part:{carry.part}")}
        for distance in LEAD_IN:
            try:
                line = self._line(self._offset(tcp, away, distance), q, f"{label} lead-in",
                                  grasp.closed_width, carry, gripped)
            except StepFailure:
                continue
            return [self._reversed(line)]
        return []

    def _wrist_regrasp(self, tcp: np.ndarray, q: np.ndarray, part_pose: np.ndarray, grasp: Grasp,
                       carry: Carry, label: str) -> list[Segment]:
        """Let go mid-screw, back off, turn wrist 3 back a revolution, grasp again."""
        saved = self.poses.get(carry.part)
        self.poses[carry.part] = part_pose
        self._apply_poses()
        free = {pair("gripper", f"part:{carry.part}")}
        back = self._offset(tcp, -tcp[:3, 2], 0.03, n=4)
        try:
            out = self._line(back, q, f"{label} wrist regrasp: back off", grasp.open_width, None, free)
            q_back = out.q[-1].copy()
            turned = q_back.copy()
            turned[5] += -2 * np.pi if q_back[5] > 0 else 2 * np.pi
            if not robot.ARM.within(turned):
                raise StepFailure(f"{label}: wrist 3 cannot turn back within its limits")
            turn = Segment("movej", f"{label} wrist regrasp: turn back", np.array([q_back, turned]),
                           time_movej(np.array([q_back, turned])), grasp.open_width, None, free)
            hit = first_collision(self.state, turn.q, grasp.open_width, None, free)
            if hit is not None:
                raise StepFailure(f"{label} wrist regrasp: collision {format_contacts(hit[1])}")
            again = self._line(back[::-1], turned, f"{label} wrist regrasp: approach", grasp.open_width,
                               None, free)
        finally:
            if saved is None:
                self.poses.pop(carry.part, None)
            else:
                self.poses[carry.part] = saved
        return [self._gripper(f"{label} wrist regrasp: open", q, grasp.open_width, None, free),
                out, turn, again, self._gripper(f"{label} wrist regrasp: close", again.q[-1],
                                                grasp.closed_width, None, free)]

    # ----- regrasp through stable poses (zap.execute.regrasp) ------------------------------

    def regrasp_graph(self, part: str, grasp: Grasp) -> RegraspGraph:
        """The regrasp graph of ``part`` lying where it is now, toward the plan's ``grasp``."""
        staged = self.poses[part]

        def blocked(pose: np.ndarray, g: Grasp) -> str:
            self.poses[part] = pose
            self._apply_poses()
            try:
                return self._grasp_blocked(pose, g)
            finally:
                self.poses[part] = staged

        return RegraspGraph(self.meshes[part], staged, np.array([*self.config.regrasp_xy, 0.0]), grasp,
                            blocked, lambda width: gripper_points(self.cell, width))

    def _regrasp(self, part: str, grasp: Grasp, label: str, why: str,
                 motions: StepMotions) -> list[Segment]:
        staged = self.poses[part]
        graph = self.regrasp_graph(part, grasp)
        found = find_chain(graph, lambda chain: self._carry_out(part, grasp, chain, label))
        self.poses[part] = staged
        self._apply_poses()
        if isinstance(found, str):
            raise StepFailure(f"{label}: {why}; and no regrasp through stable poses works: {found}")
        chain, segs = found
        self.poses[part] = chain[-1].part_pose
        motions.pick_grasp = chain[0].grasp
        motions.set_downs = chain
        motions.regrasps.append(f"the plan's grasp cannot pick the staged part ({why}); set down "
                                f"{len(chain)} time(s), in stable pose "
                                f"{', '.join(map(str, chain))}, then picked by the plan's grasp")
        return segs

    def _carry_out(self, part: str, grasp: Grasp, chain: list[SetDown], label: str) -> list[Segment] | Broken:
        """The motions of a regrasp chain, then the pick by the plan's grasp; on a failure the
        planner's state is restored and the broken link returned."""
        saved = self.q.copy(), self.width, self.poses[part]
        segs: list[Segment] = []

        def broken(link: int, stage: str, reason: str) -> Broken:
            self.q, self.width, self.poses[part] = saved[0], saved[1], saved[2]
            return Broken(link, stage, reason)

        for k, down in enumerate(chain):
            picked = self._pick(part, down.grasp, f"{label} regrasp {k + 1} pick")
            if isinstance(picked, str):
                return broken(k, "pick", picked)
            placed = self._place(part, down.grasp, down.part_pose, picked[1],
                                 f"{label} regrasp {k + 1} set-down")
            if placed is None:
                return broken(k, "set-down", self.place_failure)
            segs += [*picked[0], *placed]
            self.q, self.width = placed[-1].q[-1], down.grasp.open_width
            self.poses[part] = down.part_pose
        final = self._pick(part, grasp, f"{label} pick after regrasp")
        if isinstance(final, str):
            return broken(len(chain), "pick", final)
        return [*segs, *final[0]]

    def _grasp_blocked(self, part_pose: np.ndarray, grasp: Grasp) -> str:
        """Why the open gripper cannot stand at ``grasp`` on a part at ``part_pose`` ('' if it can)."""
        tcp = part_pose @ grasp.tcp_in_part()
        sols = self._ik_candidates(tcp, self.q)
        if not sols:
            return "out of reach"
        hits = []
        for q in sols:
            hits = self.state.collisions(q, grasp.open_width, None, set())
            if not hits:
                return ""
            if any("gripper" in (a, b) and "robot" not in (a, b) for a, b, _ in hits):
                break  # the gripper stands at the same pose on every branch: it collides on all
        return format_contacts(hits)

    def _place(self, part: str, grasp: Grasp, down: np.ndarray, q_lift: np.ndarray,
               label: str) -> list[Segment] | None:
        carry = Carry(part, np.linalg.inv(grasp.tcp_in_part()))
        self.poses.pop(part)
        self._apply_poses()
        tcp = down @ grasp.tcp_in_part()
        allowed = {pair("gripper", f"part:{part}"), pair(f"part:{part}", "table")}
        try:
            for q_down in self._ik_candidates(tcp, q_lift):
                above = self._offset(tcp, np.array([0.0, 0.0, 1.0]), LIFT)
                try:
                    lower = self._reversed(self._line(above, q_down, f"{label} lower", grasp.closed_width,
                                                      carry, allowed))
                    transfer = self._transfer(q_lift, lower.q[0], f"{label} transfer", grasp.closed_width,
                                              carry, {pair("gripper", f"part:{part}")})
                    self.poses[part] = down
                    self._apply_poses()
                    back = self._line(self._offset(tcp, -tcp[:3, 2], STANDOFF), lower.q[-1],
                                      f"{label} retreat", grasp.open_width, None,
                                      {pair("gripper", f"part:{part}")})
                except StepFailure as exc:
                    self.place_failure = str(exc)
                    self.poses.pop(part, None)
                    self._apply_poses()
                    continue
                release = self._gripper(f"{label} release", lower.q[-1], grasp.open_width, None,
                                        {pair("gripper", f"part:{part}")})
                return [transfer, lower, release, back]
            return None
        finally:
            self.poses.setdefault(part, down)
