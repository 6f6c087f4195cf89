"""The whole ``zap plan`` flow: observe -> parse -> plan -> re-validate -> write.

One function, used by the CLI and by the benchmark's :func:`zap.bench.cases.run_case`,
so both run exactly the same pipeline. Observations and dossiers can be cached in
a folder keyed by the meshes' content, because for a given assembly they do not
depend on the planning method.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from zap.assembly import Assembly
from zap.errors import ZapError, writable_folder
from zap.parser import parse
from zap.parser.schema import DOSSIERS_FORMAT, PARSER_REVISION, DossierSet
from zap.perception import OBSERVE_VERSION, ObservationSet, ObserveConfig, observe, read_registration
from zap.perception.registration_file import FILE as REGISTRATION_FILE
from zap.pipeline.gif import render_sequence_gif
from zap.pipeline.preflight import require_plannable
from zap.pipeline.revalidate import Revalidation, revalidate
from zap.planner import GeometrySummary, Method, PlanBudget, PlanResult, get_method, plan, write_plan
from zap.verify import Verifier, VerifierConfig
from zap.vlm import Backend, get_backend


@dataclass
class FlowOutputs:
    result: PlanResult
    revalidation: Revalidation
    files: dict[str, Path] = field(default_factory=dict)
    verifier_stats: dict[str, Any] = field(default_factory=dict)
    vlm_totals: dict[str, Any] = field(default_factory=dict)  # model calls, tokens, cost


class PerceptionFailure(ZapError):
    """Perception cannot drive this run: an instance matches no twin part, or a twin part was
    not observed. The run fails (the benchmark records it); nothing is patched from ground truth."""


def _stamp(digest: str) -> str:
    """What ``mesh_digest.txt`` holds: the meshes' digest and the version that observed them."""
    return f"{digest} observe-v{OBSERVE_VERSION}"


def _cached(obs_dir: Path, digest: str) -> bool:
    marker = obs_dir / "mesh_digest.txt"
    return (obs_dir / "observations.json").exists() and (obs_dir / REGISTRATION_FILE).exists() \
        and marker.exists() and marker.read_text().strip() == _stamp(digest)


def check_registration(obs_dir: Path, name: str) -> None:
    """Raise :class:`PerceptionFailure` unless every instance is a twin part and every part was seen."""
    record = read_registration(obs_dir)
    if record.failures():
        raise PerceptionFailure(f"perception failed on '{name}': {record.failure_summary()}",
                                path=obs_dir / REGISTRATION_FILE,
                                fix="the file lists every instance; lay the parts apart on the "
                                    "table, remove foreign objects and observe again")


