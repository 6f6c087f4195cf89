"""Calibrated pinhole RGB-D cameras in the OpenCV convention, and the three-camera rig.

Everything downstream (segmentation, crops, grasp-time depth) only needs ``K`` and the
world-to-camera transform, so a real rig and the digital twin's rig are the same object:
the twin places its cameras with :func:`default_rig`, a real capture reads them from
``camera.json``. The world frame is the table frame: metres, z up, table top at z = 0.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from zap.errors import ZapError

VIEWS = ("front", "side", "top")
#: depth.png units per metre: uint16 millimetres, like a RealSense D435.
DEPTH_SCALE = 1000.0


@dataclass(frozen=True)
class Camera:
    """One pinhole camera: ``p_cam = world_to_camera @ p_world``; x right, y down, z forward."""

    width: int
    height: int
    K: np.ndarray
    world_to_camera: np.ndarray
    depth_scale: float = DEPTH_SCALE

    @property
    def camera_to_world(self) -> np.ndarray:
        return np.linalg.inv(self.world_to_camera)

    @property
    def position(self) -> np.ndarray:
        return self.camera_to_world[:3, 3]

    def pixel_rays(self) -> tuple[np.ndarray, np.ndarray]:
        """World-frame unit ray per pixel (row-major) and each ray's z per unit length.

        The second array converts a hit distance along the unit ray into the
        camera-z depth that a depth sensor reports.
        """
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        cam = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
        norm = np.linalg.norm(cam, axis=1)
        dirs = (cam / norm[:, None]) @ self.camera_to_world[:3, :3].T
        return dirs, 1.0 / norm

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) and camera-z depth (N,) of world points."""
        cam = points @ self.world_to_camera[:3, :3].T + self.world_to_camera[:3, 3]
        z = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = (cam[:, :2] / z[:, None]) * np.diag(self.K)[:2] + self.K[:2, 2]
        return uv, z

    def backproject(self, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points of the pixels with depth, and their flat pixel indices.

        ``depth`` is camera-z in metres with 0 meaning no measurement.
        """
        flat = depth.reshape(-1)
        idx = np.flatnonzero(flat > 0)
        v, u = np.divmod(idx, self.width)
        z = flat[idx]
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        cam = np.stack([(u - cx) / fx * z, (v - cy) / fy * z, z], axis=1)
        c2w = self.camera_to_world
        return cam @ c2w[:3, :3].T + c2w[:3, 3], idx

    def to_json(self) -> dict:
        return {"width": self.width, "height": self.height, "K": self.K.tolist(),
                "world_to_camera": self.world_to_camera.tolist(), "depth_scale": self.depth_scale}

    @classmethod
    def from_json(cls, data: dict, source: Path) -> Camera:
        """Read one camera; every malformed field is a :class:`ZapError` naming ``source``."""
        try:
            width, height = int(data["width"]), int(data["height"])
            K = np.asarray(data["K"], dtype=float)
            w2c = np.asarray(data["world_to_camera"], dtype=float)
            scale = float(data.get("depth_scale", DEPTH_SCALE))
        except (KeyError, TypeError, ValueError) as exc:
            raise ZapError(f"camera is missing or has a bad field ({exc.__class__.__name__}: {exc})",
                           path=source, fix="give width, height, K (3x3), world_to_camera (4x4)"
                           " and optionally depth_scale") from None
        if K.shape != (3, 3) or w2c.shape != (4, 4) or width <= 0 or height <= 0 or scale <= 0:
            raise ZapError("camera needs K 3x3, world_to_camera 4x4, positive size and depth_scale",
                           path=source, fix="write the OpenCV intrinsics and extrinsics")
        rot = w2c[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-4):
            raise ZapError("world_to_camera rotation is not orthonormal", path=source,
                           fix="write a rigid transform (rotation + translation), metres")
        return cls(width, height, K, w2c, scale)


@dataclass(frozen=True)
class RigConfig:
    """Where the twin's three cameras stand: elevation above the table per view (degrees).

    A view whose camera would see part of the layout from beyond ``max_range`` is taken
    from several poses instead (:func:`view_tiles`), as a camera on the arm or on a rail
    does: the layout is cut into equal tiles along x and y, each framed from the view's
    direction by a camera of its own, named ``view-1``, ``view-2``, ... A D435's noise
    grows as the square of the range, so this keeps it bounded whatever the layout's size.

    Front stays low, side higher and top nearly overhead, so the views differ in
    height as the paper's rig does and a part hidden in one is seen by another.
    The 615 px focal length at 640x480 matches a D435 colour stream. With ``portrait``
    a camera is mounted on its side (480 x 640) where that frames the layout closer.
    """

    width: int = 640
    height: int = 480
    focal_px: float = 615.0
    elevation: dict[str, float] = field(
        default_factory=lambda: {"front": 30.0, "side": 50.0, "top": 82.0})
    margin: float = 0.06  # fraction of the image kept free around the layout
    portrait: bool = True
    max_range: float | None = 1.6  # metres from a camera to its box's farthest corner; None: one pose
    max_tiles: int = 8  # per axis of the layout


PORTRAIT_GAIN = 0.95  # portrait only when it stands at least 5 % closer: a camera's usual mount otherwise
AZIMUTH = {"front": -90.0, "side": 0.0, "top": -90.0}  # camera stands on -y, +x, -y (degrees)


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """World-to-camera for a camera at ``eye`` facing ``target`` with the world z up-ish."""
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    w2c = np.eye(4)
    w2c[:3, :3] = np.stack([right, down, forward])
    w2c[:3, 3] = -w2c[:3, :3] @ eye
    return w2c


def fit_camera(view: str, bounds: np.ndarray, config: RigConfig) -> Camera:
    """Place one camera of the rig on its viewing direction just far enough to see the whole box,
    in landscape or (``config.portrait``) portrait, whichever stands closer.

    Depth noise grows with the square of the distance. The side camera looks along the
    layout's x, so a long layout fills its short image side: on the 1.25 m bookcase
    layout, portrait brings it from 1.79 m to 1.44 m (noise 0.65x), and the panels that
    the noise had joined come apart.
    """
    landscape = frame_box(bounds, config.elevation[view], AZIMUTH[view], config)
    if not config.portrait or config.width == config.height:
        return landscape
    portrait = frame_box(bounds, config.elevation[view], AZIMUTH[view],
                         replace(config, width=config.height, height=config.width))
    centre = bounds.mean(axis=0)
    gain = np.linalg.norm(portrait.position - centre) / np.linalg.norm(landscape.position - centre)
    return portrait if gain < PORTRAIT_GAIN else landscape


def in_frame(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Which points project inside ``camera``'s image."""
    uv, z = camera.project(points)
    return (z > 0) & np.all((uv >= 0) & (uv <= [camera.width - 1, camera.height - 1]), axis=1)


def tile_grid(bounds: np.ndarray, nx: int, ny: int) -> list[np.ndarray]:
    """The box cut into ``nx`` x ``ny`` equal boxes in plan (2x3 arrays), row by row along x."""
    xs = np.linspace(bounds[0, 0], bounds[1, 0], nx + 1)
    ys = np.linspace(bounds[0, 1], bounds[1, 1], ny + 1)
    return [np.array([[xs[i], ys[j], bounds[0, 2]], [xs[i + 1], ys[j + 1], bounds[1, 2]]])
            for j in range(ny) for i in range(nx)]


def reach(camera: Camera, bounds: np.ndarray) -> float:
    """Distance from the camera to the farthest floor corner of the box it frames: the range
    of the noisiest depth it measures there."""
    corners = np.array([[x, y, bounds[0, 2]] for x in bounds[:, 0] for y in bounds[:, 1]])
    return float(np.linalg.norm(corners - camera.position, axis=1).max())


def view_tiles(view: str, bounds: np.ndarray, config: RigConfig) -> dict[str, Camera]:
    """The cameras of one view: one when it sees the whole box within ``max_range``, else the
    fewest equal tiles (ties: the nearer) whose cameras each see their own tile within it.

    Tiles of one box are the same size, so one trial camera per grid tells the range of all.
    When even ``max_tiles`` per axis stay out of range, the finest grid is used.
    """
    whole = fit_camera(view, bounds, config)
    if config.max_range is None or reach(whole, bounds) <= config.max_range:
        return {view: whole}
    trials = []  # (out of range?, tiles (most first when out of range), range, nx, ny)
    for nx in range(1, config.max_tiles + 1):
        for ny in range(1, config.max_tiles + 1):
            tile = tile_grid(bounds, nx, ny)[0]
            dist = reach(fit_camera(view, tile, config), tile)
            far = dist > config.max_range
            trials.append((far, -nx * ny if far else nx * ny, dist, nx, ny))
    nx, ny = min(trials)[3:]
    return {f"{view}-{k}": fit_camera(view, tile, config)
            for k, tile in enumerate(tile_grid(bounds, nx, ny), start=1)}


def base_view(name: str) -> str:
    """The view a camera belongs to: ``top-3`` (a tile of the top view) -> ``top``."""
    return name.split("-", 1)[0]


def nearest_per_view(cameras: dict[str, Camera], point: np.ndarray) -> dict[str, Camera]:
    """Per view (front, side, top), its camera nearest to ``point`` among those whose image
    holds it: where a tiled view sees that spot from. The farther tiles of one view add only
    noisier pixels of the same side of a part (and cost time); an untiled rig frames the whole
    layout in every view, so there each view is its own nearest."""
    best: dict[str, tuple[float, str]] = {}
    for name, cam in cameras.items():
        if not in_frame(cam, point[None])[0]:
            continue
        dist = float(np.linalg.norm(cam.position - point))
        view = base_view(name)
        if view not in best or dist < best[view][0]:
            best[view] = (dist, name)
    return {name: cameras[name] for _, name in best.values()}


def frame_box(bounds: np.ndarray, elevation_deg: float, azimuth_deg: float,
              config: RigConfig, target: np.ndarray | None = None) -> Camera:
    """A camera looking from (elevation, azimuth) at ``target`` (default: the box's floor
    centre, on the table), just far enough to see the whole box (2x3 array of min/max)
    within the config's margin."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    back = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    if target is None:
        target = np.array([(bounds[0, 0] + bounds[1, 0]) / 2, (bounds[0, 1] + bounds[1, 1]) / 2,
                           bounds[0, 2]])
    K = np.array([[config.focal_px, 0, (config.width - 1) / 2],
                  [0, config.focal_px, (config.height - 1) / 2], [0, 0, 1]])
    rot = look_at(target + back, target)[:3, :3]
    corners = np.array([[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1] for z in bounds[:, 2]])
    local = (corners - target) @ rot.T  # camera axes, origin at the target
    tan_x = (1 - 2 * config.margin) * (config.width / 2) / config.focal_px
    tan_y = (1 - 2 * config.margin) * (config.height / 2) / config.focal_px
    # a corner at local (x, y, z) is inside when |x| <= (z + d) tan_x: solve for the distance d
    dist = float(np.max(np.concatenate([np.abs(local[:, 0]) / tan_x - local[:, 2],
                                        np.abs(local[:, 1]) / tan_y - local[:, 2]])))
    dist = max(dist, float(np.max(-local[:, 2])) + 0.05)  # never inside the box
    return Camera(config.width, config.height, K, look_at(target + back * dist, target))


@dataclass
class CameraRig:
    """The cameras by view name, in the order front, side, top."""

    cameras: dict[str, Camera]

    @property
    def views(self) -> list[str]:
        return list(self.cameras)

    def __getitem__(self, view: str) -> Camera:
        return self.cameras[view]

    def save(self, path: Path) -> None:
        data = {view: cam.to_json() for view, cam in self.cameras.items()}
        path.write_text(json.dumps(data, indent=1))

    @classmethod
    def load(cls, path: Path) -> CameraRig:
        if not path.exists():
            raise ZapError("cameras.json is missing", path=path, fix="rerun `zap observe`")
        data = json.loads(path.read_text())
        return cls({view: Camera.from_json(cam, path) for view, cam in data.items()})


def default_rig(bounds: np.ndarray, config: RigConfig | None = None) -> CameraRig:
    """The twin's front/side/top rig framing a table-frame box (2x3 array of min/max); a view
    is tiled where its one camera would stand beyond ``max_range``."""
    cfg = config or RigConfig()
    return CameraRig({name: cam for view in VIEWS for name, cam in view_tiles(view, bounds, cfg).items()})
