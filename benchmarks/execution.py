"""Execute and rehearse plans; print per-step motion-planning time and rehearsal checks.

    python benchmarks/execution.py ASSEMBLY_DIR PLAN_JSON OBS_DIR OUT_DIR [--video] [...more quadruples]

Each quadruple is one case: the assembly folder, its ``zap.plan/2`` plan, the observation
folder with ``registration.json``, and where to write ``execution.json``,
``program.script``, ``rehearsal.json`` and the video. Prints, per case, each step's
result and planning seconds, then the share of cases that execute and rehearse cleanly
and the causes of the rest (the first failing check of each).

Stand-ins until issues 13 and 14 are merged (both from tests/execute_kit.py, labelled so
in the output): ``--kit-grasps [--flip]`` turns a ``zap.plan/1`` plan into ``zap.plan/2``
with grasps from ``candidate_grasps`` (and the product upside down), and
``--registration-from-twin`` writes ``registration.json`` from the observation folder's
true staging transforms (``twin.json``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

from zap.assembly import load_assembly
from zap.errors import ZapError
from zap.execute import CellConfig, execute, read_plan, write_execution
from zap.execute.rehearse import rehearse_dir
from zap.execute.run import mates_of


def cause(report: dict, failure: str | None) -> str:
    if failure:
        return failure.split(":")[1].strip() if ":" in failure else failure
    for s in report["steps"]:
        if s["unexpected_contacts"]:
            return "unexpected contact " + next(iter(s["unexpected_contacts"]))
        if s["final_pose_error_mm"] is not None and s["final_pose_error_mm"] >= 1.0:
            return "pose error"
        if not s["clean"]:
            return "drift under gravity"
    return "clean"


def run_case(assembly_dir: Path, plan_path: Path, obs: Path, out: Path, video: bool,
             replace_grasps: bool, kit: str | None = None, twin: bool = False) -> tuple[str, list]:
    assembly = load_assembly(assembly_dir)
    if kit is not None:
        from tests.execute_kit import FLIP, plan_with_grasps

        data = json.loads(plan_path.read_text())
        if data.get("format") == "zap.plan/1":
            print(f"{assembly.name}: STAND-IN plan/2 from {plan_path} with kit grasps"
                  f"{' upside down' if kit == 'flip' else ''}")
            data = plan_with_grasps(data, assembly, FLIP if kit == "flip" else None,
                                    "-z" if kit == "flip" else "z")
            out.mkdir(parents=True, exist_ok=True)
            plan_path = out / "plan_kit.json"
            plan_path.write_text(json.dumps(data))
    if twin:
        from tests.execute_kit import registration_from_twin

        print(f"{assembly.name}: STAND-IN registration.json from {obs / 'twin.json'}")
        registration_from_twin(obs)
    try:
        plan = read_plan(plan_path)
    except ZapError as exc:
        return f"refused: {exc}", []
    started = time.perf_counter()
    run = execute(assembly, plan, obs, CellConfig(), replace_grasps=replace_grasps)
    write_execution(run, out, assembly_dir)
    report = rehearse_dir(out, assembly, mates_of(assembly), film=video)
    rows = [(m.step, m.part, m.planning_seconds, m.transfer_seconds, m.failure or "ok",
             len(m.regrasps))
            for m in run.steps]
    failure = next((m.failure for m in run.steps if m.failure), None)
    seconds = time.perf_counter() - started
    print(f"{assembly.name}: {len(plan.steps)} steps, execute+rehearse {seconds:.1f} s, "
          f"executed {run.success}, rehearsal clean {report['clean']}")
    for step, part, secs, ompl, result, regrasps in rows:
        print(f"  step {step} part {part}: motion planning {secs:.2f} s (OMPL {ompl:.2f} s), "
              f"regrasps {regrasps}: {result}")
    for s in report["steps"]:
        drift = max((d["translation_m"] for d in s["drift"].values()), default=0.0)
        print(f"  rehearsal step {s['step']}: clearance {s['min_clearance_m'] * 1e3:.1f} mm, "
              f"contacts {s['unexpected_contacts'] or 'none'}, pose error {s['final_pose_error_mm']} mm, "
              f"max drift {drift * 1e3:.2f} mm (welded: {s.get('welded') or 'none'}), clean {s['clean']}")
    for kind, path in report["video"].items():
        print(f"  video ({kind}): {path}")
    return cause(report, failure), rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("cases", nargs="+", help="ASSEMBLY_DIR PLAN_JSON OBS_DIR OUT_DIR, repeated")
    parser.add_argument("--video", action="store_true")
    parser.add_argument("--replace-grasps", action="store_true")
    parser.add_argument("--kit-grasps", action="store_true", help="stand-in: plan/1 + kit grasps")
    parser.add_argument("--flip", action="store_true", help="with --kit-grasps: upside down")
    parser.add_argument("--registration-from-twin", action="store_true", help="stand-in registration")
    args = parser.parse_args(argv)
    if len(args.cases) % 4:
        parser.error("give the cases as quadruples: ASSEMBLY_DIR PLAN_JSON OBS_DIR OUT_DIR")
    causes = Counter()
    for k in range(0, len(args.cases), 4):
        a, p, o, out = map(Path, args.cases[k:k + 4])
        causes[run_case(a, p, o, out, args.video, args.replace_grasps,
                         ("flip" if args.flip else "up") if args.kit_grasps else None,
                         args.registration_from_twin)[0]] += 1
    total = sum(causes.values())
    print(f"clean: {causes['clean']}/{total}")
    for reason, n in causes.most_common():
        if reason != "clean":
            print(f"  {n} x {reason}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
