"""Instance segmentation from depth alone: remove the table plane, cluster in 3D, project back.

This never sees ground-truth ids, colours or meshes, so the same code runs on a
real three-camera capture. Each view's valid depth pixels are back-projected
into the table frame; the table plane (nominally z = 0) is refined by RANSAC;
points clearly above it from all three views are fused into one occupancy grid
whose 26-connected components are the instances. Every pixel then takes the
label of its own point's voxel, so an instance carries the same label in all
views by construction (the cross-view association is done in 3D).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError, cKDTree

from zap.errors import ZapError
from zap.perception.camera import CameraRig, base_view, in_frame

MAX_VOXELS = 60_000_000


@dataclass(frozen=True)
class SegmentConfig:
    """Thresholds, in metres unless noted.

    ``voxel`` None picks 2.5x the coarsest view's median pixel footprint on the
    objects (at least ``min_voxel``): fine enough to keep parts a few millimetres
    apart separate, coarse enough that a surface seen at a slant stays connected.
    Points must rise ``min_height`` (or 4 sigma of the table's depth noise, if
    more) above the plane. Where no camera sees the face joining two pieces of a
    part (the shoulder between a leg and its thread), the pieces come apart: a
    component joins one at least twice its size (``absorb_share``) within
    ``absorb_radius``, which must stay below the staging gap (2 cm by default).
    Components with fewer than ``min_points`` points left over are noise, unless
    at least two views saw ``min_view_points`` of them each and they rise to twice
    the height cut (a small part far away).
    Parts lie apart on the table, never on or under each other, so a component
    whose points lie mostly inside a larger one's footprint (the convex hull of
    its points seen from above) is part of it: a brace seen through a frame.
    The preparation region is what ``region_view`` (the overhead camera, or its tiles) frames:
    points outside its image are left out, since the low cameras also see the bare
    table far beyond the layout, where their noise (growing with the square of the
    distance) outgrows the cut fitted on the whole table.
    """

    voxel: float | None = None
    voxel_factor: float = 2.5
    min_height: float = 0.001
    plane_tolerance: float = 0.004
    plane_max_offset: float = 0.02
    plane_max_tilt_deg: float = 10.0
    plane_max_below: float = 0.05
    ransac_iterations: int = 300
    min_points: int = 40
    min_view_points: int = 3
    absorb_radius: float = 0.008
    absorb_share: float = 0.5
    min_voxel: float = 0.002
    fill_px: int = 2
    seed: int = 0
    region_view: str | None = "top"


@dataclass
class Segmentation:
    """Instances found in one capture; label k (1-based) is ``clusters[k - 1]``."""

    plane: np.ndarray  # (4,) a, b, c, d with (a, b, c) the unit upward normal
    voxel: float
    height_threshold: float
    labels: dict[str, np.ndarray]  # per view (H, W) uint16, 0 = table / no instance
    clusters: list[np.ndarray]  # fused table-frame points of each instance, (N, 3)


def fit_table_plane(points: np.ndarray, cfg: SegmentConfig) -> tuple[np.ndarray, float]:
    """RANSAC plane near z = 0 with an upward normal; returns the plane and its noise sigma.

    Only planes within ``plane_max_tilt_deg`` of horizontal and ``plane_max_offset``
    of z = 0 are candidates, and only those with at most ``plane_max_below`` of the
    points more than a tolerance under them: parts rest on the table, so nothing lies
    under it but noise. Where the cameras stand close over a layout of boards (the
    tiles of a large layout), an 18 mm board's top holds more points than the table
    within 2 cm of z = 0, and without that test it won, and every part vanished; a
    plane tilted by 0.25 degrees through the table on one side and the top of a
    0.86 m, 6 mm back panel on the other did too, and its height cut (7.7 mm) lost the
    panel and the dowels.
    The least-squares refit runs three times with
    the inlier band narrowed to 4 sigma of the last fit: the first band
    (``plane_tolerance``, 4 mm) can take in the top of a 6 mm back panel, which
    tilts the plane by a millimetre across the layout and triples sigma, and so
    the height cut, until the next thin panel is cut away.
    """
    rng = np.random.default_rng(cfg.seed)
    sample = points[rng.choice(len(points), min(len(points), 20000), replace=False)]
    a, b, c = (sample[rng.integers(len(sample), size=cfg.ransac_iterations)] for _ in range(3))
    normals = np.cross(b - a, c - a)
    length = np.linalg.norm(normals, axis=1)
    ok = length > 1e-12
    normals = normals[ok] / length[ok, None]
    normals *= np.where(normals[:, 2] < 0, -1.0, 1.0)[:, None]
    offsets = -np.einsum("ij,ij->i", normals, a[ok])
    ok = (normals[:, 2] >= np.cos(np.radians(cfg.plane_max_tilt_deg)))
    ok &= np.abs(offsets) <= cfg.plane_max_offset
    normals, offsets = normals[ok], offsets[ok]
    counts = np.zeros(len(normals), dtype=int)
    below = np.zeros(len(normals), dtype=int)
    for start in range(0, len(normals), 64):  # bounded memory: 64 planes x 20000 points
        dist = sample @ normals[start:start + 64].T + offsets[start:start + 64]
        counts[start:start + 64] = np.count_nonzero(np.abs(dist) < cfg.plane_tolerance, axis=0)
        below[start:start + 64] = np.count_nonzero(dist < -cfg.plane_tolerance, axis=0)
    counts[below > cfg.plane_max_below * len(sample)] = 0  # a part's top: the table lies under it
    if len(counts) == 0 or counts.max() < 0.02 * len(sample):
        raise ZapError("no table plane found near z = 0 in the depth images",
                       fix="calibrate the cameras in the table frame (metres, z up, table top "
                           "at z = 0) and make sure the table is in view")
    best = int(np.argmax(counts))
    normal, d = normals[best], float(offsets[best])
    band = cfg.plane_tolerance
    for _ in range(4):
        inliers = points[np.abs(points @ normal + d) < band]
        centre = inliers.mean(axis=0)
        normal = np.linalg.eigh(np.cov((inliers - centre).T))[1][:, 0]  # least-variance axis
        normal *= np.sign(normal[2])
        d = -float(normal @ centre)
        offset, sigma = shortest_half(inliers @ normal + d)
        d -= offset
        band = min(band, max(4 * sigma, cfg.min_height))
    return np.append(normal, d), sigma


def shortest_half(values: np.ndarray) -> tuple[float, float]:
    """Centre and normal-equivalent sigma of the shortest interval holding half the values.

    The table's residuals are noise about zero, and parts only add points above it:
    a 3 mm baseplate's top inside the first band drew the least-squares plane up and
    tilted it, and the median absolute deviation of that mixture put the height cut
    at 4.7 mm, where the plate vanished. The shortest half lies in the table's own
    points as long as they are the majority of the band (up to 50 % contamination).
    """
    ordered = np.sort(values)
    half = max(1, len(ordered) // 2)
    widths = ordered[half:] - ordered[: len(ordered) - half]
    i = int(np.argmin(widths))
    return float(ordered[i] + ordered[i + half]) / 2, float(widths[i]) / (2 * 0.6745)


def pick_voxel(rig: CameraRig, depths: dict[str, np.ndarray], above: dict[str, np.ndarray],
               cfg: SegmentConfig) -> float:
    if cfg.voxel is not None:
        return cfg.voxel
    footprints = [float(np.median(depths[v].reshape(-1)[idx])) / rig[v].K[0, 0]
                  for v, idx in above.items() if len(idx)]
    return max(cfg.min_voxel, cfg.voxel_factor * max(footprints)) if footprints else 0.005


def cluster_points(points: np.ndarray, voxel: float) -> tuple[np.ndarray, float]:
    """26-connected components of the occupied voxels; label per point (1-based) and voxel."""
    lo = points.min(axis=0)
    while True:
        shape = np.floor((points.max(axis=0) - lo) / voxel).astype(int) + 1
        if np.prod(shape.astype(float)) <= MAX_VOXELS:
            break
        voxel *= 1.25
    cells = np.floor((points - lo) / voxel).astype(int)
    grid = np.zeros(shape, dtype=bool)
    grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    labelled, _ = ndimage.label(grid, structure=np.ones((3, 3, 3), dtype=bool))
    return labelled[cells[:, 0], cells[:, 1], cells[:, 2]], voxel


def absorb_fragments(points: np.ndarray, comp: np.ndarray, radius: float, share: float,
                     cell: float) -> np.ndarray:
    """Join each component to a component at least 1/``share`` times its size within ``radius``.

    Distances are measured in the table plane (x, y) only: parts lie apart and
    never on one another, so height never separates two parts, while an unseen
    riser does cut a part in two one above the other (the low step of a puzzle
    piece, a leg's tenon) with 10-12 mm between the pieces in 3D and 3-6 mm in
    plan. Components are visited smallest first. Distances are measured from every
    point of the smaller component to the larger one's points thinned to one per
    ``cell`` in plan, which overstates a gap by at most a cell's diagonal; ``cell``
    must stay well under ``radius`` (thinning both sides at the 5 mm voxel once read a
    tenon's 4.4 mm gap to its leg as 8.5 mm, and the tenon became a part of its own).
    """
    sizes = np.bincount(comp).astype(float)
    sizes[0] = 0
    members = np.split(np.argsort(comp, kind="stable"), np.cumsum(np.bincount(comp))[:-1])
    order = [int(k) for k in np.argsort(sizes, kind="stable") if sizes[k] > 0]
    reps, boxes, trees = {}, {}, {}
    for k in order:
        pts = points[members[k], :2]
        _, first = np.unique(np.floor(pts / cell).astype(np.int64), axis=0, return_index=True)
        reps[k] = pts[first]
        boxes[k] = (pts.min(axis=0) - radius, pts.max(axis=0) + radius)
    lookup = np.arange(len(sizes))
    for i, small in enumerate(order):
        best, best_dist = None, radius
        for big in order[i + 1:]:
            if sizes[small] >= share * sizes[big]:
                continue
            lo, hi = boxes[big]
            near = points[members[small], :2]
            if np.any(near.max(axis=0) < lo) or np.any(near.min(axis=0) > hi):
                continue
            if big not in trees:
                trees[big] = cKDTree(reps[big])
            dist = float(trees[big].query(near, distance_upper_bound=best_dist)[0].min())
            if dist < best_dist:
                best, best_dist = big, dist
        if best is not None:
            lookup[small] = best
            sizes[best] += sizes[small]
    for k in reversed(order):  # resolve chains: small -> bigger -> biggest
        lookup[k] = lookup[lookup[k]]
    return lookup[comp]


def merge_enclosed(points: np.ndarray, comp: np.ndarray, margin: float) -> np.ndarray:
    """Merge each component whose points lie mostly in a larger one's top-view convex hull.

    The hull is grown by ``margin``: a face seen edge-on (a side camera grazing a
    box's back wall) leaves sparse, disconnected points exactly on the hull's
    boundary, where an exact inside test gives a coin toss.
    """
    sizes = np.bincount(comp)
    members = np.split(np.argsort(comp, kind="stable"), np.cumsum(sizes)[:-1])
    order = [int(k) for k in np.argsort(-sizes, kind="stable") if k > 0 and sizes[k] > 0]
    sample = {k: points[members[k][:: max(1, sizes[k] // 2000)], :2] for k in order}
    boxes = {k: (v.min(axis=0) - margin, v.max(axis=0) + margin) for k, v in sample.items()}
    hulls: dict[int, np.ndarray] = {}
    lookup = np.arange(len(sizes))
    lows = np.array([boxes[k][0] for k in order]).reshape(-1, 2)
    highs = np.array([boxes[k][1] for k in order]).reshape(-1, 2)
    for i, small in enumerate(order):
        centre = sample[small].mean(axis=0)
        around = np.all((centre >= lows[:i]) & (centre <= highs[:i]), axis=1)
        for big in (order[k] for k in np.flatnonzero(around)):
            if big not in hulls:
                try:
                    hulls[big] = ConvexHull(sample[big]).equations  # unit outward normals, offset
                except (QhullError, ValueError):  # a flat sliver encloses nothing
                    continue
            facets = hulls[big]
            inside = np.all(sample[small] @ facets[:, :2].T + facets[:, 2] <= margin, axis=1)
            if np.mean(inside) >= 0.5:
                lookup[small] = lookup[big]
                break
    return lookup[comp]


def real_components(comp: np.ndarray, view_of: np.ndarray, height: np.ndarray, threshold: float,
                    cfg: SegmentConfig) -> np.ndarray:
    """Component labels that are objects: ``min_points`` points, or a small, seen part.

    A dowel at the far end of a bookcase layout shows only 10-30 pixels, under
    ``min_points``. What tells it from stray grazing hits is that two cameras see
    it (``min_view_points`` each); what tells it from specks of depth noise that
    two views happen to share is that it rises to twice the height cut, some 8
    sigma of the table's noise, where noise never reaches. ``view_of`` numbers the
    views' directions, not their cameras: two tiles of the low front view both see the
    far side of a large layout at twice their range, where their noise does reach 8 sigma
    of the table's (measured mostly near), and their shared specks were instances.
    """
    n_comp = int(comp.max()) + 1
    per_view = np.zeros((n_comp, int(view_of.max(initial=0)) + 1), dtype=int)
    np.add.at(per_view, (comp, view_of), 1)
    per_view[0] = 0
    top = np.zeros(n_comp)
    np.maximum.at(top, comp, height)
    seen = ((per_view >= cfg.min_view_points).sum(axis=1) >= 2) & (top >= 2 * threshold)
    return np.flatnonzero((per_view.sum(axis=1) >= cfg.min_points) | seen)


def fill_holes(labels: np.ndarray, depth: np.ndarray, radius: int) -> np.ndarray:
    """Give pixels without depth (sensor holes) the label of the nearest instance pixel nearby."""
    if radius <= 0 or not labels.any():
        return labels
    dist, (iy, ix) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
    fill = (depth == 0) & (dist <= radius)
    out = labels.copy()
    out[fill] = labels[iy[fill], ix[fill]]
    return out


def segment(rig: CameraRig, depths: dict[str, np.ndarray],
            config: SegmentConfig | None = None) -> Segmentation:
    """Segment the instances seen in ``depths`` (per view, camera-z metres, 0 = no data)."""
    cfg = config or SegmentConfig()
    views = list(depths)
    back = {v: rig[v].backproject(depths[v]) for v in views}
    every = np.concatenate([pts for pts, _ in back.values()])
    if len(every) < 100:
        raise ZapError("the depth images hold almost no valid pixels",
                       fix="check that depth.png is uint16 millimetres and the scene is in range")
    plane, sigma = fit_table_plane(every, cfg)
    threshold = max(cfg.min_height, 4 * sigma)
    region = [rig[v] for v in views if base_view(v) == cfg.region_view]
    above_pts, above_idx = {}, {}
    for v, (pts, idx) in back.items():
        keep = np.flatnonzero(pts @ plane[:3] + plane[3] > threshold)
        if region:  # tested on the points above the table only: a tiled rig has many cameras
            keep = keep[np.any([in_frame(cam, pts[keep]) for cam in region], axis=0)]
        above_pts[v], above_idx[v] = pts[keep], idx[keep]
    voxel = pick_voxel(rig, depths, above_idx, cfg)
    fused = np.concatenate([above_pts[v] for v in views])
    if len(fused) == 0:
        empty = {v: np.zeros(depths[v].shape, dtype=np.uint16) for v in views}
        return Segmentation(plane, voxel, threshold, empty, [])
    comp, voxel = cluster_points(fused, voxel)
    comp = absorb_fragments(fused, comp, cfg.absorb_radius, cfg.absorb_share, cfg.absorb_radius / 8)
    comp = merge_enclosed(fused, comp, voxel)
    directions = sorted({base_view(v) for v in views})  # a view's tiles all look one way
    view_of = np.repeat([directions.index(base_view(v)) for v in views],
                        [len(above_idx[v]) for v in views])
    kept = real_components(comp, view_of, fused @ plane[:3] + plane[3], threshold, cfg)
    centroids = np.array([fused[comp == k].mean(axis=0) for k in kept]).reshape(-1, 3)
    kept = kept[np.lexsort((centroids[:, 1], centroids[:, 0]))] if len(kept) else kept
    relabel = np.zeros(int(comp.max()) + 1, dtype=np.uint16)
    relabel[kept] = np.arange(1, len(kept) + 1)
    point_labels = relabel[comp]
    labels, start = {}, 0
    for v in views:
        n = len(above_idx[v])
        image = np.zeros(depths[v].size, dtype=np.uint16)
        image[above_idx[v]] = point_labels[start:start + n]
        labels[v] = fill_holes(image.reshape(depths[v].shape), depths[v], cfg.fill_px)
        start += n
    clusters = [fused[point_labels == k] for k in range(1, len(kept) + 1)]
    return Segmentation(plane, voxel, threshold, labels, clusters)
