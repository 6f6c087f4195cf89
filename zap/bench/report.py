"""Turn result rows into what people read: the paper's Table 1 and 2, costs, budget curves,
paired comparisons; as markdown, a self-contained HTML page and PNG plots.

Honesty rules: every case counts (a crash or a budget overrun is a failure, not a
dropped row); every PSR comes with a Wilson 95 % interval (30 Hard cases give one
about ±15 points wide); methods are compared pairwise on the same assemblies with
McNemar's exact test; PSR at smaller budgets is read off the same runs.

One :class:`Section` list feeds both renderers, so the HTML page is made of real
headings, tables and figures with captions, and says exactly what the markdown says.
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from statistics import median
from typing import Any

from zap.assembly import MESH_EXTENSIONS
from zap.bench.plots import budget_curves, psr_bars
from zap.bench.stats import budget_for_share, paired, percentile, psr_at, wilson
from zap.bench.suite import tier_of
from zap.planner import METHODS

TIER_ORDER = ["simple", "medium", "hard"]
#: the reference every other method is compared with
REFERENCE = "ida"
#: Table 2 of the paper: the full system and its ablations
ABLATIONS = (("ida", "ZAP (full)"), ("greedy", "w/o IDA"), ("no-image", "w/o image"),
             ("no-dossier", "w/o dossiers"))
#: budgets the PSR-against-budget table reads off the runs (plus the run's own)
TABLE_BUDGETS = (10, 20, 50, 100, 200)

__all__ = ["case_facts", "summarise", "wilson", "write_report"]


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
    """(method, group) -> n, solved, psr, ci, calls and wall time figures, errors, tokens."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(row["method"], str(row.get(by, "all")))].append(row)
        if by != "all":
            groups[(row["method"], "all")].append(row)
    out = {}
    for key, items in groups.items():
        solved = [r for r in items if r.get("success")]
        calls = [r.get("verifier_calls", 0) for r in solved]
        per_part = [r.get("verifier_calls", 0) / r["n_parts"] for r in solved if r.get("n_parts")]
        lo, hi = wilson(len(solved), len(items))
        out[key] = {
            "n": len(items), "solved": len(solved), "psr": 100.0 * len(solved) / len(items),
            "ci": (100 * lo, 100 * hi), "median_calls": median(calls) if calls else None,
            "p90_calls": percentile(calls, 90),
            "median_calls_per_part": percentile(per_part, 50),
            "p90_calls_per_part": percentile(per_part, 90),
            "perception_failures": sum(1 for r in items if r.get("failure_kind") == "perception"),
            "median_proposer": percentile([r.get("proposer_calls", 0) for r in items], 50),
            "median_wall_s": percentile([r.get("wall_time_s", 0.0) for r in items], 50),
            "p90_wall_s": percentile([r.get("wall_time_s", 0.0) for r in items], 90),
            "errors": sum(1 for r in items if r.get("error")),
            "tokens_per_plan": sum(int(r.get("tokens", 0) or 0) for r in items) / len(items),
        }
    return out


# -- the document model -----------------------------------------------------------------


@dataclass
class Table:
    columns: list[str]
    rows: list[list[str]]
    note: str = ""


@dataclass
class Figure:
    file: str
    png: bytes
    caption: str


@dataclass
class Section:
    title: str
    text: str = ""
    table: Table | None = None
    figures: list[Figure] = field(default_factory=list)


def _md(title: str, intro: Sequence[str], sections: Sequence[Section]) -> str:
    out = [f"# {title}", "", *[p + "\n" for p in intro]]
    for s in sections:
        out += [f"## {s.title}", ""]
        if s.text:
            out += [s.text, ""]
        if s.table is not None:
            t = s.table
            out.append("| " + " | ".join(t.columns) + " |")
            out.append("|---|" + "---:|" * (len(t.columns) - 1))
            out += ["| " + " | ".join(r) + " |" for r in t.rows]
            out.append("")
            if t.note:
                out += [t.note, ""]
        for f in s.figures:
            out += [f"![{f.caption}]({f.file})", "", f"*{f.caption}*", ""]
    return "\n".join(out)


