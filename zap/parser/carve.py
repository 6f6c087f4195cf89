"""Depth-aware space carving: the cross-view-consistent solid behind a part's three crops.

One view alone only sees the front skin of a part; the three calibrated views
together bound the solid (the paper's orthogonal-projection prior). A voxel is
kept unless some view *proves* it empty: it projects outside the part's crop,
or in front of the surface that view measured, or onto something seen behind
it. Voxels hidden from every camera (the underside on the table) stay filled,
so the result is a conservative hull, and :func:`carve` also reports which
kept voxels lie on a measured surface (``seen``) so later stages can tell
measured geometry from assumed geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraCrop:
    """One camera's view of one part: the crop arrays plus where the crop sits in the image."""

    K: np.ndarray  # (3, 3) pinhole intrinsics
    world_to_camera: np.ndarray  # (4, 4) OpenCV convention (x right, y down, z forward)
    width: int
    height: int
    bbox: tuple[int, int, int, int]  # x0, y0, x1, y1 (x1, y1 exclusive) in full-image pixels
    mask: np.ndarray  # (h, w) bool: pixels of this part
    depth: np.ndarray  # (h, w) float metres along the optical axis, 0 = no reading


@dataclass(frozen=True)
class Grid:
    """A box-shaped voxel grid: centre ``origin + R @ ((idx + 0.5) * pitch)`` in the table frame."""

    origin: np.ndarray  # (3,) table-frame position of the grid's low corner
    rotation: np.ndarray  # (3, 3) columns are the grid axes in the table frame
    pitch: float
    shape: tuple[int, int, int]

    def centres(self) -> np.ndarray:
        """Table-frame centres of every voxel, C order, shape (N, 3)."""
        idx = np.indices(self.shape, dtype=np.float32).reshape(3, -1).T
        local = (idx + 0.5) * self.pitch
        return self.origin + local @ self.rotation.T


def _project(view: CameraCrop, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cam = points @ view.world_to_camera[:3, :3].T + view.world_to_camera[:3, 3]
    z = cam[:, 2]
    safe = np.where(z > 1e-9, z, 1e-9)
    u = view.K[0, 0] * cam[:, 0] / safe + view.K[0, 2]
    v = view.K[1, 1] * cam[:, 1] / safe + view.K[1, 2]
    # Pixel (c, r) is centred on integer coordinates, as zap.perception.camera casts its rays.
    return np.floor(u + 0.5).astype(np.int64), np.floor(v + 0.5).astype(np.int64), z


def carve_view(view: CameraCrop, points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(empty, on_surface) for each point as proven by one view.

    ``empty``: the view sees through the point (outside the part's crop with
    nothing in front, or in front of the measured depth). ``on_surface``: the
    point lies within ``tol`` of the part surface this view measured.
    """
    col, row, z = _project(view, points)
    in_image = (col >= 0) & (col < view.width) & (row >= 0) & (row < view.height) & (z > 0)
    x0, y0, x1, y1 = view.bbox
    in_crop = in_image & (col >= x0) & (col < x1) & (row >= y0) & (row < y1)
    empty = in_image & ~in_crop  # the crop is the part's whole visible extent
    on_surface = np.zeros(len(points), dtype=bool)
    if in_crop.any():
        r = row[in_crop] - y0
        c = col[in_crop] - x0
        inside = (r < view.mask.shape[0]) & (c < view.mask.shape[1])
        r, c = np.minimum(r, view.mask.shape[0] - 1), np.minimum(c, view.mask.shape[1] - 1)
        m = view.mask[r, c] & inside
        d = view.depth[r, c]
        zc = z[in_crop]
        has_depth = d > 0
        # Part pixel: empty in front of the measured surface.
        part_empty = m & has_depth & (zc < d - tol)
        # Other pixel: empty if what it shows lies behind the point, or nothing was measured.
        other_empty = ~m & (~has_depth | (d > zc + tol))
        sub_empty = part_empty | other_empty
        sub_surface = m & has_depth & (np.abs(zc - d) <= tol)
        empty[np.flatnonzero(in_crop)] = sub_empty
        on_surface[np.flatnonzero(in_crop)] = sub_surface
    return empty, on_surface


def carve(
    views: list[CameraCrop], grid: Grid, tol: float, floor_z: float | None = None,
    lift: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Occupancy and measured-surface flags of ``grid`` (both bool, ``grid.shape``).

    ``floor_z`` is the table top: nothing of a staged part lies below it. Within
    ``lift`` of the table depth cannot tell part from table (the table behind a
    voxel is as far as the voxel itself), so that slab is not carved but copied
    from the layer just above it: parts rest on the table on their lowest face.
    """
    centres = grid.centres()
    keep = np.ones(len(centres), dtype=bool)
    seen = np.zeros(len(centres), dtype=bool)
    low = np.zeros(len(centres), dtype=bool)
    if floor_z is not None:
        keep &= centres[:, 2] >= floor_z
        low = keep & (centres[:, 2] < floor_z + lift)
        keep &= ~low
    for view in views:
        idx = np.flatnonzero(keep)
        empty, surface = carve_view(view, centres[idx], tol)
        keep[idx[empty]] = False
        seen[idx[surface & ~empty]] = True
    seen &= keep
    if low.any() and floor_z is not None:
        above = centres[low].copy()
        above[:, 2] = floor_z + lift + 0.5 * grid.pitch
        keep[np.flatnonzero(low)] = _lookup(grid, keep, above)
    return keep.reshape(grid.shape), seen.reshape(grid.shape)


def _lookup(grid: Grid, flags: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``flags`` (flat, C order) of the voxels containing ``points``; False outside the grid."""
    local = (points - grid.origin) @ grid.rotation / grid.pitch
    idx = np.floor(local).astype(np.int64)
    shape = np.array(grid.shape)
    inside = np.all((idx >= 0) & (idx < shape), axis=1)
    out = np.zeros(len(points), dtype=bool)
    flat = np.ravel_multi_index(idx[inside].T, grid.shape)
    out[inside] = flags[flat]
    return out
