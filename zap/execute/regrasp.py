"""Regrasp through stable poses: the regrasp graph and the shortest chain of set-downs in it.

When the plan's grasp cannot pick a part as it lies in the staging area (a lamp base
staged upright, gripped by the plan from its underside), the part is set down at the
regrasp spot in other stable poses until the plan's grasp can pick it. This is the
classic regrasp graph (Tournassoud, Lozano-Pérez and Mazer, 1987): its nodes are the
part's stable poses at the spot plus its staged pose; an edge ``u -> v`` is a grasp that
is free on the part at ``u`` (to pick it) and at ``v`` (to set it down), the part riding
rigidly in the gripper in between; the goal is a pose in which the plan's grasp is
free. Breadth-first search gives the shortest chain (fewest set-downs, at most
:data:`MAX_SET_DOWNS`); a lamp base must be turned over, which no single grasp of it
does, so it needs two.

Edges are tested cheapest first: a grasp whose gripper, open or closed, reaches below the
table top at a pose is dropped by a vector test on the gripper's collision hulls; only the rest go
to the cell's IK and collision check. The motions of a chain (OMPL transfers, approach
and lift lines) are only planned for the chain the search returns; when one of its
links cannot be carried out, that link is removed from the graph and the search runs
again (lazy evaluation, :data:`MAX_CHAINS` chains at most), so the expensive motion
planning is spent on few chains.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from zap.execute.cell import CellModel
from zap.execute.grasps import Grasp, candidate_grasps, grasps_from_above
from zap.execute.motions import TOUCH
from zap.execute.symmetry import descriptions, symmetries

#: Set-downs a chain may make before the plan's grasp picks the part.
MAX_SET_DOWNS = 3
#: Chains whose motions are planned before the regrasp gives up.
MAX_CHAINS = 12
#: Stable poses that are nodes of the graph: the most probable, and those in which the plan's
#: grasp comes most from above.
STABLE_POSES, GOAL_POSES = 12, 4
#: Height (m) above the table of a set-down part's lowest point (it is released, then rests).
SET_DOWN_GAP = 0.0005
#: Turns (degrees) about the vertical of each stable pose at the spot: which way a grasp faces
#: the arm decides whether the arm reaches it without folding into itself.
YAWS = (0.0, 90.0, 180.0, 270.0)


@dataclass(frozen=True)
class SetDown:
    """One link of a chain: the part carried by ``grasp`` and set down at ``part_pose`` (cell
    frame), in stable pose ``pose`` (1-based, in the order of :func:`stable_poses`) turned by
    ``yaw`` degrees about the vertical."""

    pose: int
    yaw: float
    part_pose: np.ndarray
    grasp: Grasp

    def to_json(self) -> dict:
        return {"stable_pose": self.pose, "yaw_deg": self.yaw,
                "part_pose": np.round(self.part_pose, 6).tolist(), "grasp": self.grasp.to_json()}

    def __str__(self) -> str:
        return f"{self.pose}" + (f" (turned {self.yaw:.0f}°)" if self.yaw else "")


@dataclass(frozen=True)
class Broken:
    """Why a chain could not be carried out: its link ``link`` (0-based; ``len(chain)`` is the
    final pick by the plan's grasp) failed at its ``stage`` ("pick" or "set-down")."""

    link: int
    stage: str
    reason: str


def stable_poses(mesh: trimesh.Trimesh, spot: np.ndarray, approach: np.ndarray | None = None,
                 count: int = STABLE_POSES, toward: int = GOAL_POSES,
                 ) -> list[tuple[int, float, np.ndarray]]:
    """The part's ``count`` most probable resting poses on the table, then the ``toward`` others
    in which ``approach`` (a direction in the part frame) points most downward, each turned by
    every :data:`YAWS`, footprints centred on ``spot``: (pose number, yaw, pose). Why both: a
    round part has dozens of poses lying on its side (a bulb has 175), and the pose the
    plan's grasp needs (the bulb on its end) is rarely among the most probable."""
    transforms, _ = trimesh.poses.compute_stable_poses(mesh.convex_hull)
    distinct = _distinct(mesh, transforms)
    chosen = distinct[:count]
    if approach is not None:
        down = {k: float((transforms[k][:3, :3] @ np.asarray(approach))[2]) for k in distinct[count:]}
        rest = sorted(down, key=down.get)
        chosen += rest[:toward]
    out = []
    for number, k in enumerate(chosen, start=1):
        for yaw in YAWS:
            turn = np.eye(4)
            turn[:3, :3] = trimesh.transformations.rotation_matrix(np.radians(yaw), [0, 0, 1])[:3, :3]
            pose = turn @ np.asarray(transforms[k], dtype=float)
            verts = np.asarray(mesh.vertices) @ pose[:3, :3].T + pose[:3, 3]
            lo, hi = verts.min(axis=0), verts.max(axis=0)
            pose[:3, 3] += np.asarray(spot) - np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2,
                                                        lo[2] - SET_DOWN_GAP])
            out.append((number, yaw, pose))
    return out


