"""Perception figures: time per scene vs number of parts, segmentation quality, spacing curve,
and identity and pose by registration (BOP-style: identity accuracy, ADD-S / diameter,
rotation and translation errors) per family and size.

    .venv/bin/python benchmarks/perception.py [--quick] [--sections time,real,noise,spacing,poses]
    .venv/bin/python benchmarks/perception.py --survey [--families bookcase,chest] [--seeds 2] [--clean]
    .venv/bin/python benchmarks/perception.py --real-parts [--clean]   # per part, the real assets
    .venv/bin/python benchmarks/perception.py --whole-suite LOG.jsonl [--clean] [--stride 3]
    .venv/bin/python benchmarks/perception.py --folders DIR,DIR,...   # built assemblies, noise on/off
    .venv/bin/python benchmarks/perception.py --observe-suite SUITE --obs-cache DIR [--clean] [--per-tier N]
    .venv/bin/python benchmarks/perception.py --cached-suite SUITE [--obs-cache .zap-cache/obs] [--clean]

Observations are rendered with the D435-like noise model (``DepthNoise()``, 8 frames per camera,
filtered) unless ``--clean``.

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
from zap.perception.camera import in_frame
from zap.perception.metrics import cluster_majority, miou_by_view, segmentation_metrics
from zap.perception.pipeline import identify
from zap.perception.registration_score import registration_report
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
    depth = {v: r.depth for v, r in rendered.items()}
    seg = segment(rig, depth, config.segment)
    reg = identify(assembly, seg, rig, depth, config)
    t3 = time.perf_counter()
    gt = {v: r.gt for v, r in rendered.items()}
    ids = [p.id for p in staged.parts]
    metrics = segmentation_metrics(seg.labels, gt, len(ids), len(seg.clusters))
    truth = [ids[g] if g >= 0 else None
             for g in cluster_majority(seg.labels, gt, len(ids), len(seg.clusters))]
    report = registration_report(reg, assembly, truth, {p.id: p.transform for p in staged.parts})
    return {"stage": t1 - t0, "render": t2 - t1, "render_cpu": c2 - c1, "segment": t3 - t2,
            "gap": staged.gap,
            "assoc_errors": report["errors"], "faces": sum(len(p.mesh.faces)
                                                          for p in staged.parts),
            **metrics}


def full_observe(assembly: Assembly, config: ObserveConfig) -> tuple[float, float]:
    """Wall and CPU seconds of ``observe`` (CPU time is what a shared, loaded machine keeps)."""
    with tempfile.TemporaryDirectory() as tmp:
        start, cpu = time.perf_counter(), time.process_time()
        observe(assembly, tmp, config)
        return time.perf_counter() - start, time.process_time() - cpu


def quality_row(table: Table, name: str, r: dict) -> None:
    m = miou_by_view(r["miou"])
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
    for col in ("scene", "parts", "faces", "stage", "render wall", "render CPU", "segment+register",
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


def survey_sizes(lo: int, hi: int, cap: int = 30) -> list[int]:
    return sorted({n for n in (lo, 9, 16, min(hi, 30)) if lo <= n <= min(hi, cap)})


def bop_summary(instances: list[dict]) -> dict:
    """Median ADD-S / diameter, pose recall at 0.1 d, median rotation (same id) and translation."""
    scored = [r for r in instances if r["correct_id"]]
    rel = [r["add_s_rel"] for r in scored]
    res = [r["re_deg"] for r in scored if r.get("re_deg") is not None]
    return {"adds": float(np.median(rel)) if rel else float("nan"),
            "adds_max": float(max(rel)) if rel else float("nan"),
            "re": float(np.median(res)) if res else float("nan"),
            "te": float(np.median([r["te"] for r in scored]) * 1000) if scored else float("nan")}


def section_survey(families: list[str], seeds: int, noise: bool, max_parts: int = 30) -> None:
    """Per family and size: segmentation failures, and identity and pose by registration."""
    from zap.bench.suite import FAMILIES, generate  # a higher layer, only for this benchmark

    config = ObserveConfig(render=RenderConfig(noise=DepthNoise() if noise else None))
    table = Table(title=f"procedural suite: observe() at the default settings, seeds 0-{seeds - 1}, "
                        f"depth noise {'on (D435-like, 8 frames per camera, filtered)' if noise else 'off'}"
                        f"; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for col in ("family", "parts/scene", "scenes", "parts", "missed", "merged", "split", "unmatched",
                "unseen", "wrong id", "identity acc", "ambiguous", "ADD-S/d median", "ADD-S/d max",
                "pose recall 0.1d", "re deg", "te mm", "scenes failed", "mIoU mean", "observe s"):
        table.add_column(col, justify="right")
    failures = []
    totals = {"parts": 0, "correct": 0, "posed": 0, "scenes": 0, "failed": 0, "instances": []}
    for name in families:
        fam = FAMILIES[name]
        for n in survey_sizes(fam.min_parts, fam.max_parts, max_parts):
            rows = []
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
                bad = assoc["errors"] or seg["merged"] or seg["split"] or seg["missed"]
                if bad:
                    failures.append(f"{assembly.name}: missed {seg['missed']}, merged "
                                    f"{seg['merged']}, split {seg['split']}, unmatched "
                                    f"{assoc['unmatched']}, unseen {assoc['unseen_parts']}, "
                                    f"wrong {assoc['wrong_id']}")
                console.print(f"  {assembly.name}: {seg['parts']} parts, identity "
                              f"{assoc['identity_accuracy']:.3f}, pose recall {assoc['pose_recall']:.3f}, "
                              f"{seg['wall']:.1f} s{'  FAILED' if bad else ''}")
            if not rows:
                continue
            instances = [i for r in rows for i in r["association"]["instances"]]
            parts = sum(r["parts"] for r in rows)
            correct = sum(i["correct_id"] for i in instances)
            posed = sum(bool(i.get("pose_correct")) for i in instances)
            failed = sum(bool(r["association"]["errors"] or r["merged"] or r["split"] or r["missed"])
                         for r in rows)
            bop = bop_summary(instances)
            totals["parts"] += parts
            totals["correct"] += correct
            totals["posed"] += posed
            totals["scenes"] += len(rows)
            totals["failed"] += failed
            totals["instances"] += instances
            table.add_row(name, str(n), str(len(rows)), str(parts),
                          *(str(sum(r[k] for r in rows)) for k in ("missed", "merged", "split")),
                          str(sum(len(r["association"]["unmatched"]) for r in rows)),
                          str(sum(len(r["association"]["unseen_parts"]) for r in rows)),
                          str(sum(len(r["association"]["wrong_id"]) for r in rows)),
                          f"{correct / parts:.3f}",
                          str(sum(len(r["association"]["ambiguous"]) for r in rows)),
                          f"{bop['adds']:.3f}", f"{bop['adds_max']:.3f}", f"{posed / parts:.3f}",
                          f"{bop['re']:.1f}", f"{bop['te']:.1f}", str(failed),
                          f"{np.mean([r['miou_mean'] for r in rows]):.3f}",
                          f"{np.mean([r['wall'] for r in rows]):.1f}")
    bop = bop_summary(totals["instances"])
    if totals["parts"]:
        table.add_row("all", "", str(totals["scenes"]), str(totals["parts"]), *[""] * 6,
                      f"{totals['correct'] / totals['parts']:.3f}", "", f"{bop['adds']:.3f}",
                      f"{bop['adds_max']:.3f}", f"{totals['posed'] / totals['parts']:.3f}",
                      f"{bop['re']:.1f}", f"{bop['te']:.1f}", str(totals["failed"]), "", "")
    console.print(table)
    for line in failures:
        console.print(line)


def suite_scene_row(slot, noise: bool) -> dict:
    """Observe one planned suite slot; every figure the whole-suite table needs, and its times."""
    from zap.bench.suite import generate  # a higher layer, only for this benchmark

    row = {"slot": slot.index, "tier": slot.tier, "category": slot.category, "family": slot.family,
           "n_parts": slot.n_parts, "seed": slot.seed, "noise": noise}
    try:
        assembly = generate(slot.family, slot.n_parts, slot.seed)
    except (ValueError, ZapError) as exc:
        return {**row, "generate_error": str(exc).splitlines()[0]}
    return {**row, **scene_figures(assembly, noise)}


def farthest_range(rig, bounds: np.ndarray) -> float:
    """The farthest any camera sees the layout's floor: what its noise is worst at."""
    xs, ys = (np.linspace(bounds[0, k], bounds[1, k], 25) for k in (0, 1))
    floor = np.array([[x, y, bounds[0, 2]] for x in xs for y in ys])
    return max(float(np.linalg.norm(floor[in_frame(c, floor)] - c.position, axis=1).max(initial=0.0))
               for c in rig.cameras.values())


