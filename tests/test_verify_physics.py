"""Known answers of the physical twin: table, gravity stability with holders, grasp clearance.

Every assembly is built with manifold3d (sizes in mm, meshes in metres) so the
answers follow from statics and geometry alone.
"""

from __future__ import annotations

import json

import manifold3d as mf
import numpy as np
import pytest
import trimesh

from zap.assembly import Assembly, Part
from zap.bench.suite.fasteners import bolt_down
from zap.verify import Verifier, VerifierConfig
from zap.verify.cell import Orientation, orientations
from zap.verify.gripper import fingertip_front
from zap.verify.verdict import Reason


def box(lo, hi) -> mf.Manifold:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return mf.Manifold.cube(list(hi - lo)).translate(list(lo))


def cyl_x(radius, x0, x1, y, z, segments=32) -> mf.Manifold:
    return mf.Manifold.cylinder(x1 - x0, radius, radius, segments).rotate([0, 90, 0]) \
        .translate([x0, y, z])


def cyl_z(radius, z0, z1, x=0.0, y=0.0, segments=32) -> mf.Manifold:
    return mf.Manifold.cylinder(z1 - z0, radius, radius, segments).translate([x, y, z0])


def mesh(solid: mf.Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(m.vert_properties)[:, :3] * 1e-3, np.asarray(m.tri_verts))


def assembly(name: str, **solids: mf.Manifold) -> Assembly:
    return Assembly(name=name, parts={k: Part(id=k, mesh=mesh(s), name=k) for k, s in solids.items()})


def table_solids() -> tuple[mf.Manifold, dict[str, mf.Manifold]]:
    """A 120 x 80 mm table top on four legs let 5 mm into it (their sockets cut from it)."""
    top = box([-60, -40, 100], [60, 40, 110])
    legs = {}
    for n, (x, y) in enumerate([(-50, -30), (40, -30), (-50, 20), (40, 20)]):
        leg = box([x, y, 0], [x + 10, y + 10, 105])
        top = top - leg
        legs[f"leg{n}"] = leg
    return top, legs


def statics(asm: Assembly, tmp_path, **config) -> Verifier:
    """A verifier with gravity on and the table and grasp checks off (pure statics)."""
    settings = {"table": False, "grasp": False, **config}
    return Verifier(asm, VerifierConfig(**settings), cache_dir=tmp_path)


UP = Orientation("+z")


def stable(v: Verifier, parts: set[str], base: str) -> bool:
    held, _ = v.physics.stability(frozenset(parts), base, UP)
    return held == ()


# ----- gravity -----------------------------------------------------------------------------


@pytest.mark.parametrize("ratio, expected", [(0.9, True), (0.98, True), (1.03, False), (1.2, False)])
def test_block_on_an_incline_is_stable_iff_tan_theta_at_most_mu(tmp_path, ratio, expected):
    mu = 0.5
    theta = float(np.degrees(np.arctan(ratio * mu)))
    slab = box([-60, -30, -10], [60, 30, 0]).rotate([0, theta, 0])
    block = box([-10, -10, 0], [10, 10, 12]).rotate([0, theta, 0])
    v = statics(assembly("incline", slab=slab, block=block), tmp_path, friction=mu)
    assert stable(v, {"slab", "block"}, "slab") is expected


def test_beam_on_two_posts_stands_and_on_one_post_past_its_tipping_point_falls(tmp_path):
    plate = box([-100, -20, -10], [100, 20, 0])
    two = plate + box([-70, -10, 0], [-50, 10, 40]) + box([50, -10, 0], [70, 10, 40])
    one = plate + box([-70, -10, 0], [-50, 10, 40])
    beam = box([-80, -10, 40], [80, 10, 50])
    assert stable(statics(assembly("two", base=two, beam=beam), tmp_path / "a"), {"base", "beam"}, "base")
    v = statics(assembly("one", base=one, beam=beam), tmp_path / "b")
    held, moving = v.physics.stability(frozenset({"base", "beam"}), "base", UP)
    assert held is None and moving == {"beam"}
    # Within the tipping point (centre of mass over the post) one post suffices.
    short = box([-80, -10, 40], [-45, 10, 50])
    assert stable(statics(assembly("short", base=one, beam=short), tmp_path / "c"),
                  {"base", "beam"}, "base")


