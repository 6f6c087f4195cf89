"""``observe``: stage the parts, photograph them, segment, register, crop, and write ``OUT/``.

The twin path (:func:`observe`) and the real-capture path (:func:`observe_capture`)
share everything after the images exist: segmentation, then registration of every
instance against the twin's meshes (which names the instances and gives their staging
poses, ``registration.json``). The twin path only adds what a real cell lacks: the
staging transforms (written to ``twin.json``) and the renderer's ground truth, both
used only to score segmentation and registration.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from zap.assembly import Assembly
from zap.perception.camera import CameraRig, RigConfig, default_rig
from zap.perception.capture import Capture
from zap.perception.contact_sheet import contact_sheet
from zap.perception.crops import part_observations
from zap.perception.depth_check import DepthEvidence, View
from zap.perception.depth_filter import DepthFilterConfig, filter_depth
from zap.perception.images import write_labels
from zap.perception.metrics import cluster_majority, segmentation_metrics
from zap.perception.observations import ObservationSet
from zap.perception.register import RegisterConfig, Registration, build_models, register
from zap.perception.registration_file import write_registration
from zap.perception.registration_score import registration_report
from zap.perception.render import RenderConfig, SceneRenderer, noisy_frames
from zap.perception.segment import Segmentation, SegmentConfig, segment
from zap.perception.staging import StagedScene, StagingConfig, stage

#: Raised whenever staging, the rig, rendering, filtering or segmentation change what an
#: assembly's observation holds, so that folders observed before are observed again.
#: 2: views of large layouts tiled within the rig's range; the table plane under the parts.
OBSERVE_VERSION = 2


@dataclass(frozen=True)
class ObserveConfig:
    """Every knob of the perception stage; the defaults are the ones the benchmark measures."""

    staging: StagingConfig = field(default_factory=StagingConfig)
    rig: RigConfig = field(default_factory=RigConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    segment: SegmentConfig = field(default_factory=SegmentConfig)
    register: RegisterConfig = field(default_factory=RegisterConfig)
    depth_filter: DepthFilterConfig = field(default_factory=DepthFilterConfig)
    frames: int = 8  # depth frames per camera averaged when the renderer adds sensor noise
    crop_pad: int = 8  # pixels around each crop, plus 10 % of the part's box
    points_voxel: float = 0.001  # metres; one stored point per cell


@contextmanager
def steps(enabled: bool, total: int) -> Iterator:
    """A ``step(description)`` callable that advances a rich progress bar (or does nothing)."""
    if not enabled:
        yield lambda description: None
        return
    columns = (TextColumn("{task.description:<24}"), BarColumn(), TimeElapsedColumn())
    with Progress(*columns, transient=True) as progress:
        task = progress.add_task("observe", total=total)

        def step(description: str) -> None:
            progress.update(task, description=description, advance=1)

        yield step


class StageClock:
    """Wall and CPU seconds per stage of one observation, written into ``observations.json``
    (``segmentation.timing``) so a benchmark can report time per scene from cached folders.

    CPU seconds are kept beside wall seconds because the machines that observe are shared:
    wall time grows with the load, CPU time much less."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self._mark = (time.perf_counter(), time.process_time())

    def lap(self, stage: str) -> None:
        """Charge the time since the last lap to ``stage``."""
        now = (time.perf_counter(), time.process_time())
        self.wall[stage] = round(self.wall.get(stage, 0.0) + now[0] - self._mark[0], 3)
        self.cpu[stage] = round(self.cpu.get(stage, 0.0) + now[1] - self._mark[1], 3)
        self._mark = now

    def record(self) -> dict:
        return {"wall_s": {**self.wall, "total": round(sum(self.wall.values()), 3)},
                "cpu_s": {**self.cpu, "total": round(sum(self.cpu.values()), 3)}}


def instance_ids(reg: Registration) -> list[str]:
    """The id each instance goes by in the observations: its twin part, else ``unmatched-<k>``."""
    return [m.part if m.part is not None else f"unmatched-{m.instance}" for m in reg.matches]


def identify(assembly: Assembly, seg: Segmentation, rig: CameraRig, depth: dict[str, np.ndarray],
             config: ObserveConfig) -> Registration:
    """Register every instance against the twin's meshes (assembled pose) and assign ids;
    near-twins are checked against the (filtered) depth images the instances came from."""
    models = build_models({pid: part.mesh for pid, part in assembly.parts.items()}, config.register)
    evidence = DepthEvidence([View(rig[v], depth[v], seg.labels[v], v) for v in rig.views], seg.plane,
                             config.register.contradiction_cuts * seg.height_threshold)
    return register(seg.clusters, models, seg.plane, seg.voxel, seg.height_threshold, config.register,
                    rig.cameras, evidence)


