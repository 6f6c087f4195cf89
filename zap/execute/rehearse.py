"""``zap rehearse``: replay ``execution.json`` in the MuJoCo cell, check it, film it.

The arm follows the timed joint trajectory; the gripper's linkage follows its
commanded opening; a grasped part rides on the gripper's TCP *as MuJoCo computes
it* (so the insertion follows the verified path only as far as the arm's
kinematics really put it there: the final pose error measures that). The replay is
kinematic, not dynamic: MuJoCo collides convex pieces, so a peg in a tight hole or a
thread would be pushed apart by contact forces; a tight fit cannot be simulated by
contact, only checked for unexpected contacts.

Checks per sample: every contact of the arm, the gripper or the grasped part deeper
than the touching tolerance (the arm's links against each other and the gripper against
the arm included: self-collision) must be one the segment allows (gripper on its part,
part on its mates while inserted, part on the table while lifted); the smallest
distance between the robot and anything it does not hold is the clearance. After
each release, one second of gravity with every placed part free except the base (and
the parts the step's ``hold`` names, which a clamp or second arm holds) gives each
part's drift: a second opinion on the planner's stability check. Pairs the planner
counts as fastened (a screwed part and its placed mates, pairs that start
interpenetrating: execution's ``fastened_to``) are welded for it, since convex pieces
model neither a thread nor a press fit, and so are pairs whose convex pieces start
overlapping (a hole the decomposition closed); the report names every welded pair,
and the second opinion is on everything else.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from zap.assembly import Assembly
from zap.execute.cell import ARENA, CellConfig, CellModel, build_cell
from zap.execute.film import frame_renderer
from zap.execute.motions import JOINT_STEP, TOUCH

REHEARSAL_FORMAT = "zap.rehearsal/1"
#: Robot geoms report contacts this far out (m): the clearance is measured up to here.
CLEARANCE_RANGE = 0.05
#: A placed part that moves more than this (m or degrees) in the gravity second drifts.
DRIFT_LIMIT, DRIFT_DEGREES = 0.005, 2.0
#: Largest error (mm) between where the arm put a part and its assembled pose.
POSE_ERROR_MM = 1.0
#: Samples per second of trajectory checked and filmed.
RATE = 25.0
#: The gravity second's largest arena (bytes), after growing from :data:`zap.execute.cell.ARENA`.
ARENA_MOST = 1 << 30
GRAVITY_SECONDS = 1.0


@dataclass
class StepCheck:
    step: int
    part: str
    reachable: bool
    failure: str | None
    min_clearance: float = CLEARANCE_RANGE
    unexpected: dict[str, float] = field(default_factory=dict)  # pair -> deepest penetration
    pose_error_mm: float | None = None
    pose_error_deg: float | None = None
    drift: dict[str, dict[str, float]] = field(default_factory=dict)
    hold: list[str] = field(default_factory=list)
    welded: dict[str, str] = field(default_factory=dict)  # pair -> why it was welded for the drift

    @property
    def clean(self) -> bool:
        drifted = any(d["translation_m"] > DRIFT_LIMIT or d["rotation_deg"] > DRIFT_DEGREES
                      for d in self.drift.values())
        return self.reachable and not self.unexpected and not drifted and \
            (self.pose_error_mm is None or self.pose_error_mm < POSE_ERROR_MM)

    def to_json(self) -> dict:
        return {"step": self.step, "part": self.part, "reachable": self.reachable, "failure": self.failure,
                "min_clearance_m": round(self.min_clearance, 4),
                "unexpected_contacts": {k: round(v, 4) for k, v in self.unexpected.items()},
                "final_pose_error_mm": None if self.pose_error_mm is None else round(self.pose_error_mm, 3),
                "final_pose_error_deg": None if self.pose_error_deg is None
                else round(self.pose_error_deg, 3),
                "drift": self.drift, "welded": self.welded, "hold": self.hold, "clean": self.clean}


def _pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    rot = Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude()
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3]) * 1e3), float(np.degrees(rot))


class Replay:
    """Steps through an execution's samples on a cell model, collecting checks and frames."""

    def __init__(self, cell: CellModel, execution: dict, mates: set[frozenset[str]],
                 camera: str = "overview", film: bool = True, size: tuple[int, int] = (360, 480),
                 renderer: str = "auto"):
        self.cell = cell
        self.ex = execution
        self.mates = mates
        self.frames: list[np.ndarray] = []
        self.renderer, self.film_error = frame_renderer(cell.model, *size, camera, renderer) if film \
            else (None, None)
        self._robot = sorted(cell.robot_geoms)

    def _frame(self) -> None:
        if self.renderer is not None:
            mujoco.mj_forward(self.cell.model, self.cell.data)
            self.frames.append(self.renderer.render(self.cell.data))

    def _contacts(self, carried: str | None, margin: float, allowed: set) -> list:
        """MuJoCo's contacts at the current state with the robot's geoms given ``margin``, of
        pairs with something that moves and that the segment does not allow: (labels, contact)."""
        self.cell.model.geom_margin[self._robot] = margin
        mujoco.mj_kinematics(self.cell.model, self.cell.data)
        mujoco.mj_collision(self.cell.model, self.cell.data)
        moving = {"robot", "gripper"} | ({f"part:{carried}"} if carried else set())
        out = []
        for c in self.cell.data.contact[: self.cell.data.ncon]:
            a, b = self.cell.label(int(c.geom1)), self.cell.label(int(c.geom2))
            key = frozenset((a, b))
            held = carried is not None and key == frozenset(("gripper", f"part:{carried}"))
            if (a in moving or b in moving) and key not in allowed and not held:
                out.append(((a, b), c))
        return out

    def _check(self, seg: dict, carried: str | None, check: StepCheck, clearance: bool = True) -> None:
        """Contacts as the motion planner judged them (no margin), then (``clearance``) the
        clearance with the robot's geoms given a margin. Two passes, because MuJoCo computes a
        penetration with a margin on the shapes inflated by it: with 5 cm, a pad resting 0.5 mm
        on a placed part read as 4.9 mm into it (suite 113_toy)."""
        allowed = {frozenset(p) for p in seg["allowed_contacts"]}
        for (a, b), c in self._contacts(carried, 0.0, allowed):
            if c.dist < -TOUCH and not any(self.cell.outside_mesh(int(g), np.asarray(c.pos), TOUCH)
                                           for g in (c.geom1, c.geom2)):
                name = " / ".join(sorted((a, b)))
                check.unexpected[name] = max(check.unexpected.get(name, 0.0), float(-c.dist))
        if not clearance:
            return
        for (a, b), c in self._contacts(carried, CLEARANCE_RANGE, allowed):
            if {a, b} & {"robot", "gripper"} and not {a, b} <= {"robot", "gripper"}:
                # clearance to the world; the arm's own links sit closer to each other by design
                check.min_clearance = min(check.min_clearance, max(0.0, float(c.dist)))

    def run_segment(self, seg: dict, check: StepCheck, t_film: list[float]) -> None:
        carried = seg["carried"]
        part_in_tcp = np.asarray(seg["part_in_tcp"]) if carried else None
        self.cell.set_gripper(seg["gripper_width"])
        wps = seg["waypoints"]
        times = np.array([w["t"] for w in wps])
        qs = np.array([w["q"] for w in wps])
        end = times[-1] if seg["kind"] != "gripper" else times[0] + seg["duration"]
        # every RATE-th of a second, and between waypoints at least every JOINT_STEP of
        # joint travel, as the motion planner checked the move (a fast move sweeps far in 1/RATE s)
        by_joint = [np.linspace(times[k], times[k + 1],
                                max(2, int(np.ceil(np.abs(qs[k + 1] - qs[k]).max() / JOINT_STEP)) + 1))
                    for k in range(len(times) - 1)]
        timed = np.concatenate([times, np.arange(times[0], end, 1.0 / RATE), [end]])
        grid = np.unique(np.concatenate([timed, *by_joint]))
        on_clock = np.isin(grid, timed)  # the clearance is measured on the clock's samples only
        for t, clocked in zip(grid, on_clock, strict=True):
            q = np.array([np.interp(t, times, qs[:, j]) for j in range(6)]) if len(times) > 1 else qs[0]
            self.cell.set_arm(q)
            if carried:
                mujoco.mj_kinematics(self.cell.model, self.cell.data)
                self.cell.set_part(carried, self.cell.site_pose("grip/tcp") @ part_in_tcp)
            self._check(seg, carried, check, clearance=bool(clocked))
            if t >= t_film[0]:
                self._frame()
                t_film[0] += self.ex.get("film_step", 1.0 / RATE) * self.ex.get("film_speed", 1.0)