def test_peg_in_a_blind_hole_is_stable_without_friction(tmp_path):
    block = box([-30, -30, 0], [30, 30, 40]) - cyl_z(10, 15, 41)
    peg = cyl_z(10, 15, 55)
    v = statics(assembly("blind", block=block, peg=peg), tmp_path, friction=0.0)
    assert stable(v, {"block", "peg"}, "block")
    verdict = v.check("peg", ["block"])
    assert verdict.feasible and verdict.reason == Reason.OK and verdict.hold == ()


def test_cantilevered_shelf_on_pegs_is_stable_and_falls_without_them(tmp_path):
    wall = box([-5, -60, 0], [0, 60, 150])
    pegs = cyl_x(5, -1, 40, -30, 100) + cyl_x(5, -1, 40, 30, 100)
    shelf = box([0, -60, 90], [80, 60, 110]) - pegs
    v = statics(assembly("shelf", wall=wall + pegs, shelf=shelf), tmp_path / "a")
    assert stable(v, {"wall", "shelf"}, "wall")
    plain = box([0, -60, 90], [80, 60, 110])
    v = statics(assembly("noshelf", wall=wall, shelf=plain), tmp_path / "b")
    assert not stable(v, {"wall", "shelf"}, "wall")


def test_a_bracket_hanging_below_the_base_on_a_screw_is_stable(tmp_path):
    bolt, thread = bolt_down(0.0, 0.0, 0.0, 4.0, 10.0, 10.0)
    flip = [180, 0, 0]  # head at the bottom, thread up into the base
    bolt = bolt.rotate(flip)
    base = box([-30, -30, 10], [30, 30, 22]) - thread.solid().rotate(flip)
    bracket = box([-30, -30, 0], [30, 30, 10]) - cyl_z(4, -1, 11, segments=24)
    v = statics(assembly("hang", base=base, bolt=bolt, bracket=bracket), tmp_path)
    assert v.physics.fastened("base", "bolt")  # the thread is found as a screw motion
    assert stable(v, {"base", "bolt", "bracket"}, "base")
    assert not stable(v, {"base", "bracket"}, "base")  # without the bolt the bracket drops


def counterweight() -> Assembly:
    """A beam balanced off-centre on a post (it tips alone) and a weight on its short end."""
    base = box([-100, -20, -10], [100, 20, 0]) + box([-10, -10, 0], [10, 10, 50])
    beam = box([-40, -10, 50], [120, 10, 55])
    weight = box([-40, -10, 55], [-20, 10, 100])
    return assembly("counterweight", base=base, beam=beam, weight=weight)


def test_a_stack_that_needs_one_holder_is_solvable_with_one_not_with_none(tmp_path):
    asm = counterweight()
    none = statics(asm, tmp_path / "a", holders=0)
    first = none.check("beam", ["base"], base="base")
    assert first.reason == Reason.UNSTABLE and first.moving == {"beam"} and not first.blockers
    assert none.check("weight", ["base"], base="base").reason == Reason.FLOATING
    one = statics(asm, tmp_path / "b", holders=1)
    steps = one.check_sequence(["base", "beam", "weight"])
    assert all(s.feasible for s in steps)
    assert steps[1].hold == ("beam",) and steps[2].hold == ()


# ----- the table ---------------------------------------------------------------------------


def test_a_part_that_can_only_arrive_from_below_is_rejected_upright(tmp_path):
    plate = box([-30, -30, 0], [30, 30, 10]) - cyl_z(5, -1, 6)
    leg = cyl_z(5, -40, 6)
    v = Verifier(assembly("leg", top=plate, leg=leg), VerifierConfig(grasp=False), cache_dir=tmp_path)
    assert v.orientations()[:2] == ["+z", "-z"]
    upright = v.check("leg", ["top"], base="top", orientation="+z")
    assert upright.reason == Reason.BELOW_TABLE and not upright.feasible
    assert upright.blockers == frozenset()
    flipped = v.check("leg", ["top"], base="top", orientation="-z")
    assert flipped.feasible and flipped.orientation == "-z"
    assert np.allclose(flipped.insert_direction, (0, 0, 1))  # down onto the flipped top


