"""IDA, its ablations and the baselines on real geometry checked by the real verifier.

The assembly is a pegboard made with manifold3d: a base with two blind holes, two
pegs that fit them exactly, and a cover whose blind sockets take the pegs' tops.
The pegs must go in before the cover (with the cover on, a peg is blocked by the
base below and the cover above). The dossiers are written by hand from what a
parser would see, once truthful and once misleading (the cover looks like the
next structural part), so that the search has to recover from a wrong proposal.
"""

from __future__ import annotations

import json
from pathlib import Path

import manifold3d as mf
import numpy as np
import pytest
import trimesh

from zap.assembly import Assembly, Part
from zap.bench.geometry import geometry_summary
from zap.errors import ZapError
from zap.parser.schema import (
    Dossier,
    DossierSet,
    ImplicitManual,
    Interface,
    LikelyMate,
    PhysProp,
    Relations,
    SemSum,
)
from zap.pipeline.revalidate import revalidate
from zap.planner import PlanBudget, plan, read_plan, write_plan
from zap.verify import Verifier

MM = 1e-3
HOLES = [(-15 * MM, 0.0), (15 * MM, 0.0)]
DIRS = ("+x", "-x", "+y", "-y", "+z", "-z")


def _box(lo, hi) -> mf.Manifold:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return mf.Manifold.cube(tuple(hi - lo)).translate(tuple(lo))


def _cyl(r: float, z0: float, h: float, x: float, y: float) -> mf.Manifold:
    return mf.Manifold.cylinder(h, r, r, 24).translate((x, y, z0))


def _mesh(solid: mf.Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts))


def pegboard() -> Assembly:
    base = _box((-30 * MM, -20 * MM, 0), (30 * MM, 20 * MM, 10 * MM))
    cover = _box((-30 * MM, -20 * MM, 10 * MM), (30 * MM, 20 * MM, 18 * MM))
    for x, y in HOLES:
        base = base - _cyl(4 * MM, 4 * MM, 6 * MM + 1e-9, x, y)
        cover = cover - _cyl(4 * MM, 10 * MM - 1e-9, 6 * MM, x, y)
    solids = {"0": base, "1": _cyl(4 * MM, 4 * MM, 12 * MM, *HOLES[0]),
              "2": _cyl(4 * MM, 4 * MM, 12 * MM, *HOLES[1]), "3": cover}
    parts = {pid: Part(pid, _mesh(s), f"part {pid}") for pid, s in solids.items()}
    return Assembly("pegboard", parts, goal="put the cover on the pegged base")


def write_pegboard(folder: Path) -> Path:
    """The pegboard as an assembly folder (one OBJ per part and an assembly.json)."""
    for pid, part in pegboard().parts.items():
        part.mesh.export(folder / f"{pid}.obj")
    (folder / "assembly.json").write_text(json.dumps(
        {"name": "pegboard", "goal": "put the cover on the pegged base", "units": "m"}))
    return folder


def _dossier(pid: str, role: str, dims, volume: float, features: dict[str, str],
             group: int | None = None) -> Dossier:
    axes = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    return Dossier(
        part_id=pid,
        sem_sum=SemSum(name=f"{role} {pid}", role=role, colour="grey", material="plastic",
                       description=f"a {role}", assembly_role=f"the {role}"),
        phys_prop=PhysProp(obb_dims=dims, obb_axes=axes, aabb_dims=dims, centroid=(0, 0, 0),
                           volume=volume, mass_kg=volume * 1200, principal_axes=axes,
                           elongation=max(dims) / min(dims), duplicate_group=group),
        interfaces=[Interface(direction=d, feature=features.get(d, "none"),
                              size=0.008 if features.get(d) else 0.0, confidence=0.8)
                    for d in DIRS])


