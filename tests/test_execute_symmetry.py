"""A part's symmetries (zap.execute.symmetry) and what execution does with them.

An axle lying on the table with any roll is the same object in the same place; a pick
with a grasp fixed in the part's frame needs the roll in which the grasp comes from
above. ``make demo``'s 7 mm axle was registered with such a roll that the plan's grasp
pointed sideways, and no chain of set-downs could roll a lying rod: the pick failed.
"""

import numpy as np
import pytest
import trimesh

from zap.bench.suite import generate
from zap.execute.cell import CellConfig, assembly_pose, build_cell
from zap.execute.grasps import grasps_from_above
from zap.execute.regrasp import gripper_points, stable_poses
from zap.execute.steps import MotionPlanner
from zap.execute.symmetry import descriptions, symmetries


def _same_space(mesh: trimesh.Trimesh, a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance (m) from the part's vertices placed at ``a`` to its surface placed at ``b``."""
    placed = mesh.copy()
    placed.apply_transform(b)
    _, distance, _ = trimesh.proximity.closest_point(placed, trimesh.transform_points(mesh.vertices, a))
    return float(distance.max())


def test_a_round_rod_has_every_roll_a_box_three_half_turns_a_d_shaft_no_roll():
    rod = trimesh.creation.cylinder(radius=0.0035, height=0.12, sections=24)
    box = trimesh.creation.box((0.05, 0.03, 0.02))
    cutter = trimesh.creation.box((0.01, 0.02, 0.2))
    cutter.apply_translation((0.0030 + 0.005, 0.0, 0.0))  # a flat 0.5 mm deep on the +x side
    flat = trimesh.boolean.difference([rod, cutter], engine="manifold")
    assert len(symmetries(rod)) == 48  # 24 rolls, each with and without the flip end over end
    assert len(symmetries(box)) == 4
    shaft = symmetries(flat)
    axis = np.array([0.0, 0.0, 1.0])
    # the flat (0.5 mm deep, 2 % of 7 mm is 0.14 mm) is seen: no turn about the shaft's axis
    # but the identity, only the half turn end over end about the flat's normal
    assert len(shaft) == 2
    assert np.allclose(shaft[1][:3, :3] @ np.array([1.0, 0.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-6)
    assert not np.allclose(shaft[1][:3, :3] @ axis, axis)
    for s in symmetries(rod):
        assert np.allclose(s[:3, :3] @ axis, axis) or np.allclose(s[:3, :3] @ axis, -axis)


def test_the_demo_axle_lying_with_a_sideways_roll_is_picked_by_the_plan_grasp_from_above():
    assembly = generate("toy_vehicle", 4, seed=1, name="demo_toy_vehicle")
    axle = assembly.part("1").mesh
    cfg = CellConfig()
    asm_pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    cell = build_cell(assembly, asm_pose, "0", cfg, parts=["1"])
    lying = next(pose for _, yaw, pose in stable_poses(axle, np.array([0.45, -0.3, 0.0])) if yaw == 0.0)
    # the fingertips across the rod, from above
    grasp = grasps_from_above(axle, lying, lambda width: gripper_points(cell, width))[0]
    axis = np.asarray(axle.principal_inertia_vectors)[0]
    roll = trimesh.transformations.rotation_matrix(np.radians(75.0), axis, axle.center_mass)
    staged = lying @ roll  # the same rod in the same place, registered with another roll
    assert _same_space(axle, staged, lying) < 1e-4
    assert abs(float((staged[:3, :3] @ np.asarray(grasp.approach))[2])) < 0.3  # sideways as staged

    first = descriptions(axle, staged, grasp)[0]
    assert float((first[:3, :3] @ np.asarray(grasp.approach))[2]) < -0.95
    assert _same_space(axle, first, staged) < 1e-4

    planner = MotionPlanner(cell, cfg, asm_pose, {"1": axle}, set(), {"1": staged})
    picked = planner._pick("1", grasp, "step 1 pick")
    assert not isinstance(picked, str), picked
    held = planner.poses["1"]  # the description picked: the grasp from above
    assert float((held[:3, :3] @ np.asarray(grasp.approach))[2]) < -0.95
    assert _same_space(axle, held, staged) < 1e-4


def test_the_regrasp_graph_counts_a_rod_lying_on_any_facet_as_one_pose():
    rod = trimesh.creation.cylinder(radius=0.0035, height=0.12, sections=24)
    ups = {tuple(np.round(np.abs(pose[:3, :3].T @ [0.0, 0.0, 1.0]), 2))
           for _, _, pose in stable_poses(rod, np.zeros(3))}
    # lying (the axis horizontal) once, and on its end (the axis vertical)
    assert {u[2] for u in ups} == {0.0, 1.0}
    numbers = {n for n, _, _ in stable_poses(rod, np.zeros(3))}
    assert len(numbers) == 2


@pytest.mark.parametrize("deg", [15.0, 30.0])
def test_a_box_turned_by_a_non_symmetry_is_not_the_same_box(deg):
    box = trimesh.creation.box((0.05, 0.03, 0.02))
    turn = trimesh.transformations.rotation_matrix(np.radians(deg), [0.0, 0.0, 1.0])
    assert not any(np.allclose(s[:3, :3], turn[:3, :3], atol=1e-6) for s in symmetries(box))
