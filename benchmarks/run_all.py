"""`make bench`: the speed and memory scripts that need no input, one after the other.

    .venv/bin/python benchmarks/run_all.py [--quick]

Runs ``verifier.py`` (the blocking relation and the physical twin), ``perception.py``
(time per scene, segmentation, registration) and ``repair.py`` (shell repair) with their
defaults, or their short forms with ``--quick``; each prints its own tables. The scripts
that take a suite or a plan (``physical_plans.py``, ``execution.py``, ``search_guidance.py``,
...) are run by hand; their docstrings say how.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = {
    "verifier.py": ([], ["--sizes", "5,15", "--no-real", "--checks", "500"]),
    "perception.py": ([], ["--quick"]),
    "repair.py": ([], ["--shells", "8", "--no-real"]),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the scripts' short forms")
    args = ap.parse_args()
    failed = []
    for script, (full, quick) in SCRIPTS.items():
        print(f"\n=== benchmarks/{script} {' '.join(quick if args.quick else full)}", flush=True)
        rc = subprocess.call([sys.executable, str(HERE / script), *(quick if args.quick else full)],
                             cwd=HERE.parent)
        if rc:
            failed.append(f"{script} (exit {rc})")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
