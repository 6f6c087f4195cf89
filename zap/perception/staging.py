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
    median part footprint (its longer side), never less than ``min_gap`` metres;
    the failure curve in ``docs/perception.md`` sweeps it. ``aspect`` is the
    width/depth ratio the rows aim for, 4:3 like the camera images.
    """

    spacing: float = 0.5
    min_gap: float = 0.02
    aspect: float = 4 / 3

    def __post_init__(self) -> None:
        if self.spacing < 0 or self.min_gap < 0 or self.aspect <= 0:
            raise ZapError(f"staging needs spacing >= 0, min_gap >= 0, aspect > 0, got {self}",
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


def shelf_rows(cells: np.ndarray, order: np.ndarray, width: float) -> tuple[np.ndarray, float]:
    """Centres of ``cells`` (N, 2) filled into rows no wider than ``width``, and the total depth."""
    centres = np.zeros_like(cells)
    x = y = row_depth = 0.0
    for i in order:
        w, d = cells[i]
        if x > 0 and x + w > width:
            y += row_depth
            x = row_depth = 0.0
        centres[i] = [x + w / 2, y + d / 2]  # first row nearest the front camera (on -y)
        x += w
        row_depth = max(row_depth, d)
    return centres, y + row_depth


def row_layout(sizes: np.ndarray, gap: float, aspect: float) -> np.ndarray:
    """Centres (N, 2) of footprints ``sizes`` (N, 2) packed in rows, the whole centred on 0.

    Shelf packing, deepest footprints first so each row is evenly deep; of all row
    widths that start a new row at some part, the one whose layout's width/depth
    ratio is nearest ``aspect`` wins (the cameras then see the parts biggest).
    """
    cells = sizes + gap
    order = np.argsort(-cells[:, 1], kind="stable")
    best, best_score = None, np.inf
    for width in np.unique(np.cumsum(cells[order, 0])):
        centres, depth = shelf_rows(cells, order, float(width) + 1e-9)
        lo = (centres - cells / 2).min(axis=0)
        hi = (centres + cells / 2).max(axis=0)
        score = abs(np.log((hi[0] - lo[0]) / depth / aspect))
        if score < best_score:
            best, best_score = centres - (lo + hi) / 2, score
    return best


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
    gap = max(cfg.min_gap, cfg.spacing * float(np.median(sizes.max(axis=1))))
    centres = row_layout(sizes, gap, cfg.aspect)
    parts = []
    for i, (pid, mesh) in enumerate(zip(assembly.ids, meshes, strict=True)):
        box = mesh.bounds
        shift = np.eye(4)
        shift[:3, 3] = [centres[i, 0] - box[:, 0].mean(), centres[i, 1] - box[:, 1].mean(),
                        -box[0, 2]]
        mesh.apply_transform(shift)
        parts.append(StagedPart(pid, i, shift @ poses[i], mesh, probs[i]))
    return StagedScene(parts, gap, cfg)
