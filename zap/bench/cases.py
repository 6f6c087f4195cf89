"""One benchmark case -> one result row: the function the benchmark runner calls per case.

``run_case`` is a pure function of its :class:`~zap.bench.runner.Case` (assembly,
method, seed, budget, vlm, options), so it can run in a process pool or as a Ray
task. Observations and dossiers are cached per assembly (content keyed) under
``options["obs_cache_dir"]``, ``$ZAP_OBS_CACHE`` or ``.zap-cache/obs``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from zap.assembly import Assembly, load_assembly
from zap.bench.geometry import geometry_for
from zap.bench.runner import Case
from zap.perception import DepthNoise, ObserveConfig, RenderConfig
from zap.pipeline.flow import PerceptionFailure, plan_assembly
from zap.planner import PlanBudget
from zap.verify import VerifierConfig
from zap.vlm import DEFAULT_RETRIES, DEFAULT_TIMEOUT_S, get_backend

DEFAULT_OBS_CACHE = ".zap-cache/obs"
#: options a case may carry besides the obs cache (anything else is refused)
CASE_OPTIONS = ("obs_cache_dir", "base", "proposer_calls", "wall_time_s", "vlm_cache",
                "backjump", "memo", "dead_end_check", "clean_depth", "vlm_cache_mode", "vlm_timeout",
                "vlm_retries", "api_key_env", "verifier", "verifier_cache_dir")


def observe_config(clean_depth: bool) -> ObserveConfig:
    """The benchmark observes as a real cell does: D435-like depth noise on (several frames per
    camera, filtered) unless ``clean_depth``."""
    return ObserveConfig(render=RenderConfig(noise=None if clean_depth else DepthNoise()))


def obs_folder(cache_root: Path, assembly: Assembly, clean_depth: bool) -> Path:
    """An assembly's folder in an observation cache: keyed by its meshes' content and by the
    depth model, so noise-on and noise-off observations of one assembly never share a folder."""
    return cache_root / f"{assembly.name}-{assembly.mesh_digest()[:12]}{'-clean' if clean_depth else '-d435'}"


def run_case(case: Case) -> dict[str, Any]:
    """Plan one assembly with one method; return the row (never writes outside the cache)."""
    options = dict(case.options)
    unknown = sorted(set(options) - set(CASE_OPTIONS))
    if unknown:
        raise ValueError(f"unknown case options {unknown}; known: {', '.join(CASE_OPTIONS)}")
    assembly = load_assembly(case.assembly)
    cache_root = Path(options.get("obs_cache_dir") or os.environ.get("ZAP_OBS_CACHE")
                      or DEFAULT_OBS_CACHE)
    clean = bool(options.get("clean_depth", False))
    obs_dir = obs_folder(cache_root, assembly, clean)
    budget = PlanBudget(verifier_calls=case.budget,
                        proposer_calls=options.get("proposer_calls"),
                        wall_time_s=options.get("wall_time_s"))
    switches = {k: options[k] for k in ("backjump", "memo", "dead_end_check") if k in options}
    backend = get_backend(case.vlm, cache=options.get("vlm_cache"),
                          cache_mode=options.get("vlm_cache_mode"),
                          timeout=options.get("vlm_timeout", DEFAULT_TIMEOUT_S),
                          max_retries=options.get("vlm_retries", DEFAULT_RETRIES),
                          api_key=os.environ.get(options["api_key_env"])
                          if options.get("api_key_env") else None)
    try:
        # Suite assemblies were validated when the suite was built: no preflight per case.
        out = plan_assembly(assembly, None, method=case.method, vlm=backend, budget=budget,
                            base=options.get("base"), seed=int(case.seed), obs_dir=obs_dir,
                            gif=False, switches=switches, preflight=False,
                            verifier_config=VerifierConfig(**options.get("verifier", {})),
                            verifier_cache_dir=options.get("verifier_cache_dir"),
                            geometry=geometry_for(case.method, assembly),
                            observe_config=observe_config(clean))
    except PerceptionFailure as exc:  # a failure of the run, recorded like a planner failure
        return {"assembly_name": assembly.name, "n_parts": len(assembly), "success": False,
                "planner_success": False, "revalidated": False, "verifier_calls": 0,
                "proposer_calls": 0, "backtracks": 0, "wall_time_s": 0.0, "tokens": 0, "nodes": 0,
                "vlm_fallbacks": 0, "base_part": None, "order": [], "failure_kind": "perception",
                "failure": str(exc)}
    r = out.result
    revalidated = out.revalidation.solved
    return {
        # Solved means a complete plan that a fresh step-by-step verification accepts.
        "assembly_name": assembly.name, "n_parts": len(assembly),
        "success": bool(r.success and revalidated), "planner_success": r.success,
        "revalidated": revalidated,
        "verifier_calls": r.stats["verifier_calls"], "proposer_calls": r.stats["proposer_calls"],
        "backtracks": r.stats["backtracks"], "wall_time_s": r.stats["wall_time_s"],
        "tokens": r.stats["tokens"], "nodes": r.stats["nodes"],
        "vlm_fallbacks": r.stats.get("vlm_fallbacks", 0), "base_part": r.base_part,
        "order": r.order if r.success else [],
        "failure_kind": None if r.failure is None else r.failure.kind.value,
        "failure": None if r.failure is None else r.failure.reason,
        # The verifier's full configuration (physics switches included) and the cell
        # orientation the plan took, so geometry-only and physical rows never mix.
        "verifier_config": r.verifier_config,
        "orientation": (r.orientation or {}).get("up"),
        # what the model calls of this case cost (parse + propose; 0 offline, None unpriced)
        "vlm_calls": out.vlm_totals.get("calls", 0), "vlm_cached": out.vlm_totals.get("cached", 0),
        "vlm_input_tokens": out.vlm_totals.get("input_tokens", 0),
        "vlm_output_tokens": out.vlm_totals.get("output_tokens", 0),
        "vlm_cost_usd": out.vlm_totals.get("cost_usd"),
    }
