"""The cell's robot: analytic IK agrees with the MuJoCo model, limits hold, grasps map to TCP poses."""

import numpy as np
import pytest

from tests.execute_kit import write_blocks
from zap.assembly import load_assembly
from zap.execute import robot
from zap.execute.cell import CellConfig, assembly_pose, build_cell
from zap.execute.convex import ConvexConfig
from zap.execute.grasps import Grasp, candidate_grasps
from zap.execute.timing import time_movej, time_movel


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    assembly = load_assembly(write_blocks(tmp_path_factory.mktemp("blocks")))
    cfg = CellConfig(mount_xyz=(0.1, -0.05, 0.0), mount_yaw=0.4, convex=ConvexConfig(method="hull"))
    return build_cell(assembly, assembly_pose(assembly, "0", np.eye(3), 0.0, cfg), "0", cfg), cfg


def test_ik_solutions_reach_the_pose_in_the_mujoco_model(cell):
    model, cfg = cell
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-2.5, 2.5, 6)
        model.set_arm(q)
        import mujoco

        mujoco.mj_kinematics(model.model, model.data)
        target = model.site_pose("grip/tcp")
        assert np.allclose(robot.tcp_pose(q, cfg.mount), target, atol=1e-9)
        sols = robot.ik_solutions(target, cfg.mount, q)
        assert any(np.allclose(s, q, atol=1e-6) for s in sols)
        for s in sols:
            assert robot.ARM.within(s)
            model.set_arm(s)
            mujoco.mj_kinematics(model.model, model.data)
            assert np.allclose(model.site_pose("grip/tcp"), target, atol=1e-6)


def test_out_of_reach_has_no_solution(cell):
    _, cfg = cell
    far = np.eye(4)
    far[:3, 3] = [1.5, 0.0, 0.2]
    assert robot.ik_solutions(far, cfg.mount) == []


def test_gripper_opening_follows_the_linkage(cell):
    model, _ = cell
    import mujoco

    for width in (0.08, 0.05, 0.02):
        model.set_gripper(width)
        mujoco.mj_kinematics(model.model, model.data)
        left, right = (model.data.site_xpos[model.model.site(f"grip/{s}_pad").id] for s in ("left", "right"))
        assert abs(np.linalg.norm(left - right) - width) < 0.002


def test_grasp_is_the_tcp_pose_in_the_part_frame():
    g = Grasp((0.0, 0.0, 0.1), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), 0.03)
    t = g.tcp_in_part()
    assert np.allclose(t[:3, 2], [0, 0, -1]) and np.allclose(t[:3, 0], [1, 0, 0])
    assert np.isclose(np.linalg.det(t[:3, :3]), 1.0)


def test_candidate_grasps_span_the_stroke_only(tmp_path):
    assembly = load_assembly(write_blocks(tmp_path))
    plate, block = (candidate_grasps(assembly.part(p).mesh) for p in ("0", "1"))
    assert all(g.width < robot.GRIPPER.stroke for g in plate + block)
    assert block and all(abs(g.width - 0.05) < 1e-6 or abs(g.width - 0.03) < 1e-6 for g in block[:8])


def test_timing_respects_joint_limits():
    verts = np.array([[0.0] * 6, [1.0, -0.5, 0.3, 0, 0, 2.0], [1.2, -0.5, 0.3, 0.1, 0, 2.0]])
    t = time_movej(verts)
    assert np.all(np.diff(t) > 0)
    # the largest move (2 rad on wrist 3) can take no less than the speed limit allows
    assert t[1] >= 2.0 / robot.ARM.joint_speed
    samples = np.linspace([0.0] * 6, [0.4, 0, 0, 0, 0, 0], 40)
    tool = np.linspace([0, 0, 0], [0.05, 0, 0], 40)
    ts = time_movel(samples, tool)
    speeds = np.abs(np.diff(samples[:, 0])) / np.diff(ts)
    assert speeds.max() <= robot.ARM.joint_speed * 1.01
    tool_speed = np.linalg.norm(np.diff(tool, axis=0), axis=1) / np.diff(ts)
    assert tool_speed.max() <= robot.ARM.tool_speed * 1.01