def _distinct(mesh: trimesh.Trimesh, transforms: np.ndarray) -> list[int]:
    """Indices of the resting poses that differ by more than a symmetry and a turn about the
    vertical (most probable first): an axle lying on any of its 24 facets is one pose, so
    the nodes go to those that differ (on its end)."""
    turns = symmetries(mesh)[:, :3, :3]
    ups: list[np.ndarray] = []  # each kept pose's upward direction in the part's frame
    kept = []
    for k, t in enumerate(transforms):
        up = np.asarray(t)[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        # resting at t @ S is resting at t: its upward direction in the part frame is S^T up
        if any(np.linalg.norm(np.einsum("sji,j->si", turns, u) - up, axis=1).min() < 0.02 for u in ups):
            continue
        ups.append(up)
        kept.append(k)
    return kept


def gripper_points(cell: CellModel, width: float) -> np.ndarray:
    """Vertices of the gripper's collision hulls in the TCP frame at opening ``width``: what
    MuJoCo collides (a mesh geom collides as its hull, whose vertices are the mesh's)."""
    m, d = cell.model, cell.data
    cell.set_gripper(width)
    mujoco.mj_kinematics(m, d)
    tcp = cell.site_pose("grip/tcp")
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], dtype=float)
    pts = []
    for g in sorted(cell.gripper_geoms):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = m.geom_dataid[g]
            local = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
        else:  # the pads are boxes; any other primitive is bounded by its box
            local = signs * m.geom_size[g]
        pts.append(local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g])
    return (np.vstack(pts) - tcp[:3, 3]) @ tcp[:3, :3]


