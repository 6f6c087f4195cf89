"""Procedural benchmark suite: seeded families of assemblies with real mechanical joints.

``generate(family, n_parts, seed)`` makes one assembly in memory,
``write_assembly`` writes it as a folder, ``build_suite`` writes the whole
150-assembly suite (ASAP-G's tier and category split) with ``suite.json``.
See ``docs/suite.md``.
"""

from zap.bench.suite.build import CELLS, TIERS, build_suite, generate, plan_suite, tier_of
from zap.bench.suite.checks import CheckResult, check_assembly, geometry_problems
from zap.bench.suite.families import FAMILIES, Family
from zap.bench.suite.io import write_assembly

__all__ = [
    "CELLS",
    "FAMILIES",
    "TIERS",
    "CheckResult",
    "Family",
    "build_suite",
    "check_assembly",
    "generate",
    "geometry_problems",
    "plan_suite",
    "tier_of",
    "write_assembly",
]
