"""Identity and pose by registration: parts put down elsewhere than the twin's layout, a foreign
object on the table, copies of one part, the registration.json contract and its reader, and
the real-capture path end to end (a synthetic capture folder written by the test)."""

from __future__ import annotations

import json

import manifold3d as mf
import numpy as np
import pytest
import trimesh
from PIL import Image

from zap.assembly import Assembly, Part
from zap.cli.main import main
from zap.errors import ZapError
from zap.perception import (
    Capture,
    DepthNoise,
    ObserveConfig,
    RenderConfig,
    SceneRenderer,
    default_rig,
    observe,
    observe_capture,
    read_registration,
    stage,
)
from zap.perception.capture import write_calibration
from zap.perception.images import write_depth, write_rgb
from zap.perception.metrics import cluster_majority
from zap.perception.pose_metrics import add_s, transform
from zap.perception.render import noisy_frames
from zap.perception.synthetic import primitive_assembly, to_trimesh


def solid_part(pid: str, solid: mf.Manifold) -> Part:
    return Part(id=pid, mesh=to_trimesh(solid), name=pid)


def kit() -> Assembly:
    """Four distinct parts of similar footprint (so their staging places can be swapped) and
    two copies of one peg, in their assembled poses."""
    block = mf.Manifold.cube([0.06, 0.04, 0.02], True)
    bracket = mf.Manifold.cube([0.06, 0.04, 0.008], True) + mf.Manifold.cube(
        [0.008, 0.04, 0.035], True).translate([0.026, 0, 0.0175])
    drilled = mf.Manifold.cube([0.06, 0.04, 0.03], True) - mf.Manifold.cylinder(
        0.1, 0.008, circular_segments=24, center=True)
    tube = mf.Manifold.cylinder(0.04, 0.02, circular_segments=40, center=True) - mf.Manifold.cylinder(
        0.1, 0.013, circular_segments=40, center=True)
    peg = mf.Manifold.cylinder(0.05, 0.006, circular_segments=24, center=True)
    parts = {"block": block, "bracket": bracket.translate([0, 0, 0.03]),
             "drilled": drilled.translate([0, 0, 0.07]), "tube": tube.translate([0.1, 0, 0]),
             "peg-a": peg.translate([0.2, 0, 0]), "peg-b": peg.rotate([90, 0, 0]).translate([0.3, 0, 0])}
    return Assembly("kit", {pid: solid_part(pid, s) for pid, s in parts.items()}, goal="assemble")


def capture_of(meshes: list[trimesh.Trimesh], noise: DepthNoise | None = None):
    """Render a scene (any meshes, in the table frame) as a capture, plus its ground truth."""
    bounds = np.array([np.min([m.bounds[0] for m in meshes], axis=0),
                       np.max([m.bounds[1] for m in meshes], axis=0)])
    rig = default_rig(bounds)
    rendered = SceneRenderer(meshes, RenderConfig()).render_rig(rig)
    depth = {v: r.depth for v, r in rendered.items()}
    if noise is not None:
        depth = {v: noisy_frames(r.depth, noise, i, 1, 1000.0)[0]
                 for i, (v, r) in enumerate(rendered.items())}
    capture = Capture("capture", None, rig, {v: r.rgb for v, r in rendered.items()}, depth)
    return capture, {v: r.gt for v, r in rendered.items()}


def swap_places(staged, a: str, b: str) -> dict[str, np.ndarray]:
    """Staging transforms with parts ``a`` and ``b`` put down on each other's places."""
    transforms = {p.id: p.transform.copy() for p in staged.parts}
    centre = {p.id: p.mesh.bounds.mean(axis=0) for p in staged.parts}
    for x, y in ((a, b), (b, a)):
        shift = np.eye(4)
        shift[:2, 3] = centre[y][:2] - centre[x][:2]
        transforms[x] = shift @ transforms[x]
    return transforms