def truthful_dossiers() -> DossierSet:
    mates = [LikelyMate(a=p, a_direction="-z", b="0", b_direction="+z", kind="peg-blind_hole",
                        score=0.9) for p in ("1", "2")]
    mates += [LikelyMate(a=p, a_direction="+z", b="3", b_direction="-z", kind="peg-socket",
                         score=0.8) for p in ("1", "2")]
    ds = [_dossier("0", "base", (0.06, 0.04, 0.01), 2.3e-5, {"+z": "blind_hole", "-z": "flat"}),
          _dossier("1", "pin", (0.012, 0.008, 0.008), 6e-7, {"+z": "peg", "-z": "peg"}, 0),
          _dossier("2", "pin", (0.012, 0.008, 0.008), 6e-7, {"+z": "peg", "-z": "peg"}, 0),
          _dossier("3", "cover", (0.06, 0.04, 0.008), 1.8e-5, {"-z": "socket", "+z": "flat"})]
    return DossierSet(assembly="pegboard", goal="put the cover on the pegged base",
                      backend="heuristic", dossiers=ds, manual=ImplicitManual(
                          summary="a base, two pins, a cover",
                          relations=Relations(likely_mates=mates, duplicate_groups=[["1", "2"]],
                                              candidate_base="0")))


def misleading_dossiers() -> DossierSet:
    """The parser took the cover for a body panel stacked on the base, the pegs for nuts."""
    mates = [LikelyMate(a="3", a_direction="-z", b="0", b_direction="+z", kind="face-face",
                        score=0.95)]
    mates += [LikelyMate(a=p, a_direction="+z", b="3", b_direction="-z", kind="stud-socket",
                         score=0.5) for p in ("1", "2")]
    ds = [_dossier("0", "base", (0.06, 0.04, 0.01), 2.3e-5, {"+z": "flat"}),
          _dossier("1", "nut", (0.012, 0.008, 0.008), 6e-7, {"+z": "stud"}),
          _dossier("2", "nut", (0.012, 0.008, 0.008), 6e-7, {"+z": "stud"}),
          _dossier("3", "body", (0.06, 0.04, 0.008), 1.8e-5, {"-z": "flat"})]
    return DossierSet(assembly="pegboard", goal=None, backend="heuristic", dossiers=ds,
                      manual=ImplicitManual(summary="", relations=Relations(likely_mates=mates)))


@pytest.fixture(scope="module")
def board() -> Assembly:
    return pegboard()


@pytest.fixture(scope="module")
def verifier(board) -> Verifier:
    return Verifier(board)


def test_the_verifier_sees_the_precedence_this_file_relies_on(verifier) -> None:
    blocked = verifier.check("1", {"0", "3"}, base="0")
    # Down through the base would pass below the table, so the cover alone blocks the peg.
    assert blocked.reason == "blocked" and blocked.blockers == frozenset({"3"})
    assert verifier.check("1", {"0"}).feasible


def test_ida_plans_pegs_before_cover_and_the_plan_revalidates(board, verifier) -> None:
    result = plan(truthful_dossiers(), verifier)
    assert result.success and result.base_part == "0"
    assert result.order[-1] == "3"
    # one goal check for the cell, then one call per part
    assert result.stats["verifier_calls"] == 1 + 3 and result.stats["backtracks"] == 0
    assert [e["event"] for e in result.history.events if e["event"] in ("goal", "verify")][0] == "goal"
    check = revalidate(result, verifier, list(board.parts))
    assert check.valid and check.complete
    first = result.to_plan_json()["sequence"][0]
    assert np.isclose(np.linalg.norm(first["insert_direction"]), 1.0)
    assert first["insert_direction"][2] < -0.99  # the peg goes down into its hole
    assert "mate with placed part 0" in first["rationale"]


def test_a_wrong_proposal_is_undone_by_backjumping_to_the_blockers(verifier) -> None:
    full = plan(misleading_dossiers(), verifier, base="0")
    plain = plan(misleading_dossiers(), verifier, method="ida-paper", base="0")
    for r in (full, plain):
        assert r.success and r.order[-1] == "3", r.order
    jumps = [e for e in full.history.events if e["event"] == "backjump"]
    # The cover alone blocks a peg: out through the base it would pass below the table.
    assert jumps and jumps[0]["blockers"] == ["3"] and jumps[0]["part"] == "1"
    assert jumps[0]["to"] == 0 and jumps[0]["levels"] == 1  # straight back to the base
    dead = [e for e in plain.history.events if e["event"] == "dead_end"]
    assert dead and dead[0]["placed"] == ["0", "3"]  # chronological: both pegs tried first
    assert not any(e["event"] == "backjump" for e in plain.history.events)


