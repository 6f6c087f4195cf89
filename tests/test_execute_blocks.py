"""End to end on a plate with two blocks: execute, program, rehearse, and the failures caught.

Plans come from the verifier's own verdicts with grasps chosen by tests/execute_kit.py
(the stand-in for issue 13's grasps); staging poses are perception's true staging
transforms written as registration.json (the stand-in for issue 14's registration).
"""

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

from tests.execute_kit import plan_from_order, plan_with_grasps, registration_from_staging, write_blocks
from zap.assembly import load_assembly
from zap.cli.main import main


@pytest.fixture(scope="module")
def cell_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("blocks")
    asm_dir = write_blocks(root / "asm")
    assembly = load_assembly(asm_dir)
    plan = plan_with_grasps(plan_from_order(assembly, ["0", "1", "2"]), assembly)
    (root / "plan.json").write_text(json.dumps(plan))
    registration_from_staging(assembly, root / "observations")
    return root


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ZAP_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))


def _execute(root, plan_name="plan.json", out="out", extra=()):
    return main(["execute", str(root / plan_name), "--assembly", str(root / "asm"), "--out",
                 str(root / out), *extra])


def test_execute_writes_a_timed_program(cell_dir):
    assert _execute(cell_dir) == 0
    ex = json.loads((cell_dir / "out" / "execution.json").read_text())
    assert ex["format"] == "zap.execution/1" and ex["success"]
    assert "NOT been run on a real robot" in ex["note"]
    assert [s["part"] for s in ex["steps"]] == ["1", "2"]
    times = [w["t"] for s in ex["steps"] for seg in s["segments"] for w in seg["waypoints"]]
    assert np.all(np.diff(times) >= -1e-9)
    for step in ex["steps"]:
        actions = [seg["gripper"]["action"] for seg in step["segments"] if seg["kind"] == "gripper"]
        assert actions[-2:] == ["close", "open"] or actions[-1] == "open"
        assert "close" in actions
        assert step["checks"]["reachable"] and step["grasp"]["width"] == pytest.approx(0.05)
    program = (cell_dir / "out" / "program.script").read_text()
    assert program.count("rq_close_and_wait()") == 2 and "movel(p[" in program and "movej([" in program
    assert "NOT been run on a real robot" in program


def test_the_part_is_lined_up_with_its_insertion_by_a_straight_lead_in(cell_dir):
    """The transfer (a joint move) ends 5 cm back along the insertion, and a straight move
    carries the part onto the verified path: the joint move's last stretch does not swing
    the part past the product at the path's start."""
    from zap.execute import robot
    from zap.execute.rehearse import cell_config

    if not (cell_dir / "out" / "execution.json").exists():
        assert _execute(cell_dir) == 0
    ex = json.loads((cell_dir / "out" / "execution.json").read_text())
    mount = cell_config(ex).mount
    for step in ex["steps"]:
        labels = [seg["label"].split(") ", 1)[1] for seg in step["segments"]]
        k = labels.index("lead-in")
        assert labels[k - 1:k + 2] == ["transfer", "lead-in", "insert"]
        lead, insert = step["segments"][k], step["segments"][k + 1]
        assert lead["kind"] == "movel" and lead["carried"] == step["part"]
        assert lead["allowed_contacts"] == [["gripper", f"part:{step['part']}"]]  # no mate yet
        tool = np.array([robot.tcp_pose(np.array(w["q"]), mount)[:3, 3] for w in lead["waypoints"]])
        assert np.linalg.norm(tool[-1] - tool[0]) == pytest.approx(0.05, abs=1e-4)
        direction = (tool[-1] - tool[0]) / np.linalg.norm(tool[-1] - tool[0])
        off_line = (tool - tool[0]) - np.outer((tool - tool[0]) @ direction, direction)
        assert np.abs(off_line).max() < 1e-4
        assert np.allclose(lead["waypoints"][-1]["q"], insert["waypoints"][0]["q"])
        inserted = np.array([robot.tcp_pose(np.array(w["q"]), mount)[:3, 3] for w in insert["waypoints"]])
        along = (inserted[1] - inserted[0]) / np.linalg.norm(inserted[1] - inserted[0])
        assert float(direction @ along) > 0.999  # it goes on the way the insertion starts


