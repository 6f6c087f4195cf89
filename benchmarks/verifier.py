"""Verifier figures: precompute time, time per check, cache hit rate, memory, naive baseline.

    .venv/bin/python benchmarks/verifier.py [--sizes 5,15,30] [--no-real] [--checks 2000]
                                            [--real lamp,stool] [--physics-only]

For generated peg-and-plate towers of about 5, 15 and 30 parts and for the real
assemblies in ``../shared/data/real``: cold precompute of the blocking relation
(contact graph shown apart: it is the assembly layer's), time per check after
it, the cache hit rate of a lazy (no precompute) run of random checks, the
reload time from the disk cache, peak memory, and the same checks done naively
(every check sweeps the candidate against each placed part for every motion,
no relation) with the ratio. For the real assemblies it also says whether an
assembly order exists with translations only and with screws (exhaustive
search over placed sets, which is cheap once the relation is known), and the
penetration a pure translation would cause where a screw was needed.

The physics table (same run) times the physical twin on the sub-assemblies a
plan passes through (prefixes of an assembly order): a stability check per set
(median; the set's verdict never cached, its connected groups cached as in a plan,
where each new set differs from the last by one part; and with no group known), a
grasp check after the per-part grasp precompute
(median; first with the pairwise gripper masks cold, then warm), and a whole
plan of the tower with the physics on against the same plan geometry-only, both
cold (relation, contact graph and physics all computed in the run), then both warm
(a second run on the disk cache the first wrote: relation, and the grasps).
Prints tables; nothing is asserted.
"""

from __future__ import annotations

import argparse
import random
import resource
import tempfile
import time
import tracemalloc
from functools import cache
from pathlib import Path

import manifold3d as mf
import numpy as np
import trimesh
from rich.console import Console
from rich.table import Table

from zap.assembly import Assembly, Part, load_assembly
from zap.parser.schema import DossierSet, ImplicitManual, Relations
from zap.planner import PlanBudget, plan
from zap.verify import Motion, Verifier, VerifierConfig
from zap.verify.cell import Orientation
from zap.verify.grasp import antipodal_grasps

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"
console = Console(width=220)


def tower_assembly(parts: int, distinct: bool = False) -> Assembly:
    """A base plate with columns of 3 pegged plates on a grid: ``parts`` parts in all.

    The plates of a column are copies of one another (translated), which the verifier's
    per-shape grasp sharing exploits; ``distinct`` makes every plate 0.1 mm narrower than
    the one before, so that no two parts are the same shape and nothing is shared.
    """
    side = max(2, int(np.ceil(np.sqrt((parts - 1) / 3))))
    solids = {"0": mf.Manifold.cube([40.0 * side, 40.0 * side, 10.0])}

    def peg(x: float, y: float, z: float) -> mf.Manifold:
        return mf.Manifold.cylinder(8.0, 5.0, 5.0, 32).translate([x, y, z])

    for n in range(parts - 1):
        column, level = n // 3, n % 3
        x, y = 40.0 * (column % side) + 20, 40.0 * (column // side) + 20
        z = 10.0 + 12.0 * level
        half = 17.0 - (0.05 * n if distinct else 0.0)
        plate = mf.Manifold.cube([2 * half, 2 * half, 12.0]).translate([x - half, y - half, z])
        plate = plate - peg(x, y, z - 0.01) + peg(x, y, z + 12.0)
        if level == 0:
            solids["0"] = solids["0"] + peg(x, y, 10.0)
        solids[str(n + 1)] = plate
    parts_ = {}
    for pid, solid in solids.items():
        mesh = solid.to_mesh()
        tm = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3] * 1e-3,
                             np.asarray(mesh.tri_verts))
        parts_[pid] = Part(id=pid, mesh=tm, name=pid)
    return Assembly(name=f"tower{parts}{'-distinct' if distinct else ''}", parts=parts_)


def random_queries(ids: list[str], count: int, seed: int) -> list[tuple[str, list[str]]]:
    rng = random.Random(seed)
    queries = []
    for _ in range(count):
        part = rng.choice(ids)
        others = [i for i in ids if i != part]
        queries.append((part, rng.sample(others, rng.randint(1, len(others)))))
    return queries


