"""Render and compare: does a posed twin part predict the depth the cameras measured?

Registration's point residual and coverage cannot tell near-twins apart: two posts that
differ by a 10 mm cross-pin hole (1.5 % of their volume) fit the same points to within
the sensor's noise, and a 10 mm hole is closed over by coverage's 3-voxel radius. What
does tell them apart is the depth image itself: through the hole a camera sees the table,
30 mm beyond where the solid post's face would be. So each candidate (part, pose) is
ray-cast into every camera over the instance's pixels (the posed part on the fitted
table plane), and the pixels where the measurement is off the prediction by more than
``tolerance`` are counted: a wrong twin is contradicted where it differs, the right one
nowhere but at noise. This is the hypothesis verification of BOP-style pose estimators
(their VSD error counts the same pixels).

Pixels next to the predicted silhouette are left out (the two twins' poses differ by a
fraction of a pixel there, and a one-pixel shift of an edge is 30 mm of depth), and so are
pixels that segmentation gave to another instance (a part standing behind).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import trimesh
from scipy import ndimage
from trimesh.ray.ray_pyembree import RayMeshIntersector

from zap.perception.camera import Camera, nearest_per_view

EDGE = np.ones((3, 3), dtype=bool)
MAX_RAYS = 6000  # per view and pose; a larger window is sampled on a coarser grid


@dataclass
class View:
    """One camera's measured depth and segmentation labels, with its pixel rays."""

    camera: Camera
    depth: np.ndarray  # (H, W) camera-z metres, 0 = no data
    labels: np.ndarray  # (H, W) instance label per pixel, 0 = none
    name: str  # the camera's name in the rig: a view, or a tile of one (``top-2``)

    @cached_property
    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit ray and camera-z per unit length of every pixel (only when a check needs them)."""
        return self.camera.pixel_rays()


@dataclass
class DepthEvidence:
    """What the cameras measured, to check posed parts against."""

    views: list[View]
    plane: np.ndarray  # (4,) the fitted table plane
    tolerance: float  # metres: a pixel this far off its prediction contradicts it
    tracers: dict[int, RayMeshIntersector] = field(default_factory=dict, repr=False)

    def tracer(self, mesh: trimesh.Trimesh) -> RayMeshIntersector:
        key = id(mesh)
        if key not in self.tracers:
            self.tracers[key] = RayMeshIntersector(mesh)
        return self.tracers[key]


def predicted_depth(view: View, mesh: trimesh.Trimesh, tracer: RayMeshIntersector, pose: np.ndarray,
                    plane: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Camera-z depth on the pixel grid ``ys`` x ``xs`` of ``mesh`` at ``pose`` on the table
    plane, and where the part itself was hit."""
    flat = (ys[:, None] * view.camera.width + xs[None, :]).reshape(-1)
    all_dirs, z_per_t = view.rays
    dirs, eye = all_dirs[flat], view.camera.position
    inv = np.linalg.inv(pose)  # rays into the mesh frame: one BVH per part, any pose
    origins = np.broadcast_to(inv[:3, :3] @ eye + inv[:3, 3], dirs.shape)
    local = dirs @ inv[:3, :3].T
    tri = tracer.intersects_first(origins, local)
    hit = tri >= 0
    t = np.full(len(flat), np.inf)
    normal = mesh.face_normals[tri[hit]]
    v0 = mesh.vertices[mesh.faces[tri[hit], 0]]
    with np.errstate(divide="ignore", invalid="ignore"):
        t[hit] = np.einsum("ij,ij->i", v0 - origins[hit], normal) / np.einsum("ij,ij->i", local[hit], normal)
        t_table = -(plane[:3] @ eye + plane[3]) / (dirs @ plane[:3])
    hit &= np.isfinite(t) & (t > 0)
    t = np.where(hit, t, np.where(t_table > 0, t_table, np.inf))
    shape = (len(ys), len(xs))
    return (t * z_per_t[flat]).reshape(shape), hit.reshape(shape)


def window_of(camera: Camera, points: np.ndarray, pad: int) -> tuple[int, int, int, int] | None:
    uv, z = camera.project(points)
    if np.any(z <= 0):
        return None
    lo = np.floor(uv.min(axis=0)).astype(int) - pad
    hi = np.ceil(uv.max(axis=0)).astype(int) + pad + 1
    x0, y0 = max(lo[0], 0), max(lo[1], 0)
    x1, y1 = min(hi[0], camera.width), min(hi[1], camera.height)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def nearest_views(views: list[View], corners: np.ndarray) -> list[tuple[View, tuple[int, int, int, int]]]:
    """The views to check a part in, with its pixel window: per view direction the tile nearest
    to it (:func:`~zap.perception.camera.nearest_per_view`). Twelve tiles of a large board
    piled up more noise and silhouette pixels than the 8 mm holes that tell a top board
    from a bottom one."""
    named = {view.name: view for view in views}
    chosen = nearest_per_view({name: view.camera for name, view in named.items()}, corners.mean(axis=0))
    out = []
    for name in chosen:
        window = window_of(named[name].camera, corners, 2)
        if window is not None:
            out.append((named[name], window))
    return out


def contradicted(evidence: DepthEvidence, mesh: trimesh.Trimesh, hull: np.ndarray, pose: np.ndarray,
                 label: int) -> float:
    """Pixels, over all views, whose measured depth is off ``mesh`` at ``pose`` by more than the
    tolerance; ``label`` is the instance's segmentation label (its pixels and free ones count).
    A window of more than ``MAX_RAYS`` pixels is sampled every ``step`` pixels, each sample
    counting for ``step**2`` (a part that large in the image shows a 10 mm hole on a dozen
    samples still)."""
    count = 0.0
    corners = hull @ pose[:3, :3].T + pose[:3, 3]
    tracer = evidence.tracer(mesh)
    for view, window in nearest_views(evidence.views, corners):
        x0, y0, x1, y1 = window
        step = max(1, int(np.ceil(np.sqrt((x1 - x0) * (y1 - y0) / MAX_RAYS))))
        ys, xs = np.arange(y0, y1, step), np.arange(x0, x1, step)
        depth, hit = predicted_depth(view, mesh, tracer, pose, evidence.plane, ys, xs)
        seen = view.depth[np.ix_(ys, xs)]
        owner = view.labels[np.ix_(ys, xs)]
        body = ndimage.binary_fill_holes(hit)  # a through hole is inside the part's outline
        steady = ndimage.binary_erosion(body, EDGE) | ndimage.binary_erosion(~body, EDGE, border_value=1)
        usable = steady & (seen > 0) & ((owner == 0) | (owner == label)) & np.isfinite(depth)
        count += step**2 * np.count_nonzero(np.abs(seen - depth)[usable] > evidence.tolerance)
    return count
