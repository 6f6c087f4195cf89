"""``zap execute`` (plan -> robot motions, execution.json, program.script) and ``zap rehearse``.

Exit codes: 0 every step executable / rehearsal clean, 1 a step is not, 2 unusable input.
Nothing produced here has been run on a real robot.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.table import Table

from zap.assembly import load_assembly
from zap.cli.common import console
from zap.errors import ZapError
from zap.execute import CellConfig, execute, read_plan, write_execution
from zap.execute.film import RENDERERS
from zap.execute.rehearse import rehearse_dir
from zap.execute.run import NOTE, mates_of


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("execute", help="turn a zap.plan/2 plan into UR5e motions and a URScript program")
    p.add_argument("plan", help="plan.json written by `zap plan` (format zap.plan/2)")
    p.add_argument("--assembly", required=True, help="the assembly folder the plan was made for")
    p.add_argument("--obs", default=None,
                   help="observation folder with registration.json (default: PLAN's folder/observations)")
    p.add_argument("--out", required=True, help="output folder for execution.json and program.script")
    p.add_argument("--fixture-xy", type=float, nargs=2, default=None, metavar=("X", "Y"),
                   help="where the fixture stands in the cell (m; default 0.45 0.25, or in front of "
                        "the arm on its +y side when the product reaches past 0.75 m there)")
    p.add_argument("--mount", type=float, nargs=4, default=None, metavar=("X", "Y", "Z", "YAW"),
                   help="the arm's base pose in the cell (m, rad)")
    p.add_argument("--rehearse", action="store_true", help="also rehearse in MuJoCo and film it")
    p.add_argument("--replace-grasps", action="store_true",
                   help="when a planned grasp cannot insert with the real gripper meshes, try others")
    p.set_defaults(func=run_execute)
    r = sub.add_parser("rehearse", help="replay execution.json in MuJoCo: checks, drift, video")
    r.add_argument("dir", help="folder holding execution.json (from `zap execute`)")
    r.add_argument("--assembly", default=None, help="assembly folder (default: recorded in execution.json)")
    r.add_argument("--no-video", action="store_true", help="checks only")
    r.add_argument("--renderer", choices=RENDERERS, default="auto",
                   help="video renderer: MuJoCo's OpenGL one, the CPU ray caster, or auto (OpenGL "
                        "when a context can be created, else CPU)")
    r.set_defaults(func=run_rehearse)


def cell_from_args(args: argparse.Namespace) -> CellConfig:
    kwargs: dict = {}
    if args.fixture_xy:
        kwargs["fixture_xy"], kwargs["fixture_auto"] = tuple(args.fixture_xy), False
    if args.mount:
        kwargs["mount_xyz"], kwargs["mount_yaw"] = tuple(args.mount[:3]), args.mount[3]
    return CellConfig(**kwargs)


def execute_plan(plan_path: Path, assembly_dir: Path, obs_dir: Path, out: Path, config: CellConfig,
                 replace_grasps: bool = False) -> bool:
    assembly = load_assembly(assembly_dir)
    plan = read_plan(plan_path)
    table = Table(title=f"{plan.assembly}: robot execution (UR5e + 2F-85)")
    for col in ("step", "part", "grasp", "regrasps", "planning s", "result"):
        table.add_column(col)

    def row(m) -> None:
        console.print(f"step {m.step} (part {m.part}): {'ok' if m.reachable else m.failure} "
                      f"[{m.planning_seconds:.1f} s]")

    run = execute(assembly, plan, obs_dir, config, progress=row, replace_grasps=replace_grasps)
    for m in run.steps:
        table.add_row(str(m.step), m.part, f"w {m.grasp.width * 1e3:.0f} mm", str(len(m.regrasps)),
                      f"{m.planning_seconds:.1f}", "ok" if m.reachable else m.failure)
    console.print(table)
    paths = write_execution(run, out, assembly_dir)
    console.print(f"execution: {paths['execution']}\nprogram: {paths['program']}\n{NOTE}")
    return run.success


def run_execute(args: argparse.Namespace) -> int:
    plan_path = Path(args.plan)
    obs = Path(args.obs) if args.obs else plan_path.parent / "observations"
    ok = execute_plan(plan_path, Path(args.assembly), obs, Path(args.out), cell_from_args(args),
                      args.replace_grasps)
    if args.rehearse:
        ok = print_rehearsal(Path(args.out), Path(args.assembly), film=True) and ok
    return 0 if ok else 1


def print_rehearsal(out: Path, assembly_dir: Path, film: bool, renderer: str = "auto") -> bool:
    assembly = load_assembly(assembly_dir)
    report = rehearse_dir(out, assembly, mates_of(assembly), film=film, renderer=renderer)
    table = Table(title=f"{report['assembly']}: MuJoCo rehearsal")
    for col in ("step", "part", "reachable", "min clearance mm", "unexpected contacts",
                "pose error mm", "drift mm", "welded for the drift"):
        table.add_column(col)
    for s in report["steps"]:
        drift = max((d["translation_m"] for d in s["drift"].values()), default=0.0)
        contacts = ", ".join(f"{k} {v * 1e3:.1f} mm" for k, v in s["unexpected_contacts"].items())
        table.add_row(str(s["step"]), s["part"], "yes" if s["reachable"] else f"no: {s['failure']}",
                      f"{s['min_clearance_m'] * 1e3:.1f}", contacts or "none",
                      "-" if s["final_pose_error_mm"] is None else f"{s['final_pose_error_mm']:.2f}",
                      f"{drift * 1e3:.1f}",
                      "; ".join(f"{k}: {v}" for k, v in s.get("welded", {}).items()) or "-")
    console.print(table)
    console.print(f"rehearsal: {out / 'rehearsal.json'} ({'clean' if report['clean'] else 'NOT clean'})")
    for kind, path in report["video"].items():
        console.print(f"video ({kind}, {report['renderer']} renderer): {path}")
    return bool(report["clean"])


def run_rehearse(args: argparse.Namespace) -> int:
    out = Path(args.dir)
    path = out / "execution.json"
    if not path.exists():
        raise ZapError("no execution.json here", path=path, fix="run `zap execute PLAN --out DIR` first")
    recorded = json.loads(path.read_text()).get("assembly_dir")
    assembly_dir = args.assembly or recorded
    if not assembly_dir:
        raise ZapError("the assembly folder is unknown", path=path, fix="pass --assembly DIR")
    ok = print_rehearsal(out, Path(assembly_dir), film=not args.no_video, renderer=args.renderer)
    return 0 if ok else 1
