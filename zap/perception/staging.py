"""The preparation region: every part in its most likely resting pose, laid out apart on the table.

Parts are put down the way a person unpacking a kit would: each on its most
probable stable face (``trimesh.poses.compute_stable_poses`` on the convex hull),
turned so its footprint's long side runs along x, and packed in rows with a gap
between neighbouring footprints.
The staging transform of each part (assembled pose -> staged pose) is the digital
twin's knowledge; only association and evaluation use it, never the parser.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from zap.assembly import Assembly
from zap.errors import ZapError

MAX_HULL_FACES = 300


@dataclass(frozen=True)
class StagingConfig:
    """Layout parameters.

    ``spacing`` is the gap between neighbouring footprints as a fraction of the
    median part footprint (its longer side), clipped to ``min_gap`` .. ``max_gap``
    metres; the failure curve in ``docs/perception.md`` sweeps it. The cap exists
    because the cameras frame the whole layout at a fixed resolution: a kit of
    big panels and a few dowels would otherwise be laid 30 cm apart and the
    dowels shrink to a handful of pixels. The gap is also never below
    ``scale_gap`` x the layout's longer side: segmentation works on voxels of
    about 2.5 pixels, and a pixel covers more table the larger the layout, so a
    fixed gap that separates a lamp's parts merges a bookcase's shelves (2 %
    keeps the gap at about 3 voxels). ``aspect`` is the width/depth ratio the
    rows aim for, 4:3 like the camera images.
    """

    spacing: float = 0.5
    min_gap: float = 0.02
    max_gap: float = 0.05
    scale_gap: float = 0.02
    aspect: float = 4 / 3

    def __post_init__(self) -> None:
        if min(self.spacing, self.min_gap, self.max_gap, self.scale_gap) < 0 or self.aspect <= 0:
            raise ZapError(f"staging needs spacing, min_gap, max_gap, scale_gap >= 0 and "
                           f"aspect > 0, got {self}",
                           fix="pass non-negative spacing, e.g. --spacing 0.5")


@dataclass
class StagedPart:
    """One part on the table: its index (for colours and ground-truth labels) and transform."""

    id: str
    index: int
    transform: np.ndarray  # 4x4, assembled pose -> staged pose
    mesh: trimesh.Trimesh  # the mesh in its staged pose
    pose_probability: float  # quasi-static probability of the chosen resting face


@dataclass
class StagedScene:
    parts: list[StagedPart]
    gap: float  # metres between neighbouring footprints
    config: StagingConfig

    @property
    def bounds(self) -> np.ndarray:
        lo = np.min([p.mesh.bounds[0] for p in self.parts], axis=0)
        hi = np.max([p.mesh.bounds[1] for p in self.parts], axis=0)
        return np.array([lo, hi])


def support_hull(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The convex hull, with its vertices snapped to 1/32 of the part size when it is complex.

    Only the hull decides how a part rests, and trimesh's topple graph costs
    about 0.3 ms per hull face: 0.3-1.1 s for the round real parts (hulls of
    500-3400 faces) against 5-60 ms for the snapped hull (12-234 faces). On the
    38 real parts the snapped hull picks the same resting face or an equally
    likely symmetric one, except for two round parts where several faces are
    nearly equally likely (benchmarks/perception.py, section poses).
    """
    hull = mesh.convex_hull
    if len(hull.faces) <= MAX_HULL_FACES:
        return hull
    step = float(hull.extents.max()) / 32
    return trimesh.convex.convex_hull(np.unique(np.round(hull.vertices / step), axis=0) * step)


def resting_pose(mesh: trimesh.Trimesh) -> tuple[np.ndarray, float]:
    """Most probable stable pose with the footprint's long side along x, lowest point at z = 0.

    Open meshes have no meaningful volume centroid, so their surface centroid
    stands in for the centre of mass.
    """
    com = mesh.center_mass if mesh.is_watertight else mesh.centroid
    transforms, probs = trimesh.poses.compute_stable_poses(support_hull(mesh), center_mass=com)
    pose = np.asarray(transforms[0]) if len(transforms) else np.eye(4)
    prob = float(probs[0]) if len(probs) else 0.0
    hull = trimesh.transform_points(mesh.convex_hull.vertices, pose)
    to_rect, extents = trimesh.bounds.oriented_bounds_2D(hull[:, :2])
    yaw = np.eye(4)
    yaw[:2, :2] = to_rect[:2, :2]
    if extents[1] > extents[0]:  # quarter turn so the long side is along x
        yaw[:2, :2] = np.array([[0.0, -1.0], [1.0, 0.0]]) @ yaw[:2, :2]
    pose = yaw @ pose
    return pose, prob


