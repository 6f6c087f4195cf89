"""Per-tier figures of a built suite, for the CLI summary and ``docs/suite.md``."""

from __future__ import annotations

from typing import Any

import numpy as np


def tier_summary(suite: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per tier: count, parts min/median/max, random-order success mean/max, build seconds."""
    out: dict[str, dict[str, Any]] = {}
    for e in suite.get("assemblies", []):
        row = out.setdefault(str(e["tier"]), {"parts": [], "random": [], "seconds": []})
        row["parts"].append(e["n_parts"])
        stats = e.get("statistics") or {}
        if stats.get("random_success") is not None:
            row["random"].append(stats["random_success"])
        if stats.get("build_seconds") is not None:
            row["seconds"].append(stats["build_seconds"])
    result = {}
    for tier, row in out.items():
        parts, rnd, sec = row["parts"], row["random"], row["seconds"]
        result[tier] = {
            "count": len(parts), "parts_min": min(parts), "parts_median": float(np.median(parts)),
            "parts_max": max(parts),
            "random_success_mean": float(np.mean(rnd)) if rnd else None,
            "random_success_max": float(np.max(rnd)) if rnd else None,
            "build_seconds_total": float(np.sum(sec)) if sec else None,
            "build_seconds_mean": float(np.mean(sec)) if sec else None,
        }
    return result
