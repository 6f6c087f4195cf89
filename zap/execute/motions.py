"""Collision-checked arm motions in the cell: Cartesian moves by IK tracking, transfers by OMPL.

A *state* of the cell is the arm's joints, the gripper's opening and, when a part is
grasped, that part riding on the TCP. A contact is *unexpected* unless its pair of
labels (:meth:`zap.execute.cell.CellModel.label`) is allowed for the motion at hand
(the gripper touching the grasped part, the part touching its mates while it is
inserted); contacts between things the robot does not move are the scene's own and
are not judged here. Touches within :data:`TOUCH` are contact, not collision.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from zap.execute import robot
from zap.execute.cell import CellModel

#: Penetration (m) below which two convex pieces count as touching, not colliding.
TOUCH = 0.001
#: Largest joint change (rad) between two samples of a Cartesian move: more is a branch switch.
MAX_JOINT_STEP = 0.35
#: OMPL's collision-check resolution, as a fraction of the joint space's extent.
CHECK_RESOLUTION = 0.002
#: Largest joint change (rad) between two checked states of a straight joint move.
JOINT_STEP = 0.02
#: Stride of the coarse pass over a move's samples (:func:`first_collision`).
COARSE = 8


def pair(a: str, b: str) -> frozenset[str]:
    return frozenset((a, b))


@dataclass
class Carry:
    """The grasped part and its pose relative to the TCP (inverse of the grasp's TCP-in-part)."""

    part: str
    part_in_tcp: np.ndarray


class CellState:
    """Checks arm configurations against the cell, with or without a carried part."""

    def __init__(self, cell: CellModel, mount: np.ndarray):
        self.cell = cell
        self.mount = mount
        self.checks = 0
        self._carried: str | None = None
        cell.world_collides_with(None)  # only contacts with what moves are judged

    def collisions(self, q: np.ndarray, width: float, carry: Carry | None,
                   allowed: set[frozenset[str]], depth: float = TOUCH,
                   first: bool = False) -> list[tuple[str, str, float]]:
        """Unexpected contacts at ``q`` (all of them, or the first found when ``first``)."""
        self.checks += 1
        self.cell.set_arm(q)
        self.cell.set_gripper(width)
        moving = {"robot", "gripper"}
        carried = None if carry is None else carry.part
        if carried != self._carried:
            self.cell.world_collides_with(carried)
            self._carried = carried
        if carry is not None:
            self.cell.set_part(carry.part, robot.tcp_pose(q, self.mount) @ carry.part_in_tcp)
            moving.add(f"part:{carry.part}")
        return self.cell.contacts(depth, lambda a, b: (a in moving or b in moving)
                                  and pair(a, b) not in allowed, first)

    def valid(self, q: np.ndarray, width: float, carry: Carry | None, allowed: set[frozenset[str]]) -> bool:
        return not self.collisions(q, width, carry, allowed, first=True)


def track(poses: list[np.ndarray], mount: np.ndarray, q_start: np.ndarray) -> tuple[np.ndarray, int]:
    """Joint samples following TCP ``poses`` from ``q_start`` on one IK branch.

    Returns the samples reached and the index of the first pose that could not be
    reached continuously (``len(poses)`` when all were): past a joint limit (wrist 3 on
    a long screw) or a singularity the nearest solution jumps.
    """
    out = [q_start]
    for k, pose in enumerate(poses[1:], start=1):
        q = robot.nearest_solution(pose, mount, out[-1])
        if q is None or np.abs(q - out[-1]).max() > MAX_JOINT_STEP:
            return np.array(out), k
        out.append(q)
    return np.array(out), len(poses)


def first_collision(state: CellState, samples: np.ndarray, width: float, carry: Carry | None,
                    allowed: set[frozenset[str]], substeps: int = 1) -> tuple[int, list] | None:
    """Index and contacts of the first colliding sample (with ``substeps`` joint-space
    interpolants per interval), or None when the whole move is free.

    Every point is checked; a coarse pass over every :data:`COARSE`-th sample goes first,
    so that a colliding move (most branches tried) is refused after a few checks, and
    only the samples before the coarse hit are then searched for the first one."""
    points = [(k, f) for k in range(len(samples)) for f in range(substeps if k else 1)]

    def hits_at(k: int, f: int) -> list:
        q = samples[k] if f == 0 else samples[k - 1] + (samples[k] - samples[k - 1]) * f / substeps
        return state.collisions(q, width, carry, allowed, first=True)

    coarse = points[::COARSE]
    end = next((i * COARSE for i, p in enumerate(coarse) if hits_at(*p)), None)
    for i, p in enumerate(points if end is None else points[:end + 1]):
        if i % COARSE == 0 and i != end:
            continue  # free in the coarse pass
        if hits_at(*p):
            k, f = p
            q = samples[k] if f == 0 else samples[k - 1] + (samples[k] - samples[k - 1]) * f / substeps
            return k, state.collisions(q, width, carry, allowed)
    return None


@dataclass
class Transfer:
    vertices: np.ndarray | None
    seconds: float
    reason: str | None = None


def plan_transfer(state: CellState, q0: np.ndarray, q1: np.ndarray, width: float, carry: Carry | None,
                  allowed: set[frozenset[str]], limits: robot.ArmLimits = robot.ARM,
                  timeout: float = 10.0, seed: int = 1) -> Transfer:
    """A collision-free joint path from ``q0`` to ``q1`` (RRT-Connect, then shortcut)."""
    started = time.perf_counter()
    for name, q in (("start", q0), ("goal", q1)):
        hits = state.collisions(q, width, carry, allowed)
        if hits:
            return Transfer(None, time.perf_counter() - started,
                            f"transfer {name} collides: {format_contacts(hits)}")
    if state.valid(q0, width, carry, allowed) and _edge_free(state, q0, q1, width, carry, allowed):
        return Transfer(np.array([q0, q1]), time.perf_counter() - started)
    _seed_once(seed)
    verts, reason = None, f"no collision-free transfer in {timeout:.0f} s"
    for fine in (False, True):
        verts = _rrt_connect(state, q0, q1, width, carry, allowed, limits, timeout, fine)
        # the path's edges checked as a straight move is (every JOINT_STEP): OMPL's resolution is
        # 2.5 times coarser, and the rehearsal (25 samples a second) found a 1 mm self-contact
        # between its checks; a path that fails is planned again at the fine resolution
        if verts is None or all(_edge_free(state, a, b, width, carry, allowed)
                                for a, b in zip(verts[:-1], verts[1:], strict=True)):
            break
        verts, reason = None, "no transfer whose every edge is collision-free at the fine resolution"
    return Transfer(verts, time.perf_counter() - started, None if verts is not None else reason)


def _rrt_connect(state: CellState, q0: np.ndarray, q1: np.ndarray, width: float, carry: Carry | None,
                 allowed: set[frozenset[str]], limits: robot.ArmLimits, timeout: float,
                 fine: bool) -> np.ndarray | None:
    """RRT-Connect's shortcut path (vertices) or None; ``fine``: its motion checks every
    :data:`JOINT_STEP` rad instead of :data:`CHECK_RESOLUTION` of the space's extent."""
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for k in range(6):
        bounds.setLow(k, float(limits.lower[k]))
        bounds.setHigh(k, float(limits.upper[k]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(
        lambda s: state.valid(np.array([s[i] for i in range(6)]), width, carry, allowed))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(JOINT_STEP / space.getMaximumExtent() if fine
                                            else CHECK_RESOLUTION)
    start, goal = space.allocState(), space.allocState()
    for k in range(6):
        start[k], goal[k] = float(q0[k]), float(q1[k])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(info))
    solved = setup.solve(timeout)
    if not solved or not setup.haveExactSolutionPath():
        return None
    setup.simplifySolution(1.0)
    path = setup.getSolutionPath()
    return np.array([[path.getState(i)[k] for k in range(6)] for i in range(path.getStateCount())])


_SEEDED: list[int] = []


def _seed_once(seed: int) -> None:
    """OMPL takes one global seed, before its first sampler exists: runs are repeatable."""
    if not _SEEDED:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(seed)
        _SEEDED.append(seed)


def _edge_free(state: CellState, q0: np.ndarray, q1: np.ndarray, width: float, carry: Carry | None,
               allowed: set[frozenset[str]]) -> bool:
    n = max(2, int(np.ceil(np.abs(q1 - q0).max() / JOINT_STEP)) + 1)
    return all(state.valid(q0 + (q1 - q0) * f, width, carry, allowed) for f in np.linspace(0, 1, n))


def format_contacts(hits: list[tuple[str, str, float]]) -> str:
    seen = {}
    for a, b, d in hits:
        key = " / ".join(sorted((a, b)))
        seen[key] = max(seen.get(key, 0.0), d)
    return ", ".join(f"{k} ({v * 1e3:.1f} mm)" for k, v in seen.items())


