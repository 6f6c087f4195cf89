"""What the physical twin changed in a built suite: reference answers and rejected designs.

    .venv/bin/python benchmarks/suite_reference.py SUITE

Reads every ``SUITE/*/assembly.json`` written by ``zap bench build`` (the builder
records the physical reference order and orientation, the order geometry alone
accepts, and the designs it rejected on the way, with the reason). Prints, per tier
and family: assemblies, how many reference answers differ from the geometric one
(another order, or built in another orientation than upright), and how many
designs were rejected because geometry admits them but the physical twin does not.
Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import re
from collections import Counter, defaultdict
from pathlib import Path

from rich.console import Console
from rich.table import Table

PHYSICAL = "no physically feasible sequence"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("suite")
    args = ap.parse_args()
    rows: dict[tuple[str, str], Counter] = defaultdict(Counter)
    ups: Counter = Counter()
    for meta_path in sorted(Path(args.suite).glob("*/assembly.json")):
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        stats = meta.get("statistics") or {}
        ref = stats.get("reference") or {}
        if not ref:
            continue
        row = rows[(meta.get("tier") or "-", meta.get("family") or "-")]
        row["assemblies"] += 1
        row["other order"] += ref.get("sequence") != stats.get("geometric_sequence")
        row["not upright"] += ref.get("orientation") not in (None, "+z")
        ups[ref.get("orientation")] += 1
        for reason in stats.get("rejected", []):
            family = re.match(r"([a-z_]+)/", reason)
            key = (meta.get("tier") or "-", family.group(1) if family else "-")
            if PHYSICAL in reason:
                rows[key]["rejected: physics"] += 1
            else:
                rows[key]["rejected: other"] += 1
    table = Table(title=f"{args.suite}: reference answers under the physical twin")
    cols = ("assemblies", "other order", "not upright", "rejected: physics", "rejected: other")
    for col in ("tier", "family", *cols):
        table.add_column(col, justify="right")
    total: Counter = Counter()
    order = {"simple": 0, "medium": 1, "hard": 2}
    for (tier, family), row in sorted(rows.items(), key=lambda kv: (order.get(kv[0][0], 9),
                                                                      kv[0][1])):
        table.add_row(tier, family, *(str(row[c]) for c in cols))
        total.update(row)
    table.add_row("all", "", *(str(total[c]) for c in cols))
    Console(width=160).print(table)
    print("reference orientations:", dict(ups))


if __name__ == "__main__":
    main()
