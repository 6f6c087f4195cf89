"""Turn result rows into the tables and pictures people read: PSR by tier and category.

Honesty rules: every case counts (a crash or a budget overrun is a failure, not
a dropped row); PSR comes with a Wilson 95 % interval because 30 Hard cases give
a wide one; verifier calls are reported as medians over solved cases, like the
paper's budget, next to the success rate they were bought with.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from collections import defaultdict
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path
from statistics import median
from typing import Any

from zap.assembly import MESH_EXTENSIONS
from zap.bench.suite import tier_of

TIER_ORDER = ["simple", "medium", "hard"]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (robust at 0 % and 100 %)."""
    if n == 0:
        return 0.0, 0.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@lru_cache(maxsize=4096)
def case_facts(assembly_dir: str) -> dict[str, Any]:
    """Tier and category of a case, read from its assembly.json (evaluation may read it).

    Cached: a report has one row per method and seed, but each assembly is read once.
    Assemblies outside ASAP-G's 3-30 parts (tier_of gives None) report as 'other'.
    """
    path = Path(assembly_dir) / "assembly.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        meta = {}
    n_parts = sum(1 for p in Path(assembly_dir).glob("*") if p.suffix.lower() in MESH_EXTENSIONS)
    tier = meta.get("tier") or tier_of(n_parts) or "other"
    return {"tier": str(tier).lower(), "category": str(meta.get("category") or "unknown").lower(),
            "n_parts": n_parts}


