"""The real assets planned with the physical twin on: orientation, order, grasps, re-validation.

    .venv/bin/python benchmarks/physical_plans.py [--assemblies lamp,stool] [--budget 400]

Each assembly in ``../shared/data/real`` goes through the whole offline flow
(validate, observe, parse with the heuristic backend, IDA, re-validation) with
every physical check on at the defaults (table, gravity with mu = 0.5 and no
holders, 2F-85 grasps), a fresh verifier cache each, and the same flow with
``--geometry-only`` beside it. Prints one row per assembly (wall and CPU seconds
of this process); nothing is asserted.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from zap.assembly import load_assembly
from zap.pipeline.flow import plan_assembly
from zap.planner import PlanBudget
from zap.verify import VerifierConfig

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real"
console = Console(width=200)


def run(folder: Path, config: VerifierConfig, budget: int) -> dict:
    asm = load_assembly(folder)
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out_dir:
        wall, cpu = time.perf_counter(), time.process_time()
        out = plan_assembly(asm, out_dir, budget=PlanBudget(verifier_calls=budget), gif=False,
                            verifier_config=config, verifier_cache_dir=cache)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    r = out.result
    names = {p: asm.parts[p].name for p in asm.ids}
    widths = [f"{s.verdict.grasp.width * 1e3:.0f}" for s in r.steps
              if getattr(s.verdict, "grasp", None) is not None]
    return {"ok": r.success, "up": (r.orientation or {}).get("up", "-"),
            "order": ", ".join(names.get(p, p) for p in r.order) if r.success else "-",
            "widths": " ".join(widths) or "-", "valid": out.revalidation.solved,
            "calls": r.stats.get("verifier_calls"), "wall": wall, "cpu": cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--assemblies", default=None, help="comma-separated names (default all)")
    ap.add_argument("--budget", type=int, default=400)
    args = ap.parse_args()
    wanted = set(args.assemblies.split(",")) if args.assemblies else None
    folders = [p for p in sorted(REAL.iterdir()) if (p / "assembly.json").exists()
               and (wanted is None or p.name in wanted)]
    table = Table(title=f"real assets, physics on vs geometry only (budget {args.budget})")
    for col in ("assembly", "plan", "up", "order (base first)", "grasp widths mm",
                "re-validates", "calls", "wall / CPU s", "geometry-only: plan, calls, CPU s"):
        table.add_column(col)
    for folder in folders:
        phys = run(folder, VerifierConfig(), args.budget)
        geo = run(folder, VerifierConfig().geometry_only(), args.budget)
        table.add_row(folder.name, "yes" if phys["ok"] else "no", phys["up"], phys["order"],
                      phys["widths"], "yes" if phys["valid"] else "no", str(phys["calls"]),
                      f"{phys['wall']:.0f} / {phys['cpu']:.0f}",
                      f"{'yes' if geo['ok'] else 'no'}, {geo['calls']}, {geo['cpu']:.0f}")
        console.print(f"planned {folder.name}")
    console.print(table)


if __name__ == "__main__":
    main()