def test_rehearsal_is_clean_and_puts_parts_home(cell_dir, capsys):
    if not (cell_dir / "out" / "execution.json").exists():
        assert _execute(cell_dir) == 0
    assert main(["rehearse", str(cell_dir / "out"), "--no-video"]) == 0
    report = json.loads((cell_dir / "out" / "rehearsal.json").read_text())
    assert report["clean"]
    for step in report["steps"]:
        assert step["unexpected_contacts"] == {}
        assert step["final_pose_error_mm"] < 0.5
        assert all(d["translation_m"] < 0.002 for d in step["drift"].values())
        assert 0 < step["min_clearance_m"] <= 0.05


def test_a_plan_without_grasps_is_refused_in_one_line(cell_dir, capsys):
    plan = json.loads((cell_dir / "plan.json").read_text())
    plan["format"] = "zap.plan/1"
    (cell_dir / "plan1.json").write_text(json.dumps(plan))
    assert _execute(cell_dir, "plan1.json", "out1") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "zap.plan/1" in err[0] and "Traceback" not in err[0]


def test_a_fixture_out_of_reach_is_reported(cell_dir, capsys):
    assert _execute(cell_dir, out="far", extra=["--fixture-xy", "1.5", "0.6"]) == 1
    ex = json.loads((cell_dir / "far" / "execution.json").read_text())
    assert not ex["success"] and "no IK solution" in ex["steps"][0]["checks"]["failure"]


def test_a_part_inserted_through_another_is_caught(cell_dir):
    plan = json.loads((cell_dir / "plan.json").read_text())
    step = plan["sequence"][1]  # block 2 slid in along +x, straight through block 1
    step.update(insert_direction=[1.0, 0.0, 0.0], screw=None,
                path=[[-0.25, 0.0, 0.0351], [0.05, 0.0, 0.0351]])
    (cell_dir / "through.json").write_text(json.dumps(plan))
    assert _execute(cell_dir, "through.json", "through") == 1
    ex = json.loads((cell_dir / "through" / "execution.json").read_text())
    failure = ex["steps"][1]["checks"]["failure"]
    assert "insertion: none of the" in failure and "collision gripper / part:1" in failure


@pytest.mark.slow
def test_a_long_screw_turns_the_wrist_and_regrasps_at_its_limit(cell_dir):
    # block 1 screwed down 5 cm at 1 cm pitch: five turns, more than wrist 3 can make in one
    # grasp (a kinematic test of the wrist regrasp: a real part would be held by its thread)
    plan = json.loads((cell_dir / "plan.json").read_text())
    step = plan["sequence"][0]
    step.update(insert_direction=[0.0, 0.0, -1.0], screw={"axis_point": [-0.05, 0.0, 0.035], "pitch": 0.01},
                path=[[-0.05, 0.0, 0.085], [-0.05, 0.0, 0.035]])
    plan["sequence"] = [step]
    (cell_dir / "screw.json").write_text(json.dumps(plan))
    assert _execute(cell_dir, "screw.json", "screw") == 0
    ex = json.loads((cell_dir / "screw" / "execution.json").read_text())
    labels = [seg["label"] for seg in ex["steps"][0]["segments"]]
    assert sum("wrist regrasp: close" in x for x in labels) >= 2
    wrist = [w["q"][5] for seg in ex["steps"][0]["segments"] for w in seg["waypoints"]]
    assert max(abs(w) for w in wrist) <= 2 * np.pi + 1e-6
    assert main(["rehearse", str(cell_dir / "screw"), "--no-video"]) in (0, 1)
    report = json.loads((cell_dir / "screw" / "rehearsal.json").read_text())
    assert report["steps"][0]["final_pose_error_mm"] < 0.5
    assert report["steps"][0]["unexpected_contacts"] == {}