class RegraspGraph:
    """Nodes: the staged pose (0) and the stable poses at the spot (1..); edges: grasps free at both.

    ``blocked(part_pose, grasp)`` is the cell's check that the open gripper can stand at the
    grasp on the part lying there (IK and collisions; '' when it can); ``points(width)`` the
    gripper's hull vertices in the TCP frame (:func:`gripper_points`) for the cheap table test.
    """

    def __init__(self, mesh: trimesh.Trimesh, staged: np.ndarray, spot: np.ndarray, plan_grasp: Grasp,
                 blocked: Callable[[np.ndarray, Grasp], str], points: Callable[[float], np.ndarray]):
        resting = stable_poses(mesh, spot, plan_grasp.approach)
        self.nodes = [np.asarray(staged, dtype=float), *(pose for _, _, pose in resting)]
        self.labels = [(0, 0.0), *((n, yaw) for n, yaw, _ in resting)]  # (stable pose, yaw) per node
        self.plan_grasp = plan_grasp
        # grasps from above the part as it lies at each node first (they leave the table
        # clear there), then the part's box and antipodal grasps
        self._blocked, self._points = blocked, points
        self._widths: dict[float, np.ndarray] = {}
        grasps: list[Grasp] = []
        for pose in self.nodes:
            grasps += grasps_from_above(mesh, pose, self.hull)
        self.grasps = list(dict.fromkeys([*grasps, *candidate_grasps(mesh)]))
        self.mesh = mesh
        self._free: dict[tuple[int, Grasp], bool] = {}
        self._described: dict[tuple[int, Grasp], np.ndarray] = {}  # the description it is free in
        self.dead_picks: set[tuple[int, Grasp]] = set()
        self.dead_set_downs: set[tuple[int, Grasp]] = set()
        self.dead_goals: set[int] = set()
        self.tests = {"table": 0, "cell": 0}

    def free(self, node: int, grasp: Grasp) -> bool:
        """Can the open gripper stand at ``grasp`` on the part at node ``node``, in the first
        description of its pose that the part's symmetries allow (the grasp most from above
        first) whose gripper clears the table? Cached, with that description. Only that one
        goes to the cell's check (IK and collisions, the costly part): the others put the
        gripper at the same part from further to the side."""
        key = (node, grasp)
        if key not in self._free:
            pose = next((p for p in descriptions(self.mesh, self.nodes[node], grasp)
                         if not self._into_table(p, grasp)), None)
            self._free[key] = pose is not None and not self._cell_blocked(pose, grasp)
            if self._free[key]:
                self._described[key] = pose
        return self._free[key]

    def _into_table(self, pose: np.ndarray, grasp: Grasp) -> bool:
        """Does the gripper reach below the table top, open (approaching) or closed (holding the
        part before the lift)? Closing, the pads move along the approach by up to 14 mm."""
        self.tests["table"] += 1
        tcp = pose @ grasp.tcp_in_part()
        for width in (grasp.open_width, grasp.closed_width):
            if float((self.hull(width) @ tcp[2, :3]).min() + tcp[2, 3]) < -TOUCH:
                return True
        return False

    def hull(self, width: float) -> np.ndarray:
        """The gripper's hull vertices in the TCP frame at opening ``width`` (cached per 0.1 mm)."""
        key = round(width, 4)
        if key not in self._widths:
            self._widths[key] = self._points(key)
        return self._widths[key]

    def _cell_blocked(self, pose: np.ndarray, grasp: Grasp) -> bool:
        self.tests["cell"] += 1
        return bool(self._blocked(pose, grasp))

    def goal(self, node: int) -> bool:
        return node != 0 and node not in self.dead_goals and self.free(node, self.plan_grasp)

    def shortest_chain(self, max_set_downs: int = MAX_SET_DOWNS) -> list[tuple[Grasp, int]] | None:
        """The fewest set-downs from the staged pose to a goal, as (grasp, node) links; BFS, each
        node's links tried in grasp order, nodes in order of their stable pose's probability.
        None at once when the plan's grasp is free in no pose (no chain can end anywhere):
        the search over a furniture board's grasps costs minutes and cannot succeed then."""
        if not any(self.goal(v) for v in range(1, len(self.nodes))):
            return None
        parent: dict[int, tuple[int, Grasp] | None] = {0: None}
        level = [0]
        for _ in range(max_set_downs):
            following = []
            for u in level:
                for grasp in self.grasps:
                    if (u, grasp) in self.dead_picks or not self.free(u, grasp):
                        continue
                    for v in range(1, len(self.nodes)):
                        if v in parent or (v, grasp) in self.dead_set_downs or not self.free(v, grasp):
                            continue
                        parent[v] = (u, grasp)
                        following.append(v)
                        if self.goal(v):
                            return self._path(parent, v)
            level = following
            if not level:
                break
        return None

    @staticmethod
    def _path(parent: dict[int, tuple[int, Grasp] | None], v: int) -> list[tuple[Grasp, int]]:
        out = []
        while parent[v] is not None:
            u, grasp = parent[v]
            out.append((grasp, v))
            v = u
        return out[::-1]

    def drop(self, chain: list[tuple[Grasp, int]], broken: Broken) -> None:
        """Remove what could not be carried out, so the next search avoids it: picking the part
        at a node by a grasp, or setting it down at a node by a grasp (the lowering and the
        retreat depend on those two only; a failed transfer is dropped with them too)."""
        if broken.link >= len(chain):
            self.dead_goals.add(chain[-1][1])
            return
        grasp, v = chain[broken.link]
        u = chain[broken.link - 1][1] if broken.link else 0
        if broken.stage == "pick":
            self.dead_picks.add((u, grasp))
        else:
            self.dead_set_downs.add((v, grasp))

    def summary(self) -> str:
        """Where the plan's grasp is free and which poses a grasp of the staged part reaches, from
        the tests the search made (no new ones: testing every grasp at every pose for the line
        alone cost a furniture board 74 s)."""
        goals = [v for v in range(1, len(self.nodes)) if self._free.get((v, self.plan_grasp))]
        text = (f"{self.labels[-1][0]} stable poses, {len(YAWS)} turns each; the plan's grasp is free "
                f"in {self._poses(goals)}")
        if not goals:
            return text
        reached = sorted({v for (v, g), ok in self._free.items() if ok and v and self._free.get((0, g))})
        return f"{text}; one grasp of the staged part sets it down in {self._poses(reached)}"

    def _poses(self, nodes: list[int]) -> str:
        return "pose " + ", ".join(dict.fromkeys(str(self.labels[v][0]) for v in nodes)) if nodes else "none"

    def set_down(self, grasp: Grasp, node: int) -> SetDown:
        """Setting the part down at ``node`` by ``grasp``, in the description the grasp is free in."""
        return SetDown(*self.labels[node], self._described.get((node, grasp), self.nodes[node]), grasp)


def find_chain(graph: RegraspGraph, carry_out: Callable[[list[SetDown]], list | Broken],
               max_set_downs: int = MAX_SET_DOWNS, max_chains: int = MAX_CHAINS,
               ) -> tuple[list[SetDown], list] | str:
    """The shortest chain whose motions ``carry_out`` plans (its segments), or why there is none.

    ``carry_out(chain)`` plans the picks and set-downs of ``chain`` and the final pick by the
    plan's grasp, returning their segments or the :class:`Broken` link (leaving the cell as
    it found it)."""
    failures: list[str] = []
    for _ in range(max_chains):
        links = graph.shortest_chain(max_set_downs)
        if links is None:
            break
        chain = [graph.set_down(grasp, v) for grasp, v in links]
        result = carry_out(chain)
        if not isinstance(result, Broken):
            return chain, result
        graph.drop(links, result)
        failures.append(f"{len(chain)} set-down(s) via pose {', '.join(map(str, chain))}: "
                        f"{result.reason}")
    tried = "; ".join(dict.fromkeys(failures))
    return (f"no chain of at most {max_set_downs} set-downs works ({graph.summary()}"
            + (f"; tried {tried}" if tried else "") + ")")