def scene_figures(assembly: Assembly, noise: bool) -> dict:
    """Observe one assembly; every figure the whole-suite table needs, and its times."""
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise() if noise else None))
    with tempfile.TemporaryDirectory() as tmp:
        start, cpu = time.perf_counter(), time.process_time()
        seg = observe(assembly, tmp, config).segmentation
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    assoc = seg["association"]
    instances = [i for i in assoc["instances"] if i["truth"] is not None]
    staged = stage(assembly, config.staging)  # the same layout observe() made: its size and cameras
    rig = default_rig(staged.bounds, config.rig)
    return {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "load": os.getloadavg()[0],
            "layout_m": float(np.ptp(staged.bounds[:, :2], axis=0).max()),
            "camera_m": max(float(np.linalg.norm(c.position - staged.bounds.mean(axis=0)))
                            for c in rig.cameras.values()),
            "range_m": farthest_range(rig, staged.bounds), "cameras": len(rig.cameras),
            "thinnest_mm": 1000 * min(float(p.mesh.extents[2]) for p in staged.parts),
            "cut_mm": 1000 * seg["height_threshold_m"], "voxel_mm": 1000 * seg["voxel_m"],
            "parts": seg["parts"],
            **{k: seg[k] for k in ("clusters", "missed", "merged", "split", "miou_mean")},
            **{k: len(assoc[k]) for k in ("unmatched", "unseen_parts", "wrong_id", "ambiguous")},
            "identity_accuracy": assoc["identity_accuracy"], "pose_recall": assoc["pose_recall"],
            "correct": sum(bool(i["correct_id"]) for i in instances),
            "add_s_rel": [i["add_s_rel"] for i in instances if i["correct_id"]],
            "failed": bool(assoc["errors"] or seg["merged"] or seg["split"] or seg["missed"])}


