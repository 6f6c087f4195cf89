"""``zap execute``: a plan becomes motions, ``execution.json`` and a URScript ``program.script``.

Nothing here has run on a real robot: the program is generated for a UR controller
and checked only in the MuJoCo cell (``zap rehearse``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from zap.assembly import Assembly, ContactGraph, contact_graph
from zap.execute import robot
from zap.execute.cell import CellConfig, assembly_pose, build_cell, load_cameras, place_fixture
from zap.execute.plan_input import PlanInput, read_staging
from zap.execute.steps import HOME, MotionPlanner, Segment, StepMotions
from zap.execute.urscript import urscript
from zap.verify.physics import FASTEN_SHARE

EXECUTION_FORMAT = "zap.execution/1"
NOTE = ("Generated for a UR5e with a Robotiq 2F-85 and checked only in the MuJoCo cell; "
        "it has NOT been run on a real robot.")


@dataclass
class Execution:
    plan: PlanInput
    config: CellConfig
    asm_pose: np.ndarray
    staging: dict[str, np.ndarray]
    steps: list[StepMotions] = field(default_factory=list)
    home: np.ndarray = field(default_factory=lambda: HOME.copy())
    final: list[Segment] = field(default_factory=list)
    seconds: float = 0.0
    fastened: dict[int, list[str]] = field(default_factory=dict)  # step -> placed parts it is fixed to

    @property
    def success(self) -> bool:
        return len(self.steps) == len(self.plan.steps) and all(s.reachable for s in self.steps)


def mates_of(assembly: Assembly) -> set[frozenset[str]]:
    return {frozenset((c.a, c.b)) for c in contact_graph(assembly).pairs}


def fastenings(graph: ContactGraph, plan: PlanInput) -> dict[int, list[str]]:
    """Per step, the placed parts its part is fastened to, as the planner counts them
    (:meth:`zap.verify.physics.Physics.fastened`): a pair that starts interpenetrating
    (press fit, modelled thread), and a screwed part with each placed mate (the plan does
    not name the thread's partner; it is one of them). The rehearsal welds these pairs in
    its gravity second, because convex pieces model neither a thread nor a press fit."""
    deep = FASTEN_SHARE * graph.penetration_tolerance
    placed = {plan.base}
    out = {}
    for step in plan.steps:
        out[step.step] = sorted(
            (c.b if c.a == step.part else c.a) for c in graph.pairs
            if step.part in (c.a, c.b) and (c.b if c.a == step.part else c.a) in placed
            and (step.screw is not None or c.penetration > deep))
        placed.add(step.part)
    return out


def execute(assembly: Assembly, plan: PlanInput, obs_dir: Path, config: CellConfig | None = None,
            transfer_timeout: float = 10.0, progress=None, replace_grasps: bool = False) -> Execution:
    """Plan every step's motions; stop at the first step that cannot be executed.

    With ``replace_grasps`` a step whose planned grasp cannot make the insertion with the
    2F-85's real meshes tries the part's other candidate grasps (recorded per step)."""
    cfg = place_fixture(assembly, plan.base, plan.rotation, config or CellConfig())
    started = time.perf_counter()
    staging = {pid: cfg.staging @ pose for pid, pose in read_staging(obs_dir).items()}
    asm_pose = assembly_pose(assembly, plan.base, plan.rotation, plan.fixture_height, cfg)
    missing = [s.part for s in plan.steps if s.part not in staging]
    graph = contact_graph(assembly)
    run = Execution(plan, cfg, asm_pose, staging, fastened=fastenings(graph, plan))
    cell = build_cell(assembly, asm_pose, plan.base, cfg, plan.fixture_height, load_cameras(obs_dir, cfg))
    scene = {pid: pose for pid, pose in staging.items() if pid != plan.base}
    scene[plan.base] = asm_pose
    planner = MotionPlanner(cell, cfg, asm_pose, {pid: assembly.part(pid).mesh for pid in assembly.ids},
                            {frozenset((c.a, c.b)) for c in graph.pairs}, scene, transfer_timeout,
                            replace_grasps)
    for step in plan.steps:
        if step.part in missing:
            failed = StepMotions(step.step, step.part, step.grasp, step.hold)
            failed.failure = (f"step {step.step}: part {step.part} was not registered in the staging area "
                              f"(registration.json), so it cannot be picked")
            run.steps.append(failed)
            break
        motions = planner.plan_step(step)
        run.steps.append(motions)
        if progress is not None:
            progress(motions)
        if not motions.reachable:
            break
    if run.success:
        transfer = planner._transfer_to(HOME, "return home", planner.width)
        if not isinstance(transfer, str):
            run.final = transfer
    run.seconds = time.perf_counter() - started
    return run


def _segment_json(seg: Segment, t0: float) -> dict:
    data = {"kind": seg.kind, "label": seg.label, "t_start": round(t0, 4),
            "duration": round(seg.duration, 4), "gripper_width": round(seg.width, 4),
            "carried": seg.carry.part if seg.carry else None,
            "allowed_contacts": sorted(sorted(p) for p in seg.allowed)}
    if seg.carry is not None:
        data["part_in_tcp"] = np.round(seg.carry.part_in_tcp, 6).tolist()
    if seg.kind == "gripper":
        action = "close" if "close" in seg.label else "open"
        data["gripper"] = {"action": action, "width": round(seg.width, 4)}
        data["waypoints"] = [{"t": round(t0, 4), "q": np.round(seg.q[0], 6).tolist()}]
    else:
        data["waypoints"] = [{"t": round(t0 + float(t), 4), "q": np.round(q, 6).tolist()}
                             for t, q in zip(seg.t, seg.q, strict=True)]
    return data


def execution_json(run: Execution, assembly_dir: Path | None) -> dict:
    t = 0.0
    steps = []
    for s in run.steps:
        segs = []
        for seg in s.segments:
            segs.append(_segment_json(seg, t))
            t += seg.duration
        plan_grasp = next(p.grasp for p in run.plan.steps if p.step == s.step)
        steps.append({"step": s.step, "part": s.part, "grasp": s.grasp.to_json(),
                      "plan_grasp": plan_grasp.to_json(),
                      "pick_grasp": s.pick_grasp.to_json() if s.pick_grasp else None,
                      "regrasps": s.regrasps, "set_downs": [d.to_json() for d in s.set_downs],
                      "hold": list(s.hold), "path_skipped_m": round(s.path_skipped, 4),
                      "fastened_to": run.fastened.get(s.step, []),
                      "checks": {"reachable": s.reachable, "failure": s.failure},
                      "planning_seconds": round(s.planning_seconds, 3),
                      "transfer_planning_seconds": round(s.transfer_seconds, 3),
                      "segments": segs})
    final = []
    for seg in run.final:
        final.append(_segment_json(seg, t))
        t += seg.duration
    cfg = run.config
    return {"format": EXECUTION_FORMAT, "note": NOTE, "plan": str(run.plan.path),
            "assembly": run.plan.assembly, "assembly_dir": str(assembly_dir) if assembly_dir else None,
            "success": run.success, "base_part": run.plan.base,
            "cell": {"mount_xyz": list(cfg.mount_xyz), "mount_yaw": cfg.mount_yaw,
                     "fixture_xy": list(cfg.fixture_xy), "fixture_yaw": round(cfg.fixture_yaw, 6),
                     "fixture_height": run.plan.fixture_height,
                     "staging_origin": list(cfg.staging_origin), "regrasp_xy": list(cfg.regrasp_xy),
                     "assembly_pose": np.round(run.asm_pose, 6).tolist(),
                     "holders": "parts in a step's hold list are held by a clamp or second arm "
                                "that the cell does not model (see docs/cell.md)"},
            "limits": {"joint_speed": robot.ARM.joint_speed, "joint_accel": robot.ARM.joint_accel,
                       "tool_speed": robot.ARM.tool_speed, "tool_accel": robot.ARM.tool_accel},
            "staging": {pid: np.round(p, 6).tolist() for pid, p in run.staging.items()},
            "home": run.home.round(6).tolist(), "steps": steps, "final": final,
            "duration_s": round(t, 3), "planning_seconds": round(run.seconds, 3)}


def write_execution(run: Execution, out_dir: Path, assembly_dir: Path | None) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    data = execution_json(run, assembly_dir)
    paths = {"execution": out_dir / "execution.json", "program": out_dir / "program.script"}
    paths["execution"].write_text(json.dumps(data, indent=1))
    paths["program"].write_text(urscript(data))
    return paths
