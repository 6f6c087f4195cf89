"""``zap observe``: photograph an assembly's parts (or read a real capture) and write ``OUT/``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rich.console import Console

from zap.cli.common import add_assembly_argument, load_from_args
from zap.errors import writable_folder
from zap.perception import (
    DepthNoise,
    ObserveConfig,
    RenderConfig,
    RigConfig,
    StagingConfig,
    is_capture,
    load_real_capture,
    observe,
    observe_capture,
)
from zap.perception.metrics import miou_by_view


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "observe",
        help="stage, render and segment the parts into part-centric three-view observations",
        description="Lay the parts of ASSEMBLY out on a table, render three RGB-D views "
                    "(front, side, top), segment them into instances and write per-part crops, "
                    "point clouds, cameras.json, registration.json (each instance's twin part "
                    "and staging pose) and contact_sheet.png to --out. With --capture DIR the "
                    "images come from a real three-camera capture (calibration.json, front/, "
                    "side/, top/ with rgb.png and depth.png or depth_000.png...) and ASSEMBLY "
                    "is the twin the instances are registered against. ASSEMBLY may also be a "
                    "capture itself: then nothing is registered and instances are obj-0, ...")
    add_assembly_argument(p)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--spacing", type=float, default=StagingConfig.spacing,
                   help="gap between parts as a fraction of the median part size (default "
                        "%(default)s)")
    p.add_argument("--min-gap", type=float, default=StagingConfig.min_gap,
                   help="smallest gap between parts in metres (default %(default)s)")
    p.add_argument("--width", type=int, default=RigConfig.width, help="image width (px)")
    p.add_argument("--height", type=int, default=RigConfig.height, help="image height (px)")
    p.add_argument("--noise", action="store_true", help="add D435-like depth noise and holes")
    p.add_argument("--seed", type=int, default=0, help="seed of the depth noise")
    p.add_argument("--capture", type=Path, default=None,
                   help="real capture folder to observe instead of rendering ASSEMBLY's twin")
    p.add_argument("--frames", type=int, default=ObserveConfig.frames,
                   help="depth frames per camera averaged when --noise is on (default %(default)s)")
    p.add_argument("--goal", default=None, help="goal text for a real capture (else goal.txt)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    writable_folder(args.out)
    start = time.perf_counter()
    config = ObserveConfig(
        staging=StagingConfig(spacing=args.spacing, min_gap=args.min_gap),
        rig=RigConfig(width=args.width, height=args.height),
        render=RenderConfig(noise=DepthNoise(seed=args.seed) if args.noise else None),
        frames=args.frames,
    )
    if args.capture is not None:
        twin = load_from_args(args)
        obs = observe_capture(load_real_capture(args.capture, goal=args.goal or twin.goal), args.out,
                              config, progress=True, twin=twin)
    elif is_capture(Path(args.assembly)):
        obs = observe_capture(load_real_capture(Path(args.assembly), goal=args.goal), args.out,
                              config, progress=True)
    else:
        obs = observe(load_from_args(args), args.out, config, progress=True)
    seg = obs.segmentation
    line = f"{obs.assembly_name}: {len(obs.parts)} instances"
    if seg.get("ground_truth"):
        assoc = seg["association"]
        per_view = ", ".join(f"{v} {m:.3f}" for v, m in miou_by_view(seg["miou"]).items())
        line += (f", mIoU {seg['miou_mean']:.3f} ({per_view}), merged "
                 f"{seg['merged']}, split {seg['split']}, missed {seg['missed']}, association "
                 f"errors {assoc['errors']}, identity accuracy {assoc['identity_accuracy']:.3f}, "
                 f"pose recall (ADD-S < 0.1 d) {assoc['pose_recall']:.3f}")
    elif "registration" in seg:
        reg = seg["registration"]
        line += (f", unmatched {reg['unmatched'] or 'none'}, unobserved {reg['unobserved'] or 'none'}, "
                 f"ambiguous {reg['ambiguous'] or 'none'}")
    console.print(f"{line} in {time.perf_counter() - start:.1f} s")
    written = [args.out / name for name in ("observations.json", "registration.json", "contact_sheet.png")
               if (args.out / name).exists()]
    console.print(f"wrote {', '.join(map(str, written))}")
    return 0