def gravity_drift(assembly: Assembly, config: CellConfig, asm_pose: np.ndarray, base: str,
                  fixture_height: float, placed: dict[str, np.ndarray], fixed: set[str],
                  fastened: list[tuple[str, str]] = (), seconds: float = GRAVITY_SECONDS,
                  memory: int = ARENA) -> tuple[dict[str, dict[str, float]], dict[str, str]]:
    """Drift of each free placed part after ``seconds`` of gravity, and the pairs welded for it.

    ``fixed`` parts are clamped. Welded where they were placed: the ``fastened`` pairs (as
    the planner counts them), and pairs whose convex pieces start overlapping deeper than
    :data:`TOUCH` (a snug peg whose hole the decomposition closed): contact would push
    those apart, which says nothing about the assembly, so their fit is not simulated
    and the report names them. ``memory`` is MuJoCo's arena to start with; a step that runs
    out of it is run again in one four times as large (up to :data:`ARENA_MOST`).
    """
    while True:
        try:
            return _gravity_drift(assembly, config, asm_pose, base, fixture_height, placed, fixed,
                                  fastened, seconds, memory)
        except mujoco.FatalError as exc:
            # the no-slip pass needs a dense constraints-squared matrix: 694 contacts among
            # a 10-part kit's pieces (2812 constraints) asked for more than 64 MiB
            if "out of memory" not in str(exc) or memory >= ARENA_MOST:
                raise
            memory *= 4