def observations(assembly: Assembly, obs_dir: Path, progress: bool = False,
                 config: ObserveConfig | None = None) -> ObservationSet:
    """Observe once per folder and always read the views back from disk.

    Reading back makes a cached run and a fresh one see identical (quantised)
    data. Observing into a temporary sibling and renaming it makes concurrent
    benchmark workers on the same assembly safe: the first rename wins.
    """
    digest = assembly.mesh_digest()
    if not _cached(obs_dir, digest):
        tmp = obs_dir.with_name(f"{obs_dir.name}.tmp-{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        try:
            observe(assembly, tmp, config, progress=progress)
            (tmp / "mesh_digest.txt").write_text(_stamp(digest) + "\n")
        except BaseException:  # Ctrl-C or a failure: leave no half-written folder behind
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        if obs_dir.exists() and not _cached(obs_dir, digest):
            shutil.rmtree(obs_dir)
        try:
            os.rename(tmp, obs_dir)
        except OSError:  # another worker renamed its copy first
            shutil.rmtree(tmp, ignore_errors=True)
    return ObservationSet.load(obs_dir)


def dossiers_for(obs_dir: Path, obs: ObservationSet, backend: Any, images: bool,
                 with_dossiers: bool = True, progress: bool = False) -> DossierSet:
    """Parse, or reuse the dossiers cached next to these observations for this backend."""
    name = "".join(c if c.isalnum() else "_" for c in backend.spec)
    digest = (obs_dir / "mesh_digest.txt").read_text().strip()[:12]
    kind = ("img" if images else "noimg") if with_dossiers else "ids"
    # dossiers of an older format, or parsed by an older parser revision, are parsed again
    version = DOSSIERS_FORMAT.rsplit("/", 1)[-1]
    cache = obs_dir / f"dossiers-v{version}r{PARSER_REVISION}-{name}-{kind}-{digest}.json"
    if cache.exists():
        return DossierSet.model_validate_json(cache.read_text())
    calls_before = backend.log.calls
    dossiers = parse(obs, backend=backend, images=images, dossiers=with_dossiers,
                     progress=progress)
    if backend.log.failure_summary(calls_before) is not None:
        return dossiers  # partly heuristic answers: the next run should ask the model again
    tmp = cache.with_name(f"{cache.name}.tmp-{os.getpid()}")
    tmp.write_text(dossiers.model_dump_json(indent=1))
    os.replace(tmp, cache)
    return dossiers


def plan_assembly(assembly: Assembly, out_dir: str | Path | None, *, method: str | Method = "ida",
                  vlm: str | Backend = "heuristic", budget: PlanBudget | None = None,
                  base: str | None = None, seed: int = 0, obs_dir: str | Path | None = None,
                  gif: bool = True, progress: bool = False,
                  vlm_cache: str | Path | None = None,
                  switches: dict[str, Any] | None = None,
                  geometry: GeometrySummary | None = None,
                  observe_config: ObserveConfig | None = None,
                  verifier_config: VerifierConfig | None = None,
                  verifier_cache_dir: str | Path | None = None,
                  preflight: bool = True, started: float | None = None) -> FlowOutputs:
    """Run the flow for one assembly; ``out_dir=None`` writes nothing but the caches.

    The parts are those perception registered (``registration.json``); an instance
    without a twin part or a twin part unobserved fails the run with
    :class:`PerceptionFailure` before anything is parsed.

    The assembly is validated first and refused (``ZapError``) where ``zap validate``
    rejects it; ``preflight=False`` skips that for callers that did it already
    (before building ``geometry``) or whose assemblies were validated when built.
    ``vlm`` is a spec or a ready backend (built with the user's timeout and retries).
    ``budget.wall_time_s`` bounds the whole run from ``started`` (``time.monotonic()``,
    default now) on, model calls included: each request's timeout is cut to what is left.
    ``method`` is a registered name or a :class:`~zap.planner.Method`; its parse options
    (images, dossiers) decide what the parser is asked for. ``switches`` overrides its
    search options (backjump, memo, dead_end_check). ``geometry`` is the mesh summary a
    method that ``needs_geometry`` plans from (:func:`zap.bench.geometry.geometry_summary`).
    ``verifier_config`` is the twin's configuration (default: every physical check on).
    """
    spec = get_method(method)
    if switches:
        spec = spec.with_switches(**switches)
    budget = budget or PlanBudget()
    started = time.monotonic() if started is None else started
    deadline = None if budget.wall_time_s is None else started + budget.wall_time_s
    if preflight:
        require_plannable(assembly)
    out = writable_folder(out_dir) if out_dir is not None else None
    if obs_dir is None:
        if out is None:
            raise ZapError("plan_assembly needs out_dir or obs_dir", fix="pass one of them")
        obs_dir = out / "observations"
    obs_path = Path(obs_dir)
    writable_folder(obs_path.parent, "--obs")
    backend = vlm if isinstance(vlm, Backend) else get_backend(vlm, cache=vlm_cache)
    backend.deadline = deadline
    calls_before = backend.log.calls
    obs = observations(assembly, obs_path, progress, observe_config)
    check_registration(obs_path, assembly.name)
    dossiers = dossiers_for(obs_path, obs, backend, spec.images, spec.dossiers, progress)
    missing = sorted(set(assembly.parts) - set(dossiers.part_ids)
                     - {d.part_id for d in dossiers.dossiers})
    if missing:
        raise ZapError(f"perception did not find parts {missing} of '{assembly.name}'",
                       path=obs_path, fix="increase the staging spacing and observe again")
    verifier = Verifier(assembly, config=verifier_config, cache_dir=verifier_cache_dir)
    sheet = obs_path / "contact_sheet.png"
    shown = [sheet.read_bytes()] if spec.images and sheet.exists() else []
    result = plan(dossiers, verifier, method=spec, budget=budget, base=base, seed=seed,
                  geometry=geometry, vlm=backend, images=shown, deadline=deadline)
    result.vlm_fallback = backend.log.failure_summary(calls_before)
    if result.failure is not None and result.vlm_fallback is not None:
        fb = result.vlm_fallback
        result.failure = replace(result.failure, reason=(
            f"{result.failure.reason}; {fb['failed_calls']} of {fb['calls']} model calls failed "
            f"(first: {fb['first_error']})"))
    check = revalidate(result, verifier, list(assembly.parts)) if result.success else Revalidation()
    verifier.save()
    outputs = FlowOutputs(result, check, verifier_stats=dict(verifier.stats),
                          vlm_totals=backend.log.totals())
    result.settings["revalidation"] = check.to_json()
    result.settings["verifier_stats"] = outputs.verifier_stats
    if verifier.warnings:  # open meshes the loader could not repair: blocked verdicts may be false
        result.settings["verifier_warnings"] = verifier.warnings
    if out is not None:
        try:
            _write_outputs(out, outputs, dossiers, assembly, gif)
        except OSError as exc:
            raise ZapError(f"cannot write the outputs ({exc.strerror or exc})", path=out,
                           fix="free disk space or choose a writable --out folder") from None
    return outputs


def _write_outputs(out: Path, outputs: FlowOutputs, dossiers: DossierSet, assembly: Assembly,
                   gif: bool) -> None:
    result = outputs.result
    plan_path, log_path = write_plan(result, out)
    outputs.files.update(plan=plan_path, search_log=log_path)
    dossier_path = out / "dossiers.json"
    dossier_path.write_text(dossiers.model_dump_json(indent=1))
    outputs.files["dossiers"] = dossier_path
    if gif:
        outputs.files["gif"] = render_sequence_gif(assembly, result.to_plan_json(),
                                                   out / "sequence.gif")
    (out / "revalidation.json").write_text(json.dumps(outputs.revalidation.to_json(), indent=1))
    outputs.files["revalidation"] = out / "revalidation.json"