def section_folders(folders: list[Path]) -> None:
    """Assembly folders (a built suite's slots), observed with noise on and off."""
    table = Table(title="assembly folders, noise on / off")
    for col in ("assembly", "parts", "layout m", "cameras", "farthest range m", "noise", "observe s",
                "identity", "ADD-S/d median", "result"):
        table.add_column(col, justify="right")
    for folder in folders:
        assembly = load_assembly(folder)
        for noise in (True, False):
            r = scene_figures(assembly, noise)
            bad = [f"{r[k]} {k.split('_')[0]}" for k in ("missed", "merged", "split", "unmatched",
                                                          "unseen_parts", "wrong_id") if r[k]]
            table.add_row(assembly.name, str(r["parts"]), f"{r['layout_m']:.2f}", str(r["cameras"]),
                          f"{r['range_m']:.2f}", "on" if noise else "off", f"{r['wall_s']:.1f}",
                          f"{r['identity_accuracy']:.3f}",
                          f"{np.median(r['add_s_rel']):.3f}" if r["add_s_rel"] else "-",
                          ", ".join(bad) or "ok")
            console.print(f"  {assembly.name} noise {'on' if noise else 'off'}: {', '.join(bad) or 'ok'}")
    console.print(table)


def size_table(rows: list[dict], logged: list[dict]) -> None:
    """Failure rate against the farthest camera's distance (the layout's size sets it, and the
    D435's noise grows with its square); a scene's layout is the same with noise on or off,
    so the distance may come from either run's line."""
    distance = {r["slot"]: r["camera_m"] for r in logged if "camera_m" in r}
    known = [r for r in rows if r["slot"] in distance]
    if not known:
        return
    table = Table(title="failure vs camera distance (the layout's size)")
    for col in ("farthest camera m", "scenes", "failed", "failure rate", "identity acc"):
        table.add_column(col, justify="right")
    edges = (0.0, 1.0, 1.5, 2.0, 3.0, np.inf)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = [r for r in known if lo <= distance[r["slot"]] < hi]
        if sel:
            failed = sum(r["failed"] for r in sel)
            table.add_row(f"{lo:g}-{hi:g}", str(len(sel)), str(failed), f"{failed / len(sel):.2f}",
                          f"{sum(r['correct'] for r in sel) / sum(r['parts'] for r in sel):.3f}")
    console.print(table)