def _gripper_hulls(model) -> dict[str, np.ndarray]:
    """Points on and inside each gripper collision geom's convex hull (what MuJoCo collides),
    in the TCP frame, at the model's current opening."""
    import mujoco
    import trimesh

    m, d = model.model, model.data
    mujoco.mj_kinematics(m, d)
    tcp = model.site_pose("grip/tcp")
    out = {}
    for g in sorted(model.gripper_geoms):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = m.geom_dataid[g]
            local = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
        else:
            s = m.geom_size[g]
            signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)])
            local = signs * s
        world = local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        hull = trimesh.convex.convex_hull((world - tcp[:3, 3]) @ tcp[:3, :3])
        pts = np.vstack([hull.vertices, hull.sample(400, seed=0)])
        out[m.geom(g).name] = pts
    return out


def test_verifier_boxes_contain_the_gripper_collision_geoms(cell):
    """The verifier's gripper (zap.verify.gripper) bounds the 2F-85 the rehearsal collides, at
    several openings, and no more than a few mm beyond its reach: grasps the planner accepts
    are ones these fingers can make."""
    from zap.verify.gripper import gripper_boxes

    model, _ = cell
    for width in (0.004, 0.0237, 0.04, 0.061, 0.077, 0.085):
        model.set_gripper(width)
        boxes = gripper_boxes(width)
        lo, hi = np.array([b.lo for b in boxes]), np.array([b.hi for b in boxes])
        pts = np.vstack(list(_gripper_hulls(model).values()))
        tol = 3e-4  # the opening is interpolated from the measured linkage table
        inside = np.all((pts[:, None, :] >= lo - tol) & (pts[:, None, :] <= hi + tol), axis=2).any(axis=1)
        assert inside.all(), f"width {width}: {pts[~inside][:3]} outside the verifier's boxes"
        # and tight: the fingertips' reach along the approach within 2 mm, the linkage's
        # sideways (a linear bound in the opening) within 4 mm
        assert hi[:, 2].max() - pts[:, 2].max() < 0.002
        assert pts[:, 0].min() - lo[:, 0].min() < 0.004


def test_gravity_second_welds_fastened_pairs(tmp_path):
    """A block lifted 4 cm off the plate falls in the gravity second, unless it is welded to
    the plate (a pair the planner counts as fastened) or to a block that is."""
    from zap.execute.rehearse import gravity_drift

    assembly = load_assembly(write_blocks(tmp_path))
    cfg = CellConfig(convex=ConvexConfig(method="hull"))
    pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    lifted = pose.copy()
    lifted[2, 3] += 0.04
    placed = {"0": pose, "1": lifted, "2": lifted}
    free, none = gravity_drift(assembly, cfg, pose, "0", 0.0, placed, {"0"}, seconds=0.3)
    assert free["1"]["translation_m"] > 0.03 and free["2"]["translation_m"] > 0.03 and not none
    welded, why = gravity_drift(assembly, cfg, pose, "0", 0.0, placed, {"0"}, [("1", "0"), ("2", "1")],
                                seconds=0.3)
    assert welded["1"]["translation_m"] < 0.001 and welded["2"]["translation_m"] < 0.001
    assert why == {"0 / 1": "fastened in the plan", "1 / 2": "fastened in the plan"}


def test_gravity_second_grows_mujocos_arena_when_a_step_runs_out(tmp_path):
    """A 10-part kit's 694 contacts (2812 constraints) overflowed the 64 MiB arena in its
    gravity second (suite 071_factory): the no-slip pass wants a dense matrix of them. The
    blocks resting on the plate overflow a 16 KiB arena the same way; the second grows it
    and gives the drift it gives with room to spare."""
    import mujoco

    from zap.execute.rehearse import gravity_drift

    assembly = load_assembly(write_blocks(tmp_path))
    cfg = CellConfig(convex=ConvexConfig(method="hull"))
    pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    placed = {pid: pose for pid in ("0", "1", "2")}
    tight = build_cell(assembly, pose, "0", cfg, robot=False, parts=list(placed), fixed={"0": pose},
                       start=placed, memory=1 << 14)
    with pytest.raises(mujoco.FatalError, match="out of memory"):
        for _ in range(10):
            mujoco.mj_step(tight.model, tight.data)
    grown, _ = gravity_drift(assembly, cfg, pose, "0", 0.0, placed, {"0"}, seconds=0.2, memory=1 << 14)
    roomy, _ = gravity_drift(assembly, cfg, pose, "0", 0.0, placed, {"0"}, seconds=0.2)
    assert grown == roomy and all(d["translation_m"] < 0.001 for d in grown.values())


