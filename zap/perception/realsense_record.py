"""Record a capture folder (``zap.capture/1``) with Intel RealSense cameras, from every pose
the layout needs and with several depth frames per pose, as the twin observes.

    pip install 'zap[realsense]'
    # 1. the poses the twin would take this layout from (tiles where a view is out of range)
    python -m zap.perception.realsense_record plan --twin ASSEMBLY --out poses.json
    python -m zap.perception.realsense_record plan --layout=X0,Y0,X1,Y1,HEIGHT --out poses.json
    # 2. stand the cameras there, measure their extrinsics, record
    python -m zap.perception.realsense_record record --out CAPTURE --extrinsics extrinsics.json \\
        --serials front=123,side=456,top=789 [--poses poses.json] [--frames 8]

``plan`` writes ``zap.capture-poses/1`` (docs/formats.md): per pose (``front``, or
``front-1``, ``front-2``, ... where a view is tiled) its ``world_to_camera``, position and
aim point. ``extrinsics.json`` holds each pose's measured ``world_to_camera`` (4x4, OpenCV
axes, metres, table frame: z up, table top at z = 0), e.g. from a calibration board lying on
the table: ``{"front-1": [[...], ...], "front-2": ..., "side": ..., "top": ...}``; with
``--poses`` it must give exactly the planned poses. A serial per view takes all of that view's
poses in turn (``front-2=SERIAL`` gives a pose a camera of its own): before each, the script
asks on stdin for the camera to be moved there. Depth is aligned to the colour stream, so the
colour intrinsics are the capture's ``K``; the device's depth unit becomes ``depth_scale``;
``--frames`` depth frames per pose are stored as depth_000.png, ... for ``zap observe TWIN
--capture CAPTURE`` to average. Needs the cameras and ``pyrealsense2`` (an optional extra).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

from zap.errors import ZapError
from zap.perception.camera import Camera, CameraRig, RigConfig
from zap.perception.capture import CALIBRATION, write_calibration
from zap.perception.capture_poses import (
    aim_point,
    plan_poses,
    read_extrinsics,
    read_poses,
    recording_order,
    write_poses,
)
from zap.perception.images import write_rgb

WARMUP_FRAMES = 30  # auto-exposure settles within about a second at 30 fps
MOVED_TOO_FAR_M = 0.1  # a measured camera this far from its planned pose is reported


def record_view(rs, serial: str, folder: Path, frames: int, width: int, height: int,
                world_to_camera: np.ndarray) -> Camera:
    """Stream one camera at one pose, keep ``frames`` aligned depth frames and one colour image."""
    config = rs.config()
    config.enable_device(serial)
    config.enable_stream(rs.stream.depth, width, height, rs.format.z16, 30)
    config.enable_stream(rs.stream.color, width, height, rs.format.rgb8, 30)
    pipeline = rs.pipeline()
    profile = pipeline.start(config)
    try:
        units = profile.get_device().first_depth_sensor().get_depth_scale()  # metres per unit
        align = rs.align(rs.stream.color)
        for _ in range(WARMUP_FRAMES):
            pipeline.wait_for_frames()
        folder.mkdir(parents=True, exist_ok=True)
        colour = None
        for k in range(frames):
            aligned = align.process(pipeline.wait_for_frames())
            depth = np.asanyarray(aligned.get_depth_frame().get_data()).astype(np.uint16)
            Image.fromarray(depth).save(folder / f"depth_{k:03d}.png")
            colour = np.asanyarray(aligned.get_color_frame().get_data())
        write_rgb(folder / "rgb.png", colour)
        intr = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
    finally:
        pipeline.stop()
    K = np.array([[intr.fx, 0.0, intr.ppx], [0.0, intr.fy, intr.ppy], [0.0, 0.0, 1.0]])
    return Camera(intr.width, intr.height, K, world_to_camera, 1.0 / units)


def record(rs, out: Path, extrinsics: dict[str, np.ndarray], serials: dict[str, str], frames: int,
           width: int, height: int, move: Callable[[str, str], None]) -> CameraRig:
    """Record every pose of ``extrinsics`` into ``out`` and write its ``calibration.json``.

    A camera that takes several poses is moved between them: ``move(serial, pose)`` returns
    once it stands at ``pose`` (the operator's Enter, or the arm's motion done)."""
    if frames < 1:
        raise ZapError(f"--frames is {frames}", fix="record at least one depth frame per pose")
    cameras = {}
    for serial, poses in recording_order(list(extrinsics), serials):
        for pose in poses:
            if len(poses) > 1:
                move(serial, pose)
            cameras[pose] = record_view(rs, serial, out / pose, frames, width, height, extrinsics[pose])
    rig = CameraRig({pose: cameras[pose] for pose in extrinsics})
    write_calibration(out / CALIBRATION, rig)
    return rig


def planned_extrinsics(extrinsics_path: Path, poses_path: Path | None) -> dict[str, np.ndarray]:
    """The measured extrinsics, checked against the plan when there is one: the same poses,
    each camera near where it was planned (else a warning line: the depth may be noisier)."""
    measured = read_extrinsics(extrinsics_path)
    if poses_path is None:
        return measured
    planned = read_poses(poses_path)
    if set(measured) != set(planned):
        raise ZapError(f"poses {sorted(set(planned) - set(measured))} are planned but not measured, "
                       f"{sorted(set(measured) - set(planned))} measured but not planned",
                       path=extrinsics_path, fix=f"give the world_to_camera of every pose in {poses_path}")
    for pose, w2c in planned.items():
        off = float(np.linalg.norm(np.linalg.inv(measured[pose])[:3, 3] - np.linalg.inv(w2c)[:3, 3]))
        if off > MOVED_TOO_FAR_M:
            print(f"warning: camera of pose '{pose}' stands {off:.2f} m from its planned position")
    return {pose: measured[pose] for pose in planned}


def layout_bounds(args: argparse.Namespace) -> np.ndarray:
    """The layout box to plan for: the twin's staged layout, or the one given."""
    if args.twin is not None:
        from zap.assembly import load_assembly
        from zap.perception.staging import stage

        return stage(load_assembly(args.twin)).bounds
    try:
        x0, y0, x1, y1, height = (float(v) for v in args.layout.split(","))
    except ValueError:
        raise ZapError(f"--layout is {args.layout!r}", fix="give X0,Y0,X1,Y1,HEIGHT in metres") from None
    if x1 <= x0 or y1 <= y0 or height <= 0:
        raise ZapError(f"--layout {args.layout} is empty", fix="give X0 < X1, Y0 < Y1 and HEIGHT > 0")
    return np.array([[x0, y0, 0.0], [x1, y1, height]])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    plan = sub.add_parser("plan", help="write the poses the layout needs (zap.capture-poses/1)")
    where = plan.add_mutually_exclusive_group(required=True)
    where.add_argument("--twin", type=Path, help="an assembly: plan for the twin's staged layout")
    where.add_argument("--layout", help="X0,Y0,X1,Y1,HEIGHT: the layout box on the table, metres")
    plan.add_argument("--out", type=Path, required=True)
    plan.add_argument("--max-range", type=float, default=RigConfig.max_range,
                      help="metres from a camera to the farthest corner it frames (tiles beyond)")
    rec = sub.add_parser("record", help="record a capture folder (zap.capture/1)")
    rec.add_argument("--out", type=Path, required=True)
    rec.add_argument("--extrinsics", type=Path, required=True)
    rec.add_argument("--serials", required=True, help="front=SERIAL,side=SERIAL,top=SERIAL[,front-2=...]")
    rec.add_argument("--poses", type=Path, default=None, help="the plan the extrinsics must follow")
    rec.add_argument("--frames", type=int, default=8)
    rec.add_argument("--width", type=int, default=640)
    rec.add_argument("--height", type=int, default=480)
    args = parser.parse_args(argv)
    if args.command == "plan":
        bounds = layout_bounds(args)
        rig = plan_poses(bounds, RigConfig(max_range=args.max_range))
        write_poses(args.out, rig, bounds)
        print(f"wrote {args.out}: {len(rig.views)} poses ({', '.join(rig.views)})")
        return 0
    extrinsics = planned_extrinsics(args.extrinsics, args.poses)
    serials = dict(item.split("=", 1) for item in args.serials.split(",") if "=" in item)
    try:
        import pyrealsense2 as rs
    except ImportError:
        raise ZapError("pyrealsense2 is not installed", fix="pip install 'zap[realsense]'") from None

    def move(serial: str, pose: str) -> None:
        to_world = np.linalg.inv(extrinsics[pose])
        input(f"move camera {serial} to pose '{pose}' (at {np.round(to_world[:3, 3], 3).tolist()}, "
              f"aimed at {aim_point(extrinsics[pose])}), then press Enter: ")

    rig = record(rs, args.out, extrinsics, serials, args.frames, args.width, args.height, move)
    print(f"wrote {args.out}: {len(rig.views)} poses, {args.frames} depth frames each")
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except ZapError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
