"""Which twin part is each segmented instance, and where does it lie: registration at metric scale.

A real cell does not know where the parts were put down, so identity and pose come
from the points the cameras saw. Every part on a table rests on one of its stable
faces, so the global alignment enumerates them instead of searching all of SO(3):
for each of a twin mesh's likely resting poses (``compute_stable_poses`` on its
support hull, as staging uses), the pose's footprint rectangle is laid onto the
instance's top-view footprint rectangle (two yaws, four for a squarish footprint),
its lowest point on the table. A cheap size test (height and footprint sides) drops
pairs that cannot match; the surviving candidates are scored coarsely and the best
few refined by GICP (``small_gicp``). The final score has two sides: the RMS distance
from the observed points to the model (does the model explain what was seen?) and the
share of the posed model's surface that the rig's cameras would see which was seen (is
the model no larger than what was seen? a short dowel fits inside a long one). Instances are then assigned to
parts one to one by the Hungarian method, with a "no part" option per instance, so a
foreign object is reported instead of taking a part's id.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import small_gicp
import trimesh
from scipy.optimize import linear_sum_assignment
from scipy.spatial import QhullError, cKDTree

from zap.perception.camera import Camera, nearest_per_view
from zap.perception.depth_check import DepthEvidence, contradicted
from zap.perception.staging import support_hull

INFEASIBLE = 1e6
MIN_GICP_POINTS = 20
COVERAGE_POINTS = 4000
COARSE_POINTS = 300
FOOTPRINT_TRIM = 1.0  # percent of an instance's points left out at each side of its footprint


@dataclass(frozen=True)
class RegisterConfig:
    """Registration thresholds; distances in metres unless noted.

    ``voxel`` None takes the segmentation voxel: finer points only repeat the sensor's
    noise. A pair is accepted when its residual is at most ``accept_residual`` (or
    ``accept_voxels`` observed voxels, if more) and ``min_coverage`` of the model's
    surface that the cameras would see was seen. ``ambiguous_margin``: a differently
    shaped part whose cost is within this factor of the best makes the match ambiguous.
    Such near-twins are checked against the depth images (:mod:`depth_check`): each
    pixel that contradicts one twin more than the best-agreeing twin raises its cost by
    1 / ``contradiction_pixels`` of itself.
    """

    voxel: float | None = None
    max_points: int = 1500  # observed points per instance given to GICP
    model_spacing: float = 0.04  # model sample spacing as a fraction of its diameter ...
    max_model_spacing: float = 0.003  # ... but at most this (metres)
    max_poses: int = 10
    min_pose_probability: float = 0.005
    size_tolerance: float = 0.3  # relative, plus two voxels
    refine: int = 3  # candidates refined by GICP per (instance, part)
    gicp_iterations: int = 40
    accept_residual: float = 0.004
    accept_voxels: float = 1.5
    min_coverage: float = 0.6
    coverage_weight: float = 0.5  # cost of an unseen share of the model, in voxels per unit share
    ambiguous_margin: float = 1.25
    contradiction_pixels: float = 10.0  # contradicted pixels that double a near-twin's cost
    contradiction_cuts: float = 2.0  # a pixel off by this many height cuts (8 sigma) contradicts


@dataclass
class TwinModel:
    """What registration knows of one twin part: surface samples and its resting poses."""

    id: str
    mesh: trimesh.Trimesh
    samples: np.ndarray  # (N, 3) surface points, mesh frame
    sparse: np.ndarray  # at most COVERAGE_POINTS of them: enough to tell what share was seen
    hull: np.ndarray  # convex hull vertices, mesh frame: the lowest point of any pose
    tree: cKDTree
    target: small_gicp.PointCloud
    target_tree: small_gicp.KdTree
    poses: list[np.ndarray]  # 4x4 mesh frame -> resting on z = 0, footprint centred on 0
    footprints: list[np.ndarray]  # (2,) footprint sides (long, short) per pose
    heights: list[float]
    diameter: float
    group: int = -1  # equal for interchangeable copies of one part (:func:`shape_groups`)


@dataclass
class Match:
    """The registration of one instance: the part it is, its pose, and how sure we are."""

    instance: int
    part: str | None
    pose: np.ndarray  # 4x4 mesh frame (assembled pose) -> table frame
    residual: float
    coverage: float
    confidence: float
    status: str  # "ok" | "ambiguous" | "unmatched"


@dataclass
class Registration:
    matches: list[Match]  # one per instance, in label order
    unobserved: list[str]  # twin parts no instance was assigned to
    cost: np.ndarray = field(repr=False)  # (instances, parts) assignment cost, INFEASIBLE = no fit
    part_ids: list[str] = field(default_factory=list)


def shape_signature(mesh: trimesh.Trimesh) -> np.ndarray:
    """Volume, area, principal moments and box sides, scaled to be unitless where possible:
    close for copies of one part in any pose (two meshings of one leg differ by about 1 %)."""
    scale = max(float(mesh.extents.max()), 1e-9)
    moments = np.sort(np.linalg.eigvalsh(mesh.moment_inertia)) / scale**5 if mesh.is_watertight \
        else np.zeros(3)
    sides = np.sort(trimesh.bounds.oriented_bounds(mesh)[1])
    return np.concatenate([[abs(mesh.volume) / scale**3, mesh.area / scale**2], moments, sides])


def interchangeable(a: trimesh.Trimesh, b: trimesh.Trimesh, tolerance: float) -> bool:
    """True when ``b`` is ``a`` turned and moved, to within ``tolerance`` of its size: first
    the signatures, then the mean surface distance after a rigid fit (no mirror images:
    a left and a right bracket are different parts, and a depth camera tells them apart)."""
    sa, sb = shape_signature(a), shape_signature(b)
    if np.any(np.abs(sa - sb) > tolerance * np.maximum(np.abs(sa), np.abs(sb)) + 1e-12):
        return False
    # principal frames, each of the four proper sign flips, then GICP: a rigid fit of a onto b
    pa = np.asarray(trimesh.sample.sample_surface(a, 1500, seed=0)[0], dtype=float)
    pb = np.asarray(trimesh.sample.sample_surface(b, 6000, seed=1)[0], dtype=float)
    reach = 0.1 * float(a.extents.max())
    target, tree = small_gicp.preprocess_points(pb, downsampling_resolution=reach / 20, num_neighbors=10)
    source, _ = small_gicp.preprocess_points(pa, downsampling_resolution=reach / 20, num_neighbors=10)
    kd = cKDTree(pb)
    best = np.inf
    for flip in (np.diag(d) for d in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1))):
        turn = np.eye(4)
        turn[:3, :3] = flip
        init = np.linalg.inv(b.principal_inertia_transform) @ turn @ a.principal_inertia_transform
        fit = small_gicp.align(target, source, tree, init_T_target_source=init,
                               max_correspondence_distance=reach, max_iterations=30).T_target_source
        best = min(best, float(kd.query(pa @ fit[:3, :3].T + fit[:3, 3], k=1)[0].mean()))
    return best < tolerance * float(a.extents.max())


def shape_groups(meshes: dict[str, trimesh.Trimesh], tolerance: float = 0.02) -> dict[str, int]:
    """Group label per part: parts with one label are copies, and any may take another's id."""
    groups: dict[str, int] = {}
    leaders: list[str] = []
    for pid, mesh in meshes.items():
        for k, leader in enumerate(leaders):
            if interchangeable(meshes[leader], mesh, tolerance):
                groups[pid] = k
                break
        else:
            groups[pid] = len(leaders)
            leaders.append(pid)
    return groups


