"""The deterministic geometric stream: metric box, centroid, volume and axes of one part.

Everything here is measured from the three calibrated views (see
:mod:`zap.parser.carve`), never guessed: the part is carved once on a coarse
table-aligned grid to find its oriented box, then again on a fine grid aligned
with that box (the *part frame*), which is what the interface detector reads.

Part frame convention (shared with the benchmark's ground truth): the axes are
the oriented box's, ordered by extent, largest first (x, y, z); where two
extents tie within 3 % the pair is turned to line up with the table axes; each
axis is signed so that its largest table-frame component is positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from zap.parser.carve import CameraCrop, Grid, carve

COARSE_CELLS = 40  # voxels along the largest extent for the box search
FINE_CELLS = 112  # voxels along the largest extent of the part-frame grid
MAX_FINE_VOXELS = 900_000  # cap per part; thin plates stay fine, cubes coarsen a little
THIN_CELLS = 4  # voxels across the thinnest extent, at least (within the cap)
TIE = 0.03


@dataclass
class PartGeometry:
    """The carved solid of one part in its own frame, plus the numbers the dossier reports."""

    grid: Grid  # part-frame grid (its rotation columns are the part axes)
    occupied: np.ndarray  # bool, grid.shape
    seen: np.ndarray  # bool, grid.shape: occupied and on a measured surface
    axes: np.ndarray  # (3, 3) rows: part axes x, y, z in the table frame
    dims: np.ndarray  # (3,) tight extent along the part axes, m, descending
    center: np.ndarray  # (3,) box centre, table frame
    aabb_dims: np.ndarray
    centroid: np.ndarray  # volume centroid, table frame
    volume: float
    principal_axes: np.ndarray  # (3, 3) rows, inertia axes of the solid, largest spread first
    depth_step: float = 0.001  # depth quantisation of the views, m: finer steps are not real


def _signed(axis: np.ndarray) -> np.ndarray:
    """Sign an axis so that its dominant table component is positive (deterministic frames)."""
    k = int(np.argmax(np.abs(axis) + 1e-9 * np.array([3.0, 2.0, 1.0])))
    return axis if axis[k] > 0 else -axis


def _untie(axes: np.ndarray, dims: np.ndarray) -> np.ndarray:
    """Turn axes whose extents tie (a square or round cross-section) onto the table axes.

    The box search returns any rotation about a round part's axis; snapping the
    tied pair to the table frame makes the frame repeatable across identical parts.
    """
    axes = axes.copy()
    for i, j in ((0, 1), (1, 2), (0, 2)):
        if abs(dims[i] - dims[j]) > TIE * max(dims[i], 1e-9):
            continue
        k = 3 - i - j
        normal = axes[k]
        best = None
        for world in np.eye(3):
            proj = world - normal * (world @ normal)
            n = np.linalg.norm(proj)
            if n > 0.5 and (best is None or n > best[0]):
                best = (n, proj / n)
        if best is not None:
            axes[i] = best[1]
            axes[j] = np.cross(normal, axes[i])
    return axes


def _frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Part axes (rows) and extents of the minimum-volume box of ``points``."""
    if len(points) < 4:
        return np.eye(3), np.ptp(points, axis=0) if len(points) else np.zeros(3)
    try:
        to_origin, _ = trimesh.bounds.oriented_bounds(points, angle_digits=2)
        axes = np.asarray(to_origin[:3, :3], dtype=float)  # rows: box axes in the table frame
    # Flat or degenerate hull: principal axes instead. trimesh 5.2 raises TypeError when no
    # candidate box has a finite volume (every hull face degenerate).
    except (ValueError, IndexError, TypeError):
        centred = points - points.mean(axis=0)
        axes = np.linalg.eigh(centred.T @ centred)[1].T
    local = points @ axes.T
    dims = np.ptp(local, axis=0)
    order = np.argsort(-dims, kind="stable")
    axes, dims = axes[order], dims[order]
    axes = _untie(axes, dims)
    dims = np.ptp(points @ axes.T, axis=0)
    order = np.argsort(-dims, kind="stable")
    axes, dims = axes[order], dims[order]
    axes = np.array([_signed(a) for a in axes])
    if np.linalg.det(axes) < 0:  # keep a right-handed frame: flip the smallest axis
        axes[2] = -axes[2]
    return axes, dims


