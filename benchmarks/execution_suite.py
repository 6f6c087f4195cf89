"""Plan, execute and rehearse whole tiers of the suite; one JSON line per assembly.

    python benchmarks/execution_suite.py SUITE_DIR --tier simple,medium --out LOG.jsonl \
        [--obs-cache .zap-cache/obs] [--timeout 600] [--limit N] [--only NAME,...]

Each assembly is planned as the benchmark plans it (:func:`zap.bench.cases.run_case`:
``ida``, heuristic model, seed 0, budget 400, physics on, observations from the shared
obs cache with D435 noise; an assembly not observed yet is observed there), its
``plan.json`` is written, then executed and rehearsed (no video) as
``benchmarks/execution.py`` does. Each case runs in its own process under ``--timeout``
seconds (a timeout is recorded as the case's cause). Cases already in LOG are skipped,
so an interrupted run resumes. At the end (and with ``--table`` alone) it prints the
table: verified plans, executed, rehearsed cleanly, the share, and the causes counted.

A line holds: ``name``, ``tier``, ``n_parts``, ``planned`` (a verified plan),
``plan_seconds``, ``executed``, ``clean``, ``cause`` (the first failing check, short),
``failure`` (its full line), ``steps`` (per step: motion-planning seconds, OMPL's share,
regrasps, failure) and ``seconds`` (the whole case).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

DEFAULT_OBS = ".zap-cache/obs"  # the benchmark's (zap.bench.cases.DEFAULT_OBS_CACHE)


def short_cause(failure: str) -> str:
    """The kind of a failure line, without the step label, part ids or figures: countable."""
    text = re.sub(r"^step \d+ \(part [^)]*\)\s*", "", failure)
    text = text.split(";")[0]
    text = re.sub(r"\([^()]*\)", "", text)  # contact lists, depths
    text = re.sub(r"\bpart:\S+|\d+(\.\d+)?", "#", text)
    return re.sub(r"\s+", " ", text).strip(" :")


def failure_kind(failure: str) -> str:
    """The check that failed, coarser than :func:`short_cause`: the failure line up to its
    first colon (with the next clause when the head is a phase name such as 'insertion')."""
    text = re.sub(r"step \d+ \(part [^)]*\)\s*", "", failure.split(";")[0]).lstrip(": ")
    head, _, rest = text.partition(":")
    if len(head.split()) <= 2 and rest:
        head = f"{head}: {rest.split('(')[0].strip()}"
    return re.sub(r"\d+", "#", head).strip()


def rehearsal_cause(report: dict) -> str:
    for s in report["steps"]:
        if s["unexpected_contacts"]:
            pairs = {re.sub(r"part:\S+", "part", k) for k in s["unexpected_contacts"]}
            return "rehearsal: unexpected contact " + ", ".join(sorted(pairs))
        if s["final_pose_error_mm"] is not None and s["final_pose_error_mm"] >= 1.0:
            return "rehearsal: pose error"
        if not s["clean"]:
            return "rehearsal: drift under gravity"
    return "clean"


def one_case(assembly_dir: Path, work: Path, obs_cache: Path) -> dict:
    """Plan, execute and rehearse one assembly (in this process); the log line."""
    from zap.assembly import load_assembly
    from zap.bench.cases import obs_folder, observe_config
    from zap.errors import ZapError
    from zap.execute import CellConfig, execute, read_plan, write_execution
    from zap.execute.rehearse import rehearse_dir
    from zap.execute.run import mates_of
    from zap.pipeline.flow import PerceptionFailure, plan_assembly
    from zap.planner import PlanBudget

    started = time.perf_counter()
    assembly = load_assembly(assembly_dir)
    row: dict = {"name": assembly.name, "n_parts": len(assembly), "planned": False,
                 "executed": False, "clean": False, "steps": []}
    obs_dir = obs_folder(obs_cache, assembly, clean_depth=False)
    try:
        out = plan_assembly(assembly, work / "plan", method="ida", vlm="heuristic",
                            budget=PlanBudget(verifier_calls=400), seed=0, obs_dir=obs_dir, gif=False,
                            preflight=False, observe_config=observe_config(False))
    except PerceptionFailure as exc:
        return {**row, "cause": "planning: perception failure", "failure": str(exc),
                "seconds": round(time.perf_counter() - started, 2)}
    row["plan_seconds"] = round(time.perf_counter() - started, 2)
    row["planned"] = bool(out.result.success and out.revalidation.solved)
    if not row["planned"]:
        why = out.result.failure.reason if out.result.failure else "revalidation refused the plan"
        return {**row, "cause": "planning: no verified plan", "failure": why,
                "seconds": round(time.perf_counter() - started, 2)}
    try:
        plan = read_plan(work / "plan" / "plan.json")
    except ZapError as exc:
        return {**row, "cause": "plan refused by execution", "failure": str(exc),
                "seconds": round(time.perf_counter() - started, 2)}
    run = execute(assembly, plan, obs_dir, CellConfig())
    write_execution(run, work / "execution", assembly_dir)
    row["executed"] = run.success
    row["steps"] = [{"step": m.step, "part": m.part, "motion_seconds": round(m.planning_seconds, 2),
                     "ompl_seconds": round(m.transfer_seconds, 2), "regrasps": len(m.regrasps),
                     "failure": m.failure} for m in run.steps]
    failure = next((m.failure for m in run.steps if m.failure), None)
    if failure:
        return {**row, "cause": "execute: " + short_cause(failure), "failure": failure,
                "seconds": round(time.perf_counter() - started, 2)}
    report = rehearse_dir(work / "execution", assembly, mates_of(assembly), film=False)
    row["clean"] = bool(report["clean"])
    row["rehearsal"] = [{"step": s["step"], "clearance_mm": round(s["min_clearance_m"] * 1e3, 1),
                         "contacts": s["unexpected_contacts"], "pose_error_mm": s["final_pose_error_mm"],
                         "clean": s["clean"]} for s in report["steps"]]
    return {**row, "cause": rehearsal_cause(report), "failure": None,
            "seconds": round(time.perf_counter() - started, 2)}


def table(rows: list[dict]) -> str:
    lines = ["tier    cases  verified  executed  clean  clean/verified"]
    for tier in [*dict.fromkeys(r["tier"] for r in rows), "all"]:
        sel = [r for r in rows if tier in ("all", r["tier"])]
        planned = sum(r["planned"] for r in sel)
        executed = sum(r["executed"] for r in sel)
        clean = sum(r["clean"] for r in sel)
        share = f"{clean / planned:.0%}" if planned else "-"
        lines.append(f"{tier:7} {len(sel):5}  {planned:8}  {executed:8}  {clean:5}  {share:>14}")
    lines.append("causes (the first failing check):")
    kinds = Counter("execute: " + failure_kind(r["failure"]) if r["cause"].startswith("execute")
                    else r["cause"] for r in rows if r["cause"] != "clean")
    for cause, n in kinds.most_common():
        lines.append(f"  {n:3} x {cause}")
    own = sum("robot / robot" in (r["failure"] or "") or "gripper / robot" in (r["failure"] or "")
              for r in rows)
    lines.append(f"  ({own} failure lines name a self-collision among the contacts tried)")
    steps = [s["motion_seconds"] for r in rows for s in r["steps"]]
    if steps:
        steps.sort()
        lines.append(f"motion planning per step: {len(steps)} steps, median {steps[len(steps) // 2]:.1f} s, "
                     f"max {steps[-1]:.1f} s, total {sum(steps):.0f} s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("suite", type=Path)
    parser.add_argument("--tier", default="simple,medium")
    parser.add_argument("--out", type=Path, required=True, help="the JSON-lines log (appended)")
    parser.add_argument("--obs-cache", type=Path, default=Path(DEFAULT_OBS))
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per case")
    parser.add_argument("--limit", type=int, default=None, help="at most this many new cases")
    parser.add_argument("--only", default=None, help="comma-separated assembly names")
    parser.add_argument("--table", action="store_true", help="only print the table of LOG")
    parser.add_argument("--one", type=Path, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    work_root = args.out.with_suffix("")
    if args.one is not None:  # the child: one case, its line on the last line of stdout
        row = one_case(args.one, work_root / args.one.name, args.obs_cache)
        print(json.dumps(row))
        return 0
    rows = [json.loads(line) for line in args.out.read_text().splitlines() if line.strip()] \
        if args.out.exists() else []
    if args.table:
        print(table(rows))
        return 0
    suite = json.loads((args.suite / "suite.json").read_text())
    tiers = args.tier.split(",")
    only = set(args.only.split(",")) if args.only else None
    done = {r["name"] for r in rows}
    todo = [a for t in tiers for a in suite["assemblies"]
            if a["tier"] == t and a["name"] not in done and (only is None or a["name"] in only)]
    todo = todo[:args.limit] if args.limit is not None else todo
    print(f"{len(todo)} cases to run, {len(rows)} already in {args.out}", flush=True)
    for a in todo:
        started = time.perf_counter()
        work = work_root / a["name"]
        work.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, __file__, str(args.suite), "--out", str(args.out),
               "--obs-cache", str(args.obs_cache), "--one", str(args.suite / a["path"])]
        base = {"name": a["name"], "tier": a["tier"], "n_parts": a["n_parts"], "planned": False,
                "executed": False, "clean": False, "steps": []}
        try:
            done_run = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
            (work / "case.log").write_text(done_run.stdout + done_run.stderr)
            last = done_run.stdout.strip().splitlines()[-1:] if done_run.returncode == 0 else []
            row = {**base, **json.loads(last[0]), "tier": a["tier"]} if last else {
                **base, "cause": "crash", "failure": (done_run.stderr.strip().splitlines() or ["?"])[-1]}
        except subprocess.TimeoutExpired as exc:
            (work / "case.log").write_text(str(exc.stdout or "") + str(exc.stderr or ""))
            row = {**base, "cause": f"timeout ({args.timeout:.0f} s)", "failure": None}
        row["seconds"] = round(time.perf_counter() - started, 2)
        with args.out.open("a") as f:
            f.write(json.dumps(row) + "\n")
        rows.append(row)
        print(f"{a['name']}: planned {row['planned']} executed {row['executed']} clean {row['clean']} "
              f"({row['cause']}) {row['seconds']:.0f} s; steps "
              f"{[s['motion_seconds'] for s in row['steps']]}", flush=True)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
