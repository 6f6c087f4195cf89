"""Large layouts with the D435-like noise on: views tiled within range, the table found under
boards that cover most of what close cameras see, footprints that ignore stray voxels, and a
one-line failure message however many instances went wrong.

Before these, the suite's large bookcase layouts (3.9 m long) were seen from 5 m, where the
noise (growing as the square of the range) shattered 17 mm boards into a hundred instances,
and 8 mm dowels seen from 3 m vanished under the height cut.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np

from zap.perception import (
    VIEWS,
    CameraRig,
    Capture,
    DepthNoise,
    RigConfig,
    SceneRenderer,
    default_rig,
    filter_depth,
    load_real_capture,
    segment,
)
from zap.perception.camera import base_view, fit_camera, in_frame, tile_grid
from zap.perception.register import RegisterConfig, build_model, candidates, observe_instance
from zap.perception.registration_file import RegisteredInstance, RegistrationRecord
from zap.perception.render import noisy_frames
from zap.perception.segment import SegmentConfig, fit_table_plane
from zap.perception.synthetic import to_trimesh


def floor_grid(bounds: np.ndarray, n: int = 30) -> np.ndarray:
    xs, ys = (np.linspace(bounds[0, k], bounds[1, k], n) for k in (0, 1))
    return np.array([[x, y, bounds[0, 2]] for x in xs for y in ys])


def test_a_large_layout_is_seen_in_tiles_within_range():
    config = RigConfig()
    small = default_rig(np.array([[-0.3, -0.2, 0.0], [0.3, 0.2, 0.05]]))
    assert small.views == list(VIEWS)  # what fits in range keeps one camera per view
    bounds = np.array([[-1.95, -0.95, 0.0], [1.95, 0.95, 0.02]])  # suite slot 135's bookcase layout
    rig = default_rig(bounds)
    assert len(rig.views) > len(VIEWS)
    floor = floor_grid(bounds)
    for view in VIEWS:
        cameras = [rig[name] for name in rig.views if base_view(name) == view]
        nearest = np.full(len(floor), np.inf)
        for cam in cameras:
            seen = in_frame(cam, floor)
            dist = np.linalg.norm(floor - cam.position, axis=1)
            nearest[seen] = np.minimum(nearest[seen], dist[seen])
        # every spot of the layout is seen by some camera of every view, within range
        assert np.all(nearest <= config.max_range), (view, nearest.max())


def board(size, centre) -> np.ndarray:
    return to_trimesh(mf.Manifold.cube(list(size), True)).apply_translation(
        [centre[0], centre[1], size[2] / 2])


def test_boards_covering_most_of_a_close_view_are_segmented():
    """Three 18 mm boards and a 6 mm panel fill most of what a close tile's cameras see; the
    board tops (within 2 cm of z = 0) outnumber the table, and once won the table plane."""
    meshes = [board((0.5, 0.2, 0.018), (0.0, y)) for y in (-0.23, 0.0, 0.23)]
    meshes.append(board((0.3, 0.66, 0.006), (0.43, 0.0)))
    tile = np.array([[-0.27, -0.35, 0.0], [0.6, 0.35, 0.02]])
    config = RigConfig(margin=0.0, portrait=False)
    rig = CameraRig({view: fit_camera(view, tile, config) for view in VIEWS})
    views = SceneRenderer(meshes).render_rig(rig)
    noise = DepthNoise(seed=3)
    depth = {v: filter_depth(noisy_frames(r.depth, noise, i, 8, rig[v].depth_scale))
             for i, (v, r) in enumerate(views.items())}
    table = sum(np.count_nonzero((r.gt == 0) & (depth[v] > 0)) for v, r in views.items())
    parts = sum(np.count_nonzero(r.gt > 0) for r in views.values())
    assert parts > table  # the boards do cover most of the images
    seg = segment(rig, depth)
    assert abs(seg.plane[3]) < 0.001 and seg.plane[2] > 0.99999  # the table, not a board, not tilted
    assert len(seg.clusters) == len(meshes)
    for mesh in meshes:
        centre = mesh.bounds.mean(axis=0)[:2]
        assert sum(np.linalg.norm(c[:, :2].mean(axis=0) - centre) < 0.03 for c in seg.clusters) == 1


def test_the_table_plane_is_not_a_board_top_nor_tilted_onto_a_panel():
    """Board tops (18 mm) over half the points, a 6 mm panel beside them, the table between:
    the 4 mm band of a plane tilted from the table onto the panel held more points."""
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.8, 0.8, (60000, 2))
    z = np.where(np.abs(xy[:, 1]) > 0.35, 0.018, 0.0)
    z[(xy[:, 0] > 0.0) & (xy[:, 0] < 0.6) & (np.abs(xy[:, 1]) < 0.25)] = 0.006
    points = np.column_stack([xy, z + rng.normal(0, 0.0006, len(xy))])
    plane, sigma = fit_table_plane(points, SegmentConfig())
    assert abs(plane[3]) < 0.0005 and plane[2] > 0.99999, plane
    assert sigma < 0.001


def test_a_dowel_footprint_ignores_a_few_stray_voxels():
    """A 24 x 8 mm dowel of dense points and 1 % strays up to 20 mm off: thinned to 5 mm
    voxels the strays were a tenth of the points, past the 1 % trim, and the dowel 42 mm long."""
    rng = np.random.default_rng(1)
    dowel = np.column_stack([rng.uniform(-0.012, 0.012, 3000), rng.uniform(-0.004, 0.004, 3000),
                             rng.uniform(0.002, 0.008, 3000)])
    strays = np.column_stack([rng.uniform(-0.03, -0.015, 25), rng.uniform(0.006, 0.016, 25),
                              np.full(25, 0.0025)])
    voxel = 0.0055
    obs = observe_instance(np.vstack([dowel, strays]), np.array([0.0, 0.0, 1.0, 0.0]), voxel,
                           1500, 0, [])
    model = build_model("dowel", to_trimesh(mf.Manifold.cube([0.024, 0.008, 0.008], True)),
                        RegisterConfig())
    assert obs.footprint[0] < 0.03, obs.footprint
    assert candidates(model, obs, voxel, RegisterConfig())  # the size test lets it be a dowel


def test_a_shattered_layout_fails_in_one_line():
    pose = np.eye(4)
    instances = [RegisteredInstance(k, None, pose, None, 0.0, "unmatched") for k in range(96)]
    record = RegistrationRecord(instances, [str(k) for k in range(11)])
    assert len(record.failures()) == 107  # every one, as registration.json keeps them
    assert record.failure_summary() == ("96 instances match no twin part (0, 1, 2, 3, 4 and 91 more); "
                                        "11 twin parts were not observed (0, 1, 2, 3, 4 and 6 more)")
    one = RegistrationRecord(instances[:1], [])
    assert one.failure_summary() == "1 instance matches no twin part (0)"


def test_tiles_cover_the_box_exactly():
    bounds = np.array([[-1.0, -0.5, 0.0], [1.0, 0.5, 0.02]])
    tiles = tile_grid(bounds, 3, 2)
    assert len(tiles) == 6
    area = sum(np.prod(t[1, :2] - t[0, :2]) for t in tiles)
    assert np.isclose(area, 2.0)
    assert np.allclose(np.min([t[0] for t in tiles], axis=0), bounds[0])
    assert np.allclose(np.max([t[1] for t in tiles], axis=0), bounds[1])


def test_a_tiled_capture_reads_back(tmp_path):
    """``OUT/views`` of a tiled layout, or a real capture taken from several poses per view."""
    rig = default_rig(np.array([[-1.2, -0.45, 0.0], [1.2, 0.45, 0.02]]))
    rgb = {v: np.full((rig[v].height, rig[v].width, 3), 90, dtype=np.uint8) for v in rig.views}
    depth = {v: np.full((rig[v].height, rig[v].width), 1.25, dtype=np.float32) for v in rig.views}
    Capture("tiles", None, rig, rgb, depth).save(tmp_path)
    back = load_real_capture(tmp_path, depth_filter=None)
    assert back.rig.views == rig.views and len(rig.views) > len(VIEWS)
    assert np.allclose(back.depth[rig.views[-1]], 1.25)