def _grid(lo: np.ndarray, hi: np.ndarray, rotation: np.ndarray, cells: int, cap: int) -> Grid:
    size = np.maximum(hi - lo, 1e-6)
    pitch = float(size.max() / cells)
    shape = np.maximum(np.ceil(size / pitch).astype(int), 1)
    while int(np.prod(shape)) > cap:
        pitch *= 1.15
        shape = np.maximum(np.ceil(size / pitch).astype(int), 1)
    return Grid(origin=rotation @ lo, rotation=rotation, pitch=pitch,
                shape=(int(shape[0]), int(shape[1]), int(shape[2])))


def measure(
    views: list[CameraCrop], points: np.ndarray, floor_z: float | None, depth_step: float = 0.001
) -> PartGeometry:
    """Carve the part from its views and measure it.

    ``points`` (table frame) only bound the search; ``depth_step`` is the
    depth quantisation (1 mm for uint16 millimetre depth), which sets how
    far in front of a measured surface a voxel must be to count as empty.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.15 * (hi - lo).max() + 0.002
    lo, hi = lo - pad, hi + pad
    if floor_z is not None:
        lo[2] = max(lo[2], floor_z)
    coarse = _grid(lo, hi, np.eye(3), COARSE_CELLS, 200_000)
    tol_c = 0.55 * depth_step + coarse.pitch
    occ_c, _ = carve(views, coarse, tol_c, floor_z, lift=2 * tol_c)
    solid = coarse.centres()[occ_c.ravel()]
    # A part lying flat that is thinner than the coarse table slab (a 29 mm table top
    # 0.9 m long: coarse voxels of 30 mm, a 61 mm slab) has no coarse layer above the
    # slab to copy its footprint from, and carves to a few stray voxels with a wrong frame;
    # its fused points (the top view sees the whole footprint) give the frame instead.
    height = float(points[:, 2].max() - (floor_z if floor_z is not None else points[:, 2].min()))
    flat = len(solid) < 4 or height < 2 * tol_c + coarse.pitch
    if flat:
        solid = points
    axes, _ = _frame(solid)

    local = solid @ axes.T
    pad = (2 * depth_step + 0.002) if flat else 2 * coarse.pitch
    lo_l, hi_l = local.min(axis=0) - pad, local.max(axis=0) + pad
    # At least THIN_CELLS voxels across the part's thinnest extent (a 6 mm back panel
    # 0.87 m long is thinner than one voxel of 112 along its length, and the table slab
    # then swallows it whole), within the voxel cap.
    thin = float(np.ptp(local, axis=0).min())
    cells = FINE_CELLS if thin <= 0 else max(
        FINE_CELLS, int(np.ceil(float((hi_l - lo_l).max()) * THIN_CELLS / thin)))
    fine = _grid(lo_l, hi_l, axes.T, cells, MAX_FINE_VOXELS)
    tol = 0.55 * depth_step + 0.5 * fine.pitch
    occ, seen = carve(views, fine, tol, floor_z, lift=max(2 * tol, 0.002))
    # Voxels that no camera can prove empty (behind the part from every view, or
    # hidden by a neighbour) stay filled up to the grid's padding. Across the table
    # the fused points bound the part: the top camera sees every footprint, so no
    # part reaches past its own observed points sideways by more than a voxel.
    grown = np.array([points.min(axis=0), points.max(axis=0)])
    grown[:, :2] += np.array([[-1.0], [1.0]]) * (fine.pitch + depth_step)
    all_centres = fine.centres()
    inside_xy = np.all((all_centres[:, :2] >= grown[0, :2]) & (all_centres[:, :2] <= grown[1, :2]),
                       axis=1).reshape(occ.shape)
    occ &= inside_xy
    seen &= inside_xy
    centres = all_centres[occ.ravel()]
    if len(centres) == 0:
        centres = points
    local = centres @ axes.T
    lo_t, hi_t = local.min(axis=0) - fine.pitch / 2, local.max(axis=0) + fine.pitch / 2
    dims = hi_t - lo_t
    center = axes.T @ ((lo_t + hi_t) / 2)
    centroid = centres.mean(axis=0)
    cov = np.cov((centres - centroid).T) if len(centres) > 3 else np.eye(3)
    evals, evecs = np.linalg.eigh(cov)
    principal = np.array([_signed(evecs[:, i]) for i in np.argsort(-evals)])
    aabb = np.ptp(centres, axis=0) + fine.pitch
    return PartGeometry(
        grid=fine, occupied=occ, seen=seen, axes=axes, dims=dims, center=center,
        aabb_dims=aabb, centroid=centroid, volume=float(occ.sum()) * fine.pitch**3,
        principal_axes=principal, depth_step=depth_step,
    )