def suite_markdown(log: Path) -> None:
    """Per scene, noise on and off side by side: the table docs/perception_suite.md holds."""
    import json

    rows: dict[int, dict[bool, dict]] = {}
    for line in log.read_text().splitlines():
        r = json.loads(line)
        rows.setdefault(r["slot"], {})[r["noise"]] = r

    def verdict(r: dict | None) -> str:
        if r is None:
            return "-"
        if "generate_error" in r:
            return "not generated"
        bad = [f"{r[k]} {k.split('_')[0]}" for k in ("missed", "merged", "split", "unmatched",
                                                      "unseen_parts", "wrong_id") if r[k]]
        return ", ".join(bad) or "ok"

    print("| slot | tier | family | parts | layout m | farthest camera m | noise on: observe s (CPU s) "
          "| identity | result | noise off: observe s (CPU s) | identity | result |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---|---:|---:|---|")
    for slot in sorted(rows):
        on, off = rows[slot].get(True), rows[slot].get(False)
        first = on or off
        size = next((r for r in (off, on) if r and "layout_m" in r), None)
        cells = [f"{first['slot']:03d}", first["tier"], first["family"], str(first["n_parts"]),
                 f"{size['layout_m']:.2f}" if size else "-", f"{size['camera_m']:.2f}" if size else "-"]
        for r in (on, off):
            timed = r is not None and "wall_s" in r
            cells += [f"{r['wall_s']:.1f} ({r['cpu_s']:.1f})" if timed else "-",
                      f"{r['identity_accuracy']:.3f}" if timed else "-", verdict(r)]
        print("| " + " | ".join(cells) + " |")


