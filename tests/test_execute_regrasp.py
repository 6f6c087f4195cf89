"""Regrasp through stable poses (zap.execute.regrasp): the shortest chain of set-downs.

A block staged upside down, whose plan grasp comes from above in the assembly, must be
turned over (it has a pocket in its top: a plain box upside down is the same box, which
execution sees through its symmetries, tests/test_execute_symmetry.py): a grasp that can
set it down on the table turns it about a horizontal line, and no grasp free on both the
upside-down and the upright block does that by half a turn, so it goes through two
set-downs (on its side, then upright). The real lamp base, staged upright while the plan
grips it from its underside, is set down on its side.
"""

import json
from functools import partial

import numpy as np
import pytest

from tests.execute_kit import plan_from_order, plan_with_grasps, registration_from_staging, write_blocks
from zap.assembly import contact_graph, load_assembly
from zap.cli.main import main
from zap.execute.cell import CellConfig, assembly_pose, build_cell
from zap.execute.grasps import Grasp
from zap.execute.plan_input import read_plan
from zap.execute.regrasp import find_chain, gripper_points
from zap.execute.run import execute
from zap.execute.steps import MotionPlanner, StepMotions


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ZAP_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))


def _flip_block(obs_in, obs_out, part="1", center=(-0.05, 0.0, 0.035)):
    """registration.json with ``part`` turned upside down about its centre."""
    obs_out.mkdir(exist_ok=True)
    reg = json.loads((obs_in / "registration.json").read_text())
    for inst in reg["instances"]:
        if inst["part"] == part:
            flip = np.diag([1.0, -1.0, -1.0, 1.0])
            flip[:3, 3] = np.asarray(center) - flip[:3, :3] @ np.asarray(center)
            inst["pose"] = (np.asarray(inst["pose"]) @ flip).tolist()
    (obs_out / "registration.json").write_text(json.dumps(reg))
    return obs_out


@pytest.fixture(scope="module")
def flipped(tmp_path_factory):
    root = tmp_path_factory.mktemp("flipped")
    assembly = load_assembly(write_blocks(root / "asm", notched=True))
    plan = plan_with_grasps(plan_from_order(assembly, ["0", "1", "2"]), assembly)
    (root / "plan.json").write_text(json.dumps(plan))
    registration_from_staging(assembly, root / "observations")
    _flip_block(root / "observations", root / "flipped")
    return root, assembly


def test_one_set_down_cannot_turn_the_block_over_two_can(flipped):
    root, assembly = flipped
    plan = read_plan(root / "plan.json")
    cfg = CellConfig()
    from zap.execute.plan_input import read_staging

    staged = cfg.staging @ read_staging(root / "flipped")["1"]
    asm_pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    cell = build_cell(assembly, asm_pose, "0", cfg)
    planner = MotionPlanner(cell, cfg, asm_pose, {p: assembly.part(p).mesh for p in assembly.ids}, set(),
                            {"0": asm_pose, "1": staged})
    graph = planner.regrasp_graph("1", plan.steps[0].grasp)
    assert not graph.free(0, plan.steps[0].grasp)  # from below: the fingers in the table
    assert graph.shortest_chain(max_set_downs=1) is None
    chain = graph.shortest_chain()
    assert chain is not None and len(chain) == 2
    # the block's z axis: horizontal after the first set-down, up after the second
    assert abs(graph.nodes[chain[0][1]][2, 2]) < 0.1 and graph.nodes[chain[1][1]][2, 2] > 0.99


def test_a_block_staged_upside_down_is_executed_through_two_set_downs(flipped):
    root, _ = flipped
    assert main(["execute", str(root / "plan.json"), "--assembly", str(root / "asm"), "--out",
                 str(root / "out"), "--obs", str(root / "flipped")]) == 0
    step = json.loads((root / "out" / "execution.json").read_text())["steps"][0]
    downs = step["set_downs"]
    assert len(downs) == 2 and "set down 2 time(s)" in step["regrasps"][0]
    side, upright = (np.asarray(d["part_pose"]) for d in downs)
    assert abs(side[2, 2]) < 0.1 and upright[2, 2] > 0.99
    labels = [seg["label"] for seg in step["segments"]]
    assert sum("set-down release" in x for x in labels) == 2
    # each set-down leaves the block where the next pick finds it
    releases = [k for k, x in enumerate(labels) if "set-down release" in x]
    carried = [step["segments"][k - 1] for k in releases]  # the lowering, part in hand
    assert all(seg["carried"] == "1" for seg in carried)
    assert main(["rehearse", str(root / "out"), "--no-video"]) == 0
    report = json.loads((root / "out" / "rehearsal.json").read_text())
    assert report["clean"] and report["steps"][0]["unexpected_contacts"] == {}


