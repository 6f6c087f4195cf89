"""Build the 150-assembly procedural suite with ASAP-G's tier and category proportions.

The plan (which family, size and seed fills each of the 150 slots) is a pure
function of the suite seed. Each slot is generated, written, read back and
checked (:mod:`zap.bench.suite.checks`); a slot whose assembly fails (too easy
for its tier, say) is retried with the next seed, then with another family of
the same category or a neighbouring size. Finished folders are skipped on a
rerun, so an interrupted build resumes where it stopped.
"""

from __future__ import annotations

import json
import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from zap.assembly import Assembly, load_assembly
from zap.bench.relabel import relabel_copy
from zap.bench.suite.checks import MAX_RANDOM_SUCCESS, RANDOM_TRIALS, check_assembly
from zap.bench.suite.families import FAMILIES
from zap.bench.suite.io import intact, write_assembly
from zap.errors import ZapError

#: Tier name -> (fewest parts, most parts, assemblies in the suite): ASAP-G's 7:5:3 split.
TIERS = {"simple": (3, 5, 70), "medium": (6, 10, 50), "hard": (11, 30, 30)}
#: Assemblies per category and tier; rows add up to Table 1's 31/70/28/21 split.
CELLS = {
    "factory": {"simple": 14, "medium": 10, "hard": 7},
    "furniture": {"simple": 33, "medium": 23, "hard": 14},
    "other": {"simple": 13, "medium": 10, "hard": 5},
    "toy": {"simple": 10, "medium": 7, "hard": 4},
}
ATTEMPTS = 4  # seeds tried per (family, size) before moving on


def tier_of(n_parts: int) -> str | None:
    return next((t for t, (lo, hi, _) in TIERS.items() if lo <= n_parts <= hi), None)


def generate(family: str, n_parts: int, seed: int, name: str | None = None) -> Assembly:
    """One assembly of ``family`` with exactly ``n_parts`` parts; deterministic in ``seed``."""
    if family not in FAMILIES:
        raise ZapError(f"unknown family '{family}'", fix=f"use one of {', '.join(FAMILIES)}")
    design = FAMILIES[family].build(n_parts, np.random.default_rng(seed))
    if len(design.parts) != n_parts:
        raise ValueError(f"family '{family}' made {len(design.parts)} parts, not {n_parts}")
    return design.finish(name or f"{family}_{n_parts}_{seed}", seed, tier_of(n_parts))


@dataclass(frozen=True)
class Slot:
    index: int
    tier: str
    category: str
    family: str
    n_parts: int
    seed: int

    @property
    def name(self) -> str:
        return f"{self.index:03d}_{self.category}"


def _sizes(tier: str, count: int, rng: np.random.Generator) -> list[int]:
    """Spread sizes over the tier: Simple and Medium evenly, Hard skewed towards 11-20."""
    lo, hi, _ = TIERS[tier]
    if tier == "hard":
        q = (np.arange(count) + 0.5) / count
        sizes = [int(round(lo + (hi - lo) * v ** 1.6)) for v in q]
    else:
        sizes = [lo + i % (hi - lo + 1) for i in range(count)]
    return [sizes[int(i)] for i in rng.permutation(count)]


def plan_suite(seed: int) -> list[Slot]:
    """The 150 slots: category x tier cells, families of a category taken in turn."""
    rng = np.random.default_rng(seed)
    slots: list[Slot] = []
    for tier in TIERS:
        for category, cells in CELLS.items():
            fams = [f.name for f in FAMILIES.values() if f.category == category]
            fams = [fams[int(i)] for i in rng.permutation(len(fams))]
            for k, n in enumerate(_sizes(tier, cells[tier], rng)):
                usable = [f for f in fams if FAMILIES[f].min_parts <= n <= FAMILIES[f].max_parts]
                family = usable[k % len(usable)]
                slots.append(Slot(len(slots), tier, category, family, n,
                                  int(rng.integers(1 << 31))))
    return slots


