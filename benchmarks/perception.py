"""Perception figures: time per scene vs number of parts, segmentation quality, spacing curve.

    .venv/bin/python benchmarks/perception.py [--quick] [--sections time,real,noise,spacing,poses]
    .venv/bin/python benchmarks/perception.py --survey [--families bookcase,chest] [--seeds 2] [--noise]

Prints tables; nothing is asserted. Scenes are seeded assemblies of manifold3d
primitives (``zap.perception.synthetic``) and the real assemblies in
``../shared/data/real``. ``--survey`` runs ``observe`` over the procedural suite
(``zap.bench.suite``): every family at its smallest size, 9, 16 and its largest
(at most 30) parts, and lists every scene with a missed, merged, split or unmatched part,
since any one of those makes the planner fail that assembly.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import trimesh
from rich.console import Console
from rich.table import Table

from zap.assembly import Assembly, load_assembly
from zap.errors import ZapError
from zap.perception import (
    DepthNoise,
    ObserveConfig,
    RenderConfig,
    SceneRenderer,
    StagingConfig,
    default_rig,
    observe,
    segment,
    stage,
)
from zap.perception.associate import associate
from zap.perception.metrics import segmentation_metrics
from zap.perception.staging import MAX_HULL_FACES, support_hull
from zap.perception.synthetic import primitive_assembly

REAL = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real"
console = Console(width=200)


def real_assemblies() -> list[Assembly]:
    return [load_assembly(p) for p in sorted(REAL.iterdir()) if (p / "assembly.json").exists()]


def timed_scene(assembly: Assembly, config: ObserveConfig) -> dict:
    """Each stage's wall time and the segmentation scores of one scene."""
    t0 = time.perf_counter()
    staged = stage(assembly, config.staging)
    rig = default_rig(staged.bounds, config.rig)
    t1, c1 = time.perf_counter(), time.process_time()
    rendered = SceneRenderer([p.mesh for p in staged.parts], config.render).render_rig(rig)
    t2, c2 = time.perf_counter(), time.process_time()
    seg = segment(rig, {v: r.depth for v, r in rendered.items()}, config.segment)
    boxes = np.array([p.mesh.bounds for p in staged.parts])
    assoc = associate(seg.clusters, [p.id for p in staged.parts], boxes, 2 * seg.voxel)
    t3 = time.perf_counter()
    metrics = segmentation_metrics(seg.labels, {v: r.gt for v, r in rendered.items()},
                                   len(staged.parts), len(seg.clusters))
    return {"stage": t1 - t0, "render": t2 - t1, "render_cpu": c2 - c1, "segment": t3 - t2,
            "gap": staged.gap,
            "assoc_errors": assoc.report()["errors"], "faces": sum(len(p.mesh.faces)
                                                                  for p in staged.parts),
            **metrics}


def full_observe(assembly: Assembly, config: ObserveConfig) -> tuple[float, float]:
    """Wall and CPU seconds of ``observe`` (CPU time is what a shared, loaded machine keeps)."""
    with tempfile.TemporaryDirectory() as tmp:
        start, cpu = time.perf_counter(), time.process_time()
        observe(assembly, tmp, config)
        return time.perf_counter() - start, time.process_time() - cpu


def quality_row(table: Table, name: str, r: dict) -> None:
    m = r["miou"]
    table.add_row(name, str(r["parts"]), str(r["clusters"]), f"{m['front']:.3f}",
                  f"{m['side']:.3f}", f"{m['top']:.3f}", f"{r['miou_mean']:.3f}",
                  str(r["merged"]), str(r["split"]), str(r["missed"]), str(r["assoc_errors"]))


def quality_table(title: str) -> Table:
    table = Table(title=title)
    for col in ("scene", "parts", "found", "mIoU front", "side", "top", "mean", "merged",
                "split", "missed", "assoc err"):
        table.add_column(col, justify="right")
    return table