def test_orientation_rotations_put_up_on_cell_z():
    for o in orientations("z"):
        r = o.rotation
        assert np.allclose(r @ o.up_vector, (0, 0, 1)) and np.isclose(np.linalg.det(r), 1.0)


# ----- grasps ------------------------------------------------------------------------------


def test_a_small_part_sunk_in_a_pocket_of_a_placed_wall_has_no_grasp(tmp_path):
    plate = box([-60, -60, -10], [60, 60, 0])
    wall = box([-20, -20, 0], [20, 20, 20]) - box([-5, -5, 10], [5, 5, 21])
    cube = box([-5, -5, 10], [5, 5, 20])
    loose = box([35, -5, 0], [45, 5, 10])
    asm = assembly("pocket", plate=plate, wall=wall, cube=cube, loose=loose)
    v = Verifier(asm, VerifierConfig(stability=False), cache_dir=tmp_path)
    verdict = v.check("cube", ["plate", "wall"], base="plate")
    assert verdict.reason == Reason.NO_GRASP and verdict.blockers == {"wall"}
    assert v.physics.grasps("cube")  # the cube alone is graspable; the wall is in the way
    free = v.check("loose", ["plate", "wall"], base="plate")
    assert free.feasible and free.grasp is not None
    g = free.grasp.to_json()
    assert set(g) == {"center", "closing_axis", "approach", "width"}
    assert 0 < g["width"] <= 0.085 and abs(np.dot(g["closing_axis"], g["approach"])) < 1e-6
    geometric = Verifier(asm, VerifierConfig(stability=False, grasp=False), cache_dir=tmp_path)
    assert geometric.check("cube", ["plate", "wall"], base="plate").feasible


def spur_gear(r_root: float, r_tip: float, teeth: int, thickness: float, z0: float) -> mf.Manifold:
    """Trapezoid teeth: no two flank points are antipodal within the friction cone."""
    pts = []
    for k in range(teeth):
        for frac, r in ((0.0, r_root), (0.2, r_tip), (0.5, r_tip), (0.7, r_root)):
            a = 2 * np.pi * (k + frac) / teeth
            pts.append((r * np.cos(a), r * np.sin(a)))
    return mf.Manifold.extrude(mf.CrossSection([pts]), thickness).translate([0, 0, z0])


def test_a_thin_gear_lying_on_a_plate_is_held_by_its_tooth_tips_from_above(tmp_path):
    plate = box([-60, -60, -10], [60, 60, 0])
    gear = spur_gear(15.5, 18.0, 12, 4.0, 0.0)
    v = Verifier(assembly("gear", plate=plate, gear=gear), VerifierConfig(stability=False),
                 cache_dir=tmp_path)
    verdict = v.check("gear", ["plate"], base="plate")
    assert verdict.feasible, verdict.reason
    g = verdict.grasp
    # Flat pads on the tooth tips, across the gear (its 4 mm thickness would put a pad
    # into the plate), at a depth that keeps the fingertips on the gear, off the plate.
    assert 0.030 < g.width < 0.037
    assert g.approach[2] < -0.7
    tips = g.center + fingertip_front(g.width) * g.approach
    assert tips[2] >= -v.contact_tolerance  # touching the plate is allowed, cutting is not


def gripper_overlap_mm3(grasp, solid: mf.Manifold, shrink: float) -> float:
    """Exact volume (mm^3) the grasp's gripper boxes, shrunk by the touch tolerance ``shrink``
    (m) as the verifier shrinks them, share with ``solid`` (manifold3d)."""
    total = 0.0
    for b in grasp.boxes:
        lo, hi = b.lo + shrink, b.hi - shrink
        if np.any(lo >= hi):
            continue
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        world = (corners @ grasp.frame.T + grasp.center) * 1e3
        total += (mf.Manifold.hull_points(world.tolist()) ^ solid).volume()
    return total