def _candidates(slot: Slot) -> list[tuple[str, int]]:
    """(family, size) to try in order: the planned one, other families, neighbouring sizes."""
    lo, hi, _ = TIERS[slot.tier]
    fams = [slot.family] + sorted(f.name for f in FAMILIES.values()
                                  if f.category == slot.category and f.name != slot.family)
    sizes = [slot.n_parts] + sorted((n for n in range(lo, hi + 1) if n != slot.n_parts),
                                    key=lambda n: (abs(n - slot.n_parts), n))
    return [(f, n) for n in sizes for f in fams
            if FAMILIES[f].min_parts <= n <= FAMILIES[f].max_parts]


def _stats(assembly: Assembly, check: Any, seconds: float, attempts: int) -> dict[str, Any]:
    faces = [len(p.mesh.faces) for p in assembly.parts.values()]
    return {"n_parts": len(assembly), "random_success": check.random_success,
            "random_trials": RANDOM_TRIALS, "solvable": True,
            "reference": {"sequence": check.sequence, "orientation": check.orientation,
                          "twin": "physical"},
            "geometric_sequence": check.geometric_sequence,
            "build_seconds": round(seconds, 2), "attempts": attempts,
            "max_faces": max(faces), "total_faces": sum(faces),
            "diagonal_m": round(assembly.diagonal, 5)}


def build_slot(slot: Slot, out: Path, suite_seed: int, cache_dir: str | None = None,
               fallback: bool = True) -> dict[str, Any]:
    """Make (or find already made) the assembly of one slot; returns its suite.json entry.

    ``fallback=False`` keeps the slot's family and size (only the seed is retried)."""
    folder = out / slot.name
    tag = {"suite": {"seed": suite_seed, "index": slot.index}}
    meta = intact(folder, tag)
    if meta is None:
        meta = _make(slot, folder, tag, cache_dir, fallback)
    return {"path": slot.name, "name": meta["name"], "tier": meta["tier"],
            "category": meta["category"], "family": meta["family"],
            "n_parts": meta["statistics"]["n_parts"], "goal": meta["goal"], "seed": meta["seed"],
            "statistics": {k: v for k, v in meta["statistics"].items() if k != "mesh_digest"}}


def _make(slot: Slot, folder: Path, tag: dict, cache_dir: str | None,
          fallback: bool = True) -> dict[str, Any]:
    started = time.perf_counter()
    attempts = 0
    reasons: list[str] = []
    for family, n in _candidates(slot) if fallback else [(slot.family, slot.n_parts)]:
        for k in range(ATTEMPTS):
            seed = slot.seed + 1009 * k
            try:
                assembly = generate(family, n, seed, name=slot.name)
            except ValueError:
                break  # this family cannot make this size
            attempts += 1
            assembly.metadata.update(tag)
            write_assembly(assembly, folder)
            loaded = load_assembly(folder)
            try:
                check = check_assembly(loaded, slot.tier, seed, cache_dir)
            except Exception as exc:  # a verifier fault on one design must not end the build
                reasons.append(f"{family}/{n}/{seed}: checker error {type(exc).__name__}: {exc}")
                continue
            if check.ok:
                stats = _stats(loaded, check, time.perf_counter() - started, attempts)
                stats["rejected"] = reasons
                write_assembly(assembly, folder, statistics=stats)
                return json.loads((folder / "assembly.json").read_text(encoding="utf-8"))
            reasons.append(f"{family}/{n}/{seed}: {check.problems[0]}")
        if attempts >= 12:
            break
    shutil.rmtree(folder, ignore_errors=True)
    raise RuntimeError(f"slot {slot.index} ({slot.category}, {slot.tier}): no valid assembly "
                       f"after {attempts} tries; last: {'; '.join(reasons[-3:])}")


def _real_split(folder: Path, out: Path, seed: int) -> list[dict[str, Any]]:
    """Entries for real assemblies, copied under ``out/real`` with shuffled part ids
    (their hand-made numbering puts the base at "0"; see zap.bench.relabel)."""
    if not folder.is_dir():
        raise ZapError("no such folder", path=folder, fix="pass the folder of real assemblies")
    entries = []
    for k, src in enumerate(sorted(p for p in folder.iterdir() if (p / "assembly.json").exists())):
        sub = out / "real" / src.name
        relabel_copy(src, sub, seed * 10007 + k)
        meta = json.loads((sub / "assembly.json").read_text(encoding="utf-8"))
        n = len([p for p in sub.iterdir() if p.suffix.lower() == ".obj"])
        entries.append({"path": str(sub.resolve()), "name": meta.get("name", sub.name),
                        "tier": tier_of(n), "category": meta.get("category") or "unknown",
                        "family": "real", "n_parts": n, "goal": meta.get("goal"),
                        "statistics": None})
    if not entries:
        raise ZapError("holds no assembly folders (each needs an assembly.json)", path=folder,
                       fix="pass the folder whose subfolders are assemblies")
    return entries