def section_time(quick: bool) -> None:
    table = Table(title="time per scene vs parts (640x480, 3 views; seconds, wall and CPU; "
                        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    for col in ("scene", "parts", "faces", "stage", "render wall", "render CPU", "segment+assoc",
                "observe wall", "observe CPU", "mIoU", "merged"):
        table.add_column(col, justify="right")
    config = ObserveConfig()
    real = real_assemblies()
    tiled = Assembly("real-30", {f"{a.name}-{pid}": replace(p, id=f"{a.name}-{pid}")
                                 for a in real for pid, p in a.parts.items()}, goal=None)
    tiled.parts = dict(list(tiled.parts.items())[:30])
    scenes = [primitive_assembly(n, seed=n) for n in ((5, 30) if quick else (5, 10, 20, 30))]
    for a in [*scenes, tiled]:
        r = timed_scene(a, config)
        wall, cpu = full_observe(a, config)
        table.add_row(a.name, str(r["parts"]), str(r["faces"]), f"{r['stage']:.2f}",
                      f"{r['render']:.2f}", f"{r['render_cpu']:.2f}", f"{r['segment']:.2f}",
                      f"{wall:.2f}", f"{cpu:.2f}", f"{r['miou_mean']:.3f}", str(r["merged"]))
    console.print(table)


def section_quality(noise: bool, quick: bool) -> None:
    render = RenderConfig(noise=DepthNoise() if noise else None)
    config = ObserveConfig(render=render)
    table = quality_table(f"segmentation at the default spacing, depth noise {'on' if noise else 'off'}")
    for a in real_assemblies():
        quality_row(table, a.name, timed_scene(a, config))
    for seed in range(2 if quick else 6):
        a = primitive_assembly(12 + 3 * seed, seed=100 + seed)
        quality_row(table, a.name, timed_scene(a, config))
    console.print(table)


def section_spacing(quick: bool) -> None:
    scenes = real_assemblies()[:3 if quick else None]
    scenes += [primitive_assembly(15, seed=200 + s) for s in range(1 if quick else 3)]
    table = Table(title=f"failure curve: segmentation vs spacing ({len(scenes)} scenes, "
                        "min_gap 0, no cap, no noise)")
    for col in ("spacing", "median gap mm", "mIoU mean", "mIoU worst", "merged parts",
                "split", "missed", "assoc err"):
        table.add_column(col, justify="right")
    for spacing in (0.5, 0.3, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01, 0.0):
        # no floor and no cap, so that spacing alone sets the gap
        config = ObserveConfig(staging=StagingConfig(spacing=spacing, min_gap=0.0, max_gap=np.inf,
                                                     scale_gap=0.0))
        rows = [timed_scene(a, config) for a in scenes]
        table.add_row(f"{spacing:g}", f"{np.median([r['gap'] for r in rows]) * 1000:.1f}",
                      f"{np.mean([r['miou_mean'] for r in rows]):.3f}",
                      f"{min(r['miou_mean'] for r in rows):.3f}",
                      str(sum(r["merged"] for r in rows)), str(sum(r["split"] for r in rows)),
                      str(sum(r["missed"] for r in rows)),
                      str(sum(r["assoc_errors"] for r in rows)))
    console.print(table)


def section_poses() -> None:
    """Exact stable poses vs the snapped support hull that staging uses for complex hulls."""
    table = Table(title="resting pose: compute_stable_poses on the hull vs the snapped hull")
    for col in ("parts", "faces", "hull faces > 300", "exact median ms", "exact max ms",
                "snapped median ms", "snapped max ms", "same face", "equally likely", "differs"):
        table.add_column(col, justify="right")
    exact_t, snap_t, faces, complex_hulls, verdicts = [], [], [], 0, []
    for a in real_assemblies():
        for p in a.parts.values():
            com = p.mesh.center_mass
            start = time.perf_counter()
            t1, p1 = trimesh.poses.compute_stable_poses(p.mesh, center_mass=com)
            exact_t.append(time.perf_counter() - start)
            start = time.perf_counter()
            t2, p2 = trimesh.poses.compute_stable_poses(support_hull(p.mesh), center_mass=com)
            snap_t.append(time.perf_counter() - start)
            faces.append(len(p.mesh.faces))
            complex_hulls += len(p.mesh.convex_hull.faces) > MAX_HULL_FACES
            down1, down2 = t1[0][:3, :3].T @ [0, 0, -1], t2[0][:3, :3].T @ [0, 0, -1]
            if down1 @ down2 > np.cos(np.radians(5)):
                verdicts.append("same")
            elif abs(p1[0] - p2[0]) < 0.03:
                verdicts.append("equal")
            else:
                verdicts.append("differs")
    ms = [np.median(exact_t), max(exact_t), np.median(snap_t), max(snap_t)]
    table.add_row(str(len(faces)), f"{min(faces)}-{max(faces)}", str(complex_hulls),
                  *(f"{x * 1000:.0f}" for x in ms), str(verdicts.count("same")),
                  str(verdicts.count("equal")), str(verdicts.count("differs")))
    console.print(table)


def survey_sizes(lo: int, hi: int) -> list[int]:
    return sorted({n for n in (lo, 9, 16, min(hi, 30)) if lo <= n <= hi})


def section_survey(families: list[str], seeds: int, noise: bool) -> None:
    """Per family: how many parts ``observe`` misses, merges, splits or leaves unmatched."""
    from zap.bench.suite import FAMILIES, generate  # a higher layer, only for this benchmark

    config = ObserveConfig(render=RenderConfig(noise=DepthNoise() if noise else None))
    table = Table(title=f"procedural suite: observe() at the default settings, seeds 0-{seeds - 1}, "
                        f"depth noise {'on' if noise else 'off'}")
    for col in ("family", "sizes", "scenes", "parts", "missed", "merged", "split", "unmatched",
                "assoc err", "scenes failed", "mIoU mean", "mIoU worst", "height cut mm",
                "observe wall s"):
        table.add_column(col, justify="right")
    failures = []
    for name in families:
        fam = FAMILIES[name]
        sizes = survey_sizes(fam.min_parts, fam.max_parts)
        rows = []
        for n in sizes:
            for seed in range(seeds):
                try:
                    assembly = generate(name, n, seed)
                except (ValueError, ZapError) as exc:  # the suite is still being polished
                    failures.append(f"{name} {n} parts seed {seed}: generate failed ({exc})")
                    continue
                with tempfile.TemporaryDirectory() as tmp:
                    start = time.perf_counter()
                    seg = observe(assembly, tmp, config).segmentation
                    seg["wall"] = time.perf_counter() - start
                rows.append(seg)
                assoc = seg["association"]
                if assoc["errors"] or seg["merged"] or seg["split"] or seg["missed"]:
                    failures.append(f"{assembly.name}: missed {seg['missed']}, merged "
                                    f"{seg['merged']}, split {seg['split']}, unmatched "
                                    f"{assoc['unmatched']}, unseen {assoc['unseen_parts']}, "
                                    f"wrong {assoc['wrong_id']}, ambiguous {assoc['ambiguous']}")
        total = {k: sum(r[k] for r in rows) for k in ("parts", "missed", "merged", "split")}
        cuts = [r["height_threshold_m"] * 1000 for r in rows]
        failed = sum(bool(r["association"]["errors"] or r["merged"] or r["split"] or r["missed"])
                     for r in rows)
        table.add_row(name, ",".join(map(str, sizes)), str(len(rows)), str(total["parts"]),
                      str(total["missed"]), str(total["merged"]), str(total["split"]),
                      str(sum(len(r["association"]["unmatched"]) for r in rows)),
                      str(sum(r["association"]["errors"] for r in rows)), str(failed),
                      f"{np.mean([r['miou_mean'] for r in rows]):.3f}",
                      f"{min(r['miou_mean'] for r in rows):.3f}",
                      f"{min(cuts):.1f}-{max(cuts):.1f}",
                      f"{np.mean([r['wall'] for r in rows]):.1f}")
        if not rows:
            continue
    console.print(table)
    for line in failures:
        console.print(line)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer scenes")
    parser.add_argument("--sections", default="time,real,noise,spacing,poses")
    parser.add_argument("--survey", action="store_true",
                        help="only the procedural-suite survey (zap.bench.suite)")
    parser.add_argument("--families", default=None, help="survey: comma-separated families")
    parser.add_argument("--seeds", type=int, default=2, help="survey: seeds per size")
    parser.add_argument("--noise", action="store_true", help="survey: D435-like depth noise")
    args = parser.parse_args()
    if args.survey:
        from zap.bench.suite import FAMILIES

        section_survey(args.families.split(",") if args.families else list(FAMILIES), args.seeds,
                       args.noise)
        return
    wanted = args.sections.split(",")
    if "poses" in wanted:
        section_poses()
    if "time" in wanted:
        section_time(args.quick)
    if "real" in wanted:
        section_quality(False, args.quick)
    if "noise" in wanted:
        section_quality(True, args.quick)
    if "spacing" in wanted:
        section_spacing(args.quick)


if __name__ == "__main__":
    main()