def test_a_finger_may_not_pass_through_a_rail_between_surface_samples(tmp_path):
    # A drawer filling its bay under the carcass's 18 mm rail (the suite's chest): on a part
    # this large the surface samples lie ~20 mm apart, so a sample test alone let a finger
    # reach into the drawer through the rail; the gripper's edges cannot pass it.
    bays = [(z, z + 130) for z in (16, 164, 312)]
    carcass = box([-270, 0, 0], [270, 450, 460])
    for z0, z1 in bays:
        carcass -= box([-240, -1, z0], [240, 432, z1])
    z0, z1 = bays[1]
    drawer = (box([-240, 0, z0], [240, 432, z1]) - box([-228, 12, z0 + 12], [228, 420, z1 + 1])
              + box([-242, -12, z0 - 2], [242, 0, z1 + 2]))
    v = Verifier(assembly("chest", carcass=carcass, drawer=drawer),
                 VerifierConfig(stability=False), cache_dir=tmp_path)
    verdict = v.check("drawer", ["carcass"], base="carcass")
    assert verdict.reason == Reason.NO_GRASP  # nothing holds a drawer that fills its bay
    candidates = v.physics.grasps("drawer")
    motions = v.relation.motions("drawer")
    k = next(i for i, m in enumerate(motions) if np.allclose(m.r, [0, -1, 0]))
    for n, grasp in enumerate(candidates):  # every grasp the check let through is truly clear
        if not v.physics._grip_blocked("drawer", "carcass", k, n):
            assert gripper_overlap_mm3(grasp, carcass, v.contact_tolerance) < 1.0


def test_grasps_are_cached_on_disk_and_reload_to_the_same_verdicts(tmp_path):
    plate = box([-60, -60, -10], [60, 60, 0])
    wall = box([-20, -20, 0], [20, 20, 20]) - box([-5, -5, 10], [5, 5, 21])
    loose = box([35, -5, 0], [45, 5, 10])
    asm = assembly("pocket", plate=plate, wall=wall, loose=loose)
    first = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    verdict = first.check("loose", ["plate", "wall"], base="plate")
    assert first.save() and first.physics.grasp_file.exists()
    again = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    assert [g.to_row() for g in again.physics.grasps("loose")] == \
        [g.to_row() for g in first.physics.grasps("loose")]
    assert not again.physics._new_grasps  # read, not sampled again
    reloaded = again.check("loose", ["plate", "wall"], base="plate")
    assert reloaded.grasp.to_row() == verdict.grasp.to_row()
    other = Verifier(asm, VerifierConfig(friction=0.3), cache_dir=tmp_path)
    other.physics.grasps("loose")
    assert other.physics._new_grasps  # another friction cone: not the cached grasps
    stored = json.loads(first.physics.grasp_file.read_text())
    first.physics.grasp_file.write_text(json.dumps({**stored, "grasp_format": 1}))
    older = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    older.physics.grasps("loose")
    assert older.physics._new_grasps  # grasps an older sampler cached are not reused