def _gravity_drift(assembly: Assembly, config: CellConfig, asm_pose: np.ndarray, base: str,
                   fixture_height: float, placed: dict[str, np.ndarray], fixed: set[str],
                   fastened: list[tuple[str, str]], seconds: float, memory: int,
                   ) -> tuple[dict[str, dict[str, float]], dict[str, str]]:
    clamped = {pid: placed[pid] for pid in fixed if pid in placed}
    reasons = {frozenset(p): "fastened in the plan" for p in fastened if set(p) <= set(placed)}

    def cell_with(welds: list[tuple[str, str]]) -> CellModel:
        return build_cell(assembly, asm_pose, base, config, fixture_height, robot=False,
                          parts=list(placed), fixed=clamped, start=placed, welds=welds, memory=memory)

    cell = cell_with([])
    mujoco.mj_kinematics(cell.model, cell.data)
    mujoco.mj_collision(cell.model, cell.data)
    overlap: dict[frozenset[str], float] = {}
    for c in cell.data.contact[: cell.data.ncon]:
        a, b = (cell.part_of_geom.get(int(g)) for g in (c.geom1, c.geom2))
        if a and b and a != b and c.dist < -TOUCH:
            overlap[frozenset((a, b))] = max(overlap.get(frozenset((a, b)), 0.0), float(-c.dist))
    for pair_, depth in overlap.items():
        reasons.setdefault(pair_, f"convex pieces overlap {depth * 1e3:.1f} mm (fit not modelled)")
    welds = [tuple(sorted(p)) for p in reasons if not p <= set(clamped)]
    if welds:
        cell = cell_with(welds)
    for _ in range(int(seconds / cell.model.opt.timestep)):
        mujoco.mj_step(cell.model, cell.data)
    out = {}
    for pid in cell.part_qpos:
        mm, deg = _pose_error(placed[pid], cell.part_pose(pid))
        out[pid] = {"translation_m": round(mm / 1e3, 5), "rotation_deg": round(deg, 3)}
    return out, {" / ".join(sorted(p)): why for p, why in reasons.items()}


def cell_config(execution: dict) -> CellConfig:
    c = execution["cell"]
    return CellConfig(mount_xyz=tuple(c["mount_xyz"]), mount_yaw=c["mount_yaw"],
                      fixture_xy=tuple(c["fixture_xy"]), fixture_yaw=c.get("fixture_yaw", 0.0),
                      fixture_auto=False, staging_origin=tuple(c["staging_origin"]),
                      regrasp_xy=tuple(c["regrasp_xy"]))


