"""``observe``: stage the parts, photograph them, segment, crop, name, and write ``OUT/``.

The twin path (:func:`observe`) and the real-capture path (:func:`observe_capture`)
share everything after the images exist; the twin path only adds what the twin
knows: the staging transforms (to name instances with part ids and written to
``twin.json``) and the renderer's ground truth (to score the segmentation).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from zap.assembly import Assembly
from zap.perception.associate import associate
from zap.perception.camera import RigConfig, default_rig
from zap.perception.capture import Capture
from zap.perception.contact_sheet import contact_sheet
from zap.perception.crops import part_observations
from zap.perception.images import write_labels
from zap.perception.metrics import cluster_majority, segmentation_metrics
from zap.perception.observations import ObservationSet
from zap.perception.render import RenderConfig, SceneRenderer
from zap.perception.segment import Segmentation, SegmentConfig, segment
from zap.perception.staging import StagedScene, StagingConfig, stage


@dataclass(frozen=True)
class ObserveConfig:
    """Every knob of the perception stage; the defaults are the ones the benchmark measures."""

    staging: StagingConfig = field(default_factory=StagingConfig)
    rig: RigConfig = field(default_factory=RigConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    segment: SegmentConfig = field(default_factory=SegmentConfig)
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


def write_outputs(out_dir: Path, capture: Capture, seg: Segmentation, ids: list[str],
                  segmentation: dict, config: ObserveConfig) -> ObservationSet:
    """Everything both paths write: views, labels, parts, observations, contact sheet."""
    capture.save(out_dir / "views")
    for view, labels in seg.labels.items():
        write_labels(out_dir / "views" / view / "labels.png", labels)
    parts = part_observations(capture, seg, ids, config.crop_pad, config.points_voxel)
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
    """Stage, render, segment, crop and associate ``assembly``; write ``out_dir``."""
    cfg = config or ObserveConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with steps(progress, 5) as step:
        step("staging parts")
        staged = stage(assembly, cfg.staging)
        rig = default_rig(staged.bounds, cfg.rig)
        step("rendering three views")
        rendered = SceneRenderer([p.mesh for p in staged.parts], cfg.render).render_rig(rig)
        capture = Capture(assembly.name, assembly.goal, rig,
                          {v: r.rgb for v, r in rendered.items()},
                          {v: r.depth for v, r in rendered.items()})
        step("segmenting")
        seg = segment(rig, capture.depth, cfg.segment)
        step("associating")
        boxes = np.array([p.mesh.bounds for p in staged.parts])
        part_ids = [p.id for p in staged.parts]
        assoc = associate(seg.clusters, part_ids, boxes, margin=2 * seg.voxel)
        gt = {v: r.gt for v, r in rendered.items()}
        metrics = segmentation_metrics(seg.labels, gt, len(part_ids), len(seg.clusters))
        majority = cluster_majority(seg.labels, gt, len(part_ids), len(seg.clusters))
        wrong = [name for name, g in zip(assoc.ids, majority, strict=True)
                 if not name.startswith("unmatched-") and (g < 0 or part_ids[g] != name)]
        report = {**assoc.report(), "wrong_id": wrong}
        report["errors"] += len(wrong)
        segmentation = {"ground_truth": True, **metrics, "association": report,
                        "voxel_m": seg.voxel, "height_threshold_m": seg.height_threshold}
        step("writing")
        for view, r in rendered.items():
            (out / "views" / view).mkdir(parents=True, exist_ok=True)
            write_labels(out / "views" / view / "gt_instances.png", r.gt)
        (out / "twin.json").write_text(json.dumps(twin_record(assembly, staged), indent=1))
        return write_outputs(out, capture, seg, assoc.ids, segmentation, cfg)


def observe_capture(capture: Capture, out_dir: str | Path, config: ObserveConfig | None = None,
                    progress: bool = False) -> ObservationSet:
    """Segment and crop a real capture; instances are named ``obj-0``, ``obj-1``, ..."""
    cfg = config or ObserveConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with steps(progress, 2) as step:
        step("segmenting")
        seg = segment(capture.rig, capture.depth, cfg.segment)
        ids = [f"obj-{k}" for k in range(len(seg.clusters))]
        step("writing")
        segmentation = {"ground_truth": False, "clusters": len(ids), "voxel_m": seg.voxel,
                        "height_threshold_m": seg.height_threshold}
        return write_outputs(out, capture, seg, ids, segmentation, cfg)
