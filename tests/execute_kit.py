"""Test fixtures for zap.execute, clearly not product code.

* :func:`plan_with_grasps` turns a ``zap.plan/1`` plan into the ``zap.plan/2`` shape
  (issue 13) until the planner writes grasps itself: every step gets the first grasp of
  :func:`zap.execute.grasps.candidate_grasps` at least 1 cm wide whose approach pushes the
  part along its insertion (the fingers trail the part), from above when there is a tie.
* :func:`registration_from_twin` writes ``registration.json`` from the observation
  folder's TRUE staging transforms (``twin.json``): a stand-in for issue 14's
  registration, exact by construction.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from zap.assembly import Assembly
from zap.execute.grasps import candidate_grasps

FLIP = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]  # "up": "-z"


def choose_grasp(assembly: Assembly, part: str, insert_direction, rotation) -> dict:
    rot = np.asarray(rotation, dtype=float)
    d = rot @ np.asarray(insert_direction, dtype=float)
    # a pinch of at least 1 cm first (narrower antipodal pairs sit in grooves and threads)
    best = max(candidate_grasps(assembly.part(part).mesh),
               key=lambda g: (g.width >= 0.01, round(float(rot @ np.array(g.approach) @ d), 1),
                              -round(float((rot @ np.array(g.approach))[2]), 1), -g.width))
    return best.to_json()


def plan_with_grasps(plan: dict, assembly: Assembly, rotation=None, up: str = "z",
                     fixture_height: float = 0.0) -> dict:
    rotation = np.eye(3).tolist() if rotation is None else rotation
    out = dict(plan, format="zap.plan/2", orientation={"up": up, "rotation": rotation},
               fixture_height=fixture_height)
    out["sequence"] = [dict(s, grasp=choose_grasp(assembly, s["part"], s["insert_direction"], rotation),
                            hold=s.get("hold", [])) for s in plan["sequence"]]
    return out


def registration_from_twin(obs_dir: Path) -> Path:
    twin = json.loads((obs_dir / "twin.json").read_text())
    instances = [{"instance": k, "part": pid, "pose": rec["staging_transform"], "residual": 0.0,
                  "confidence": 1.0, "status": "ok"} for k, (pid, rec) in enumerate(twin["parts"].items())]
    path = obs_dir / "registration.json"
    path.write_text(json.dumps({"format": "zap.registration/1", "instances": instances, "unobserved": []}))
    return path


def plan_from_order(assembly: Assembly, order: list[str]) -> dict:
    """A ``zap.plan/1``-shaped plan of ``order`` from the verifier's own verdicts (paths, screws)."""
    from zap.verify import Verifier

    verdicts = Verifier(assembly, cache_dir=None).check_sequence(order)
    steps = []
    for k, v in enumerate(verdicts[1:], start=1):
        assert v.feasible, v.to_json()
        data = v.to_json()
        steps.append({"step": k, "part": v.part, "insert_direction": list(v.insert_direction),
                      "screw": data.get("screw"), "path": [list(p) for p in v.path]})
    return {"format": "zap.plan/1", "assembly": assembly.name, "success": True, "base_part": order[0],
            "sequence": steps}


def registration_from_staging(assembly: Assembly, obs_dir: Path) -> Path:
    """``registration.json`` from perception's staging layout (the true transforms), no rendering."""
    from zap.perception.staging import stage

    staged = stage(assembly)
    instances = [{"instance": k, "part": p.id, "pose": p.transform.tolist(), "residual": 0.0,
                  "confidence": 1.0, "status": "ok"} for k, p in enumerate(staged.parts)]
    obs_dir.mkdir(parents=True, exist_ok=True)
    path = obs_dir / "registration.json"
    path.write_text(json.dumps({"format": "zap.registration/1", "instances": instances, "unobserved": []}))
    return path


def write_blocks(folder: Path, notched: bool = False) -> Path:
    """A base plate with two flat blocks standing on it, 5 cm apart (metres, assembled pose).

    ``notched``: block 1 has a 1 cm pocket, 5 mm deep, near one corner of its top, so that it
    has no symmetry (:mod:`zap.execute.symmetry`): upside down it is not the same block
    (and its convex hull, which decides how it rests, is still the box)."""
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    plate = trimesh.creation.box((0.16, 0.16, 0.02))
    plate.apply_translation((0, 0, 0.01))
    plate.export(folder / "0.obj")
    for pid, x in (("1", -0.05), ("2", 0.05)):
        block = trimesh.creation.box((0.05, 0.05, 0.03))
        block.apply_translation((x, 0, 0.035))
        if notched and pid == "1":
            pocket = trimesh.creation.box((0.01, 0.01, 0.01))
            pocket.apply_translation((x + 0.012, 0.012, 0.05))
            block = trimesh.boolean.difference([block, pocket], engine="manifold")
        block.export(folder / f"{pid}.obj")
    (folder / "assembly.json").write_text(json.dumps({"name": "blocks", "units": "m"}))
    return folder