def section_whole_suite(seed: int, noise: bool, log: Path, stride: int) -> None:
    """The suite's 150 planned slots (``plan_suite``; every ``stride``-th), observed one by one;
    each scene is appended to ``log`` as a JSON line, so an interrupted run resumes."""
    import json

    from zap.bench.suite.build import plan_suite  # a higher layer, only for this benchmark

    slots = plan_suite(seed)[::stride]
    done = {}
    if log.exists():
        for line in log.read_text().splitlines():
            r = json.loads(line)
            done[(r["slot"], r["noise"])] = r
    for slot in slots:
        if (slot.index, noise) in done:
            continue
        row = suite_scene_row(slot, noise)
        with log.open("a") as fh:
            fh.write(json.dumps(row) + "\n")
        done[(slot.index, noise)] = row
        console.print(f"  {slot.index:03d} {slot.family} {slot.n_parts}: "
                      + (row.get("generate_error") or f"identity {row['identity_accuracy']:.3f}, "
                         f"{row['wall_s']:.1f} s{'  FAILED' if row['failed'] else ''}"))
    rows = [done[(s.index, noise)] for s in slots if "generate_error" not in done[(s.index, noise)]]
    table = Table(title=f"whole suite (plan_suite({seed}), {len(rows)} of {len(slots)} slots generated), "
                        f"depth noise {'on' if noise else 'off'}; load average "
                        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for col in ("tier", "scenes", "parts", "missed", "merged", "split", "unmatched", "unseen",
                "wrong id", "ambiguous", "identity acc", "pose recall", "ADD-S/d median",
                "ADD-S/d max", "scenes failed", "observe s median", "observe s max", "CPU s median"):
        table.add_column(col, justify="right")
    for tier in ("simple", "medium", "hard", "all"):
        sel = [r for r in rows if tier in ("all", r["tier"])]
        if not sel:
            continue
        parts = sum(r["parts"] for r in sel)
        rel = [x for r in sel for x in r["add_s_rel"]]
        table.add_row(tier, str(len(sel)), str(parts),
                      *(str(sum(r[k] for r in sel)) for k in ("missed", "merged", "split", "unmatched",
                                                              "unseen_parts", "wrong_id", "ambiguous")),
                      f"{sum(r['correct'] for r in sel) / parts:.3f}",
                      f"{sum(r['pose_recall'] * r['parts'] for r in sel) / parts:.3f}",
                      f"{np.median(rel):.3f}", f"{max(rel):.3f}", str(sum(r["failed"] for r in sel)),
                      f"{np.median([r['wall_s'] for r in sel]):.1f}", f"{max(r['wall_s'] for r in sel):.1f}",
                      f"{np.median([r['cpu_s'] for r in sel]):.1f}")
    console.print(table)
    size_table(rows, list(done.values()))
    for r in rows:
        if r["failed"]:
            console.print(f"{r['slot']:03d} {r['family']} {r['n_parts']}/{r['seed']}: missed {r['missed']}, "
                          f"merged {r['merged']}, split {r['split']}, unmatched {r['unmatched']}, "
                          f"unseen {r['unseen_parts']}, wrong {r['wrong_id']}")
    for s in slots:
        if "generate_error" in done[(s.index, noise)]:
            console.print(f"{s.index:03d} {s.family} {s.n_parts}/{s.seed}: "
                          f"{done[(s.index, noise)]['generate_error']}")


def section_noise_curve(scenes: list[str], levels: list[float], frames: int) -> None:
    """Failure rate against the sensor's noise level (sigma at 1 m), on named suite scenes."""
    from zap.bench.suite import generate  # a higher layer, only for this benchmark

    table = Table(title=f"failure vs depth noise ({frames} frames per camera, filtered): "
                        f"{', '.join(scenes)}")
    for col in ("sigma at 1 m mm", "scenes", "parts", "missed", "merged", "split", "unmatched",
                "unseen", "wrong id", "identity acc", "pose recall", "scenes failed"):
        table.add_column(col, justify="right")
    assemblies = [generate(*(int(x) if x.isdigit() else x for x in spec.split(":"))) for spec in scenes]
    for sigma in levels:
        noise = DepthNoise(sigma_at_1m=sigma / 1000) if sigma > 0 else None
        config = ObserveConfig(render=RenderConfig(noise=noise), frames=frames)
        rows = []
        for a in assemblies:
            with tempfile.TemporaryDirectory() as tmp:
                rows.append(observe(a, tmp, config).segmentation)
        assoc = [r["association"] for r in rows]
        parts = sum(r["parts"] for r in rows)
        pairs = list(zip(assoc, rows, strict=True))
        lists = ("unmatched", "unseen_parts", "wrong_id")
        table.add_row(f"{sigma:g}", str(len(rows)), str(parts),
                      *(str(sum(r[k] for r in rows)) for k in ("missed", "merged", "split")),
                      *(str(sum(len(a[k]) for a in assoc)) for k in lists),
                      f"{sum(a['identity_accuracy'] * r['parts'] for a, r in pairs) / parts:.3f}",
                      f"{sum(a['pose_recall'] * r['parts'] for a, r in pairs) / parts:.3f}",
                      str(sum(bool(a["errors"] or r["merged"] or r["split"] or r["missed"])
                              for a, r in pairs)))
    console.print(table)


def fmt(value: float | None, scale: float = 1.0, digits: int = 1) -> str:
    return "-" if value is None else f"{value * scale:.{digits}f}"


def section_real_parts(noise: bool) -> None:
    """Every real part: the id registration gave it, and its pose errors."""
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise() if noise else None))
    state = "on (D435-like, 8 frames)" if noise else "off"
    table = Table(title=f"real assemblies, per part, depth noise {state}")
    for col in ("assembly", "part", "name", "registered as", "status", "confidence", "residual mm",
                "ADD-S mm", "ADD-S/d", "re deg", "te mm", "observe s"):
        table.add_column(col, justify="right")
    for a in real_assemblies():
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            seg = observe(a, tmp, config).segmentation
            wall = time.perf_counter() - start
        for r in sorted(seg["association"]["instances"], key=lambda r: str(r["truth"])):
            table.add_row(a.name, str(r["truth"]), a.parts[r["truth"]].name if r["truth"] else "-",
                          str(r["part"]), r["status"], f"{r['confidence']:.2f}",
                          fmt(r["residual"], 1000, 2), fmt(r.get("add_s"), 1000, 2),
                          fmt(r.get("add_s_rel"), 1, 3), fmt(r.get("re_deg")), fmt(r.get("te"), 1000),
                          f"{wall:.1f}")
        assoc = seg["association"]
        console.print(f"{a.name}: identity accuracy {assoc['identity_accuracy']:.3f}, pose recall "
                      f"{assoc['pose_recall']:.3f}, unmatched {assoc['unmatched']}, unseen "
                      f"{assoc['unseen_parts']}, wrong {assoc['wrong_id']}, {wall:.1f} s")
    console.print(table)