@pytest.mark.slow
def test_parts_on_swapped_places_are_still_named_and_posed(tmp_path):
    assembly = kit()
    staged = stage(assembly)
    truth = swap_places(staged, "block", "drilled")
    meshes = [assembly.parts[p.id].mesh.copy().apply_transform(truth[p.id]) for p in staged.parts]
    capture, gt = capture_of(meshes)
    obs = observe_capture(capture, tmp_path, twin=assembly)
    reg = read_registration(tmp_path)
    ids = [p.id for p in staged.parts]
    seg_labels = {v: np.asarray(Image.open(tmp_path / "views" / v / "labels.png"))
                  for v in capture.rig.views}
    majority = cluster_majority(seg_labels, gt, len(ids), len(reg.instances))
    assert reg.unobserved == [] and len(reg.instances) == len(assembly)
    copies = {"peg-a", "peg-b"}
    for entry, g in zip(reg.instances, majority, strict=True):
        true_id = ids[g]
        assert entry.part == true_id or {entry.part, true_id} <= copies, (entry, true_id)
        mesh = assembly.parts[entry.part].mesh
        est = transform(np.asarray(mesh.sample(1000, seed=0)), entry.pose)
        ref = transform(np.asarray(assembly.parts[true_id].mesh.sample(4000, seed=1)), truth[true_id])
        assert add_s(est, ref) < 0.1 * float(np.linalg.norm(mesh.extents)), entry
        assert entry.status in ("ok", "ambiguous") and 0 < entry.confidence <= 1
    # the twin's own layout would have named them the other way round
    where = {e.part: e.pose[:2, 3] for e in reg.instances}
    original = {p.id: p.transform[:2, 3] for p in staged.parts}
    assert np.linalg.norm(where["block"] - original["drilled"]) < np.linalg.norm(
        where["block"] - original["block"])
    assert sorted(obs.parts) == sorted(assembly.ids)


@pytest.mark.slow
def test_a_foreign_object_is_reported_not_matched(tmp_path):
    assembly = kit()
    staged = stage(assembly)
    meshes = [p.mesh for p in staged.parts]
    lo, hi = staged.bounds
    stranger = to_trimesh(mf.Manifold.sphere(0.025, 48)).apply_translation(
        [hi[0] + 0.06, (lo[1] + hi[1]) / 2, 0.025])
    capture, _ = capture_of([*meshes, stranger])
    obs = observe_capture(capture, tmp_path, twin=assembly)
    reg = read_registration(tmp_path)
    unmatched = [e for e in reg.instances if e.part is None]
    assert len(unmatched) == 1 and unmatched[0].status == "unmatched"
    assert np.linalg.norm(unmatched[0].pose[:3, 3] - stranger.bounds.mean(axis=0)) < 0.02
    assert reg.unobserved == []
    assert {e.part for e in reg.instances if e.part} == set(assembly.ids)
    assert f"unmatched-{unmatched[0].instance}" in obs.parts
    assert reg.failures() == [f"instance {unmatched[0].instance} matches no twin part"]


@pytest.mark.slow
def test_a_part_missing_from_the_table_is_unobserved(tmp_path):
    assembly = kit()
    staged = stage(assembly)
    capture, _ = capture_of([p.mesh for p in staged.parts if p.id != "tube"])
    observe_capture(capture, tmp_path, twin=assembly)
    reg = read_registration(tmp_path)
    assert reg.unobserved == ["tube"] and all(e.part for e in reg.instances)