def test_a_no_grasp_verdict_names_blockers_that_meet_every_grasps_blockers(tmp_path):
    # A cube boxed in by four walls 3 mm away: each grasp is in the way of some walls. The
    # verdict's blockers must meet the full set of blockers of every grasp (a nogood the
    # planner may trust), found by asking every grasp of every placed part here.
    plate = box([-80, -80, -10], [80, 80, 0])
    cube = box([-5, -5, 0], [5, 5, 10])
    walls = {"east": box([8, -20, 0], [14, 20, 20]), "west": box([-14, -20, 0], [-8, 20, 20]),
             "north": box([-8, 8, 0], [8, 14, 20]), "south": box([-8, -14, 0], [8, -8, 20])}
    post = box([50, 50, 0], [60, 60, 40])
    asm = assembly("boxed", plate=plate, cube=cube, post=post, **walls)
    v = Verifier(asm, VerifierConfig(stability=False), cache_dir=tmp_path)
    placed = ["plate", "post", *walls]
    verdict = v.check("cube", placed, base="plate")
    assert verdict.reason == Reason.NO_GRASP
    assert verdict.blockers and "post" not in verdict.blockers  # the plate blocks from below
    up = Orientation("+z")
    for k in range(len(v.relation.motions("cube"))):
        if any(v.relation.bits("cube", j) >> k & 1 for j in placed):
            continue  # the motion itself is blocked: its blockers are the relation's
        below = v.physics.grip_below_table("cube", k, "plate", up)
        for n in range(len(v.physics.grasps("cube"))):
            if not below >> n & 1:
                every = {j for j in placed if v.physics._grip_blocked("cube", j, k, n)}
                assert every & verdict.blockers, (k, n, every)


def test_identical_parts_share_their_grasps_moved_and_a_turned_copy_does_not(tmp_path):
    plate = box([-80, -80, -10], [80, 80, 0])
    bracket = box([0, 0, 0], [30, 10, 10]) + box([0, 0, 10], [10, 10, 30])  # an L, not symmetric
    asm = assembly("pair", plate=plate, a=bracket.translate([-60, -40, 0]),
                   b=bracket.translate([20, 30, 0]),
                   turned=bracket.rotate([0, 0, 90]).translate([50, -50, 0]))
    # A copy written in single precision (as STL stores it) is still the same shape.
    asm.parts["b"].mesh.vertices = asm.parts["b"].mesh.vertices.astype(np.float32).astype(float)
    v = Verifier(asm, VerifierConfig(stability=False), cache_dir=tmp_path)
    owner, offset = v.parts.shape_twin("b")
    assert owner == "a" and np.allclose(offset, [0.080, 0.070, 0.0], atol=1e-6)
    assert v.parts.shape_twin("turned")[0] == "turned" and v.parts.shape_twin("plate")[0] == "plate"
    shared = v.physics.grasps("b")
    assert [g.center.tolist() for g in shared] == \
        [(g.center + offset).tolist() for g in v.physics.grasps("a")]
    assert v.check("b", ["plate"], base="plate").grasp is not None


def test_the_goal_check_names_the_parts_below_the_table_and_refutes_only_that_cell(tmp_path):
    # A table: clamped by its top upright, the legs stand below the top's lowest point, so no
    # order can finish there; upside down the finished table rests on its top.
    top, legs = table_solids()
    asm = assembly("table", top=top, **legs)
    v = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    upright = v.check_goal("top", "+z")
    assert not upright.feasible and upright.reason == Reason.BELOW_TABLE
    assert upright.parts == frozenset(legs)
    flipped = v.check_goal("top", "-z")
    assert flipped.feasible and flipped.reason == Reason.OK and not flipped.parts
    # the same answer a full plan's last step gets in each cell
    order = ["top", *sorted(legs)]
    assert not v.check_sequence(order, orientation="+z")[-1].feasible
    assert all(verdict.feasible for verdict in v.check_sequence(order, orientation="-z"))



def test_the_goal_check_says_when_the_finished_product_cannot_rest_without_a_holder(tmp_path):
    # a beam on the base's one post, nothing under its other end: finished, it tips
    base = box([-100, -20, -10], [100, 20, 0]) + box([-70, -10, 0], [-50, 10, 40])
    asm = assembly("cantilever", base=base, beam=box([-80, -10, 40], [80, 10, 50]))
    tips = Verifier(asm, VerifierConfig(), cache_dir=tmp_path / "a").check_goal("base", "+z")
    assert not tips.feasible and tips.reason == Reason.UNSTABLE and tips.parts == {"beam"}
    held = Verifier(asm, VerifierConfig(holders=1), cache_dir=tmp_path / "b")
    assert held.check_goal("base", "+z").feasible  # a cell with one holder keeps it there
