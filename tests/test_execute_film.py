"""The rehearsal video without OpenGL: the CPU ray caster films the cell (zap.execute.film)."""

import ctypes.util
import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tests.execute_kit import plan_from_order, plan_with_grasps, registration_from_staging, write_blocks
from zap.assembly import load_assembly
from zap.cli.main import main
from zap.execute.cell import CellConfig, assembly_pose, build_cell
from zap.execute.convex import ConvexConfig
from zap.execute.film import CpuRenderer
from zap.execute.steps import HOME
from zap.perception.render import BACKGROUND

REPO = Path(__file__).resolve().parents[1]


def _background_share(frame: np.ndarray) -> float:
    bg = np.round(BACKGROUND * 255).astype(int)
    return float(np.all(np.abs(frame[..., :3].astype(int) - bg) <= 2, axis=-1).mean())


def test_cpu_renderer_draws_the_arm_where_mujoco_puts_it(tmp_path):
    assembly = load_assembly(write_blocks(tmp_path / "asm"))
    cfg = CellConfig(convex=ConvexConfig(method="hull"))
    cell = build_cell(assembly, assembly_pose(assembly, "0", np.eye(3), 0.0, cfg), "0", cfg)
    with_arm = CpuRenderer(cell.model, 360, 480, "overview")
    cell.model.geom_rgba[sorted(cell.robot_geoms), 3] = 0.0  # invisible: left out of the scene
    without = CpuRenderer(cell.model, 360, 480, "overview")
    frames = []
    for q in (HOME, HOME + np.array([0.8, 0.5, -0.6, 0.0, 0.0, 0.0])):
        cell.set_arm(q)
        mujoco.mj_forward(cell.model, cell.data)
        frame, bare = with_arm.render(cell.data), without.render(cell.data)
        frames.append(frame)
        # at the elbow's and the wrist's pixels the arm is drawn over what lies behind it
        uv, _ = with_arm._camera(cell.data).project(np.array(
            [cell.data.xpos[cell.model.body(f"arm/{b}").id] for b in ("forearm_link", "wrist_2_link")]))
        for u, v in np.round(uv).astype(int):
            assert np.abs(frame[v, u].astype(int) - bare[v, u].astype(int)).max() > 20
    assert frames[0].shape == (360, 480, 3) and frames[0].dtype == np.uint8
    assert _background_share(frames[0]) < 0.9
    assert (np.abs(frames[0].astype(int) - frames[1].astype(int)).max(axis=-1) > 30).mean() > 0.01


@pytest.mark.slow
def test_a_rehearsal_without_opengl_still_writes_a_gif_of_the_robot(tmp_path, monkeypatch):
    if ctypes.util.find_library("OSMesa"):
        pytest.skip("OSMesa is installed here: MUJOCO_GL=osmesa would not turn OpenGL off")
    assembly = load_assembly(write_blocks(tmp_path / "asm"))
    plan = plan_with_grasps(plan_from_order(assembly, ["0", "1"]), assembly)
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    registration_from_staging(assembly, tmp_path / "observations")
    monkeypatch.setenv("ZAP_CACHE_DIR", str(tmp_path / "cache"))
    assert main(["execute", str(tmp_path / "plan.json"), "--assembly", str(tmp_path / "asm"),
                 "--out", str(tmp_path / "out")]) == 0
    # a fresh process in which MuJoCo's OpenGL context cannot be created (no OSMesa), at
    # 40x speed so that the rehearsal is short
    code = ("import sys; from pathlib import Path; from zap.assembly import load_assembly; "
            "from zap.execute.run import mates_of; from zap.execute.rehearse import rehearse_dir; "
            "a = load_assembly(Path(sys.argv[2])); "
            "rehearse_dir(Path(sys.argv[1]), a, mates_of(a), speed=40.0)")
    env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa", PYTHONPATH=str(REPO))
    env.pop("DISPLAY", None)
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "out"), str(tmp_path / "asm")],
                   env=env, check=True, timeout=300)
    report = json.loads((tmp_path / "out" / "rehearsal.json").read_text())
    assert report["renderer"] == "cpu" and "opengl_error" in report
    import imageio.v2 as imageio

    frames = imageio.mimread(report["video"]["gif"])
    assert len(frames) >= 5 and frames[0].shape[:2] == (180, 240)
    assert all(_background_share(f) < 0.9 for f in frames)
    moved = [(np.abs(f[..., :3].astype(int) - frames[0][..., :3].astype(int)).max(axis=-1) > 30).mean()
             for f in frames[1:]]
    assert max(moved) > 0.01  # the arm moves between frames
    assert Path(report["video"]["mp4"]).stat().st_size > 0