@pytest.mark.slow
@pytest.mark.parametrize("noise", [False, True])
def test_generated_assembly_identities_and_poses(tmp_path, noise):
    assembly = primitive_assembly(10, seed=3)
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise(seed=1) if noise else None))
    seg = observe(assembly, tmp_path, config).segmentation
    report = seg["association"]
    assert report["identity_accuracy"] == 1.0 and report["errors"] == 0, report
    assert report["pose_recall"] == 1.0 and report["add_s_rel_mean"] < 0.05, report
    doc = json.loads((tmp_path / "registration.json").read_text())
    assert doc["format"] == "zap.registration/1" and set(doc) == {"format", "instances", "unobserved"}
    for entry in doc["instances"]:
        assert set(entry) == {"instance", "part", "pose", "residual", "confidence", "status"}
        pose = np.array(entry["pose"])
        assert pose.shape == (4, 4) and np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-6)
        assert entry["residual"] < 0.004
    twin = json.loads((tmp_path / "twin.json").read_text())["parts"]
    for entry in read_registration(tmp_path).instances:
        true = np.array(twin[entry.part]["staging_transform"])
        centre = assembly.parts[entry.part].mesh.centroid[None]  # symmetric parts: the frame may turn
        assert np.linalg.norm(transform(centre, entry.pose) - transform(centre, true)) < 0.005


def test_read_registration_errors_name_the_file(tmp_path):
    with pytest.raises(ZapError, match="registration.json"):
        read_registration(tmp_path)
    (tmp_path / "registration.json").write_text(json.dumps({"format": "zap.registration/0"}))
    with pytest.raises(ZapError, match="zap.registration/1"):
        read_registration(tmp_path)
    (tmp_path / "registration.json").write_text(json.dumps(
        {"format": "zap.registration/1", "instances": [{"instance": 0, "part": "a", "pose": [[1]],
                                                        "residual": 0.001, "confidence": 1,
                                                        "status": "ok"}], "unobserved": []}))
    with pytest.raises(ZapError, match="4x4"):
        read_registration(tmp_path)


@pytest.mark.slow
def test_cli_observes_a_capture_folder_with_depth_frames(tmp_path, capsys):
    """A synthetic capture in the documented format: calibration.json, rgb.png and four noisy
    depth frames per view; `zap observe TWIN --capture DIR` registers every part."""
    assembly = kit()
    twin_dir = tmp_path / "twin"
    twin_dir.mkdir()
    for pid, part in assembly.parts.items():
        part.mesh.export(twin_dir / f"{pid}.obj")
    staged = stage(assembly)
    capture, _ = capture_of([p.mesh for p in staged.parts])
    folder = tmp_path / "capture"
    folder.mkdir()
    write_calibration(folder / "calibration.json", capture.rig)
    rendered = SceneRenderer([p.mesh for p in staged.parts]).render_rig(capture.rig)
    for i, (view, r) in enumerate(rendered.items()):
        (folder / view).mkdir()
        write_rgb(folder / view / "rgb.png", r.rgb)
        for k, frame in enumerate(noisy_frames(r.depth, DepthNoise(seed=5), i, 4, 1000.0)):
            write_depth(folder / view / f"depth_{k:03d}.png", frame)
    out = tmp_path / "out"
    assert main(["observe", str(twin_dir), "--capture", str(folder), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "unmatched none, unobserved none" in err, err
    reg = read_registration(out)
    assert sorted(e.part for e in reg.instances) == sorted(assembly.ids)
    assert (out / "views" / "calibration.json").exists()
    timing = json.loads((out / "observations.json").read_text())["segmentation"]["timing"]
    assert list(timing["wall_s"]) == list(timing["cpu_s"]) == ["segment", "register", "crop", "total"]
    (folder / "calibration.json").write_text("{}")
    assert main(["observe", str(twin_dir), "--capture", str(folder), "--out", str(out)]) == 2
    assert "calibration.json" in capsys.readouterr().err


def test_near_twins_are_told_apart_by_the_depth_images(tmp_path):
    """Posts that differ only by a 10 mm cross hole (1.5 % of their volume) fit the seen
    points equally well; the depth seen through the hole names them (truss 9/0 swapped them)."""
    post = mf.Manifold.cube([0.03, 0.03, 0.17], True)
    hole = mf.Manifold.cylinder(0.04, 0.005, circular_segments=24, center=True).rotate([90, 0, 0])
    holed = post - hole.translate([0, 0, 0.06])
    shapes = {"solid-a": post, "solid-b": post.translate([0.1, 0, 0]),
              "holed-a": holed.translate([0.2, 0, 0]), "holed-b": holed.translate([0.3, 0, 0])}
    posts = Assembly("posts", {pid: solid_part(pid, s) for pid, s in shapes.items()}, goal=None)
    seg = observe(posts, tmp_path).segmentation
    assoc = seg["association"]
    assert assoc["errors"] == 0 and assoc["identity_accuracy"] == 1.0, assoc
    # decided, not a coin toss: without the depth check every post is "ambiguous"
    assert assoc["ambiguous"] == [], assoc


def test_depth_check_counts_the_pixels_seen_through_a_hole():
    """The solid twin is contradicted where the camera sees the table through the hole; the
    holed part at its own pose nowhere, and a pose turned so the hole faces away is."""
    from zap.perception.depth_check import DepthEvidence, View, contradicted

    post = to_trimesh(mf.Manifold.cube([0.17, 0.03, 0.03], True).translate([0, 0, 0.015]))
    holed = to_trimesh(mf.Manifold.cube([0.17, 0.03, 0.03], True).translate([0, 0, 0.015])
                       - mf.Manifold.cylinder(0.1, 0.005, circular_segments=24, center=True))
    rig = default_rig(holed.bounds)
    rendered = SceneRenderer([holed]).render_rig(rig)
    views = [View(rig[v], rendered[v].depth, rendered[v].gt, v) for v in rig.views]
    evidence = DepthEvidence(views, np.array([0.0, 0.0, 1.0, 0.0]), tolerance=0.004)
    hull = np.asarray(post.convex_hull.vertices)
    assert contradicted(evidence, holed, hull, np.eye(4), label=1) == 0
    through = contradicted(evidence, post, hull, np.eye(4), label=1)
    # the lone post fills the frames: its hole covers over a thousand pixels of the views
    assert through > 500
    turned = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0], [0, 0, 0.015])
    assert contradicted(evidence, holed, hull, turned, label=1) > through / 2