def suite_entries(suite: Path, per_tier: int | None) -> list[dict]:
    """The suite's scenes (``suite.json``), or ``per_tier`` of each tier spread evenly over it
    (the tiers list their scenes from small to large, so a spread sample keeps the sizes)."""
    import json

    meta = json.loads((suite / "suite.json").read_text())["assemblies"]
    if per_tier is None:
        return meta
    chosen = []
    for tier in dict.fromkeys(e["tier"] for e in meta):
        entries = [e for e in meta if e["tier"] == tier]
        picks = sorted({int(round(k)) for k in np.linspace(0, len(entries) - 1, min(per_tier, len(entries)))})
        chosen += [entries[k] for k in picks]
    return chosen


def section_observe_suite(suite: Path, cache: Path, clean: bool, per_tier: int | None) -> None:
    """Observe a built suite's scenes into ``cache`` as the benchmark does (one folder per
    assembly and depth model, :func:`zap.bench.cases.obs_folder`); folders already observed by
    this code are kept, so an interrupted run resumes. Each folder records its stage times."""
    import json

    from zap.bench.cases import obs_folder, observe_config
    from zap.pipeline.flow import observations

    entries = suite_entries(suite, per_tier)
    for k, entry in enumerate(entries):
        assembly = load_assembly(suite / entry["path"])
        folder = obs_folder(cache, assembly, clean)
        start = time.perf_counter()
        try:
            observations(assembly, folder, config=observe_config(clean))
        except ZapError as exc:
            console.print(f"[{k + 1}/{len(entries)}] {entry['name']}: not observed: {exc}")
            continue
        seg = json.loads((folder / "observations.json").read_text())["segmentation"]
        timing = seg.get("timing", {}).get("wall_s", {})
        console.print(f"[{k + 1}/{len(entries)}] {entry['name']} ({entry['tier']}, {entry['family']}, "
                      f"{seg['parts']} parts): identity {seg['association']['identity_accuracy']:.3f}, "
                      f"observe {timing.get('total', float('nan')):.1f} s recorded, "
                      f"{time.perf_counter() - start:.1f} s here")