def rehearse(assembly: Assembly, execution: dict, mates: set[frozenset[str]], film: bool = True,
             config: CellConfig | None = None, renderer: str = "auto",
             ) -> tuple[list[StepCheck], list[np.ndarray], dict]:
    """Replay every step; returns the per-step checks, the video frames and which renderer
    filmed them (``renderer``: ``auto``, ``mujoco`` or ``cpu``, :mod:`zap.execute.film`)."""
    cfg = config or cell_config(execution)
    asm_pose = np.asarray(execution["cell"]["assembly_pose"])
    base = execution["base_part"]
    height = execution["cell"]["fixture_height"]
    cell = build_cell(assembly, asm_pose, base, cfg, height)
    poses = {pid: np.asarray(p) for pid, p in execution["staging"].items()}
    poses[base] = asm_pose
    for pid, pose in poses.items():
        cell.set_part(pid, pose)
    placed = {base: asm_pose}
    replay = Replay(cell, execution, mates, film=film, renderer=renderer)
    cell.set_arm(np.asarray(execution["home"]))
    film_clock = [0.0]
    checks = []
    welds: list[tuple[str, str]] = []
    for step in execution["steps"]:
        check = StepCheck(step["step"], step["part"], step["checks"]["reachable"], step["checks"]["failure"],
                          hold=step["hold"])
        checks.append(check)
        for seg in step["segments"]:
            replay.run_segment(seg, check, film_clock)
            if "insert" in seg["label"] and seg["carried"]:
                target = asm_pose
                mm, deg = _pose_error(target, cell.part_pose(step["part"]))
                check.pose_error_mm, check.pose_error_deg = mm, deg
        if check.reachable:
            placed[step["part"]] = cell.part_pose(step["part"])
            welds += [(step["part"], other) for other in step.get("fastened_to", [])]
            check.drift, check.welded = gravity_drift(assembly, cfg, asm_pose, base, height, placed,
                                                      {base, *step["hold"]}, welds)
    for seg in execution["final"]:
        replay.run_segment(seg, checks[-1] if checks else StepCheck(0, "", True, None), film_clock)
    filmed = {} if replay.renderer is None else {"renderer": replay.renderer.name}
    if replay.film_error:
        filmed["opengl_error"] = replay.film_error
    return checks, replay.frames, filmed


def write_video(frames: list[np.ndarray], out_dir: Path, fps: float) -> dict[str, Path]:
    """MP4 (imageio-ffmpeg) and a smaller GIF of the rehearsal."""
    import imageio.v2 as imageio

    paths = {}
    if not frames:
        return paths
    mp4 = out_dir / "rehearsal.mp4"
    with imageio.get_writer(mp4, fps=fps, codec="libx264", quality=6, macro_block_size=8) as w:
        for f in frames:
            w.append_data(f)
    paths["mp4"] = mp4
    gif = out_dir / "rehearsal.gif"
    step = max(1, len(frames) // 150)
    small = [f[::2, ::2] for f in frames[::step]]
    imageio.mimsave(gif, small, duration=1000 * step / fps, loop=0)
    paths["gif"] = gif
    return paths


def rehearse_dir(out_dir: Path, assembly: Assembly, mates: set[frozenset[str]], film: bool = True,
                 speed: float = 2.0, renderer: str = "auto") -> dict:
    """Rehearse ``out_dir/execution.json``; write ``rehearsal.json`` and the video beside it."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    execution = json.loads((out_dir / "execution.json").read_text())
    execution["film_speed"] = speed
    checks, frames, filmed = rehearse(assembly, execution, mates, film=film, renderer=renderer)
    files = write_video(frames, out_dir, RATE) if film else {}
    report = {"format": REHEARSAL_FORMAT, "assembly": execution["assembly"],
              "note": "kinematic replay in MuJoCo: tight fits cannot be simulated by convex contact; "
                      "not run on a real robot",
              "clean": bool(checks) and execution["success"] and all(c.clean for c in checks),
              "steps": [c.to_json() for c in checks],
              "video": {k: str(v) for k, v in files.items()}, "video_speed": speed, **filmed}
    (out_dir / "rehearsal.json").write_text(json.dumps(report, indent=1))
    return report
