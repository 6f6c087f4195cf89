"""Verifier calls per part, by tier and method, from ``zap bench run`` results (issue 17).

Usage::

    python benchmarks/search_guidance.py LABEL=results.jsonl [LABEL=results.jsonl ...]

Each file's rows are labelled (``before``, ``after``, ...) and grouped by suite tier
(from the part count) and method; a failed case counts with the calls it spent (the
whole budget when the budget ended it); a case that failed perception spent no call and
is left out of the calls (counted in its own column). Prints a markdown table: cases, solved,
median and 90th-percentile verifier calls per part, the largest number of calls, and
the median ratio against the first label's ``ida`` on the same assemblies.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from zap.bench.suite import tier_of


def rows_of(spec: str) -> tuple[str, list[dict]]:
    label, _, path = spec.partition("=")
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    return label, [r for r in rows if "verifier_calls" in r]


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    reference: dict[str, float] = {}
    for k, spec in enumerate(argv):
        label, rows = rows_of(spec)
        for r in rows:
            method = r.get("method") or r.get("case", {}).get("method", "?")
            tier = tier_of(int(r["n_parts"])) or "?"
            groups[(tier, label, method)].append(r)
            if k == 0 and method == "ida":
                reference[r["assembly_name"]] = r["verifier_calls"]
    print("| tier | run | method | cases | perception failed | solved | calls/part median | p90 |"
          " max calls | median ratio to first ida |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    order = {"simple": 0, "medium": 1, "hard": 2}
    for (tier, label, method), cases in sorted(groups.items(),
                                               key=lambda g: (order.get(g[0][0], 9), g[0][1:])):
        rows = [r for r in cases if r.get("failure_kind") != "perception"]
        unseen = len(cases) - len(rows)
        if not rows:
            print(f"| {tier} | {label} | {method} | {len(cases)} | {unseen} | 0 | - | - | - | - |")
            continue
        per_part = np.array([r["verifier_calls"] / r["n_parts"] for r in rows])
        ratios = [r["verifier_calls"] / reference[r["assembly_name"]] for r in rows
                  if reference.get(r["assembly_name"])]
        ratio = f"{np.median(ratios):.2f}" if ratios else "-"
        solved = sum(bool(r["success"]) for r in rows)
        print(f"| {tier} | {label} | {method} | {len(cases)} | {unseen} | {solved} | "
              f"{np.median(per_part):.2f} | {np.percentile(per_part, 90):.2f} | "
              f"{max(r['verifier_calls'] for r in rows)} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