def section_cached_suite(suite: Path, cache: Path, clean: bool, per_tier: int | None) -> None:
    """Identity, pose and time per scene on a built suite from cached observations (``zap bench
    run`` or ``--observe-suite`` observe each assembly once, into ``.zap-cache/obs`` by
    default): every scene whose folder is stamped with this code's ``OBSERVE_VERSION``; per
    tier and family. Times come from the folders' ``segmentation.timing`` (folders observed
    before it was recorded count for identity and pose only)."""
    import json

    from zap.bench.cases import obs_folder
    from zap.perception import OBSERVE_VERSION

    meta = suite_entries(suite, per_tier)
    rows, stale = [], []
    for entry in meta:
        assembly = load_assembly(suite / entry["path"])
        folder = obs_folder(cache, assembly, clean)
        stamp = folder / "mesh_digest.txt"
        if not stamp.exists() or f"observe-v{OBSERVE_VERSION}" not in stamp.read_text():
            stale.append(entry["name"])
            continue
        seg = json.loads((folder / "observations.json").read_text())["segmentation"]
        assoc = seg["association"]
        instances = [i for i in assoc["instances"] if i.get("truth") is not None]
        timing = seg.get("timing")
        rows.append({"tier": entry["tier"], "family": entry["family"], "parts": seg["parts"],
                     "correct": sum(bool(i["correct_id"]) for i in instances),
                     "add_s_rel": [i["add_s_rel"] for i in instances if i["correct_id"]],
                     "pose_ok": sum(bool(i.get("pose_correct")) for i in instances),
                     "failed": bool(assoc["errors"] or seg["merged"] or seg["split"] or seg["missed"]),
                     "wall": timing["wall_s"] if timing else None,
                     "cpu": timing["cpu_s"] if timing else None,
                     **{k: len(assoc[k]) for k in ("unmatched", "unseen_parts", "wrong_id", "ambiguous")},
                     **{k: seg[k] for k in ("missed", "merged", "split")}})
    state = "off" if clean else "on"
    table = Table(title=f"{suite.name}: {len(rows)} of {len(meta)} scenes observed by this code "
                        f"(noise {state}), from {cache}")
    for col in ("tier / family", "scenes", "parts", "identity acc", "ADD-S/d median", "ADD-S/d p90",
                "pose recall", "missed", "merged", "split", "wrong id", "unmatched", "failed scenes"):
        table.add_column(col, justify="right")

    def spread(values: list[float]) -> tuple[str, str]:
        if not values:
            return "-", "-"
        return f"{np.median(values):.1f}", f"{np.percentile(values, 90):.1f}"

    def add(label: str, sel: list[dict]) -> None:
        parts = sum(r["parts"] for r in sel)
        adds = [a for r in sel for a in r["add_s_rel"]]
        table.add_row(label, str(len(sel)), str(parts),
                      f"{sum(r['correct'] for r in sel) / max(parts, 1):.3f}",
                      f"{np.median(adds):.3f}" if adds else "-",
                      f"{np.percentile(adds, 90):.3f}" if adds else "-",
                      f"{sum(r['pose_ok'] for r in sel) / max(parts, 1):.3f}",
                      *(str(sum(r[k] for r in sel)) for k in ("missed", "merged", "split", "wrong_id",
                                                             "unmatched")),
                      str(sum(r["failed"] for r in sel)))

    tiers = ("simple", "medium", "hard")
    for tier in tiers:
        add(tier, [r for r in rows if r["tier"] == tier])
    for family in sorted({r["family"] for r in rows}):
        add(f"  {family}", [r for r in rows if r["family"] == family])
    add("all", rows)
    console.print(table)
    timed = [r for r in rows if r["wall"] is not None]
    if timed:
        stages = list(dict.fromkeys(k for r in timed for k in r["wall"] if k != "total"))
        times = Table(title=f"seconds per scene (noise {state}), median / p90; stages: wall seconds")
        for col in ("tier", "timed scenes", "parts median", "observe wall s", "observe CPU s", *stages):
            times.add_column(col, justify="right")
        for label, sel in [*((t, [r for r in timed if r["tier"] == t]) for t in tiers), ("all", timed)]:
            if sel:
                cells = [" / ".join(spread([r[clock]["total"] for r in sel])) for clock in ("wall", "cpu")]
                cells += [" / ".join(spread([r["wall"].get(st, 0.0) for r in sel])) for st in stages]
                times.add_row(label, str(len(sel)), f"{np.median([r['parts'] for r in sel]):.0f}", *cells)
        console.print(times)
    if stale:
        console.print(f"not observed by this code yet ({len(stale)}): {', '.join(stale)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer scenes")
    parser.add_argument("--sections", default="time,real,noise,spacing,poses")
    parser.add_argument("--survey", action="store_true",
                        help="only the procedural-suite survey (zap.bench.suite)")
    parser.add_argument("--families", default=None, help="survey: comma-separated families")
    parser.add_argument("--seeds", type=int, default=2, help="survey: seeds per size")
    parser.add_argument("--max-parts", type=int, default=30,
                        help="survey: leave out the sizes above this (a subset when time is short)")
    parser.add_argument("--clean", action="store_true",
                        help="survey / real parts / observed and cached suite: clean depth instead "
                             "of the D435-like noise")
    parser.add_argument("--real-parts", action="store_true",
                        help="only the per-part registration table of the real assemblies")
    parser.add_argument("--whole-suite", default=None, metavar="LOG",
                        help="observe the suite's planned slots; one JSON line per scene in LOG (resumes)")
    parser.add_argument("--folders", default=None, metavar="DIRS",
                        help="observe these assembly folders (comma-separated), noise on and off")
    parser.add_argument("--suite-seed", type=int, default=0, help="whole suite: plan_suite's seed")
    parser.add_argument("--markdown", action="store_true",
                        help="whole suite: print the per-scene table of LOG (noise on and off) and stop")
    parser.add_argument("--stride", type=int, default=1, help="whole suite: every n-th slot only")
    parser.add_argument("--noise-curve", default=None,
                        help="failure vs noise level on these suite scenes, e.g. chest:16:1,table:16:0")
    parser.add_argument("--levels", default="0,1,2,3,4", help="noise curve: sigma at 1 m, mm")
    parser.add_argument("--frames", type=int, default=ObserveConfig.frames,
                        help="noise curve: depth frames per camera")
    parser.add_argument("--cached-suite", default=None, metavar="SUITE",
                        help="identity and pose of a built suite from a benchmark run's cached "
                             "observations (--obs-cache)")
    parser.add_argument("--observe-suite", default=None, metavar="SUITE",
                        help="observe a built suite's scenes into --obs-cache (resumes); "
                             "--clean for noise off")
    parser.add_argument("--obs-cache", default=".zap-cache/obs",
                        help="cached / observed suite: the obs cache")
    parser.add_argument("--per-tier", type=int, default=None,
                        help="cached / observed suite: only this many scenes per tier, spread evenly")
    args = parser.parse_args()
    if args.observe_suite:
        section_observe_suite(Path(args.observe_suite), Path(args.obs_cache), args.clean, args.per_tier)
        return
    if args.cached_suite:
        section_cached_suite(Path(args.cached_suite), Path(args.obs_cache), args.clean, args.per_tier)
        return
    if args.whole_suite and args.markdown:
        suite_markdown(Path(args.whole_suite))
        return
    if args.folders:
        section_folders([Path(f) for f in args.folders.split(",")])
        return
    if args.whole_suite:
        section_whole_suite(args.suite_seed, not args.clean, Path(args.whole_suite), args.stride)
        return
    if args.noise_curve:
        section_noise_curve(args.noise_curve.split(","), [float(x) for x in args.levels.split(",")],
                            args.frames)
        return
    if args.survey:
        from zap.bench.suite import FAMILIES

        section_survey(args.families.split(",") if args.families else list(FAMILIES), args.seeds,
                       not args.clean, args.max_parts)
        return
    if args.real_parts:
        section_real_parts(not args.clean)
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
