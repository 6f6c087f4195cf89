"""The RealSense recorder: the poses a layout needs (tiles where a view is out of range), the
extrinsics it records from, and a recording of several frames per pose end to end.

``pyrealsense2`` is an optional extra with no cameras here, so the recording test drives
the recorder with a stand-in for the library whose frames the twin's renderer draws (with
sensor noise, a new draw per frame) at the pose the camera was moved to; what it writes is
then observed with ``zap observe TWIN --capture`` as a real capture would be.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from tests.test_perception_registration import kit
from zap.errors import ZapError
from zap.perception import (
    VIEWS,
    DepthNoise,
    RigConfig,
    SceneRenderer,
    default_rig,
    load_real_capture,
    observe_capture,
    read_registration,
    stage,
)
from zap.perception.camera import Camera, base_view
from zap.perception.capture_poses import read_extrinsics, read_poses, recording_order
from zap.perception.realsense_record import main, planned_extrinsics, record
from zap.perception.render import noisy_frames
from zap.perception.synthetic import primitive_assembly

LARGE = np.array([[-1.95, -0.95, 0.0], [1.95, 0.95, 0.02]])  # suite slot 135's bookcase layout


def test_plan_of_a_large_layout_gives_the_twins_tiles(tmp_path):
    out = tmp_path / "poses.json"
    assert main(["plan", "--layout=-1.95,-0.95,1.95,0.95,0.02", "--out", str(out)]) == 0
    twin = default_rig(LARGE)
    poses = read_poses(out)
    assert list(poses) == twin.views and len(poses) > len(VIEWS)
    doc = json.loads(out.read_text())
    assert doc["format"] == "zap.capture-poses/1" and np.allclose(doc["layout"], LARGE)
    for name, entry in doc["poses"].items():
        cam = twin[name]
        assert np.allclose(poses[name], cam.world_to_camera, atol=1e-5)
        assert np.allclose(entry["position"], cam.position, atol=1e-3)
        assert (entry["width"], entry["height"]) == (cam.width, cam.height)
        aim = np.array(entry["aim"])  # on the table, inside the layout's plan
        assert abs(aim[2]) < 1e-3 and np.all(aim[:2] >= LARGE[0, :2] - 0.01)
        assert np.all(aim[:2] <= LARGE[1, :2] + 0.01)
        uv, z = cam.project(aim[None])  # the optical axis: the image centre
        assert z[0] > 0 and np.allclose(uv[0], cam.K[:2, 2], atol=1.0)


def test_plan_of_a_twin_frames_its_staged_layout(tmp_path):
    assembly = primitive_assembly(3, seed=2)
    folder = tmp_path / "twin"
    folder.mkdir()
    for pid, part in assembly.parts.items():
        part.mesh.export(folder / f"{pid}.obj")
    out = tmp_path / "poses.json"
    assert main(["plan", "--twin", str(folder), "--out", str(out)]) == 0
    assert list(read_poses(out)) == list(VIEWS)  # a small layout: one pose per view
    doc = json.loads(out.read_text())
    assert np.allclose(doc["layout"], stage(assembly).bounds, atol=2e-3)


def test_bad_poses_and_extrinsics_are_one_line_errors_naming_the_file(tmp_path):
    eye = np.eye(4).tolist()
    cases = [({"front": eye, "side": eye}, "no pose for ['top']"),
             ({"front": eye, "side": eye, "top": eye, "back-1": eye}, "no view: ['back-1']"),
             ({"front": eye, "side": eye, "top": [[2, 0, 0, 0]] * 4}, "pose 'top' is not a 4x4 rigid"),
             ([eye], "must hold a JSON object")]
    for doc, message in cases:
        path = tmp_path / "extrinsics.json"
        path.write_text(json.dumps(doc))
        with pytest.raises(ZapError) as err:
            read_extrinsics(path)
        assert message in str(err.value) and str(path) in str(err.value) and "\n" not in str(err.value)
    path.write_text(json.dumps({"front": eye, "side": eye, "top": eye}))
    with pytest.raises(ZapError, match="expected 'zap.capture-poses/1'"):
        read_poses(path)
    with pytest.raises(ZapError, match="--layout"):
        main(["plan", "--layout", "0,0,1", "--out", str(tmp_path / "p.json")])


def test_each_camera_takes_its_views_poses_in_turn():
    names = ["front-1", "front-2", "side", "top-1", "top-2"]
    order = recording_order(names, {"front": "F", "side": "S", "top": "T", "top-2": "T2"})
    assert order == [("F", ["front-1", "front-2"]), ("S", ["side"]), ("T", ["top-1"]),
                     ("T2", ["top-2"])]
    with pytest.raises(ZapError, match="no camera for pose 'side'"):
        recording_order(names, {"front": "F", "top": "T"})


def test_measured_extrinsics_must_follow_the_plan(tmp_path, capsys):
    rig = default_rig(LARGE)
    plan = tmp_path / "poses.json"
    main(["plan", "--layout=-1.95,-0.95,1.95,0.95,0.02", "--out", str(plan)])
    measured = {name: cam.world_to_camera.tolist() for name, cam in rig.cameras.items()}
    moved = np.array(measured[rig.views[0]])
    moved[:3, 3] += [0.2, 0.0, 0.0]  # the camera stands 0.2 m off its planned place
    path = tmp_path / "extrinsics.json"
    path.write_text(json.dumps({**measured, rig.views[0]: moved.tolist()}))
    assert list(planned_extrinsics(path, plan)) == rig.views
    assert f"pose '{rig.views[0]}' stands 0.20 m" in capsys.readouterr().out
    del measured[rig.views[-1]]
    path.write_text(json.dumps(measured))
    with pytest.raises(ZapError, match=f"poses \\['{rig.views[-1]}'\\] are planned but not measured"):
        planned_extrinsics(path, plan)


class StandInRealSense:
    """What the recorder calls of ``pyrealsense2``, drawn by the twin's renderer: each camera
    (serial) sees the scene from the pose it was last moved to; every frame is a new noise draw."""

    UNITS = 0.001  # metres per depth unit, a D435's default

    def __init__(self, meshes, poses: dict[str, np.ndarray], rig_config: RigConfig):
        self.renderer = SceneRenderer(meshes)
        self.poses, self.rig_config = poses, rig_config
        self.at: dict[str, str] = {}  # serial -> pose name it stands at
        self.noise = DepthNoise(seed=3)
        self.draws = 0
        self.stream = SimpleNamespace(depth="depth", color="color")
        self.format = SimpleNamespace(z16="z16", rgb8="rgb8")

    def camera(self, pose: str, width: int, height: int) -> Camera:
        """The camera standing at ``pose``, with the intrinsics the twin frames its poses with."""
        f = self.rig_config.focal_px
        K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1]])
        return Camera(width, height, K, self.poses[pose])

    def config(self):
        chosen = SimpleNamespace(serial=None, size=None)

        def enable_stream(stream, width, height, fmt, fps):
            chosen.size = (width, height)

        return SimpleNamespace(enable_device=lambda serial: setattr(chosen, "serial", serial),
                               enable_stream=enable_stream, chosen=chosen)

    def pipeline(self):
        device = self

        class Pipeline:
            def start(self, config):
                cam = device.camera(device.at[config.chosen.serial], *config.chosen.size)
                self.view = device.renderer.render(cam)
                intr = SimpleNamespace(fx=cam.K[0, 0], fy=cam.K[1, 1], ppx=cam.K[0, 2], ppy=cam.K[1, 2],
                                       width=cam.width, height=cam.height)
                sensor = SimpleNamespace(get_depth_scale=lambda: device.UNITS)
                stream = SimpleNamespace(as_video_stream_profile=lambda: SimpleNamespace(
                    get_intrinsics=lambda: intr))
                return SimpleNamespace(get_device=lambda: SimpleNamespace(first_depth_sensor=lambda: sensor),
                                       get_stream=lambda kind: stream)

            def wait_for_frames(self):
                device.draws += 1
                draw, clean, rgb = device.draws, self.view.depth, self.view.rgb

                def units():  # drawn when read: the warm-up frames are never read
                    depth = noisy_frames(clean, device.noise, draw, 1, 1 / device.UNITS)[0]
                    return np.round(depth / device.UNITS).astype(np.uint16)

                return SimpleNamespace(get_depth_frame=lambda: SimpleNamespace(get_data=units),
                                       get_color_frame=lambda: SimpleNamespace(get_data=lambda: rgb))

            def stop(self):
                pass

        return Pipeline()

    def align(self, stream):
        return SimpleNamespace(process=lambda frames: frames)


@pytest.mark.slow
def test_a_tiled_recording_of_several_frames_is_observed_like_the_twin(tmp_path):
    """A layout whose front and side views are out of range is planned in tiles, each camera
    moved through its view's tiles, four frames recorded per pose; the capture names every part."""
    assembly = kit()
    staged = stage(assembly)
    config = RigConfig(portrait=False, max_range=0.3)
    rig = default_rig(staged.bounds, config)
    assert len(rig.views) > len(VIEWS)
    extrinsics = {name: cam.world_to_camera for name, cam in rig.cameras.items()}
    device = StandInRealSense([p.mesh for p in staged.parts], extrinsics, config)
    moves = []

    def move(serial: str, pose: str) -> None:
        moves.append(pose)
        device.at[serial] = pose

    serials = {"front": "F", "side": "S", "top": "T"}
    device.at.update({s: next(n for n in rig.views if base_view(n) == v) for v, s in serials.items()})
    out = tmp_path / "capture"
    record(device, out, extrinsics, serials, 4, 640, 480, move)
    assert moves == [n for n in rig.views
                     if sum(base_view(m) == base_view(n) for m in rig.views) > 1]
    for name in rig.views:
        assert sorted(p.name for p in (out / name).glob("depth_*.png")) == \
            [f"depth_{k:03d}.png" for k in range(4)]
    capture = load_real_capture(out)
    assert capture.rig.views == rig.views
    assert all(np.allclose(capture.rig[n].world_to_camera, rig[n].world_to_camera) for n in rig.views)
    observe_capture(capture, tmp_path / "obs", twin=assembly)
    reg = read_registration(tmp_path / "obs")
    assert reg.unobserved == [] and sorted(e.part for e in reg.instances) == sorted(assembly.ids)
    assert all(e.status != "unmatched" for e in reg.instances)