def write_outputs(out_dir: Path, capture: Capture, seg: Segmentation, ids: list[str],
                  segmentation: dict, config: ObserveConfig, clock: StageClock) -> ObservationSet:
    """Everything both paths write: views, labels, parts, observations, contact sheet.
    The clock's record goes in before the writing, which it therefore leaves out."""
    parts = part_observations(capture, seg, ids, config.crop_pad, config.points_voxel)
    clock.lap("crop")
    segmentation = {**segmentation, "timing": clock.record()}
    capture.save(out_dir / "views")
    for view, labels in seg.labels.items():
        write_labels(out_dir / "views" / view / "labels.png", labels)
    obs = ObservationSet(capture.name, capture.goal, capture.rig.views, capture.rig, parts,
                         seg.plane, segmentation)
    obs.save(out_dir)
    miou = segmentation.get("miou_mean")
    score = f"mIoU {miou:.3f}, " if miou is not None else ""
    subtitle = (f"{len(ids)} instances, {score}voxel {seg.voxel * 1000:.1f} mm, table plane "
                f"[{', '.join(f'{x:.3f}' for x in seg.plane)}]")
    title = f"{capture.name}: {capture.goal or 'no goal given'}"
    contact_sheet(capture.rgb, seg.labels, ids, title, subtitle).save(out_dir / "contact_sheet.png")
    return obs


def twin_record(assembly: Assembly, staged: StagedScene) -> dict:
    cfg = staged.config
    return {
        "format": "zap.twin/1",
        "assembly": assembly.name,
        "layout": {"spacing": cfg.spacing, "min_gap": cfg.min_gap, "aspect": cfg.aspect,
                   "gap_m": staged.gap},
        "parts": {p.id: {"staging_transform": p.transform.tolist(),
                         "pose_probability": p.pose_probability, "gt_label": p.index + 1}
                  for p in staged.parts},
    }


def observe(assembly: Assembly, out_dir: str | Path, config: ObserveConfig | None = None,
            progress: bool = False) -> ObservationSet:
    """Stage, render, segment, register and crop ``assembly``; write ``out_dir``.

    With sensor noise on, each camera takes ``config.frames`` depth frames (independent
    noise on the same scene), filtered as a real capture is (:mod:`depth_filter`).
    """
    cfg = config or ObserveConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with steps(progress, 5) as step:
        clock = StageClock()
        step("staging parts")
        staged = stage(assembly, cfg.staging)
        rig = default_rig(staged.bounds, cfg.rig)
        clock.lap("stage")
        step("rendering three views")
        noise = cfg.render.noise
        renderer = SceneRenderer([p.mesh for p in staged.parts], replace(cfg.render, noise=None))
        rendered = renderer.render_rig(rig)
        depth = {v: r.depth for v, r in rendered.items()}
        clock.lap("render")
        if noise is not None:
            depth = {v: filter_depth(noisy_frames(r.depth, noise, i, cfg.frames, rig[v].depth_scale),
                                     cfg.depth_filter)
                     for i, (v, r) in enumerate(rendered.items())}
            clock.lap("depth_filter")
        capture = Capture(assembly.name, assembly.goal, rig, {v: r.rgb for v, r in rendered.items()},
                          depth)
        step("segmenting")
        seg = segment(rig, capture.depth, cfg.segment)
        clock.lap("segment")
        step("registering")
        reg = identify(assembly, seg, rig, capture.depth, cfg)
        clock.lap("register")
        gt = {v: r.gt for v, r in rendered.items()}
        part_ids = [p.id for p in staged.parts]
        metrics = segmentation_metrics(seg.labels, gt, len(part_ids), len(seg.clusters))
        majority = cluster_majority(seg.labels, gt, len(part_ids), len(seg.clusters))
        truth = [part_ids[g] if g >= 0 else None for g in majority]
        report = registration_report(reg, assembly, truth, {p.id: p.transform for p in staged.parts})
        segmentation = {"ground_truth": True, **metrics, "association": report,
                        "voxel_m": seg.voxel, "height_threshold_m": seg.height_threshold,
                        "depth_frames": cfg.frames if noise is not None else 1}
        clock.lap("score")
        step("writing")
        obs = write_outputs(out, capture, seg, instance_ids(reg), segmentation, cfg, clock)
        for view, r in rendered.items():
            write_labels(out / "views" / view / "gt_instances.png", r.gt)
        (out / "twin.json").write_text(json.dumps(twin_record(assembly, staged), indent=1))
        write_registration(out, reg)
        return obs


def observe_capture(capture: Capture, out_dir: str | Path, config: ObserveConfig | None = None,
                    progress: bool = False, twin: Assembly | None = None) -> ObservationSet:
    """Segment, register (when the ``twin`` is given) and crop a real capture.

    Without a twin, instances are named ``obj-0``, ``obj-1``, ... and no
    ``registration.json`` is written.
    """
    cfg = config or ObserveConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with steps(progress, 3) as step:
        clock = StageClock()
        step("segmenting")
        seg = segment(capture.rig, capture.depth, cfg.segment)
        clock.lap("segment")
        segmentation = {"ground_truth": False, "clusters": len(seg.clusters), "voxel_m": seg.voxel,
                        "height_threshold_m": seg.height_threshold}
        step("registering")
        if twin is None:
            ids = [f"obj-{k}" for k in range(len(seg.clusters))]
        else:
            reg = identify(twin, seg, capture.rig, capture.depth, cfg)
            write_registration(out, reg)
            ids = instance_ids(reg)
            segmentation["registration"] = {"unmatched": [i for i in ids if i.startswith("unmatched-")],
                                            "unobserved": reg.unobserved,
                                            "ambiguous": [m.part for m in reg.matches
                                                          if m.status == "ambiguous"]}
        clock.lap("register")
        step("writing")
        return write_outputs(out, capture, seg, ids, segmentation, cfg, clock)
