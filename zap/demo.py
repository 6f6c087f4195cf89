"""``make demo``: the whole flow, offline, on a small generated toy vehicle (the paper's toy car).

It generates the assembly (seeded, so every run is the same), writes it as an
assembly folder, and runs ``zap plan`` on it with the embedded defaults — the
heuristic proposer and the physical twin — then executes the plan on the UR5e cell
and rehearses it in MuJoCo, and says where to look. The exit code is the plan's
(found and re-validated); the rehearsal's verdict is printed as it is (clean for this
vehicle, docs/cell.md "Measured"; not every verified plan executes cleanly).
"""

from __future__ import annotations

import sys
from pathlib import Path

from zap.bench.suite import generate, write_assembly
from zap.cli.main import main as zap

OUT = Path("demo-out")


def run(out: Path = OUT) -> int:
    assembly_dir = out / "toy_vehicle_assembly"
    if not (assembly_dir / "assembly.json").exists():
        write_assembly(generate("toy_vehicle", 4, seed=1, name="demo_toy_vehicle"), assembly_dir)
    print(f"assembly: {assembly_dir}  (zap info {assembly_dir})")
    code = zap(["info", str(assembly_dir)])
    if code:
        return code
    code = zap(["plan", str(assembly_dir), "--out", str(out / "plan")])
    if code:
        return code
    clean = zap(["execute", str(out / "plan" / "plan.json"), "--assembly", str(assembly_dir),
                 "--obs", str(out / "plan" / "observations"), "--out", str(out / "plan" / "execution"),
                 "--rehearse"]) == 0
    print(f"\noutputs in {out / 'plan'}: plan.json (the sequence), search_log.json (the IDA tree),"
          f" sequence.gif (the assembly, step by step), observations/contact_sheet.png (what the"
          f" cameras saw), dossiers.json (the implicit manual), execution/ (robot motions,"
          f" program.script, rehearsal.json)")
    video = out / "plan" / "execution" / "rehearsal.mp4"
    print(f"rehearsal video: {video}" if video.exists() else "no rehearsal video (see the messages above)")
    print("rehearsal: clean" if clean else "rehearsal: NOT clean (the table above says why; robot "
          "execution does not yet run every verified plan, see docs/cell.md)")
    return code


if __name__ == "__main__":
    sys.exit(run())
