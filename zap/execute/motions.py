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
#: OMPL's collision-check resolution while it searches, as a fraction of the joint space's
#: extent (about 0.06 rad per check: coarse, so that RRT-Connect stays fast).
CHECK_RESOLUTION = 0.002
#: Largest joint change (rad) between two checked states of a move once it is planned,
#: here and in the rehearsal alike. At the UR5e's reach 0.01 rad at the shoulder moves the
#: tool about 8 mm (0.005 rad doubled the motion planning of a regrasp-heavy kit); OMPL's
#: search step moves it about 5 cm, through which a long carried part can sweep into the
#: product just before the pre-insertion pose.
JOINT_STEP = 0.01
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
                    allowed: set[frozenset[str]], step: float = JOINT_STEP) -> tuple[int, list] | None:
    """Index of the first sample at or before which the move collides, and the contacts there,
    or None when the whole move is free.

    The move is checked at every sample and between samples every ``step`` rad of joint
    travel (the rehearsal replays it at least that finely: a contact between two samples
    of a Cartesian move counts as one at them). A coarse pass over every :data:`COARSE`-th
    point goes first, so that a colliding move (most branches tried) is refused after a few
    checks, and only the points before the coarse hit are then searched for the first one."""
    points: list[np.ndarray] = []
    owner: list[int] = []  # the sample each point leads up to
    for k, q in enumerate(samples):
        if k:
            a = samples[k - 1]
            n = max(1, int(np.ceil(np.abs(q - a).max() / step)))
            points += [a + (q - a) * (f / n) for f in range(1, n)]
            owner += [k] * (n - 1)
        points.append(q)
        owner.append(k)

    def hits_at(i: int) -> list:
        return state.collisions(points[i], width, carry, allowed, first=True)

    end = next((i for i in range(0, len(points), COARSE) if hits_at(i)), None)
    for i in range(len(points) if end is None else end + 1):
        if i % COARSE == 0 and i != end:
            continue  # free in the coarse pass
        if hits_at(i):
            return owner[i], state.collisions(points[i], width, carry, allowed)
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
    if first_collision(state, densify(np.array([q0, q1])), width, carry, allowed) is None:
        return Transfer(np.array([q0, q1]), time.perf_counter() - started)
    _seed_once(seed)
    # Search coarse, then check the simplified path at JOINT_STEP; where a contact hides
    # between the coarse checks, search once more at JOINT_STEP (lazy validation).
    hit = None
    for fine in (False, True):
        verts = _rrt_connect(state, q0, q1, width, carry, allowed, limits, timeout, fine)
        if verts is None:
            return Transfer(None, time.perf_counter() - started,
                            f"no collision-free transfer in {timeout:.0f} s")
        hit = first_collision(state, densify(verts), width, carry, allowed)
        if hit is None:
            return Transfer(verts, time.perf_counter() - started)
    return Transfer(None, time.perf_counter() - started,
                    f"the transfer's path collides between its checked states: {format_contacts(hit[1])}")


def _rrt_connect(state: CellState, q0: np.ndarray, q1: np.ndarray, width: float, carry: Carry | None,
                 allowed: set[frozenset[str]], limits: robot.ArmLimits, timeout: float,
                 fine: bool) -> np.ndarray | None:
    """RRT-Connect's shortcut path (its vertices), checked at CHECK_RESOLUTION or, ``fine``,
    at JOINT_STEP; None when it finds none in ``timeout``."""
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for k in range(6):
        bounds.setLow(k, float(limits.lower[k]))
        bounds.setHigh(k, float(limits.upper[k]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(
        lambda s: state.valid(np.array([s[i] for i in range(6)]), width, carry, allowed))
    resolution = JOINT_STEP / space.getMaximumExtent() if fine else CHECK_RESOLUTION
    setup.getSpaceInformation().setStateValidityCheckingResolution(resolution)
    start, goal = space.allocState(), space.allocState()
    for k in range(6):
        start[k], goal[k] = float(q0[k]), float(q1[k])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    if not setup.solve(timeout) or not setup.haveExactSolutionPath():
        return None
    setup.simplifySolution(1.0)
    path = setup.getSolutionPath()
    return np.array([[path.getState(i)[k] for k in range(6)] for i in range(path.getStateCount())])


def densify(vertices: np.ndarray, step: float = JOINT_STEP) -> np.ndarray:
    """The joint path through ``vertices`` with no joint changing more than ``step`` between rows."""
    out = [vertices[:1]]
    for a, b in zip(vertices[:-1], vertices[1:], strict=True):
        n = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        out.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(out)


_SEEDED: list[int] = []


def _seed_once(seed: int) -> None:
    """OMPL takes one global seed, before its first sampler exists: runs are repeatable."""
    if not _SEEDED:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(seed)
        _SEEDED.append(seed)


def format_contacts(hits: list[tuple[str, str, float]]) -> str:
    seen = {}
    for a, b, d in hits:
        key = " / ".join(sorted((a, b)))
        seen[key] = max(seen.get(key, 0.0), d)
    return ", ".join(f"{k} ({v * 1e3:.1f} mm)" for k, v in seen.items())


