"""The benchmark runner: process pool and Ray engines, resume, crashes as failures, report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from zap.bench.report import summarise, write_report
from zap.bench.runner import Case, run_cases
from zap.bench.stats import budget_for_share, paired, psr_at, wilson

from .conftest import real_path

CASE_FN = "tests.bench_cases:contact_case"


def cases(names: list[str], methods: list[str]) -> list[Case]:
    return [Case(assembly=str(real_path(n)), method=m, seed=0, budget=400) for n in names
            for m in methods]


def lines(path: Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines()]


@pytest.mark.slow
@pytest.mark.real
def test_process_pool_runs_resumes_and_records_crashes(tmp_path: Path) -> None:
    results = tmp_path / "results.jsonl"
    first = run_cases(cases(["lamp", "drawer"], ["contact"]), results, engine="process",
                      workers=2, case_fn=CASE_FN, show_progress=False)
    assert [r["success"] for r in first] == [True, True]
    assert len(lines(results)) == 2
    # Rerun with one more assembly and a crashing method: only the new cases run.
    rows = run_cases(cases(["lamp", "drawer", "asap_beam"], ["contact", "crash"]), results,
                     engine="process", workers=2, case_fn=CASE_FN, show_progress=False)
    assert len(rows) == 6 and len(lines(results)) == 6
    crashed = [r for r in rows if r["method"] == "crash"]
    assert all(not r["success"] and "deliberate crash" in r["error"] for r in crashed)
    # A torn last line (crash mid-write) is ignored, not fatal.
    with results.open("a") as f:
        f.write('{"key": "torn')
    again = run_cases(cases(["lamp"], ["contact"]), results, engine="process",
                      case_fn=CASE_FN, show_progress=False)
    assert again[0]["success"]


@pytest.mark.slow
@pytest.mark.real
def test_ray_engine_gives_the_same_rows(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    rows = run_cases(cases(["lamp", "round_table"], ["contact"]), tmp_path / "r.jsonl",
                     engine="ray", workers=2, case_fn=CASE_FN, show_progress=False)
    assert {r["engine"] for r in rows} == {"ray"}
    assert [r["verifier_calls"] for r in rows] == [3, 2]


@pytest.mark.slow
@pytest.mark.real
def test_report_counts_every_case_and_writes_pictures(tmp_path: Path) -> None:
    rows = run_cases(cases(["lamp", "stool"], ["contact", "crash"]), tmp_path / "r.jsonl",
                     engine="serial", case_fn=CASE_FN, show_progress=False)
    summary = summarise([{**r, "tier": "simple"} for r in rows], "tier")
    assert summary[("crash", "simple")]["psr"] == 0.0
    assert summary[("contact", "simple")]["solved"] == 2
    paths = write_report(rows, tmp_path / "report")
    for name in ("psr_by_tier", "psr_by_category", "psr_vs_budget"):
        assert paths[name].read_bytes()[:4] == b"\x89PNG"
    page = paths["html"].read_text()
    assert "data:image/png;base64" in page and "crash" in page
    # Real HTML throughout: headings, tables and captioned figures, no markdown left in it.
    assert page.count("<figure>") == page.count("<figcaption>") == 3
    assert "<h1>ZAP benchmark report</h1>" in page and "<table>" in page
    assert "|---|" not in page and "\n# " not in page and "### " not in page
    md = paths["md"].read_text()
    assert "## Table 1" in md and "![" in md and "|---|" in md


def test_wilson_interval_is_sane() -> None:
    lo, hi = wilson(30, 30)
    assert hi == pytest.approx(1.0) and 0.85 < lo < 0.9
    assert wilson(0, 0) == (0.0, 0.0)


def test_psr_at_smaller_budgets_is_read_off_the_same_runs() -> None:
    rows = [{"method": "ida", "success": True, "verifier_calls": c} for c in (8, 15, 60)]
    rows.append({"method": "ida", "success": False, "verifier_calls": 400})
    # 4 cases: <=10 solves 1, <=20 solves 2, <=50 still 2, <=100 and <=400 solve 3
    assert [psr_at(rows, b) for b in (10, 20, 50, 100, 400)] == [25.0, 50.0, 50.0, 75.0, 75.0]
    assert budget_for_share(rows, 0.95) == 60 and budget_for_share(rows, 0.6) == 15
    assert budget_for_share(rows[3:]) is None


def test_paired_comparison_counts_discordant_pairs_and_tests_them_exactly() -> None:
    ref = [{"assembly": f"a{i}", "success": i < 12} for i in range(20)]
    other = [{"assembly": f"a{i}", "success": i < 2 or 12 <= i < 13} for i in range(20)]
    p = paired(other, ref)
    assert (p.pairs, p.both, p.only_a, p.only_b, p.neither) == (20, 2, 1, 10, 7)
    # exact two-sided binomial: P(X <= 1 or X >= 10 | n=11, 1/2) = 24/2048
    assert p.p_value == pytest.approx(24 / 2048)
    assert paired(ref, ref).p_value == 1.0


def test_calls_per_part_by_tier_are_over_solved_cases_and_perception_losses_counted() -> None:
    from zap.bench.report import calls_per_part

    rows = [{"assembly": "a", "method": "ida", "tier": "hard", "success": True,
             "verifier_calls": 40, "n_parts": 20},
            {"assembly": "b", "method": "ida", "tier": "hard", "success": True,
             "verifier_calls": 30, "n_parts": 10},
            {"assembly": "c", "method": "ida", "tier": "hard", "success": False,
             "verifier_calls": 400, "n_parts": 12},
            {"assembly": "d", "method": "ida", "tier": "simple", "success": False,
             "verifier_calls": 0, "n_parts": 4, "failure_kind": "perception"}]
    table = calls_per_part(rows, ["ida"]).table
    assert table.columns == ["method", "simple", "hard", "all", "perception failures"]
    # hard: 40/20 = 2.0 and 30/10 = 3.0 solved (the 400-call failure is not a cost figure)
    assert table.rows == [["ida", "-", "2.50 (2.90)", "2.50 (2.90)", "1"]]
