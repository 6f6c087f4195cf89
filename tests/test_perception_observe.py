"""End to end: observe() on the real chair and on generated assemblies, the files it writes,
the real-capture path, and the ``zap observe`` command."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from PIL import Image

from zap.assembly import load_assembly
from zap.cli.main import main
from zap.errors import ZapError
from zap.perception import (
    DepthNoise,
    ObservationSet,
    ObserveConfig,
    RenderConfig,
    StagingConfig,
    load_real_capture,
    observe,
    observe_capture,
    read_registration,
)
from zap.perception.synthetic import primitive_assembly

from .conftest import real_path

pytestmark = [pytest.mark.slow, pytest.mark.real]


@pytest.fixture(scope="module")
def chair_out(tmp_path_factory):
    assembly = load_assembly(real_path("chair"))
    out = tmp_path_factory.mktemp("chair")
    return assembly, observe(assembly, out), out


def test_chair_is_segmented_and_named_by_part_id(chair_out):
    assembly, obs, _ = chair_out
    seg = obs.segmentation
    assert seg["ground_truth"] is True
    assert all(v >= 0.9 for v in seg["miou"].values()), seg["miou"]
    assert (seg["merged"], seg["split"], seg["missed"]) == (0, 0, 0)
    assert seg["association"]["errors"] == 0
    assert sorted(obs.parts) == sorted(assembly.ids)
    assert obs.goal == assembly.goal and obs.views == ["front", "side", "top"]


def test_output_files_follow_the_contract(chair_out):
    assembly, obs, out = chair_out
    doc = json.loads((out / "observations.json").read_text())
    assert doc["format"] == "zap.observations/1" and doc["assembly"] == "chair"
    assert doc["table"]["frame"] == "table, metres, z up"
    assert np.allclose(doc["table"]["plane"][:3], [0, 0, 1], atol=0.01)
    cams = json.loads((out / "cameras.json").read_text())
    assert set(cams) == {"front", "side", "top"}
    assert all(c["depth_scale"] == 1000 and np.array(c["K"]).shape == (3, 3) for c in cams.values())
    for view in obs.views:
        depth = Image.open(out / "views" / view / "depth.png")
        labels = np.asarray(Image.open(out / "views" / view / "labels.png"))
        gt = np.asarray(Image.open(out / "views" / view / "gt_instances.png"))
        assert depth.mode == "I;16" and labels.dtype == np.uint16 and gt.dtype == np.uint16
        rgb = np.asarray(Image.open(out / "views" / view / "rgb.png"))
        for k, entry in enumerate(doc["parts"], start=1):
            crop = entry["views"][view]
            x0, y0, x1, y1 = crop["bbox"]
            np.testing.assert_array_equal(np.asarray(Image.open(out / crop["rgb"])),
                                          rgb[y0:y1, x0:x1])
            mask = np.asarray(Image.open(out / crop["mask"])) > 0
            np.testing.assert_array_equal(mask, labels[y0:y1, x0:x1] == k)
            assert crop["visible_px"] == int(mask.sum()) == int((labels == k).sum())
    twin = json.loads((out / "twin.json").read_text())
    assert set(twin["parts"]) == set(assembly.ids)
    assert (out / "contact_sheet.png").exists()
    # the stage times a benchmark reads back per scene (clean depth: no frames to filter)
    timing = doc["segmentation"]["timing"]
    assert doc["segmentation"]["depth_frames"] == 1
    stages = ["stage", "render", "segment", "register", "score", "crop"]
    for clock in ("wall_s", "cpu_s"):
        assert list(timing[clock]) == [*stages, "total"]
        assert all(timing[clock][k] >= 0 for k in stages)
        assert np.isclose(timing[clock]["total"], sum(timing[clock][k] for k in stages), atol=0.01)


def test_observations_leak_nothing_from_assembly_json(chair_out):
    assembly, _, out = chair_out
    text = (out / "observations.json").read_text() + (out / "cameras.json").read_text()
    for part in assembly.parts.values():
        assert part.name not in text  # e.g. "chair_seat"
    assert "role_hint" not in text and "FurnitureBench" not in text


def test_load_round_trips_and_points_lie_on_the_staged_part(chair_out):
    _, obs, out = chair_out
    loaded = ObservationSet.load(out)
    registered = read_registration(out).by_part()
    assembly = load_assembly(real_path("chair"))
    assert loaded.assembly_name == obs.assembly_name and sorted(loaded.parts) == sorted(obs.parts)
    for pid, part in loaded.parts.items():
        mine = obs.parts[pid]
        np.testing.assert_array_equal(part.points, mine.points)
        for view, crop in part.views.items():
            np.testing.assert_array_equal(crop.rgb, mine.views[view].rgb)
            np.testing.assert_array_equal(crop.mask, mine.views[view].mask)
            np.testing.assert_allclose(crop.depth, mine.views[view].depth, atol=1e-6)
            assert crop.depth.dtype == np.float32 and crop.bbox == mine.views[view].bbox
        # the fused points sit on the part's surface at its registered pose (the two chair
        # legs are copies to 0.3 mm, so either may take the other's id)
        staged = assembly.parts[pid].mesh.copy().apply_transform(registered[pid].pose)
        _, dist, _ = staged.nearest.on_surface(part.points[:: max(1, len(part.points) // 300)])
        assert np.percentile(dist, 95) < 0.003  # metres


def test_real_capture_path_reproduces_the_twin_segmentation(chair_out, tmp_path):
    _, obs, out = chair_out
    capture_dir = tmp_path / "capture"
    shutil.copytree(out / "views", capture_dir)
    (capture_dir / "goal.txt").write_text("build the chair\n")
    capture = load_real_capture(capture_dir, depth_filter=None)
    assert capture.goal == "build the chair"
    again = observe_capture(capture, tmp_path / "out")
    assert sorted(again.parts) == [f"obj-{k}" for k in range(len(obs.parts))]
    assert again.segmentation["ground_truth"] is False
    for view in obs.views:
        a = np.asarray(Image.open(out / "views" / view / "labels.png"))
        b = np.asarray(Image.open(tmp_path / "out" / "views" / view / "labels.png"))
        np.testing.assert_array_equal(a, b)


def test_real_capture_errors_name_the_file(chair_out, tmp_path):
    _, _, out = chair_out
    shutil.copytree(out / "views", tmp_path / "cap")
    side_camera = (tmp_path / "cap" / "side" / "camera.json").read_text()
    (tmp_path / "cap" / "side" / "camera.json").unlink()
    calibration = (tmp_path / "cap" / "calibration.json").read_text()
    (tmp_path / "cap" / "calibration.json").unlink()
    with pytest.raises(ZapError, match="side"):
        load_real_capture(tmp_path / "cap")
    doc = json.loads(calibration)
    del doc["cameras"]["top"]
    (tmp_path / "cap" / "calibration.json").write_text(json.dumps(doc))
    with pytest.raises(ZapError, match="calibration has no camera for \\['top'\\]"):
        load_real_capture(tmp_path / "cap")
    (tmp_path / "cap" / "calibration.json").unlink()
    (tmp_path / "cap" / "side" / "camera.json").write_text(side_camera)
    Image.fromarray(np.zeros((10, 10), np.uint16)).save(tmp_path / "cap" / "top" / "depth.png")
    with pytest.raises(ZapError, match="depth.png"):
        load_real_capture(tmp_path / "cap")
    Image.fromarray(np.zeros((480, 640, 3), np.uint8)).save(tmp_path / "cap" / "top" / "depth.png")
    with pytest.raises(ZapError, match="16-bit"):
        load_real_capture(tmp_path / "cap")
    with pytest.raises(ZapError, match="observations.json"):
        ObservationSet.load(tmp_path)


@pytest.mark.parametrize("noise", [False, True])
def test_generated_assembly_meets_the_quality_bar(tmp_path, noise):
    """Clean depth: every view >= 0.9. D435-like noise costs a few points in the front view,
    where the smallest parts are a few hundred pixels (docs/perception.md)."""
    assembly = primitive_assembly(14, seed=7)
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise(seed=3) if noise else None))
    obs = observe(assembly, tmp_path, config)
    seg = obs.segmentation
    worst = min(seg["miou"].values())
    assert (worst >= 0.85 and seg["miou_mean"] >= 0.9) if noise else worst >= 0.9, seg
    assert seg["merged"] == 0 and seg["missed"] == 0 and seg["association"]["errors"] == 0
    assert sorted(obs.parts) == sorted(assembly.ids)


def test_touching_parts_are_reported_merged(tmp_path):
    assembly = primitive_assembly(8, seed=7)
    obs = observe(assembly, tmp_path, ObserveConfig(staging=StagingConfig(spacing=0, min_gap=0, scale_gap=0)))
    seg = obs.segmentation
    assert seg["merged"] >= 2 and seg["clusters"] < len(assembly)
    assert seg["association"]["errors"] > 0


def test_cli_observe_writes_the_folder(tmp_path, capsys):
    src = tmp_path / "kit"
    src.mkdir()
    for pid, part in primitive_assembly(3, seed=1).parts.items():
        part.mesh.export(src / f"{pid}.obj")
    assert main(["observe", str(src), "--out", str(tmp_path / "out")]) == 0
    assert "3 instances" in capsys.readouterr().err
    assert sorted(ObservationSet.load(tmp_path / "out").parts) == ["0", "1", "2"]
    assert main(["observe", str(tmp_path / "missing"), "--out", str(tmp_path / "o2")]) == 2
    assert "no such folder" in capsys.readouterr().err