def shelf_rows(cells: np.ndarray, order: np.ndarray, width: float) -> list[list[int]]:
    """Indices of ``cells`` (N, 2) filled in ``order`` into rows no wider than ``width``."""
    rows: list[list[int]] = [[]]
    x = 0.0
    for i in order:
        if rows[-1] and x + cells[i, 0] > width:
            rows.append([])
            x = 0.0
        rows[-1].append(int(i))
        x += cells[i, 0]
    return rows


def place_rows(cells: np.ndarray, rows: list[list[int]], heights: np.ndarray) -> np.ndarray:
    """Centres (N, 2) of the rows' cells, arranged like a class photo for the cameras.

    The front and top cameras stand on -y and the side camera on +x, so the rows
    go front to back by their tallest part and each row runs from its tallest part
    (at -x) to its lowest (at +x): a carcass never hides the dowels behind it.
    """
    centres = np.zeros_like(cells)
    y = 0.0
    for row in sorted(rows, key=lambda r: float(heights[r].max())):
        depth = float(cells[row, 1].max())
        x = 0.0
        for i in sorted(row, key=lambda i: -float(heights[i])):
            centres[i] = [x + cells[i, 0] / 2, y + depth / 2]
            x += cells[i, 0]
        y += depth
    return centres


def row_layout(sizes: np.ndarray, heights: np.ndarray, gap: float, aspect: float) -> np.ndarray:
    """Centres (N, 2) of footprints ``sizes`` (N, 2) packed in rows, the whole centred on 0.

    Shelf packing, deepest footprints first so each row is evenly deep; of all row
    widths that start a new row at some part, the one whose layout's width/depth
    ratio is nearest ``aspect`` wins (the cameras then see the parts biggest).
    Only then are rows and parts within rows reordered by height (:func:`place_rows`),
    which keeps the layout's extent.
    """
    cells = sizes + gap
    order = np.argsort(-cells[:, 1], kind="stable")
    best, best_score = None, np.inf
    for width in np.unique(np.cumsum(cells[order, 0])):
        rows = shelf_rows(cells, order, float(width) + 1e-9)
        extent = np.array([max(cells[r, 0].sum() for r in rows),
                           sum(cells[r, 1].max() for r in rows)])
        score = abs(np.log(extent[0] / extent[1] / aspect))
        if score < best_score:
            best, best_score = rows, score
    centres = place_rows(cells, best, heights)
    lo = (centres - cells / 2).min(axis=0)
    hi = (centres + cells / 2).max(axis=0)
    return centres - (lo + hi) / 2


def layout_gap(sizes: np.ndarray, heights: np.ndarray, cfg: StagingConfig) -> tuple[float, np.ndarray]:
    """The gap and the centres of a layout whose gap is at least ``scale_gap`` of its size.

    A wider gap makes a wider layout, so the gap is raised to the floor of the
    layout it produces until it holds; it settles within a few rounds because
    the layout grows by only a few gaps per row.
    """
    gap = cfg.spacing * float(np.median(sizes.max(axis=1)))
    gap = min(max(cfg.min_gap, gap), max(cfg.min_gap, cfg.max_gap))
    centres = row_layout(sizes, heights, gap, cfg.aspect)
    for _ in range(10):
        extent = (centres + sizes / 2).max(axis=0) - (centres - sizes / 2).min(axis=0)
        floor = cfg.scale_gap * float(extent.max())
        if gap >= floor - 1e-9:
            break
        gap = floor
        centres = row_layout(sizes, heights, gap, cfg.aspect)
    return gap, centres


def stage(assembly: Assembly, config: StagingConfig | None = None) -> StagedScene:
    """Lay out every part of ``assembly`` on the table and record its staging transform."""
    cfg = config or StagingConfig()
    poses, probs, meshes = [], [], []
    for part in assembly.parts.values():
        pose, prob = resting_pose(part.mesh)
        poses.append(pose)
        probs.append(prob)
        meshes.append(part.mesh.copy().apply_transform(pose))
    sizes = np.array([m.extents[:2] for m in meshes])
    gap, centres = layout_gap(sizes, np.array([m.extents[2] for m in meshes]), cfg)
    parts = []
    for i, (pid, mesh) in enumerate(zip(assembly.ids, meshes, strict=True)):
        box = mesh.bounds
        shift = np.eye(4)
        shift[:3, 3] = [centres[i, 0] - box[:, 0].mean(), centres[i, 1] - box[:, 1].mean(),
                        -box[0, 2]]
        mesh.apply_transform(shift)
        parts.append(StagedPart(pid, i, shift @ poses[i], mesh, probs[i]))
    return StagedScene(parts, gap, cfg)