def test_a_few_stray_points_do_not_widen_an_instance_footprint():
    """A 42 mm leg seen at 2 m carries 1 % of stray points 15 mm off its sides."""
    from zap.perception.register import FOOTPRINT_TRIM, seen_footprint

    rng = np.random.default_rng(0)
    leg = rng.uniform([-0.21, -0.021], [0.21, 0.021], size=(5000, 2))
    stray = rng.uniform([-0.2, -0.036], [0.2, 0.036], size=(50, 2))
    turn = trimesh.transformations.rotation_matrix(0.3, [0, 0, 1])[:2, :2]
    points = np.vstack([leg, stray]) @ turn.T + [0.5, 0.2]
    to_rect, extents = seen_footprint(points, FOOTPRINT_TRIM)
    assert extents == pytest.approx([0.42, 0.042], abs=0.01)
    centre = np.linalg.solve(to_rect[:2, :2], -to_rect[:2, 2])  # the rectangle's centre, table frame
    assert centre == pytest.approx([0.5, 0.2], abs=0.005)


def test_points_on_one_line_in_plan_have_a_footprint():
    """Suite slot 97 (bookcase 9), clean depth: an instance whose points lie on one line in plan
    (no 2D hull) stopped the whole observation with a QhullError."""
    from zap.perception.register import footprint_frame

    xy = np.array([[0.1, 0.2], [0.2, 0.3], [0.3, 0.4]])
    to_rect, extents = footprint_frame(xy)
    assert extents == pytest.approx([np.hypot(0.2, 0.2), 0.0], abs=1e-9)
    local = xy @ to_rect[:2, :2].T + to_rect[:2, 2]
    assert local[:, 1] == pytest.approx(0.0, abs=1e-9) and local[:, 0].mean() == pytest.approx(0.0, abs=1e-9)
