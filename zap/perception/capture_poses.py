"""Where a real rig's cameras must stand for one layout, and which camera takes which pose.

The twin frames a large layout from several poses per view (:func:`~zap.perception.camera.
default_rig` tiles a view whose one camera would stand beyond the D435's useful range). A
real capture must do the same, or its depth is noisier than the twin's and segmentation
fails where the benchmark said it held. So the poses the twin would use are written out
for the cell (``zap.capture-poses/1``, docs/formats.md): the recorder reads them to know
which views to take, and the operator (or the arm holding a camera) to know where to stand.
The extrinsics of a capture are still measured (e.g. a calibration board): a camera put
down by hand is never exactly where it was planned.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from zap.assembly.load import read_json
from zap.errors import ZapError
from zap.perception.camera import VIEWS, CameraRig, RigConfig, base_view, default_rig

POSES_FORMAT = "zap.capture-poses/1"
FRAME = "table, metres, z up, table top at z = 0"


def plan_poses(bounds: np.ndarray, config: RigConfig | None = None) -> CameraRig:
    """The twin's cameras for a layout box (2x3 min/max, table frame): the poses to record."""
    return default_rig(np.asarray(bounds, dtype=float), config)


def aim_point(world_to_camera: np.ndarray) -> list[float]:
    """Where a camera's optical axis meets the table (z = 0): what the operator aims it at."""
    to_world = np.linalg.inv(world_to_camera)
    position, forward = to_world[:3, 3], to_world[:3, 2]
    t = -position[2] / forward[2] if forward[2] < 0 else 0.0
    return [round(float(x), 4) for x in position + t * forward]


def write_poses(path: Path, rig: CameraRig, bounds: np.ndarray) -> None:
    """Write the poses file: per pose its ``world_to_camera``, position, aim point and the image
    size the twin frames it with (``height > width``: the camera is mounted on its side)."""
    doc = {"format": POSES_FORMAT, "frame": FRAME,
           "layout": np.asarray(bounds, dtype=float).round(4).tolist(),
           "poses": {name: {"world_to_camera": cam.world_to_camera.round(6).tolist(),
                            "position": cam.position.round(4).tolist(), "aim": aim_point(cam.world_to_camera),
                            "width": cam.width, "height": cam.height}
                     for name, cam in rig.cameras.items()}}
    path.write_text(json.dumps(doc, indent=1))


def check_views(names: list[str], path: Path) -> None:
    """Every name is a view or a tile of one (``front-2``), and every view has at least one."""
    stray = [n for n in names if base_view(n) not in VIEWS]
    missing = [v for v in VIEWS if not any(base_view(n) == v for n in names)]
    if stray or missing:
        raise ZapError(f"names poses of no view: {stray}" if stray else f"has no pose for {missing}",
                       path=path, fix="name each pose front, side, top or a tile of one "
                                      "(front-1, front-2, ...), every view at least once")


def read_poses(path: Path) -> dict[str, np.ndarray]:
    """The planned ``world_to_camera`` per pose name, in the file's order."""
    doc = read_json(path)
    poses = doc.get("poses")
    if doc.get("format") != POSES_FORMAT or not isinstance(poses, dict):
        raise ZapError(f"format is {doc.get('format')!r}, expected {POSES_FORMAT!r} with \"poses\"",
                       path=path, fix="write it with `python -m zap.perception.realsense_record plan`")
    check_views(list(poses), path)
    return {name: rigid(entry.get("world_to_camera") if isinstance(entry, dict) else None, name, path)
            for name, entry in poses.items()}


def read_extrinsics(path: Path) -> dict[str, np.ndarray]:
    """Measured ``world_to_camera`` per pose name: ``{"front": 4x4, "front-2": 4x4, ...}``."""
    doc = read_json(path)
    check_views(list(doc), path)
    return {name: rigid(matrix, name, path) for name, matrix in doc.items()}


def rigid(matrix: object, name: str, path: Path) -> np.ndarray:
    """A 4x4 rigid transform, or an error naming the pose and the file."""
    try:
        m = np.asarray(matrix, dtype=float)
    except (TypeError, ValueError):
        m = np.zeros(0)
    rot = m[:3, :3] if m.shape == (4, 4) else None
    if rot is None or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-4) \
            or not np.allclose(m[3], [0, 0, 0, 1]):
        raise ZapError(f"pose '{name}' is not a 4x4 rigid world_to_camera", path=path,
                       fix="write rotation and translation (metres, OpenCV axes) as 4 rows of 4")
    return m


def recording_order(names: list[str], serials: dict[str, str]) -> list[tuple[str, list[str]]]:
    """Which camera takes which poses, one camera after the other: a pose's own serial
    (``front-2=...``) if given, else its view's (``front=...``), so one camera can take
    every tile of its view in turn."""
    order: dict[str, list[str]] = {}
    for name in names:
        serial = serials.get(name) or serials.get(base_view(name))
        if serial is None:
            raise ZapError(f"--serials names no camera for pose '{name}'",
                           fix=f"add {base_view(name)}=SERIAL (or {name}=SERIAL) to --serials")
        order.setdefault(serial, []).append(name)
    return list(order.items())
