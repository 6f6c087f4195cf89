"""The twin on CAD-like parts: shells the loader merged give the verdicts of the clean part, and an
open mesh never turns a free insertion into a silent 'blocked'."""

from __future__ import annotations

from pathlib import Path

import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from zap.assembly import Assembly, Part, load_assembly
from zap.assembly.repair import repair_part
from zap.assembly.solid import from_manifold, to_manifold
from zap.bench.suite import generate, write_assembly
from zap.bench.suite.cadexport import overlapping_shells, write_cad_export
from zap.verify import Verifier, VerifierConfig

#: Small suite assemblies whose parts are axis-aligned and joint-rich (pegs, dowels, shafts).
CASES = [("dowel_plates", 3, 0), ("table", 4, 1), ("shaft_stack", 3, 2), ("toy_vehicle", 4, 0)]



@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch) -> None:
    """Repairs and relations go to a fresh cache folder, never the user's."""
    monkeypatch.setenv("ZAP_CACHE_DIR", str(tmp_path_factory.mktemp("zap-cache")))

def verdicts(assembly: Assembly, cache: Path) -> dict:
    """Every part against all the others and against each other part alone.

    Every check but the grasp's: grasps are sampled on the surface, so a re-triangulated
    mesh (the merged shells) gets other candidates, and a part with few clear grasps (a
    dowel plate between its pins) can flip. The contact, table and stability checks are
    deterministic in the geometry and must agree."""
    verifier = Verifier(assembly, VerifierConfig(grasp=False), cache_dir=cache)
    out = {}
    for part in assembly.ids:
        others = [p for p in assembly.ids if p != part]
        for placed in [others, *([p] for p in others)]:
            v = verifier.check(part, placed)
            out[part, tuple(placed)] = (v.feasible, v.reason, tuple(sorted(v.blockers)))
    return out


@settings(max_examples=4, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(case=st.sampled_from(CASES), pick=st.integers(0, 29), count=st.integers(2, 9),
       overlap=st.floats(0.05, 0.6))
def test_part_cut_into_overlapping_shells_gives_the_clean_verdicts(tmp_path_factory, case, pick, count,
                                                                  overlap) -> None:
    root = tmp_path_factory.mktemp("shells")
    clean = load_assembly(write_assembly(generate(*case), root / "clean"))
    part = clean.ids[pick % len(clean)]
    shells = overlapping_shells(clean.parts[part].mesh, count, overlap)
    assert len(shells) >= 2
    product = write_cad_export(clean, root / "export.obj", {part: count})
    cut = load_assembly(product)
    assert cut.ids == clean.ids
    assert cut.parts[part].repair is not None and cut.parts[part].repair.code == "shells-merged"
    assert cut.parts[part].volume == pytest.approx(clean.parts[part].volume, rel=1e-6)
    assert verdicts(cut, root / "cache") == verdicts(clean, root / "cache")


def test_open_mesh_blocking_a_free_insertion_names_the_part(tmp_path: Path) -> None:
    """A lid in a tray that also holds a stray open sheet above the lid (a leftover face, no volume).

    The lid lifts out freely; with the sheet it reads blocked, and the verdict
    names the open part. The loader would have dropped the sheet (and said so). The
    blocking relation is what is tested, so the twin is geometric here (the 100 mm lid
    sunk in its tray has no grasp for an 85 mm gripper: physics would say no_grasp).
    """
    geometric = VerifierConfig().geometry_only()
    outer = box_mesh((0.12, 0.12, 0.04), (0, 0, 0.02))
    pocket = box_mesh((0.1, 0.1, 0.04), (0, 0, 0.03))
    tray = from_manifold(to_manifold(outer) - to_manifold(pocket))
    lid = box_mesh((0.1, 0.1, 0.02), (0, 0, 0.02))
    sheet = trimesh.Trimesh([[-0.03, -0.03, 0.05], [0.03, -0.03, 0.05], [0.03, 0.03, 0.05],
                             [-0.03, 0.03, 0.05]], [[0, 2, 1], [0, 3, 2]])  # facing down

    def assembly(tray_mesh: trimesh.Trimesh) -> Assembly:
        return Assembly("tray", {"0": Part("0", tray_mesh, "tray"), "1": Part("1", lid, "lid")})

    free = Verifier(assembly(tray), geometric, cache_dir=tmp_path).check("1", ["0"])
    assert free.feasible and free.insert_direction == (0.0, 0.0, -1.0) and not free.warnings
    verifier = Verifier(assembly(trimesh.util.concatenate([tray, sheet])), geometric,
                        cache_dir=tmp_path)
    assert verifier.open_parts == {"0"} and verifier.warnings[0].startswith("part 0: mesh is open")
    verdict = verifier.check("1", ["0"])
    assert not verdict.feasible and verdict.reason == "blocked" and verdict.blockers == {"0"}
    assert len(verdict.warnings) == 1 and "open mesh in part 0" in verdict.warnings[0]
    assert verdict.to_json()["warnings"] == list(verdict.warnings)
    repaired, record = repair_part(trimesh.util.concatenate([tray, sheet]), verifier.penetration_tolerance)
    assert record.dropped == 1 and repaired.volume == pytest.approx(tray.volume, rel=1e-9)


def box_mesh(size: tuple[float, float, float], at: tuple[float, float, float]) -> trimesh.Trimesh:
    mesh = trimesh.creation.box(size)
    mesh.apply_translation(at)
    return mesh
