"""Seconds per rehearsal frame at 480x360: the CPU ray caster, and MuJoCo's OpenGL renderer when
a context can be created.

    python benchmarks/film.py EXECUTION_DIR [ASSEMBLY_DIR] [--frames N]

Renders ``N`` frames of the cell at joint samples spread over ``execution.json``'s
trajectory (parts at their staging poses) with each renderer and prints the mean seconds
per frame and the triangles the CPU renderer casts against.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from zap.assembly import load_assembly  # noqa: E402
from zap.execute.cell import build_cell  # noqa: E402
from zap.execute.film import CpuRenderer, MujocoRenderer  # noqa: E402
from zap.execute.rehearse import cell_config  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("execution_dir")
    ap.add_argument("assembly_dir", nargs="?", help="default: recorded in execution.json")
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args()
    ex = json.loads((Path(args.execution_dir) / "execution.json").read_text())
    assembly = load_assembly(Path(args.assembly_dir or ex["assembly_dir"]))
    cell = build_cell(assembly, np.asarray(ex["cell"]["assembly_pose"]), ex["base_part"], cell_config(ex),
                      ex["cell"]["fixture_height"])
    for pid, pose in ex["staging"].items():
        cell.set_part(pid, np.asarray(pose))
    qs = [np.asarray(w["q"]) for s in ex["steps"] for seg in s["segments"] for w in seg["waypoints"]]
    qs = [qs[k] for k in np.linspace(0, len(qs) - 1, args.frames).astype(int)]
    renderers = [CpuRenderer(cell.model, 360, 480, "overview")]
    try:
        renderers.append(MujocoRenderer(cell.model, 360, 480, "overview"))
    except Exception as exc:  # no OpenGL here: the CPU figure alone  # noqa: BLE001
        print(f"mujoco: no OpenGL context ({type(exc).__name__})")
    print(f"{assembly.name}: {sum(len(f) for _, _, f in renderers[0].geoms)} triangles, {len(qs)} frames")
    for r in renderers:
        started = time.perf_counter()
        for q in qs:
            cell.set_arm(q)
            mujoco.mj_forward(cell.model, cell.data)
            r.render(cell.data)
        print(f"{r.name}: {(time.perf_counter() - started) / len(qs):.3f} s per frame")


if __name__ == "__main__":
    main()