def test_greedy_commits_to_its_first_idea(verifier) -> None:
    good = plan(truthful_dossiers(), verifier, method="greedy")
    bad = plan(misleading_dossiers(), verifier, method="greedy", base="0")
    assert good.success
    assert not bad.success and bad.failure.kind == "rejected"
    assert bad.failure.blockers == ["3"]


def test_random_and_asap_baselines_solve_it(board, verifier) -> None:
    for seed in range(3):
        r = plan(truthful_dossiers(), verifier, method="random", seed=seed, base="0")
        assert r.success and revalidate(r, verifier).valid
    asap = plan(truthful_dossiers(), verifier, method="asap-heur",
                geometry=geometry_summary(board))
    assert asap.success and asap.base_part == "0" and asap.order[-1] == "3"
    assert revalidate(asap, verifier).valid


def test_no_dossier_plans_from_ids_and_verdicts_alone(verifier) -> None:
    r = plan(truthful_dossiers(), verifier, method="no-dossier")
    assert r.success and revalidate(r, verifier).valid
    assert all(e.get("source") in (None, "no-dossier") for e in r.history.events)


def test_budget_exhaustion_is_a_failure(verifier) -> None:
    r = plan(misleading_dossiers(), verifier, base="0", budget=PlanBudget(verifier_calls=2))
    assert not r.success and r.failure.kind == "budget"
    assert r.failure.budget == "verifier_calls" and r.stats["verifier_calls"] == 2


def test_plan_json_contract_and_files(tmp_path, verifier) -> None:
    result = plan(truthful_dossiers(), verifier)
    plan_path, log_path = write_plan(result, tmp_path / "out")
    data = read_plan(plan_path)
    assert set(data) == {"format", "assembly", "method", "vlm", "vlm_fallback", "success", "base_part",
                         "orientation", "verifier_config", "sequence", "stats", "failure"}
    assert data["format"] == "zap.plan/2" and data["vlm"] == "heuristic"
    assert data["orientation"]["up"] == "+z" and data["orientation"]["rotation"][2] == [0, 0, 1]
    assert data["verifier_config"]["stability"] and data["verifier_config"]["friction"] == 0.5
    assert [s["step"] for s in data["sequence"]] == [1, 2, 3]
    assert sorted(s["part"] for s in data["sequence"]) == ["1", "2", "3"]
    for s in data["sequence"]:
        assert set(s) == {"step", "part", "insert_direction", "screw", "path", "grasp", "hold",
                          "rationale"}
        assert s["screw"] is None and len(s["path"]) >= 2
        assert set(s["grasp"]) == {"center", "closing_axis", "approach", "width"}
        assert s["hold"] == []
    assert {"verifier_calls", "proposer_calls", "backtracks", "wall_time_s",
            "tokens"} <= set(data["stats"])
    log = json.loads(log_path.read_text())
    kinds = {e["event"] for e in log["events"]}
    assert {"node", "proposal", "verify", "step", "end"} <= kinds
    verdicts = [e for e in log["events"] if e["event"] == "verify"]
    goals = [e for e in log["events"] if e["event"] == "goal"]  # one per cell entered
    assert len(verdicts) + len(goals) == data["stats"]["verifier_calls"] and len(goals) == 1
    assert all("scores" not in e and "blockers" in e for e in verdicts)


def test_bad_input_names_the_fix(verifier, tmp_path) -> None:
    with pytest.raises(ZapError, match="base part '9'"):
        plan(truthful_dossiers(), verifier, base="9")
    with pytest.raises(ZapError, match="unknown planning method"):
        plan(truthful_dossiers(), verifier, method="astar")
    with pytest.raises(ZapError, match="geometry summary"):
        plan(truthful_dossiers(), verifier, method="asap-heur")
    bad = tmp_path / "plan.json"
    bad.write_text('{"format": "other"}')
    with pytest.raises(ZapError, match="zap.plan/2"):
        read_plan(bad)