def measure(asm: Assembly, checks: int, naive_checks: int, config: VerifierConfig) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        lazy = Verifier(asm, config, cache_dir=folder)
        queries = random_queries(asm.ids, checks, seed=1)
        t = time.perf_counter()
        for part, placed in queries[:200]:
            lazy.check(part, placed)
        lazy_s = time.perf_counter() - t
        lazy_hits = lazy.stats["cache_hits"] / max(1, lazy.stats["calls"])

    with tempfile.TemporaryDirectory() as folder:
        v = Verifier(asm, config, cache_dir=folder)
        t = time.perf_counter()
        v.contact(asm.ids[0], asm.ids[-1])  # builds the contact graph
        contact_s = time.perf_counter() - t
        tracemalloc.start()
        t = time.perf_counter()
        v.precompute(progress=False)
        v.save()
        precompute_s = time.perf_counter() - t
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        v.reset_stats()
        t = time.perf_counter()
        for part, placed in queries:
            v.check(part, placed)
        check_s = (time.perf_counter() - t) / len(queries)
        hit_rate = v.stats["cache_hits"] / v.stats["calls"]
        t = time.perf_counter()
        Verifier(asm, config, cache_dir=folder).check(*queries[0])
        reload_s = time.perf_counter() - t

        t = time.perf_counter()
        agree = 0
        for part, placed in queries[:naive_checks]:
            motions = v.motions(part)
            free = [m for m in motions if not any(v.sweep(part, j, m) for j in placed)]
            agree += bool(free) == v.check(part, placed).feasible or \
                v.check(part, placed).reason == "floating"
        naive_s = (time.perf_counter() - t) / max(1, naive_checks)
    return {"contact_s": contact_s, "precompute_s": precompute_s, "check_ms": check_s * 1e3,
            "hit_rate": hit_rate, "lazy_hit_rate": lazy_hits, "lazy_s": lazy_s,
            "reload_ms": reload_s * 1e3, "peak_mb": peak / 1e6, "naive_ms": naive_s * 1e3,
            "ratio": naive_s / check_s, "agree": f"{agree}/{naive_checks}",
            "motions": sum(len(v.motions(p)) for p in asm.ids) / len(asm)}


def solvable(v: Verifier) -> list[str] | None:
    """An assembly order (base first) if any exists, by search over placed sets."""
    ids = v.assembly.ids

    @cache
    def finish(placed: frozenset[str]) -> tuple[str, ...] | None:
        if len(placed) == len(ids):
            return ()
        for part in ids:
            if part not in placed and v.check(part, placed).feasible:
                rest = finish(placed | {part})
                if rest is not None:
                    return (part, *rest)
        return None

    for base in ids:
        rest = finish(frozenset([base]))
        if rest is not None:
            return [base, *rest]
    return None


def screw_report(v: Verifier) -> list[str]:
    notes = []
    for part in v.assembly.ids:
        for m in v.motions(part):
            if not m.is_screw:
                continue
            partner = min((j for j in v.assembly.ids if j != part and v.sweep(part, j, Motion(
                m.direction))), default=None, key=lambda j: v.contact(part, j)[0])
            cut = v.penetration(part, partner, Motion(m.direction)) if partner else 0.0
            notes.append(f"{part}: {m.key}; straight out past {partner}: cuts {cut * 1e3:.2f} mm")
    return notes


def blind_dossiers(asm: Assembly) -> DossierSet:
    """No dossiers: the planner learns from verdicts alone (same input for both twins)."""
    return DossierSet(assembly=asm.name, goal=None, backend="heuristic", dossiers_used=False,
                      part_ids=list(asm.parts), dossiers=[],
                      manual=ImplicitManual(summary="", relations=Relations()))