def test_gravity_second_welds_pairs_whose_convex_pieces_start_overlapping(tmp_path):
    """Two blocks sunk 3 mm into each other (what a decomposition that closes a snug hole
    gives) would be pushed apart by contact: they are welded, and the report says why."""
    from zap.execute.rehearse import gravity_drift

    assembly = load_assembly(write_blocks(tmp_path))
    cfg = CellConfig(convex=ConvexConfig(method="hull"))
    pose = assembly_pose(assembly, "0", np.eye(3), 0.0, cfg)
    sunk = pose.copy()
    sunk[2, 3] -= 0.003
    drift, why = gravity_drift(assembly, cfg, pose, "0", 0.0, {"0": pose, "1": sunk}, {"0"}, seconds=0.2)
    assert list(why) == ["0 / 1"] and "overlap 3.0 mm" in why["0 / 1"]
    assert drift["1"]["translation_m"] < 0.001


def test_ik_branches_that_keep_the_arm_clear_come_first(cell):
    """Of the up to 8 branches at a pick above the table, the first keeps elbow and wrists
    above the table with the elbow up, although another branch is nearer the reference."""
    from zap.execute.steps import ARM_CLEARANCE, MotionPlanner

    model, cfg = cell
    planner = MotionPlanner(model, cfg, np.eye(4), {}, set(), {})
    tcp = np.eye(4)
    tcp[:3, :3] = np.diag([1.0, -1.0, -1.0])  # fingers down
    tcp[:3, 3] = [0.45, -0.2, 0.05]
    all_branches = robot.ik_solutions(tcp, cfg.mount)
    awkward = [q for q in all_branches if planner._posture(q) != (False, False)]
    assert len(all_branches) >= 4 and awkward
    ordered = planner._ik_candidates(tcp, awkward[0])  # the reference is an awkward branch
    assert planner._posture(ordered[0]) == (False, False)
    assert not np.allclose(ordered[0], awkward[0])
    import mujoco

    model.set_arm(ordered[0])
    mujoco.mj_kinematics(model.model, model.data)
    assert model.data.xpos[model.model.body("arm/forearm_link").id][2] > ARM_CLEARANCE


def test_fastenings_are_the_planners_screws_and_interpenetrating_pairs(tmp_path):
    """A screwed block is fastened to its placed mate (the plate), a block set down is not."""
    from zap.assembly import contact_graph
    from zap.execute.plan_input import PlanInput, PlanStep
    from zap.execute.run import fastenings

    assembly = load_assembly(write_blocks(tmp_path))
    grasp = candidate_grasps(assembly.part("1").mesh)[0]
    down = np.array([0.0, 0.0, -1.0])
    steps = (PlanStep(1, "1", down, None, np.zeros((2, 3)), grasp, ()),
             PlanStep(2, "2", down, (np.zeros(3), 0.005), np.zeros((2, 3)), grasp, ()))
    plan = PlanInput(tmp_path / "plan.json", "blocks", "0", np.eye(3), 0.0, steps)
    assert fastenings(contact_graph(assembly), plan) == {1: [], 2: ["0"]}