def summarise(rows: Iterable[dict[str, Any]], by: str) -> dict[tuple[str, str], dict[str, Any]]:
    """(method, group) -> n, solved, psr, ci, median calls over solved, mean wall time."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(row["method"], str(row.get(by, "all")))].append(row)
        if by != "all":
            groups[(row["method"], "all")].append(row)
    out = {}
    for key, items in groups.items():
        solved = [r for r in items if r.get("success")]
        calls = [r.get("verifier_calls", 0) for r in solved]
        lo, hi = wilson(len(solved), len(items))
        out[key] = {
            "n": len(items), "solved": len(solved), "psr": 100.0 * len(solved) / len(items),
            "ci": (100 * lo, 100 * hi), "median_calls": median(calls) if calls else None,
            "mean_wall_s": sum(r.get("wall_time_s", 0.0) for r in items) / len(items),
            "errors": sum(1 for r in items if r.get("error")),
            "tokens": sum(int(r.get("tokens", 0) or 0) for r in items),
        }
    return out


def ordered_groups(summary: dict[tuple[str, str], Any]) -> list[str]:
    groups = {g for _, g in summary}
    known = [g for g in TIER_ORDER if g in groups]
    rest = sorted(g for g in groups if g not in known and g != "all")
    return known + rest + (["all"] if "all" in groups else [])


def cell(summary: dict[tuple[str, str], Any], method: str, group: str) -> dict[str, str] | None:
    """The texts of one table cell (PSR, solved/cases, median calls, CI), or None if empty."""
    s = summary.get((method, group))
    if s is None:
        return None
    calls = "-" if s["median_calls"] is None else f"{s['median_calls']:g}"
    return {"psr": f"{s['psr']:.1f}", "count": f"{s['solved']}/{s['n']}", "calls": calls,
            "ci": f"{s['ci'][0]:.0f}-{s['ci'][1]:.0f}"}


def markdown_table(summary: dict[tuple[str, str], Any], title: str) -> str:
    methods = sorted({m for m, _ in summary})
    groups = ordered_groups(summary)
    lines = [f"### {title}", "", "| method | " + " | ".join(groups) + " |",
             "|---|" + "---:|" * len(groups)]
    for m in methods:
        cells = [cell(summary, m, g) for g in groups]
        lines.append(f"| {m} | " + " | ".join(
            "-" if c is None else f"{c['psr']} ({c['count']}, calls {c['calls']})"
            for c in cells) + " |")
    lines.append("")
    lines.append("Cells: PSR % (solved/cases, median verifier calls over solved cases).")
    return "\n".join(lines)


#: Budgets below the run's own at which PSR is read off the same runs.
TIGHTER_BUDGETS = (10, 20, 50, 100)


def budget_curve(rows: list[dict[str, Any]], tier: str) -> str:
    """PSR at smaller verifier budgets, read off runs made with a larger one.

    The budget only stops a search, it never steers it, so a deterministic run
    that solved an assembly within b calls would have solved it with budget b
    (and one that needed more would have failed): the curve needs no reruns.
    """
    methods = sorted({r["method"] for r in rows})
    run_budget = min(int(r.get("budget", 400)) for r in rows)
    budgets = [b for b in TIGHTER_BUDGETS if b < run_budget] + [run_budget]
    lines = [f"### PSR at smaller verifier budgets ({tier})", "",
             "| method | " + " | ".join(f"<= {b}" for b in budgets) + " | mean calls (solved) |",
             "|---|" + "---:|" * (len(budgets) + 1)]
    for m in methods:
        items = [r for r in rows if r["method"] == m and (tier == "all" or r.get("tier") == tier)]
        if not items:
            continue
        solved = [r for r in items if r.get("success")]
        cells = [f"{100 * sum(r['verifier_calls'] <= b for r in solved) / len(items):.1f}"
                 for b in budgets]
        mean = sum(r["verifier_calls"] for r in solved) / len(solved) if solved else float("nan")
        lines.append(f"| {m} | " + " | ".join(cells) + f" | {mean:.1f} |")
    return "\n".join(lines)


def html_table(summary: dict[tuple[str, str], Any], title: str) -> str:
    methods = sorted({m for m, _ in summary})
    groups = ordered_groups(summary)
    head = "".join(f"<th>{html.escape(g)}</th>" for g in groups)
    rows = []
    for m in methods:
        cells = [cell(summary, m, g) for g in groups]
        tds = "".join(
            "<td>-</td>" if c is None else
            f"<td title='95% CI {c['ci']}'><b>{c['psr']}</b><br><small>{c['count']}, "
            f"calls {c['calls']}</small></td>" for c in cells)
        rows.append(f"<tr><th>{html.escape(m)}</th>{tds}</tr>")
    return (f"<h3>{html.escape(title)}</h3><table border=1 cellpadding=4 "
            f"style='border-collapse:collapse'><tr><th>method</th>{head}</tr>{''.join(rows)}</table>")


def psr_plot(summary: dict[tuple[str, str], Any], title: str) -> bytes:
    """Grouped bars of PSR with Wilson intervals, as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = sorted({m for m, _ in summary})
    groups = ordered_groups(summary)
    width = 0.8 / max(len(methods), 1)
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(groups), 3.6), dpi=110)
    for i, m in enumerate(methods):
        xs, ys, errs = [], [], [[], []]
        for j, g in enumerate(groups):
            s = summary.get((m, g))
            if s is None:
                continue
            xs.append(j + (i - (len(methods) - 1) / 2) * width)
            ys.append(s["psr"])
            errs[0].append(max(0.0, s["psr"] - s["ci"][0]))  # rounding can cross zero
            errs[1].append(max(0.0, s["ci"][1] - s["psr"]))
        ax.bar(xs, ys, width, yerr=errs, capsize=2, label=m)
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylim(0, 105)
    ax.set_ylabel("PSR (%)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=min(len(methods), 4), loc="lower left")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_report(rows: list[dict[str, Any]], out_dir: Path) -> dict[str, Path]:
    """Write report.md, report.html and the PSR plots; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    enriched = [{**case_facts(str(r["assembly"])), **r} for r in rows]
    sections, tables, images = [], [], {}
    for by, title in (("tier", "PSR by tier"), ("category", "PSR by category")):
        summary = summarise(enriched, by)
        sections.append(markdown_table(summary, title))
        tables.append(html_table(summary, title))
        png = psr_plot(summary, title)
        path = out_dir / f"psr_by_{by}.png"
        path.write_bytes(png)
        images[by] = png
    curves = [budget_curve(enriched, tier) for tier in ("medium", "hard")
              if any(r.get("tier") == tier for r in enriched)]
    sections += curves
    budgets = sorted({r.get("budget") for r in rows})
    header = (f"# Benchmark report\n\n{len(rows)} runs, {len({r['assembly'] for r in rows})} "
              f"assemblies, methods: {', '.join(sorted({r['method'] for r in rows}))}, "
              f"verifier budget: {budgets}. Errors (crashed cases, counted as failures): "
              f"{sum(1 for r in rows if r.get('error'))}.\n")
    md = header + "\n" + "\n\n".join(sections) + "\n"
    (out_dir / "report.md").write_text(md, encoding="utf-8")
    body = "".join(
        f"{table}<p><img alt='{by}' src='data:image/png;base64,"
        f"{base64.b64encode(images[by]).decode()}'/></p>"
        for table, by in zip(tables, ("tier", "category"), strict=True))
    (out_dir / "report.html").write_text(
        f"<!doctype html><meta charset='utf-8'><title>ZAP benchmark</title>"
        f"<body style='font-family:sans-serif'><pre>{html.escape(header)}</pre>{body}"
        + "".join(f"<pre>{html.escape(c)}</pre>" for c in curves) + "</body>",
        encoding="utf-8")
    return {"md": out_dir / "report.md", "html": out_dir / "report.html",
            "tier_png": out_dir / "psr_by_tier.png", "category_png": out_dir / "psr_by_category.png"}