_NUMERIC = re.compile(r"^[-+]?[\d.]+( |$)|^-$")
_CSS = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0}th,td{border:1px solid #bbb;padding:3px 8px}"
        "td{text-align:left}td.num{text-align:right}th{background:#f0f0f0}"
        "figure{margin:1em 0}figcaption{font-size:.9em;color:#555}img{max-width:100%}"
        "p.note{font-size:.9em;color:#555}")


def _html(title: str, intro: Sequence[str], sections: Sequence[Section]) -> str:
    e = html.escape
    parts = ["<!doctype html>", "<html lang='en'><head><meta charset='utf-8'>",
             f"<title>{e(title)}</title><style>{_CSS}</style></head><body>", f"<h1>{e(title)}</h1>"]
    parts += [f"<p>{e(p)}</p>" for p in intro]
    for s in sections:
        parts.append(f"<section><h2>{e(s.title)}</h2>")
        if s.text:
            parts.append(f"<p>{e(s.text)}</p>")
        if s.table is not None:
            head = "".join(f"<th scope='col'>{e(c)}</th>" for c in s.table.columns)
            body = "".join("<tr>" + "".join(
                f"<td class='num'>{e(c)}</td>" if _NUMERIC.match(c) else f"<td>{e(c)}</td>"
                for c in r) + "</tr>" for r in s.table.rows)
            parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            if s.table.note:
                parts.append(f"<p class='note'>{e(s.table.note)}</p>")
        for f in s.figures:
            data = base64.b64encode(f.png).decode()
            parts.append(f"<figure><img alt='{e(f.caption)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption>{e(f.caption)}</figcaption></figure>")
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)


# -- the sections -----------------------------------------------------------------------


def method_order(methods: Iterable[str]) -> list[str]:
    """Registered methods in registry order, then anything else alphabetically."""
    present = set(methods)
    return [m for m in METHODS if m in present] + sorted(present - set(METHODS))


def _psr(s: dict[str, Any] | None, of: int | None = None) -> str:
    """PSR [Wilson 95 %]; with ``n=`` when the method ran on fewer cases than the column has."""
    if s is None:
        return "-"
    text = f"{s['psr']:.1f} [{s['ci'][0]:.0f}-{s['ci'][1]:.0f}]"
    return text if of is None or s["n"] == of else f"{text} n={s['n']}"


def _num(x: float | None, fmt: str = "g") -> str:
    return "-" if x is None else format(x, fmt)


def _groups(rows: Sequence[dict[str, Any]], by: str) -> list[str]:
    present = {str(r.get(by)) for r in rows}
    known = [g for g in TIER_ORDER if g in present] if by == "tier" else []
    return known + sorted(present - set(known))


def _count(rows: Sequence[dict[str, Any]], by: str, group: str) -> int:
    return len({r["assembly"] for r in rows if str(r.get(by)) == group})


