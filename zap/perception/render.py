"""CPU RGB-D rendering of the preparation region by embree ray casting, one ray per pixel.

No display or GPU is needed: trimesh's embree intersector returns the first
triangle each ray hits (about 30 ms per 640x480 view once the BVH is built), and
the hit distance follows exactly from that triangle's plane. The table is an
analytic rectangle at z = 0. Depth is camera-z in metres, quantised to the
millimetres that ``depth.png`` stores, optionally with seeded D435-like noise.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector

from zap.perception.camera import Camera, CameraRig

BACKGROUND = np.array([0.23, 0.24, 0.26])
TABLE_ALBEDO = np.array([0.86, 0.83, 0.76])


@dataclass(frozen=True)
class DepthNoise:
    """Stereo-like depth error: Gaussian with sigma growing as z^2, holes at edges and at random.

    A D435 at 1 m reports depth with about 2 mm RMS error that grows with the
    square of the distance, and loses pixels where one of its two imagers is
    shadowed, i.e. along depth discontinuities.
    """

    sigma_at_1m: float = 0.002
    dropout: float = 0.003
    edge_dropout: float = 0.5
    edge_jump: float = 0.01
    seed: int = 0

    def apply(self, depth: np.ndarray, stream: int = 0) -> np.ndarray:
        """Noisy copy of ``depth``; ``stream`` gives each camera its own reproducible draw."""
        rng = np.random.default_rng([self.seed, stream])
        valid = depth > 0
        noisy = depth + rng.normal(size=depth.shape) * self.sigma_at_1m * depth**2
        padded = np.pad(depth, 1, mode="edge")
        jump = np.zeros(depth.shape, dtype=bool)
        for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):
            neighbour = padded[dy:dy + depth.shape[0], dx:dx + depth.shape[1]]
            jump |= np.abs(neighbour - depth) > self.edge_jump
        lost = (jump & (rng.random(depth.shape) < self.edge_dropout))
        lost |= rng.random(depth.shape) < self.dropout
        return np.where(valid & ~lost, np.maximum(noisy, 0.0), 0.0)


def noisy_frames(depth: np.ndarray, noise: DepthNoise, camera: int, frames: int,
                 depth_scale: float) -> list[np.ndarray]:
    """``frames`` independent noisy reads of one camera's clean depth, quantised as stored.

    The scene is static, so a real camera's consecutive frames differ only by sensor noise;
    each frame draws its own noise stream (camera, frame), reproducibly from the seed.
    """
    return [(np.clip(np.round(noise.apply(depth, camera * 1000 + k) * depth_scale), 0, 65535)
             / depth_scale).astype(np.float32) for k in range(frames)]


@dataclass(frozen=True)
class RenderConfig:
    """Shading and sensor options; the light comes from above, front-left."""

    noise: DepthNoise | None = None
    light: tuple[float, float, float] = (-0.4, -0.6, 1.0)
    ambient: float = 0.35
    diffuse: float = 0.6
    specular: float = 0.25
    shininess: float = 40.0
    table_margin: float = 0.35  # table extends this fraction of the layout size beyond it
    table: bool = True  # draw the analytic table at z = 0 (off when a scene models its own)


@dataclass
class RenderedView:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, 0 = no data, quantised to millimetres
    gt: np.ndarray  # (H, W) uint16 ground-truth instance: 0 table/background, i + 1 part i


def part_colour(index: int) -> np.ndarray:
    """Deterministic, well separated colours: hues step by the golden ratio."""
    hue = (0.07 + index * 0.618034) % 1.0
    sat = 0.55 + 0.2 * ((index * 7) % 3) / 2
    return np.array(colorsys.hsv_to_rgb(hue, sat, 0.9))


def table_texture(points: np.ndarray) -> np.ndarray:
    """Light wood-like grain with faint 10 cm grid lines, so the table reads as a surface."""
    x, y = points[:, 0], points[:, 1]
    grain = 0.035 * np.sin(2 * np.pi * (x * 37 + 0.8 * np.sin(y * 9.0)))
    near_line = np.minimum(np.abs(((x + 0.05) % 0.1) - 0.05), np.abs(((y + 0.05) % 0.1) - 0.05))
    line = np.where(near_line < 0.0015, -0.08, 0.0)
    return TABLE_ALBEDO[None, :] * (1.0 + grain + line)[:, None]


class SceneRenderer:
    """The parts of one scene in the table frame, ready to be seen from any camera."""

    def __init__(self, meshes: list[trimesh.Trimesh], config: RenderConfig | None = None,
                 colours: np.ndarray | None = None):
        """``colours`` (one RGB in [0, 1] per mesh) replace the parts' distinct colours."""
        self.config = config or RenderConfig()
        self.mesh = trimesh.util.concatenate(meshes)
        self.face_part = np.repeat(np.arange(len(meshes)), [len(m.faces) for m in meshes])
        self.colours = np.array([part_colour(i) for i in range(len(meshes))]) if colours is None \
            else np.asarray(colours, dtype=float)
        self.intersector = RayMeshIntersector(self.mesh)
        lo, hi = self.mesh.bounds
        grow = self.config.table_margin * float(np.max(hi[:2] - lo[:2]))
        self.table = np.array([lo[:2] - grow, hi[:2] + grow])

    def render(self, camera: Camera, stream: int = 0) -> RenderedView:
        cfg = self.config
        dirs, z_per_t = camera.pixel_rays()
        eye = camera.position
        origins = np.broadcast_to(eye, dirs.shape)
        tri = self.intersector.intersects_first(origins, dirs)
        hit = tri >= 0
        normals = np.zeros_like(dirs)
        t = np.full(len(dirs), np.inf)
        n_hit = self.mesh.face_normals[tri[hit]]
        v0 = self.mesh.vertices[self.mesh.faces[tri[hit], 0]]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_hit = np.einsum("ij,ij->i", v0 - eye, n_hit) / np.einsum("ij,ij->i", dirs[hit], n_hit)
        good = np.isfinite(t_hit) & (t_hit > 0)
        hit[np.flatnonzero(hit)[~good]] = False
        t[hit] = t_hit[good]
        normals[hit] = n_hit[good]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_table = np.where(dirs[:, 2] < 0, -eye[2] / dirs[:, 2], np.inf)
        table_pts = eye + dirs * np.where(np.isfinite(t_table), t_table, 0.0)[:, None]
        on_table = (~hit & np.isfinite(t_table) & cfg.table
                    & np.all((table_pts[:, :2] >= self.table[0]) & (table_pts[:, :2] <= self.table[1]),
                             axis=1))
        t[on_table] = t_table[on_table]
        normals[on_table] = [0.0, 0.0, 1.0]

        albedo = np.tile(BACKGROUND, (len(dirs), 1))
        albedo[hit] = self.colours[self.face_part[tri[hit]]]
        albedo[on_table] = table_texture(table_pts[on_table])
        seen = hit | on_table
        flip = np.einsum("ij,ij->i", normals, dirs) > 0  # open meshes: shade the side we see
        normals[flip] *= -1
        light = np.asarray(cfg.light, dtype=float)
        light /= np.linalg.norm(light)
        half = light[None, :] - dirs
        half /= np.linalg.norm(half, axis=1, keepdims=True)
        lambert = np.clip(normals @ light, 0.0, 1.0)
        spec = np.clip(np.einsum("ij,ij->i", normals, half), 0.0, 1.0) ** cfg.shininess
        shade = albedo * (cfg.ambient + cfg.diffuse * lambert)[:, None]
        shade += (cfg.specular * spec * hit)[:, None]
        shade[~seen] = BACKGROUND
        rgb = (np.clip(shade, 0, 1) * 255 + 0.5).astype(np.uint8)

        shape = (camera.height, camera.width)
        depth = np.where(seen, t * z_per_t, 0.0).reshape(shape)
        if cfg.noise is not None:
            depth = cfg.noise.apply(depth, stream)
        depth_mm = np.clip(np.round(depth * camera.depth_scale), 0, 65535)
        gt = np.zeros(len(dirs), dtype=np.uint16)
        gt[hit] = self.face_part[tri[hit]] + 1
        return RenderedView(rgb.reshape(*shape, 3), (depth_mm / camera.depth_scale)
                            .astype(np.float32), gt.reshape(shape))

    def render_rig(self, rig: CameraRig) -> dict[str, RenderedView]:
        return {view: self.render(cam, i) for i, (view, cam) in enumerate(rig.cameras.items())}