def build_suite(out: str | Path, seed: int = 0, workers: int = 1,
                include_real: str | Path | None = None, cache_dir: str | None = None,
                progress: bool = True, limit: int | None = None) -> dict[str, Any]:
    """Build (or resume) the suite in ``out`` and write ``suite.json``; returns its content.

    ``limit`` builds only the first slots of each tier in proportion (for quick trials).
    """
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    slots = plan_suite(seed)
    if limit is not None:
        slots = slots[:limit]
    started = time.perf_counter()
    entries: dict[int, dict[str, Any]] = {}
    columns = (TextColumn("[bold]bench build"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("{task.description}"))
    with Progress(*columns, disable=not progress) as bar:
        task = bar.add_task("", total=len(slots))
        if workers <= 1:
            for slot in slots:
                bar.update(task, description=f"{slot.name} {slot.family} ({slot.n_parts})")
                entries[slot.index] = build_slot(slot, root, seed, cache_dir)
                bar.advance(task)
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(build_slot, s, root, seed, cache_dir): s for s in slots}
                for fut in as_completed(futures):
                    entries[futures[fut].index] = fut.result()
                    bar.update(task, description=futures[fut].name)
                    bar.advance(task)
    listed = [entries[i] for i in sorted(entries)]
    rejected = {e["path"]: e["statistics"]["rejected"] for e in listed
                if e["statistics"].get("rejected")}
    suite = {"format": "zap-suite/1", "source": "procedural", "seed": seed,
             "random_success_threshold": MAX_RANDOM_SUCCESS, "random_trials": RANDOM_TRIALS,
             "build_seconds": round(time.perf_counter() - started, 1),
             "counts": _counts(listed), "assemblies": listed, "rejected": rejected,
             "plan": [asdict(s) for s in slots]}
    if include_real is not None:
        suite["splits"] = {"real": _real_split(Path(include_real), root, seed)}
    (root / "suite.json").write_text(json.dumps(suite, indent=1), encoding="utf-8")
    return suite


def build_families(out: str | Path, families: list[str], sizes: list[int], seed: int = 0,
                   cache_dir: str | None = None, progress: bool = True) -> dict[str, Any]:
    """A side set of chosen families at chosen sizes (Medium and Hard), with the suite's
    checks and ``suite.json`` format: to measure a family before it rotates into a suite
    built from scratch (``zap bench run`` takes the folder as it takes a suite)."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    slots = []
    for family in families:
        fam = FAMILIES[family]
        for n in sizes:
            tier = tier_of(n)
            if tier is None or not fam.min_parts <= n <= fam.max_parts:
                continue
            slots.append(Slot(len(slots), tier, fam.category, family, n,
                              int(rng.integers(1 << 31))))
    entries = []
    with Progress(TextColumn("[bold]bench build"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TextColumn("{task.description}"),
                  disable=not progress) as bar:
        task = bar.add_task("", total=len(slots))
        for slot in slots:
            bar.update(task, description=f"{slot.family} ({slot.n_parts})")
            entries.append(build_slot(slot, root, seed, cache_dir, fallback=False))
            bar.advance(task)
    suite = {"format": "zap-suite/1", "source": "procedural-families", "seed": seed,
             "random_success_threshold": MAX_RANDOM_SUCCESS, "random_trials": RANDOM_TRIALS,
             "counts": _counts(entries), "assemblies": entries,
             "plan": [asdict(s) for s in slots]}
    (root / "suite.json").write_text(json.dumps(suite, indent=1), encoding="utf-8")
    return suite


def _counts(entries: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = {"tier": {}, "category": {}, "family": {}}
    for e in entries:
        for k in out:
            out[k][e[k]] = out[k].get(e[k], 0) + 1
    return out