def test_the_arm_folded_into_itself_is_refused(cell):
    """Self-collision on the UR5e's and the 2F-85's meshes: the elbow folded back puts the
    forearm into the upper arm and the shoulder, the wrist turned back puts the gripper into
    the wrist; HOME and the linkage's own pivots are free."""
    from zap.execute.motions import CellState
    from zap.execute.steps import HOME

    model, cfg = cell
    state = CellState(model, cfg.mount)
    for width in (robot.GRIPPER.stroke, 0.0):
        assert state.collisions(HOME, width, None, set()) == []
    folded = HOME.copy()
    folded[2] = 3.1  # elbow near its pi limit
    hits = state.collisions(folded, robot.GRIPPER.stroke, None, set())
    assert max(d for a, b, d in hits if (a, b) == ("robot", "robot")) > 0.05, hits
    assert not state.valid(folded, robot.GRIPPER.stroke, None, set())
    wrist = HOME.copy()
    wrist[4] = np.pi  # wrist 2 turned a half turn from HOME: the gripper swings into wrist 1
    hits = state.collisions(wrist, robot.GRIPPER.stroke, None, set())
    assert hits and all({a, b} == {"robot", "gripper"} for a, b, _ in hits)
    assert not state.valid(wrist, robot.GRIPPER.stroke, None, set())


def test_the_rehearsal_reports_the_arm_in_itself(tmp_path):
    """The replay's contact check sees self-collision too, and its clearance figure is to the
    world only (the arm's own links sit closer than 5 cm to each other by design)."""
    from zap.execute.rehearse import Replay, StepCheck
    from zap.execute.steps import HOME

    assembly = load_assembly(write_blocks(tmp_path))
    cfg = CellConfig(convex=ConvexConfig(method="hull"))
    model = build_cell(assembly, assembly_pose(assembly, "0", np.eye(3), 0.0, cfg), "0", cfg)
    for k, pid in enumerate(("1", "2")):  # the free blocks on the table, away from the arm
        pose = np.eye(4)
        pose[:3, 3] = [0.5, -0.4 + 0.15 * k, 0.0]
        model.set_part(pid, pose)
    replay = Replay(model, {}, set(), film=False)
    home = StepCheck(1, "1", True, None)
    model.set_arm(HOME)
    model.set_gripper(robot.GRIPPER.stroke)
    replay._check({"allowed_contacts": []}, None, home)
    assert home.unexpected == {}
    folded = StepCheck(1, "1", True, None)
    q = HOME.copy()
    q[2] = 3.1
    model.set_arm(q)
    replay._check({"allowed_contacts": []}, None, folded)
    assert folded.unexpected.get("robot / robot", 0.0) > 0.05 and not folded.clean
    assert home.min_clearance > 0.02  # the wrist links, closer than that to each other, do not count


def test_a_transfer_is_free_at_every_joint_step_not_only_where_ompl_looked(cell, tmp_path):
    """OMPL searches at a coarse resolution (a check every ~0.06 rad, ~5 cm of tool travel);
    the path it returns is checked again at JOINT_STEP, the rehearsal's own sampling, so a
    contact between two coarse checks cannot reach the program. Here the straight joint move
    between two low poses either side of the plate sweeps the gripper through the blocks."""
    from zap.execute.motions import JOINT_STEP, CellState, densify, first_collision, plan_transfer

    model, cfg = cell
    assembled = assembly_pose(load_assembly(write_blocks(tmp_path)), "0", np.eye(3), 0.0, cfg)
    for pid in ("0", "1", "2"):
        model.set_part(pid, assembled)
    state = CellState(model, cfg.mount)
    ends = []
    for dx in (-0.15, 0.15):  # along the row of blocks, the fingertips at their mid-height
        tcp = np.diag([1.0, -1.0, -1.0, 1.0])  # tool pointing down
        tcp[:3, 3] = [cfg.fixture_xy[0] + dx, cfg.fixture_xy[1], 0.035]
        ends.append(next(q for q in robot.ik_solutions(tcp, cfg.mount, HOME_Q)
                         if state.valid(q, robot.GRIPPER.stroke, None, set())))
    straight = densify(np.array(ends))
    assert np.abs(np.diff(straight, axis=0)).max() <= JOINT_STEP + 1e-12
    assert first_collision(state, straight, robot.GRIPPER.stroke, None, set()) is not None
    result = plan_transfer(state, ends[0], ends[1], robot.GRIPPER.stroke, None, set())
    assert result.vertices is not None, result.reason
    assert np.allclose(result.vertices[0], ends[0]) and np.allclose(result.vertices[-1], ends[1])
    assert first_collision(state, densify(result.vertices), robot.GRIPPER.stroke, None, set()) is None


HOME_Q = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