def footprint_frame(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """3x3 planar transform putting the footprint's rectangle on the axes, long side on x.

    Points on one line in plan (a wall seen edge-on, the only points of a fragment) have no
    hull: their rectangle is the segment along their principal axis."""
    try:
        to_rect, extents = trimesh.bounds.oriented_bounds_2D(xy)
    except QhullError:
        centre = xy.mean(axis=0)
        axis = np.linalg.eigh(np.cov((xy - centre).T))[1][:, -1] if len(xy) > 1 else np.array([1.0, 0.0])
        turn = np.array([[axis[0], axis[1]], [-axis[1], axis[0]]])
        local = (xy - centre) @ turn.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        to_rect = np.eye(3)
        to_rect[:2, :2] = turn
        to_rect[:2, 2] = -turn @ centre - (lo + hi) / 2
        extents = hi - lo
    if extents[1] > extents[0]:
        to_rect = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) @ to_rect
        extents = extents[::-1]
    return to_rect, np.asarray(extents, dtype=float)


def seen_footprint(xy: np.ndarray, trim: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`footprint_frame` of observed points, its sides from the ``trim`` .. 100 - ``trim``
    percentiles: a 42 mm table leg seen at 2 m carries a few stray points 15 mm off each side
    (1 % of them), which made its rectangle 73 mm wide and failed the size test."""
    to_rect, _ = footprint_frame(xy)
    local = xy @ to_rect[:2, :2].T + to_rect[:2, 2]
    lo, hi = np.percentile(local, [trim, 100 - trim], axis=0)
    shift = np.eye(3)
    shift[:2, 2] = -(lo + hi) / 2
    to_rect, extents = shift @ to_rect, hi - lo
    if extents[1] > extents[0]:
        to_rect = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) @ to_rect
        extents = extents[::-1]
    return to_rect, extents


def planar(to_rect: np.ndarray) -> np.ndarray:
    """A 3x3 planar rigid transform as a 4x4 about z."""
    out = np.eye(4)
    out[:2, :2] = to_rect[:2, :2]
    out[:2, 3] = to_rect[:2, 2]
    return out


def build_model(pid: str, mesh: trimesh.Trimesh, cfg: RegisterConfig) -> TwinModel:
    hull = support_hull(mesh)
    diameter = float(np.max(np.linalg.norm(hull.vertices[:, None] - hull.vertices[None], axis=2)))
    spacing = min(cfg.max_model_spacing, cfg.model_spacing * diameter)
    count = int(np.clip(mesh.area / spacing**2, 2000, 60000))
    samples, _ = trimesh.sample.sample_surface(mesh, count, seed=0)  # even sampling: 10x slower
    samples = np.asarray(samples, dtype=float)
    target, target_tree = small_gicp.preprocess_points(samples, downsampling_resolution=spacing,
                                                       num_neighbors=10)
    com = mesh.center_mass if mesh.is_watertight else mesh.centroid
    transforms, probs = trimesh.poses.compute_stable_poses(hull, center_mass=com)
    order = [i for i in np.argsort(-np.asarray(probs)) if probs[i] >= cfg.min_pose_probability]
    order = order[:cfg.max_poses] or [0]
    if not len(transforms):
        transforms = [np.eye(4)]
    poses, footprints, heights = [], [], []
    for i in order:
        rest = np.asarray(transforms[i], dtype=float)
        pts = trimesh.transform_points(hull.vertices, rest)
        to_rect, extents = footprint_frame(pts[:, :2])
        lift = np.eye(4)
        lift[2, 3] = -pts[:, 2].min()
        poses.append(lift @ planar(to_rect) @ rest)
        footprints.append(extents)
        heights.append(float(np.ptp(pts[:, 2])))
    sparse = samples[np.random.default_rng(0).permutation(len(samples))[:COVERAGE_POINTS]]
    return TwinModel(pid, mesh, samples, sparse, np.asarray(hull.vertices, dtype=float),
                     cKDTree(samples), target, target_tree, poses, footprints,
                     heights, diameter)


def build_models(meshes: dict[str, trimesh.Trimesh], config: RegisterConfig | None = None
                 ) -> list[TwinModel]:
    cfg = config or RegisterConfig()
    models = [build_model(pid, mesh, cfg) for pid, mesh in meshes.items()]
    groups = shape_groups(meshes)
    for model in models:
        model.group = groups[model.id]
    return models


@dataclass
class Observed:
    """One instance's points, thinned, with its footprint rectangle and height above the table."""

    points: np.ndarray  # at most max_points, for fitting
    tree: cKDTree  # over every thinned point, for coverage
    cloud: small_gicp.PointCloud  # the same points with covariances, GICP's source
    to_rect: np.ndarray  # 4x4 table frame -> footprint rectangle frame (centred, long side on x)
    footprint: np.ndarray
    height: float
    table_z: float
    cameras: list  # the calibrated cameras that saw it (empty: assume an overhead view)


def observe_instance(points: np.ndarray, plane: np.ndarray, voxel: float, max_points: int,
                     seed: int, cameras: list) -> Observed:
    """Thin to one point per voxel (all of them tell what was seen), and draw at most
    ``max_points`` of those for fitting. The footprint is trimmed over every point, not the
    thinned ones: a stray voxel of table noise beside a dowel is one point in a hundred
    there, but one in ten of the dowel's 27 voxels, beyond the 1 % trim, and it made the
    dowel's rectangle 42 mm long instead of 24."""
    _, first = np.unique(np.floor(points / voxel).astype(np.int64), axis=0, return_index=True)
    every = points[np.sort(first)].astype(float)
    pts = every
    if len(pts) > max_points:
        pts = pts[np.random.default_rng(seed).choice(len(pts), max_points, replace=False)]
    table_z = float(-plane[3] / plane[2])
    to_rect, extents = seen_footprint(points[:, :2], FOOTPRINT_TRIM)
    cloud, _ = small_gicp.preprocess_points(pts, downsampling_resolution=voxel / 4, num_neighbors=10)
    return Observed(pts, cKDTree(every), cloud, planar(to_rect), extents,
                    float(np.percentile(every[:, 2], 99.5) - table_z), table_z, cameras)


def seen_from(points: np.ndarray, cameras: list, bin_px: float, depth_tol: float) -> np.ndarray:
    """Which of a posed model's surface points some camera sees: a coarse z-buffer per camera
    (bins of ``bin_px`` pixels); a point within ``depth_tol`` of its bin's nearest is in front."""
    seen = np.zeros(len(points), dtype=bool)
    for cam in cameras:
        uv, z = cam.project(points)
        inside = (z > 0) & np.all((uv >= 0) & (uv < [cam.width, cam.height]), axis=1)
        cells = np.floor(uv[inside] / bin_px).astype(np.int64)
        key = cells[:, 0] * (int(cam.height / bin_px) + 2) + cells[:, 1]
        _, inverse = np.unique(key, return_inverse=True)
        nearest = np.full(inverse.max(initial=-1) + 1, np.inf)
        np.minimum.at(nearest, inverse, z[inside])
        idx = np.flatnonzero(inside)
        seen[idx[z[inside] <= nearest[inverse] + depth_tol]] = True
    return seen


def top_surface(points: np.ndarray, cell: float) -> np.ndarray:
    """Without cameras: the highest point per ``cell`` x ``cell`` column, as from overhead."""
    keys = np.floor(points[:, :2] / cell).astype(np.int64)
    order = np.lexsort((-points[:, 2], keys[:, 1], keys[:, 0]))
    keys = keys[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(keys[1:] != keys[:-1], axis=1)
    seen = np.zeros(len(points), dtype=bool)
    seen[order[first]] = True
    return seen


def fit_residual(model: TwinModel, points: np.ndarray, pose: np.ndarray) -> float:
    """RMS distance of the observed points to the model at ``pose``, the worst 5 % left out
    (stray points at silhouettes)."""
    inv = np.linalg.inv(pose)
    dist = model.tree.query(points @ inv[:3, :3].T + inv[:3, 3], k=1)[0]
    return float(np.sqrt(np.mean(np.sort(dist)[: max(1, int(0.95 * len(dist)))] ** 2)))


def score(model: TwinModel, obs: Observed, pose: np.ndarray, voxel: float, height_cut: float,
          cfg: RegisterConfig) -> tuple[float, float, float]:
    """(cost, residual, coverage) of ``model`` at ``pose`` (mesh frame -> table frame)."""
    residual = fit_residual(model, obs.points, pose)
    world = model.sparse @ pose[:3, :3].T + pose[:3, 3]
    if obs.cameras:
        spacing = np.sqrt(model.mesh.area / len(model.sparse))
        depth = float(np.median([np.linalg.norm(c.position - obs.points.mean(axis=0)) for c in obs.cameras]))
        bin_px = max(3.0, 2 * spacing * obs.cameras[0].K[0, 0] / depth)
        seen = seen_from(world, obs.cameras, bin_px, 2 * voxel)
    else:
        seen = top_surface(world, 2 * voxel)
    top = world[seen & (world[:, 2] > obs.table_z + 2 * height_cut)]
    if len(top) == 0:
        coverage = 1.0
    else:
        near = obs.tree.query(top, k=1, distance_upper_bound=3 * voxel)[0]
        coverage = float(np.mean(np.isfinite(near)))
    cost = residual + cfg.coverage_weight * voxel * (1.0 - coverage)
    return cost, residual, coverage


def candidates(model: TwinModel, obs: Observed, voxel: float, cfg: RegisterConfig) -> list[np.ndarray]:
    """Initial poses: each resting pose whose size fits, its rectangle laid on the instance's."""
    out = []
    back = np.linalg.inv(obs.to_rect)
    for rest, sides, height in zip(model.poses, model.footprints, model.heights, strict=True):
        slack = cfg.size_tolerance * np.append(sides, height) + 2 * voxel
        if np.any(np.abs(np.append(obs.footprint, obs.height) - np.append(sides, height)) > slack):
            continue
        turns = (0.0, 180.0, 90.0, 270.0) if sides[1] > 0.8 * sides[0] else (0.0, 180.0)
        for deg in turns:
            yaw = trimesh.transformations.rotation_matrix(np.radians(deg), [0, 0, 1])
            lift = np.eye(4)
            lift[2, 3] = obs.table_z
            out.append(lift @ back @ yaw @ rest)
    return out


def refine(model: TwinModel, obs: Observed, pose: np.ndarray, voxel: float,
           cfg: RegisterConfig) -> np.ndarray:
    """GICP from ``pose``: wide correspondences first, then tight ones, as the fit settles."""
    init = np.linalg.inv(pose)  # table frame -> mesh frame, as small_gicp's target <- source
    if len(obs.points) < MIN_GICP_POINTS:  # too few to estimate covariances: keep the candidate
        return pose
    for reach in (max(0.1 * model.diameter, 4 * voxel), 3 * voxel):
        result = small_gicp.align(model.target, obs.cloud, model.target_tree, init_T_target_source=init,
                                  registration_type="GICP", max_correspondence_distance=reach,
                                  max_iterations=cfg.gicp_iterations)
        if result.converged or result.num_inliers >= len(obs.points) // 2:
            init = result.T_target_source
    return on_table(model, np.linalg.inv(init), obs.table_z)


def on_table(model: TwinModel, pose: np.ndarray, table_z: float) -> np.ndarray:
    """``pose`` moved up or down so the part's lowest point touches the table.

    The height cut hides a part's lowest millimetres, so GICP may sink a thicker twin
    into the table until its top meets the seen top (an 8 mm bearing on a 6 mm one);
    a part lying on the table cannot, and then the extra height shows in the residual.
    """
    lowest = float((model.hull @ pose[:3, :3].T + pose[:3, 3])[:, 2].min())
    out = pose.copy()
    out[2, 3] += table_z - lowest
    return out


def register_pair(model: TwinModel, obs: Observed, voxel: float, height_cut: float,
                  cfg: RegisterConfig, refine_count: int | None = None
                  ) -> list[tuple[float, float, float, np.ndarray]]:
    """(cost, residual, coverage, pose) of one part on one instance from the best
    ``refine_count`` (default ``cfg.refine``; 0 = all) candidates, cheapest first; empty if none."""
    starts = candidates(model, obs, voxel, cfg)
    few = obs.points[:: max(1, len(obs.points) // COARSE_POINTS)]
    coarse = sorted((fit_residual(model, few, p), i) for i, p in enumerate(starts))
    count = cfg.refine if refine_count is None else refine_count or len(coarse)
    fits = []
    for _, i in coarse[:count]:
        pose = refine(model, obs, starts[i], voxel, cfg)
        fits.append((*score(model, obs, pose, voxel, height_cut, cfg), pose))
    return sorted(fits, key=lambda fit: fit[0])


def verified_fit(model: TwinModel, obs: Observed, label: int, evidence: DepthEvidence, voxel: float,
                 height_cut: float, cfg: RegisterConfig) -> tuple[float, float, float, float, np.ndarray]:
    """(contradicted pixels, cost, residual, coverage, pose): of every resting pose refined, the
    one the depth images contradict least, among those that fit the points nearly as well as the
    best. The point fit alone may pick any turn of a post about its axis; only the depth
    images show which turn puts its hole where the hole was seen."""
    fits = register_pair(model, obs, voxel, height_cut, cfg, refine_count=0)
    fits = [fit for fit in fits if fit[0] <= cfg.ambiguous_margin * fits[0][0]]
    checked = [(contradicted(evidence, model.mesh, model.hull, fit[3], label), *fit) for fit in fits]
    return min(checked, key=lambda c: (c[0], c[1]))


def register(clusters: list[np.ndarray], models: list[TwinModel], plane: np.ndarray, voxel: float,
             height_cut: float, config: RegisterConfig | None = None,
             cameras: dict[str, Camera] | None = None, evidence: DepthEvidence | None = None
             ) -> Registration:
    """Identify and pose every instance (fused table-frame points) against the twin's parts.

    ``cameras`` (the rig that saw them, by name) tell which surfaces of a posed model should
    have been seen, from each view's camera nearest to the instance; without them an overhead
    view is assumed. ``evidence`` (the depth images
    and labels; instance k is label k + 1) settles near-twins (:func:`settle_near_twins`).
    """
    cfg = config or RegisterConfig()
    voxel = cfg.voxel or voxel
    accept = max(cfg.accept_residual, cfg.accept_voxels * voxel)
    n, m = len(clusters), len(models)
    cost = np.full((n, m), INFEASIBLE)
    residual = np.full((n, m), np.inf)
    coverage = np.zeros((n, m))
    poses = np.tile(np.eye(4), (n, m, 1, 1))
    observed = [observe_instance(c, plane, voxel, cfg.max_points, k,
                                 list(nearest_per_view(cameras or {}, c.mean(axis=0)).values()))
                for k, c in enumerate(clusters)]
    for i, obs in enumerate(observed):
        for j, model in enumerate(models):
            fits = register_pair(model, obs, voxel, height_cut, cfg)
            if not fits:
                continue
            c, r, cov, pose = fits[0]
            ok = r <= accept and cov >= cfg.min_coverage
            cost[i, j] = c if ok else INFEASIBLE
            residual[i, j], coverage[i, j], poses[i, j] = r, cov, pose
    if evidence is not None:
        for i, obs in enumerate(observed):
            settle_near_twins(i, obs, cost, residual, coverage, poses, models, evidence, voxel,
                              height_cut, accept, cfg)
    centroids = np.array([c.mean(axis=0) for c in clusters]).reshape(-1, 3)
    return assign(cost, residual, coverage, poses, centroids, models, accept, cfg)


def settle_near_twins(i: int, obs: Observed, cost: np.ndarray, residual: np.ndarray,
                      coverage: np.ndarray, poses: np.ndarray, models: list[TwinModel],
                      evidence: DepthEvidence, voxel: float, height_cut: float, accept: float,
                      cfg: RegisterConfig) -> None:
    """Where differently shaped parts fit instance ``i`` within the ambiguity margin, check
    each against the depth images and raise the cost of those contradicted more than the
    best-agreeing one (in place)."""
    feasible = np.flatnonzero(cost[i] < INFEASIBLE)
    if not len(feasible):
        return
    close = [int(j) for j in feasible if cost[i, j] <= cfg.ambiguous_margin * cost[i, feasible].min()]
    if len({models[j].group for j in close}) < 2:
        return
    checked = {j: verified_fit(models[j], obs, i + 1, evidence, voxel, height_cut, cfg) for j in close}
    base = min(c[0] for c in checked.values())
    for j, (bad, c, r, cov, pose) in checked.items():
        if r > accept or cov < cfg.min_coverage:
            continue  # the pose the depth images prefer does not fit the points: keep the first
        cost[i, j] = c * (1.0 + (bad - base) / cfg.contradiction_pixels)
        residual[i, j], coverage[i, j], poses[i, j] = r, cov, pose


def assign(cost: np.ndarray, residual: np.ndarray, coverage: np.ndarray, poses: np.ndarray,
           centroids: np.ndarray, models: list[TwinModel], accept: float, cfg: RegisterConfig
           ) -> Registration:
    """One-to-one assignment with a "no part" column per instance; confidence from the margin."""
    n, m = cost.shape
    reject = np.full((n, n), INFEASIBLE)
    np.fill_diagonal(reject, 2 * INFEASIBLE / 3)  # cheaper than no fit, dearer than any fit
    rows, cols = linear_sum_assignment(np.hstack([cost, reject])) if n else ([], [])
    matches, taken = [], set()
    for i, j in zip(rows, cols, strict=True):
        if j >= m or cost[i, j] >= INFEASIBLE:
            # no part: report where the object lies (its centroid), and how close the best fit came
            pose = np.eye(4)
            pose[:3, 3] = centroids[i]
            best = float(residual[i].min()) if m else np.inf
            matches.append(Match(int(i), None, pose, best, 0.0, 0.0, "unmatched"))
            continue
        taken.add(int(j))
        fit = max(0.0, 1.0 - residual[i, j] / accept) * coverage[i, j]
        others = [cost[i, k] for k in range(m) if models[k].group != models[j].group]
        rival = min(others, default=INFEASIBLE)
        margin = rival / max(cost[i, j], 1e-9)
        sure = min(1.0, (margin - 1.0) / (cfg.ambiguous_margin - 1.0)) if rival < INFEASIBLE else 1.0
        status = "ambiguous" if margin < cfg.ambiguous_margin else "ok"
        matches.append(Match(int(i), models[j].id, poses[i, j], float(residual[i, j]),
                             float(coverage[i, j]), float(np.clip(fit * sure, 0, 1)), status))
    matches.sort(key=lambda x: x.instance)
    unobserved = [mdl.id for k, mdl in enumerate(models) if k not in taken]
    return Registration(matches, unobserved, cost, [mdl.id for mdl in models])
