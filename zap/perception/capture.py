"""A three-camera RGB-D capture: what a real rig records and what the twin's renderer produces.

On disk a capture is a folder with ``front/``, ``side/`` and ``top/``, each holding
``rgb.png``, ``depth.png`` (uint16, ``depth_scale`` units per metre, millimetres by
default) and ``camera.json`` (``width``, ``height``, ``K``, ``world_to_camera`` in the
table frame, OpenCV convention). An optional ``goal.txt`` holds the goal text.
``zap observe`` writes its rendered views in exactly this layout under ``views/``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from zap.errors import ZapError
from zap.perception.camera import VIEWS, Camera, CameraRig
from zap.perception.images import read_depth, read_rgb, write_depth, write_rgb


@dataclass
class Capture:
    name: str
    goal: str | None
    rig: CameraRig
    rgb: dict[str, np.ndarray]  # per view (H, W, 3) uint8
    depth: dict[str, np.ndarray]  # per view (H, W) float32 metres, 0 = no data

    def save(self, folder: Path) -> None:
        for view in self.rig.views:
            sub = folder / view
            sub.mkdir(parents=True, exist_ok=True)
            cam = self.rig[view]
            write_rgb(sub / "rgb.png", self.rgb[view])
            write_depth(sub / "depth.png", self.depth[view], cam.depth_scale)
            (sub / "camera.json").write_text(json.dumps(cam.to_json(), indent=1))


def is_capture(folder: Path) -> bool:
    """True when ``folder`` looks like a capture (every view folder has a camera.json)."""
    return all((folder / view / "camera.json").exists() for view in VIEWS)


def load_real_capture(folder: str | Path, goal: str | None = None) -> Capture:
    """Read a capture folder; ``goal`` overrides ``goal.txt``. Errors name the file and the fix."""
    root = Path(folder)
    if not root.is_dir():
        raise ZapError("no such capture folder", path=root,
                       fix="pass a folder with front/, side/ and top/")
    cameras, rgb, depth = {}, {}, {}
    for view in VIEWS:
        sub = root / view
        if not (sub / "camera.json").exists():
            raise ZapError(f"view '{view}' has no camera.json", path=sub,
                           fix="add camera.json with width, height, K and world_to_camera")
        try:
            data = json.loads((sub / "camera.json").read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ZapError(f"not valid JSON ({exc.__class__.__name__})", path=sub / "camera.json",
                           fix="fix the syntax") from None
        if not isinstance(data, dict):
            raise ZapError("must hold a JSON object", path=sub / "camera.json",
                           fix="write {\"width\": ..., \"K\": ...}")
        cam = Camera.from_json(data, sub / "camera.json")
        cameras[view] = cam
        rgb[view] = read_rgb(sub / "rgb.png")
        depth[view] = read_depth(sub / "depth.png", cam.depth_scale)
        for name, image in (("rgb.png", rgb[view]), ("depth.png", depth[view])):
            if image.shape[:2] != (cam.height, cam.width):
                raise ZapError(f"image is {image.shape[1]}x{image.shape[0]} but camera.json says "
                               f"{cam.width}x{cam.height}", path=sub / name,
                               fix="use the aligned (registered) images of that camera")
    goal_file = root / "goal.txt"
    if goal is None and goal_file.exists():
        goal = goal_file.read_text(encoding="utf-8").strip() or None
    return Capture(root.resolve().name, goal, CameraRig(cameras), rgb, depth)
