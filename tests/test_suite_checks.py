"""The validity checks accept generated assemblies and reject deliberately broken ones."""

from __future__ import annotations

import numpy as np
import pytest

from zap.bench.suite import check_assembly, generate, geometry_problems
from zap.bench.suite.csg import cylinder
from zap.bench.suite.design import Design


@pytest.fixture(scope="module")
def plates():
    return generate("dowel_plates", 4, seed=3)


def _moved(assembly, pid, offset):
    copy = generate(assembly.metadata["family"], len(assembly), assembly.metadata["seed"])
    copy.parts[pid].mesh.apply_translation(offset)
    return copy


def _pin(assembly):
    return next(p for p, t in assembly.metadata["ground_truth"].items() if t["role"] == "pin")


def test_generated_assembly_passes_geometry(plates):
    assert geometry_problems(plates) == []


def test_interpenetration_is_rejected(plates):
    pid = _pin(plates)
    broken = _moved(plates, pid, (0.0015, 0.0, 0.0))  # 1.5 mm sideways into the hole wall
    assert any("interpenetrate" in p for p in geometry_problems(broken))


def test_detached_mate_is_rejected(plates):
    pid = _pin(plates)
    broken = _moved(plates, pid, (0.0, 0.0, 0.3))  # lifted far above the stack
    problems = geometry_problems(broken)
    assert any("does not touch" in p for p in problems)
    assert any("not connected" in p for p in problems)


def test_undeclared_contact_is_rejected(plates):
    broken = generate("dowel_plates", 4, seed=3)
    broken.metadata["mates"] = broken.metadata["mates"][1:]
    assert any("not a declared mate" in p for p in geometry_problems(broken))


def test_open_mesh_is_rejected(plates):
    broken = generate("dowel_plates", 4, seed=3)
    mesh = broken.parts[_pin(broken)].mesh
    mesh.update_faces(np.arange(len(mesh.faces)) > 0)
    assert any("not a closed solid" in p for p in geometry_problems(broken))


@pytest.mark.slow
def test_trapped_ring_is_unsolvable(tmp_path):
    """A ring between the two end discs of a dumbbell can never be put there.

    12-sided: the verifier's screw search on the ring's zero-clearance bore takes 1.5 s
    with 12 sides and 40 s with the suite's 24 (both find it unsolvable)."""
    d = Design("test", "other", "put the ring on the dumbbell")
    bar = (cylinder(5.0, (0, 0, 0), 60.0, segments=12) + cylinder(20.0, (0, 0, -8.0), 8.0, segments=12)
           + cylinder(20.0, (0, 0, 60.0), 8.0, segments=12))
    ring = cylinder(12.0, (0, 0, 20.0), 10.0, segments=12) - cylinder(5.0, (0, 0, 20.0), 10.0, segments=12)
    d.mate(d.add(bar, "dumbbell", "base"), d.add(ring, "ring", "ring"))
    result = check_assembly(d.finish("trapped", 0), None, 0, cache_dir=str(tmp_path))
    assert geometry_problems(d.finish("trapped", 0)) == []
    assert not result.ok and "no feasible assembly sequence" in result.problems[0]


@pytest.mark.slow
def test_solvable_threaded_assembly_and_random_orders(tmp_path):
    a = generate("shaft_stack", 4, seed=2)
    result = check_assembly(a, "simple", 0, cache_dir=str(tmp_path))
    assert result.ok, result.problems
    assert result.sequence[0] == a.base_part and sorted(result.sequence) == sorted(a.ids)
    assert 0.0 <= result.random_success < 1.0  # the nut must follow the items it retains


def test_too_easy_for_its_tier_is_rejected(tmp_path):
    """Legs screwed into a top in any order: fine as Simple, too easy to count as Medium."""
    table = generate("table", 5, seed=4)
    assert check_assembly(table, "simple", 0, cache_dir=str(tmp_path)).ok
    hard = check_assembly(table, "medium", 0, cache_dir=str(tmp_path))
    assert hard.random_success >= 0.5 and any("too easy" in p for p in hard.problems)