def _timed(fn) -> tuple[float, float]:
    """(wall, CPU) seconds of one call: on the shared 2-core machine the CPU time of this
    process is the figure that does not depend on how many other jobs are running."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def physics_figures(asm: Assembly, order: list[str]) -> dict:
    """Stability and grasp check times on the prefixes of ``order`` (base first)."""
    with tempfile.TemporaryDirectory() as folder:
        v = Verifier(asm, VerifierConfig(), cache_dir=folder)
        ph = v.physics
        up = Orientation(v.orientations()[0])
        base = order[0]
        v.precompute(progress=False)
        pairs = [(a, b) for n, a in enumerate(asm.ids) for b in asm.ids[n + 1:]
                 if v.contact(a, b)[0] <= v.contact_tolerance]
        patch_s = _timed(lambda: [ph.patches(a, b) for a, b in pairs])[0]
        grasp_pre_s = _timed(lambda: [ph.grasps(p) for p in asm.ids])[0]
        config = v.config
        each_s = _timed(lambda: [antipodal_grasps(v.parts.geometry(p), config.friction,
                                                  v.contact_tolerance, config.seed)
                                 for p in asm.ids])[0]
        shapes = len({v.parts.shape_twin(p)[0] for p in asm.ids})
        stab: list[tuple[float, float]] = []
        stab_cold: list[tuple[float, float]] = []
        for runs, cold_groups in ((stab_cold, True), (stab, False)):
            for model in ph._models.values():
                model._rests.clear()
            for k in range(2, len(order) + 1):
                parts = frozenset(order[:k])
                if cold_groups:  # nothing known: every group of the set is a fresh LP
                    for model in ph._models.values():
                        model._rests.clear()
                runs.append(_timed(lambda parts=parts: ph.stability(parts, base, up)))
                ph._stable.clear()  # a new set each time (the planner caches by set)
        cold: list[tuple[float, float]] = []
        warm: list[tuple[float, float]] = []
        for runs in (cold, warm):
            for k in range(1, len(order)):
                part, placed = order[k], frozenset(order[:k])
                runs.append(_timed(lambda part=part, placed=placed:
                                   ph.choose_grasp(part, placed, [0], base, up)))
    med = {name: (float(np.median([w for w, _ in xs])) * 1e3,
                  float(np.median([c for _, c in xs])) * 1e3)
           for name, xs in (("stab", stab), ("stab_cold", stab_cold), ("cold", cold),
                            ("warm", warm))}
    return {"stab": med["stab"], "stab_cold": med["stab_cold"], "cold": med["cold"],
            "warm": med["warm"], "patch_s": patch_s,
            "grasp_pre_s": grasp_pre_s, "each_s": each_s, "shapes": shapes,
            "patches": sum(len(ph.patches(a, b)) for a, b in pairs),
            "grasps": sum(len(ph.grasps(p)) for p in asm.ids) / len(asm)}


def plan_times(asm: Assembly) -> dict:
    """Wall time of one planning run, geometry-only and physical: first from a cold verifier,
    then again from the disk cache that run wrote (relation, and for physics the grasps),
    as a second planner or a rerun on the same assembly starts."""
    out = {}
    for name, config in (("geometry", VerifierConfig().geometry_only()), ("physics", VerifierConfig())):
        with tempfile.TemporaryDirectory() as folder:
            for start in ("cold", "warm"):
                t, cpu = time.perf_counter(), time.process_time()
                v = Verifier(asm, config, cache_dir=folder)
                r = plan(blind_dossiers(asm), v, base="0", budget=PlanBudget(verifier_calls=2000))
                out[name, start] = (time.perf_counter() - t, time.process_time() - cpu, r.success,
                                    r.stats["verifier_calls"], (r.orientation or {}).get("up"))
                v.save()
    return out


def physics_table(cases: list[Assembly], orders: dict[str, list[str]]) -> None:
    table = Table(title="physical twin (same run): stability LP and grasp checks on plan prefixes")
    for col in ("assembly", "parts", "contact patches", "patch precompute s", "grasps/part",
                "shapes", "grasp precompute s (per shape)", "same, every part",
                "stability ms wall / CPU", "stability ms, no group known",
                "grasp check ms cold masks",
                "grasp check ms warm"):
        table.add_column(col, justify="right")
    for asm in cases:
        order = orders.get(asm.name)
        if not order:
            continue
        r = physics_figures(asm, order)
        table.add_row(asm.name, str(len(asm)), str(r["patches"]), f"{r['patch_s']:.2f}",
                      f"{r['grasps']:.0f}", str(r["shapes"]), f"{r['grasp_pre_s']:.2f}",
                      f"{r['each_s']:.2f}",
                      "{:.1f} / {:.1f}".format(*r["stab"]), "{:.1f} / {:.1f}".format(*r["stab_cold"]),
                      "{:.0f} / {:.0f}".format(*r["cold"]),
                      "{:.2f} / {:.2f}".format(*r["warm"]))
        console.print(f"physics measured {asm.name}")
    console.print(table)
    plans = Table(title="one plan (blind proposer): physics vs geometry-only, from a cold "
                        "verifier and again from the disk cache the first run wrote")
    for col in ("assembly", "start", "geometry-only s wall / CPU", "physics s wall / CPU",
                "ratio (CPU)", "calls geo/phys", "up"):
        plans.add_column(col, justify="right")
    for asm in [c for c in cases if c.root is None]:
        r = plan_times(asm)
        for start in ("cold", "warm"):
            (g, gcpu, gs, gc, _), (p, pcpu, ps, pc, up) = r["geometry", start], r["physics", start]
            plans.add_row(asm.name, start, f"{g:.2f} / {gcpu:.2f}{'' if gs else ' (failed)'}",
                          f"{p:.2f} / {pcpu:.2f}{'' if ps else ' (failed)'}",
                          f"{pcpu / gcpu:.2f}x", f"{gc}/{pc}", str(up))
        console.print(f"plans timed {asm.name}")
    console.print(plans)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="5,15,30")
    ap.add_argument("--checks", type=int, default=2000)
    ap.add_argument("--naive-checks", type=int, default=20)
    ap.add_argument("--no-real", action="store_true")
    ap.add_argument("--real", default=None, help="comma-separated real assemblies (default all)")
    ap.add_argument("--physics-only", action="store_true", help="only the physical twin's tables")
    args = ap.parse_args()
    config = VerifierConfig().geometry_only()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    sizes = [int(n) for n in args.sizes.split(",") if n]
    cases = [tower_assembly(n) for n in sizes] + [tower_assembly(max(sizes), distinct=True)]
    if not args.no_real and REAL.exists():
        wanted = set(args.real.split(",")) if args.real else None
        cases += [load_assembly(p) for p in sorted(REAL.iterdir()) if (p / "assembly.json").exists()
                  and (wanted is None or p.name in wanted)]
    orders = {asm.name: asm.ids for asm in cases if asm.root is None}  # towers: ids are an order
    with tempfile.TemporaryDirectory() as folder:
        for asm in [c for c in cases if c.root is not None]:
            orders[asm.name] = solvable(Verifier(asm, config, cache_dir=folder)) or []
    physics_table(cases, orders)
    if args.physics_only:
        return
    table = Table(title="verifier (2-core machine; times in the same run)")
    for col in ("assembly", "parts", "motions/part", "contact graph s", "precompute s",
                "check ms", "hit rate", "lazy 200 s", "lazy hit rate", "reload ms", "peak MB",
                "naive ms", "naive/check", "agree"):
        table.add_column(col, justify="right")
    for asm in cases:
        r = measure(asm, args.checks, args.naive_checks, config)
        table.add_row(asm.name, str(len(asm)), f"{r['motions']:.1f}", f"{r['contact_s']:.2f}",
                      f"{r['precompute_s']:.2f}", f"{r['check_ms']:.3f}", f"{r['hit_rate']:.0%}",
                      f"{r['lazy_s']:.2f}", f"{r['lazy_hit_rate']:.0%}", f"{r['reload_ms']:.0f}",
                      f"{r['peak_mb']:.0f}", f"{r['naive_ms']:.1f}", f"{r['ratio']:.0f}x",
                      r["agree"])
        console.print(f"measured {asm.name}")
    console.print(table)
    rss = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1e3
    console.print(f"process peak RSS: {rss:.0f} MB above start")
    if args.no_real or not REAL.exists():
        return
    solv = Table(title="real assemblies: is there an assembly order?")
    for col in ("assembly", "translations only", "with screws", "screws found"):
        solv.add_column(col)
    with tempfile.TemporaryDirectory() as folder:
        for asm in [c for c in cases if c.root is not None]:
            plain = solvable(Verifier(asm, VerifierConfig(screws=False), cache_dir=folder))
            v = Verifier(asm, config, cache_dir=folder)
            order = solvable(v)
            solv.add_row(asm.name, ",".join(plain) if plain else "no",
                         ",".join(order) if order else "no", "\n".join(screw_report(v)) or "-")
    console.print(solv)


if __name__ == "__main__":
    main()