@pytest.mark.slow
def test_a_grasp_that_cannot_insert_is_refused_or_replaced_on_request(cell_dir):
    plan = json.loads((cell_dir / "plan.json").read_text())
    grasp = plan["sequence"][0]["grasp"]
    # from below: the fingers would go through the plate at the end of the insertion
    plan["sequence"][0]["grasp"] = dict(grasp, approach=[0.0, 0.0, 1.0], center=[-0.05, 0.0, 0.03])
    (cell_dir / "from_below.json").write_text(json.dumps(plan))
    assert _execute(cell_dir, "from_below.json", "from_below") == 1
    ex = json.loads((cell_dir / "from_below" / "execution.json").read_text())
    failure = ex["steps"][0]["checks"]["failure"]
    assert "insertion: none of the 8 IK branches" in failure and "into the table on every branch" in failure
    assert _execute(cell_dir, "from_below.json", "replaced", extra=["--replace-grasps"]) == 0
    step = json.loads((cell_dir / "replaced" / "execution.json").read_text())["steps"][0]
    assert step["plan_grasp"]["approach"] == [0.0, 0.0, 1.0] and step["grasp"]["approach"][2] < -0.9
    assert any("replaced" in r for r in step["regrasps"])


def test_an_insertion_path_starting_out_of_reach_is_entered_where_the_arm_reaches_it(cell_dir):
    """A path that starts a metre above the plate (as above a tall product): the transfer
    carries the block to the first path pose in reach; the insertion follows the rest."""
    plan = json.loads((cell_dir / "plan.json").read_text())
    step = plan["sequence"][0]
    start = np.asarray(step["path"][0])
    step["path"] = [(start + [0.0, 0.0, 1.0]).tolist(), *step["path"]]
    (cell_dir / "high.json").write_text(json.dumps(plan))
    assert _execute(cell_dir, "high.json", "high") == 0
    ex = json.loads((cell_dir / "high" / "execution.json").read_text())
    assert ex["success"] and 0.3 < ex["steps"][0]["path_skipped_m"] < 1.0
    assert ex["steps"][1]["path_skipped_m"] == 0.0
    assert main(["rehearse", str(cell_dir / "high"), "--no-video"]) == 0
    report = json.loads((cell_dir / "high" / "rehearsal.json").read_text())
    assert report["steps"][0]["final_pose_error_mm"] < 1.0


def test_a_product_too_long_for_the_fixture_spot_is_turned_in_front_of_the_arm():
    """The suite's 016_furniture (a table, 3 parts, its seed) as the benchmark plans it (upside
    down on its top, part 1), 0.78 m long: at the default fixture spot its far end is 0.9 m
    from the arm's base axis, beyond the UR5e's reach."""
    from zap.bench.suite.build import generate
    from zap.execute.cell import FIXTURE_REACH, CellConfig, assembly_pose, place_fixture

    assembly = generate("table", 3, 809899614)
    upside_down = np.diag([1.0, -1.0, -1.0])

    def farthest(cfg):
        pose = assembly_pose(assembly, "1", upside_down, 0.0, cfg)
        verts = np.vstack([assembly.part(p).mesh.vertices for p in assembly.ids]) @ pose[:3, :3].T
        return float(np.linalg.norm((verts + pose[:3, 3])[:, :2], axis=1).max())

    default = CellConfig()
    assert farthest(default) > 0.85
    placed = place_fixture(assembly, "1", upside_down, default)
    assert farthest(placed) < FIXTURE_REACH and placed.fixture_xy[1] > 0.15  # the +y side
    # an explicit spot is kept, and so is the default for a product that fits
    explicit = CellConfig(fixture_xy=(0.45, 0.25), fixture_auto=False)
    assert place_fixture(assembly, "1", upside_down, explicit) == explicit
    blocks = load_assembly(write_blocks(Path(tempfile.mkdtemp()) / "asm"))
    assert place_fixture(blocks, "0", np.eye(3), default) == default