def test_a_grasp_into_the_table_is_caught_when_no_regrasp_is_in_reach(flipped):
    root, assembly = flipped
    cfg = CellConfig(regrasp_xy=(1.1, 0.65))  # on the table, out of the arm's reach
    run = execute(assembly, read_plan(root / "plan.json"), root / "flipped", cfg)
    failure = run.steps[0].failure
    assert not run.success and "collides at the pick" in failure and "table" in failure
    assert "no regrasp through stable poses works" in failure


@pytest.mark.real
@pytest.mark.slow
def test_the_lamp_base_staged_upright_is_regrasped_for_a_grasp_from_its_underside(real_dir, monkeypatch):
    """The grasp `zap plan lamp --base 2` gives the lamp base (screwed on last, the hood
    upside down on the fixture): across its 84.7 mm foot, approaching along its +z, i.e.
    from under the base as it stands in the staging area."""
    monkeypatch.delenv("ZAP_CACHE_DIR")  # the base's CoACD pieces, cached across runs
    from zap.perception.staging import stage

    assembly = load_assembly(real_dir / "lamp")
    cfg = CellConfig()
    staged = cfg.staging @ next(p.transform for p in stage(assembly).parts if p.id == "0")
    assert staged[2, 2] > 0.99  # staged upright
    plan_grasp = Grasp((0.0, 0.004, 0.001), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.0847)
    asm_pose = assembly_pose(assembly, "2", np.diag([1.0, -1.0, -1.0]), 0.0, cfg)
    cell = build_cell(assembly, asm_pose, "2", cfg, parts=["0"])
    mates = {frozenset((c.a, c.b)) for c in contact_graph(assembly).pairs}
    planner = MotionPlanner(cell, cfg, asm_pose, {"0": assembly.part("0").mesh}, mates, {"0": staged})
    why = planner._pick("0", plan_grasp, "pick")
    assert isinstance(why, str) and "table" in why
    motions = StepMotions(1, "0", plan_grasp, ())
    segs = planner._regrasp("0", plan_grasp, "step 1", why, motions)
    assert motions.set_downs and len(motions.set_downs) <= 2
    # picked first from above (its neck), last by the plan's grasp where it lies then
    assert np.asarray(staged[:3, :3] @ motions.pick_grasp.approach)[2] < -0.5
    last = motions.set_downs[-1].part_pose
    assert planner.poses["0"] is last or np.allclose(planner.poses["0"], last)
    assert (last[:3, :3] @ np.asarray(plan_grasp.approach))[2] < 0.3
    assert segs[-1].label.endswith("pick after regrasp lift") and segs[-1].carry.part == "0"



def test_a_cap_screw_staged_on_its_head_is_laid_down_and_stood_on_its_foot():
    """The suite's 004_factory (housing_cover, 3 parts, its seed): the 10 mm cap screw is
    staged standing on its head, and the plan's grasp comes from above the head as
    assembled. Turning it over takes a set-down lying, which needs a grasp slanted steeply
    at the standing screw (near its top) and gently at the lying one, its fingertips clear
    of the table: slanted by 45 deg (the only tilt before), the 22 mm wide fingertips reach
    8 mm below their contacts, into the table beside a 10 mm screw lying down, and no chain
    was found."""
    from zap.bench.suite.build import generate
    from zap.execute.grasps import grasps_from_above
    from zap.perception.staging import stage

    assembly = generate("housing_cover", 3, 1818006483)
    screw = assembly.part("1").mesh
    cfg = CellConfig()
    staged = cfg.staging @ next(p.transform for p in stage(assembly).parts if p.id == "1")
    asm_pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    cell = build_cell(assembly, asm_pose, "0", cfg, parts=["1"])
    planner = MotionPlanner(cell, cfg, asm_pose, {"1": screw}, set(), {"1": staged})
    hull = partial(gripper_points, planner.cell)
    plan_grasp = grasps_from_above(screw, np.eye(4), hull)[0]  # straight down on the assembled head
    graph = planner.regrasp_graph("1", plan_grasp)
    assert not graph.free(0, plan_grasp)  # from under the staged screw: into the table
    found = find_chain(graph, lambda chain: planner._carry_out("1", plan_grasp, chain, "step 1"))
    assert not isinstance(found, str), found
    chain, segments = found
    assert len(chain) == 2
    lying, upright = (down.part_pose for down in chain)
    axis = np.asarray(screw.principal_inertia_vectors)[0]  # the long axis (lying, on head and tip)
    assert abs((lying[:3, :3] @ axis)[2]) < 0.3 and abs((upright[:3, :3] @ axis)[2]) > 0.98
    # closed on the screw, the fingertips stay above the table at every pick and set-down
    for down, before in zip(chain, [staged, lying], strict=True):
        closed = gripper_points(planner.cell, down.grasp.closed_width)
        for pose in (before, down.part_pose):
            tcp = pose @ down.grasp.tcp_in_part()
            assert float((closed @ tcp[2, :3]).min() + tcp[2, 3]) > -1e-3
    assert segments[-1].label.endswith("pick after regrasp lift")