def table1(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> Section:
    tiers, cats = _groups(rows, "tier"), _groups(rows, "category")
    by_tier, by_cat = summarise(rows, "tier"), summarise(rows, "category")
    n_all = len({r["assembly"] for r in rows})
    cols = (["method"] + [f"{t} ({_count(rows, 'tier', t)})" for t in tiers]
            + [f"{c} ({_count(rows, 'category', c)})" for c in cats] + [f"all ({n_all})"])
    seeds = len({r.get("seed", 0) for r in rows})
    body = [[m] + [_psr(by_tier.get((m, t)), seeds * _count(rows, "tier", t)) for t in tiers]
            + [_psr(by_cat.get((m, c)), seeds * _count(rows, "category", c)) for c in cats]
            + [_psr(by_tier.get((m, "all")), seeds * n_all)] for m in methods]
    return Section("Table 1: planning success rate by tier and category", table=Table(
        cols, body, "PSR % with its Wilson 95 % interval in brackets; column heads give the "
        "number of assemblies, and n= the cases of a method that ran on fewer. A case counts as "
        "solved only if the plan is complete and re-validates step by step; crashes count as "
        "failures."))


def table2(rows: Sequence[dict[str, Any]]) -> Section | None:
    present = {r["method"] for r in rows}
    chosen = [(m, name) for m, name in ABLATIONS if m in present]
    if REFERENCE not in present or len(chosen) < 2:
        return None
    tiers = _groups(rows, "tier")
    by_tier = summarise(rows, "tier")
    ref = by_tier[(REFERENCE, "all")]["psr"]
    body = []
    for m, name in chosen:
        s = by_tier.get((m, "all"))
        delta = "-" if m == REFERENCE or s is None else f"{s['psr'] - ref:+.1f}"
        body.append([f"{name} ({m})"] + [_psr(by_tier.get((m, t))) for t in tiers]
                    + [_psr(s), delta])
    return Section("Table 2: ablations", table=Table(
        ["variant"] + tiers + ["all", "Δ all vs full"], body,
        "PSR % [Wilson 95 %]. w/o IDA commits to the top proposal at every step; w/o image "
        "parses and proposes without images; w/o dossiers proposes from ids and verdicts only."))


def costs(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> Section:
    s = summarise(rows, "all")
    body = [[m, _psr(s[(m, 'all')]), _num(s[(m, 'all')]["median_calls"]),
             _num(s[(m, 'all')]["p90_calls"], ".0f"), _num(s[(m, 'all')]["median_proposer"], ".0f"),
             _num(s[(m, 'all')]["median_wall_s"], ".2f"), _num(s[(m, 'all')]["p90_wall_s"], ".2f"),
             f"{s[(m, 'all')]['tokens_per_plan']:.0f}", str(s[(m, 'all')]["errors"])]
            for m in methods]
    return Section("What a plan costs", table=Table(
        ["method", "PSR all", "verifier calls median", "p90", "proposer calls median",
         "wall s median", "p90", "tokens per plan", "errors"], body,
        "Verifier calls over solved cases (the paper's budget unit, counted by the planner); "
        "proposer calls, wall time and tokens over all cases. Wall time includes observing "
        "and parsing only when the observation cache was cold."))


def calls_per_part(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> Section:
    """Verifier calls per part by tier: the search-guidance unit (a plan needs at least one
    call per part), so tiers of different sizes compare; and the cases perception lost."""
    tiers = _groups(rows, "tier")
    by_tier = summarise(rows, "tier")

    def cell(m: str, t: str) -> str:
        s = by_tier.get((m, t))
        if s is None or s["median_calls_per_part"] is None:
            return "-"
        return f"{s['median_calls_per_part']:.2f} ({s['p90_calls_per_part']:.2f})"

    body = [[m] + [cell(m, t) for t in [*tiers, "all"]]
            + [str(by_tier[(m, "all")]["perception_failures"]) if (m, "all") in by_tier else "-"]
            for m in methods]
    return Section("Verifier calls per part", table=Table(
        ["method"] + tiers + ["all", "perception failures"], body,
        "Median (90th percentile) of verifier calls divided by the assembly's parts, over solved "
        "cases. Perception failures: cases whose observation found an instance with no twin part "
        "or left a twin part unseen; they fail for every method alike."))


def budget_section(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> Section:
    run_budget = min(int(r.get("budget", 400)) for r in rows)
    budgets = [b for b in TABLE_BUDGETS if b < run_budget] + [run_budget]
    tiers = _groups(rows, "tier")
    panels = {t: {m: [r for r in rows if r["method"] == m and r.get("tier") == t]
                  for m in methods} for t in tiers}
    panels["all"] = {m: [r for r in rows if r["method"] == m] for m in methods}
    body = []
    for panel in ("all", *[t for t in tiers if t == "hard"]):
        for m in methods:
            items = panels[panel][m]
            if not items:
                continue
            reach = budget_for_share(items)
            body.append([f"{m}, {panel}"] + [f"{psr_at(items, b):.1f}" for b in budgets]
                        + [_num(reach)])
    figure = Figure("psr_vs_budget.png", budget_curves(panels, run_budget),
                    "PSR against verifier budget, read off the same runs (log axis).")
    return Section("PSR against verifier budget", table=Table(
        ["method, tier"] + [f"<= {b}" for b in budgets] + ["budget for 95 % of final PSR"], body,
        "The budget only stops a search, so the PSR a method would have reached with a smaller "
        "budget is the share of cases it solved within that many calls. The last column is the "
        "smallest budget at which a method reaches 95 % of its PSR at the run's budget."),
        figures=[figure])


def paired_section(rows: Sequence[dict[str, Any]], methods: Sequence[str]) -> Section | None:
    ref = [r for r in rows if r["method"] == REFERENCE]
    if not ref:
        return None
    body = []
    for m in methods:
        if m == REFERENCE:
            continue
        p = paired([r for r in rows if r["method"] == m], ref)
        body.append([m, str(p.pairs), str(p.both), str(p.neither), str(p.only_a), str(p.only_b),
                     f"{p.p_value:.3g}"])
    return Section(f"Paired comparison against {REFERENCE}", table=Table(
        ["method", "pairs", "both solve", "neither", f"only method (loses for {REFERENCE})",
         f"only {REFERENCE} (wins for {REFERENCE})", "McNemar exact p"], body,
        "Pairs are the same assembly (and seed when the reference ran several). McNemar's exact "
        "test is a two-sided binomial test of the discordant pairs at 1/2 (scipy.stats.binomtest); "
        "p >= 0.05 means this suite cannot tell the two apart."))


def methods_section(methods: Sequence[str]) -> Section:
    body = [[m, METHODS[m].summary if m in METHODS else "not a registered method"] for m in methods]
    return Section("Methods", table=Table(["method", "what it is (zap.planner.METHODS)"], body))


def errors_section(rows: Sequence[dict[str, Any]]) -> Section | None:
    bad = [r for r in rows if r.get("error")]
    if not bad:
        return None
    body = [[str(r.get("assembly_name") or Path(str(r["assembly"])).name), r["method"],
             str(r["error"])[:160]] for r in bad[:30]]
    return Section("Crashed cases", text=f"{len(bad)} cases crashed; each counts as a failure.",
                   table=Table(["assembly", "method", "error"], body))


def write_report(rows: list[dict[str, Any]], out_dir: Path) -> dict[str, Path]:
    """Write report.md, report.html and the PNG plots; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    enriched = [{**case_facts(str(r["assembly"])), **r} for r in rows]
    methods = method_order(r["method"] for r in enriched)
    by_tier, by_cat = summarise(enriched, "tier"), summarise(enriched, "category")
    tier_fig = Figure("psr_by_tier.png", psr_bars(by_tier, methods, _groups(enriched, "tier")
                                                  + ["all"], "PSR by tier"),
                      "PSR by tier with Wilson 95 % intervals (the paper's Figure 4).")
    cat_fig = Figure("psr_by_category.png", psr_bars(by_cat, methods, _groups(enriched, "category")
                                                     + ["all"], "PSR by category"),
                     "PSR by category with Wilson 95 % intervals.")
    first = table1(enriched, methods)
    first.figures = [tier_fig, cat_fig]
    sections = [methods_section(methods), first, table2(enriched), costs(enriched, methods),
                calls_per_part(enriched, methods), budget_section(enriched, methods),
                paired_section(enriched, methods), errors_section(enriched)]
    shown = [s for s in sections if s is not None]
    budgets = sorted({int(r.get("budget", 400)) for r in rows})
    backends = sorted({str(r.get("vlm", "heuristic")) for r in rows})
    intro = [f"{len(rows)} runs on {len({r['assembly'] for r in rows})} assemblies; methods: "
             f"{', '.join(methods)}; verifier budget: {', '.join(map(str, budgets))} calls; "
             f"proposer backend: {', '.join(backends)}; seeds: "
             f"{', '.join(sorted({str(r.get('seed', 0)) for r in rows}))}.",
             f"Crashed cases (counted as failures): {sum(1 for r in rows if r.get('error'))}."]
    title = "ZAP benchmark report"
    (out_dir / "report.md").write_text(_md(title, intro, shown), encoding="utf-8")
    (out_dir / "report.html").write_text(_html(title, intro, shown), encoding="utf-8")
    paths = {"md": out_dir / "report.md", "html": out_dir / "report.html"}
    for s in shown:
        for f in s.figures:
            (out_dir / f.file).write_bytes(f.png)
            paths[f.file.removesuffix(".png")] = out_dir / f.file
    return paths
