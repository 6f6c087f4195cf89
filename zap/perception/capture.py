"""A three-camera RGB-D capture: what a real rig records and what the twin's renderer produces.

On disk a capture (``zap.capture/1``) is a folder with one ``calibration.json`` holding
every camera (``width``, ``height``, ``K``, ``world_to_camera`` in the table frame, OpenCV
convention, ``depth_scale`` units per metre) and one folder per view (``front/``,
``side/``, ``top/``; or per tile of one, ``front-1/``, ``front-2/``, ... where a view was
taken from several poses) holding ``rgb.png`` and either ``depth.png`` or several frames
``depth_000.png``, ``depth_001.png``, ... (uint16, aligned to the colour image). Several
frames are averaged and filtered (:mod:`zap.perception.depth_filter`). An optional
``goal.txt`` holds the goal text. A folder whose views each hold a ``camera.json``
instead of the shared calibration (``OUT/views`` of ``zap observe``) reads the same.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from zap.assembly.load import read_json
from zap.errors import ZapError
from zap.perception.camera import VIEWS, Camera, CameraRig, base_view
from zap.perception.depth_filter import DepthFilterConfig, filter_depth
from zap.perception.images import read_depth, read_rgb, write_depth, write_rgb

CAPTURE_FORMAT = "zap.capture/1"
CALIBRATION = "calibration.json"
DEFAULT_FILTER = DepthFilterConfig()


@dataclass
class Capture:
    name: str
    goal: str | None
    rig: CameraRig
    rgb: dict[str, np.ndarray]  # per view (H, W, 3) uint8
    depth: dict[str, np.ndarray]  # per view (H, W) float32 metres, 0 = no data

    def save(self, folder: Path) -> None:
        """Write the capture format: ``calibration.json`` plus, per view, the images and
        that camera alone in ``camera.json``."""
        folder.mkdir(parents=True, exist_ok=True)
        write_calibration(folder / CALIBRATION, self.rig)
        for view in self.rig.views:
            sub = folder / view
            sub.mkdir(parents=True, exist_ok=True)
            cam = self.rig[view]
            write_rgb(sub / "rgb.png", self.rgb[view])
            write_depth(sub / "depth.png", self.depth[view], cam.depth_scale)
            (sub / "camera.json").write_text(json.dumps(cam.to_json(), indent=1))


def write_calibration(path: Path, rig: CameraRig) -> None:
    doc = {"format": CAPTURE_FORMAT, "frame": "table, metres, z up, table top at z = 0",
           "cameras": {view: cam.to_json() for view, cam in rig.cameras.items()}}
    path.write_text(json.dumps(doc, indent=1))


def is_capture(folder: Path) -> bool:
    """True when ``folder`` looks like a capture (a calibration file, or a camera.json per view)."""
    return (folder / CALIBRATION).exists() or all((folder / view / "camera.json").exists()
                                                  for view in VIEWS)


def read_cameras(root: Path) -> dict[str, Camera]:
    """The rig from ``calibration.json``, else from each view's ``camera.json``."""
    calib = root / CALIBRATION
    if calib.exists():
        doc = read_json(calib)
        cams = doc.get("cameras")
        names = list(cams) if isinstance(cams, dict) else []
        missing = [v for v in VIEWS if not any(base_view(name) == v for name in names)]
        stray = [name for name in names if base_view(name) not in VIEWS]
        if missing or stray:
            raise ZapError(f"calibration has no camera for {missing}" if missing else
                           f"calibration names cameras of no view: {stray}", path=calib,
                           fix="give \"cameras\": {\"front\": {...}, \"side\": {...}, \"top\": {...}}, "
                               "or tiles of them (\"front-1\", \"front-2\", ...)")
        return {name: Camera.from_json(cams[name], calib) for name in names}
    cameras = {}
    for view in VIEWS:
        path = root / view / "camera.json"
        if not path.exists():
            raise ZapError(f"view '{view}' has no camera.json and there is no {CALIBRATION}",
                           path=root / view, fix="add calibration.json with width, height, K and "
                                                 "world_to_camera for every view")
        cameras[view] = Camera.from_json(read_json(path), path)
    return cameras


def depth_frames(sub: Path, scale: float) -> list[np.ndarray]:
    """``depth_000.png``, ``depth_001.png``, ... if present, else ``depth.png``."""
    frames = sorted(sub.glob("depth_[0-9]*.png"))
    return [read_depth(p, scale) for p in frames] if frames else [read_depth(sub / "depth.png", scale)]


def load_real_capture(folder: str | Path, goal: str | None = None,
                      depth_filter: DepthFilterConfig | None = DEFAULT_FILTER) -> Capture:
    """Read a capture folder; ``goal`` overrides ``goal.txt``. Errors name the file and the fix.

    ``depth_filter`` None keeps the depth exactly as stored (a single frame), e.g. to
    read back the twin's own clean views.
    """
    root = Path(folder)
    if not root.is_dir():
        raise ZapError("no such capture folder", path=root,
                       fix="pass a folder with calibration.json, front/, side/ and top/")
    cameras = read_cameras(root)
    rgb, depth = {}, {}
    for view, cam in cameras.items():
        sub = root / view
        rgb[view] = read_rgb(sub / "rgb.png")
        frames = depth_frames(sub, cam.depth_scale)
        for name, image in (("rgb.png", rgb[view]), ("depth.png", frames[0])):
            if image.shape[:2] != (cam.height, cam.width):
                raise ZapError(f"image is {image.shape[1]}x{image.shape[0]} but the calibration says "
                               f"{cam.width}x{cam.height}", path=sub / name,
                               fix="use the aligned (registered) images of that camera")
        if any(f.shape != frames[0].shape for f in frames):
            raise ZapError("depth frames differ in size", path=sub, fix="record every frame aligned")
        depth[view] = filter_depth(frames, depth_filter) if depth_filter is not None else frames[0]
    goal_file = root / "goal.txt"
    if goal is None and goal_file.exists():
        goal = goal_file.read_text(encoding="utf-8").strip() or None
    return Capture(root.resolve().name, goal, CameraRig(cameras), rgb, depth)
