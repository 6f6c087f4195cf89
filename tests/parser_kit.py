"""A small kit of manifold3d parts with known features, for the parser tests.

A plate with two through holes, two identical pins that fit them, and a block
with a blind hole on top: every feature the tests check is built here, in
millimetres, so the expected answers follow from the construction.
"""

from __future__ import annotations

import json
from pathlib import Path

import trimesh

from zap.assembly import Assembly, Part
from zap.bench.suite.csg import box, cylinder, to_trimesh

PIN_R, PIN_L = 4.0, 30.0
PLATE = (90.0, 60.0, 10.0)
BLOCK = (40.0, 40.0, 24.0)
BLIND_R = 6.0
GOAL = "put the two pins through the plate"


def _mesh(solid) -> trimesh.Trimesh:
    mesh = to_trimesh(solid)
    mesh.apply_scale(0.001)
    return mesh


def kit_meshes() -> dict[str, trimesh.Trimesh]:
    """Part id -> mesh in the assembled pose (metres): plate 0, pins 1 and 2, block 3."""
    px, py, pz = PLATE
    plate = box((0, 0, 0), PLATE)
    for x in (20.0, 70.0):
        plate -= cylinder(PIN_R, (x, py / 2, -1.0), pz + 2.0)
    pins = [cylinder(PIN_R, (x, py / 2, 0.0), PIN_L) for x in (20.0, 70.0)]
    bx, by, bz = BLOCK
    block = box((100.0, 0, 0), (100.0 + bx, by, bz))
    block -= cylinder(BLIND_R, (100.0 + bx / 2, by / 2, bz - 12.0), 13.0)
    return {"0": _mesh(plate), "1": _mesh(pins[0]), "2": _mesh(pins[1]), "3": _mesh(block)}


def kit_assembly(folder: Path | None = None) -> Assembly:
    """The kit as an :class:`Assembly`; with ``folder`` the meshes are also written there."""
    meshes = kit_meshes()
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        for pid, mesh in meshes.items():
            mesh.export(folder / f"{pid}.obj")
        (folder / "assembly.json").write_text(json.dumps({"name": "kit", "goal": GOAL}))
    parts = {pid: Part(id=pid, mesh=m, name=f"part{pid}") for pid, m in meshes.items()}
    return Assembly(name="kit", parts=parts, goal=GOAL,
                    root=folder)
