"""The planner with the physical twin: orientation search, holders, and no learning from `unstable`.

Stability is not monotone in the placed set (a later part can carry an earlier
one), so the search must never turn an `unstable` verdict into a nogood; the
table and grasp reasons are monotone and do feed backjumping.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_planner_search import IdOrder
from tests.test_verify_physics import assembly, box, counterweight, table_solids
from zap.parser.schema import DossierSet, ImplicitManual, LikelyMate, Relations
from zap.pipeline.revalidate import revalidate
from zap.planner import get_method, plan
from zap.verify import Verifier, VerifierConfig
from zap.verify.verdict import Reason, blockers_in_any_cell


def blind(asm) -> DossierSet:
    """No dossiers: the proposer ranks by what the verifier tells it (ids break ties)."""
    return DossierSet(assembly=asm.name, goal=None, backend="heuristic", dossiers_used=False,
                      part_ids=list(asm.parts), dossiers=[],
                      manual=ImplicitManual(summary="", relations=Relations()))


def verdicts(result, event="verify"):
    return [e for e in result.history.events if e["event"] == event]


def test_a_beam_that_tips_alone_waits_for_its_second_post(tmp_path):
    base = box([-100, -20, -10], [100, 20, 0]) + box([-70, -10, 0], [-50, 10, 40])
    asm = assembly("posts", base=base, beam=box([-80, -10, 40], [80, 10, 50]),
                   post=box([50, -10, 0], [70, 10, 40]))
    v = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    early = v.check("beam", ["base"], base="base")
    assert early.reason == Reason.UNSTABLE and early.moving == {"beam"}
    # A nogood from it ("beam never goes in once base is placed") would kill the only plan:
    assert v.check("beam", ["base", "post"], base="base").feasible
    # the beam first, on purpose (ties among blind parts fall by a seeded hash otherwise)
    result = plan(blind(asm), v, base="base", proposer=IdOrder())
    assert result.success and result.order == ["base", "post", "beam"]
    assert [(e["part"], e["reason"]) for e in verdicts(result)][0] == ("beam", "unstable")
    assert not verdicts(result, "backjump") and not verdicts(result, "skip")
    assert revalidate(result, v, list(asm.parts)).valid


@pytest.mark.slow
def test_a_temporarily_unstable_state_is_planned_with_one_holder(tmp_path):
    asm = counterweight()
    unheld = plan(blind(asm), Verifier(asm, VerifierConfig(), cache_dir=tmp_path / "a"),
                  base="base")
    assert not unheld.success
    held = Verifier(asm, VerifierConfig(holders=1), cache_dir=tmp_path / "b")
    result = plan(blind(asm), held, base="base")
    assert result.success and result.order == ["base", "beam", "weight"]
    steps = result.to_plan_json()["sequence"]
    assert steps[0]["hold"] == ["beam"] and steps[1]["hold"] == []
    assert result.to_plan_json()["verifier_config"]["holders"] == 1
    assert revalidate(result, held, list(asm.parts)).valid


@pytest.mark.slow
def test_a_table_is_built_upside_down(tmp_path):
    top, legs = table_solids()
    asm = assembly("table", top=top, **legs)
    v = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    result = plan(blind(asm), v, base="top")
    assert result.success and result.orientation["up"] == "-z"
    assert np.allclose(result.orientation["rotation"], np.diag([1, -1, -1]))
    tried = [e for e in result.history.events if e["event"] == "base"]
    assert [e["orientation"] for e in tried] == ["+z", "-z"]  # upright first, then flipped
    # one goal check refutes the upright cell: the legs stand below the top it is clamped by
    goals = verdicts(result, "goal")
    assert [(g["orientation"], g["feasible"], g["reason"]) for g in goals] == [
        ("+z", False, "below_table"), ("-z", True, "ok")]
    assert goals[0]["parts"] == sorted(legs)
    assert result.stats["verifier_calls"] == 2 + len(legs)  # two goal checks, one per leg
    # without it the search meets a leg below the table, with nothing placed to blame
    unchecked = plan(blind(asm), v, base="top", method=get_method("ida").with_switches(goal_check=False))
    upright = [e for e in verdicts(unchecked) if e["reason"] == "below_table"]
    assert unchecked.success and upright and upright[0]["blockers"] == []
    data = result.to_plan_json()
    assert all(s["grasp"] is not None and s["insert_direction"][2] > 0.99
               for s in data["sequence"])  # each leg comes down onto the flipped top
    assert revalidate(data, v, list(asm.parts)).valid


@pytest.mark.slow
def test_what_does_not_depend_on_the_cell_is_learned_once_for_every_cell(tmp_path):
    # The upside-down table with a cap on one leg's foot: upright, the cap floats against the
    # top and the legs pass below the table (the cell is dead); flipped, the search must not
    # ask the twin again whether the cap touches the top: contact knows no cell.
    top, legs = table_solids()
    cap = box([-52, -32, -4], [-38, -18, 0])  # under leg0's foot
    asm = assembly("capped", top=top, cap=cap, **legs)
    v = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)
    # (without the goal check, which would refute the upright cell before the cap is asked)
    result = plan(blind(asm), v, base="top", proposer=IdOrder(),
                  method=get_method("ida").with_switches(goal_check=False))
    assert result.success and result.orientation["up"] == "-z"
    asked = [(e["part"], e["reason"]) for e in verdicts(result) if not e.get("known")]
    assert asked.count(("cap", "floating")) == 1
    reused = [e for e in verdicts(result) if e.get("known") and e["part"] == "cap"]
    assert reused and reused[0]["reason"] == "floating"


def test_a_blocked_verdict_holds_in_every_cell_only_with_the_table_motions_hit_too():
    # '+z' is blocked by the cap; '-z' by the foot and, in this cell, the table; sideways
    # by the top. The cell's blockers may skip the foot (the table blocks '-z' here); in
    # another orientation only the foot does, so the nogood for every cell must name it.
    blocked_by = {"+z": {"cap"}, "-z": {"foot", "table"}, "+x": {"top"}, "-x": {"top", "cap"}}
    assert blockers_in_any_cell(blocked_by) == {"cap", "foot", "top"}
    assert blockers_in_any_cell({"+z": {"cap"}, "-z": {"table"}}) is None  # the table alone


def test_a_part_found_unstable_waits_for_a_likely_mate_before_it_is_asked_again(tmp_path):
    # The beam tips on the base's one post until the loose post is in; three pegs elsewhere
    # on the base carry nothing. Ranked first at every state (id order), the beam would be
    # asked again after each peg; it waits instead for a part it likely mates with.
    base = box([-100, -20, -10], [240, 20, 0]) + box([-70, -10, 0], [-50, 10, 40])
    asm = assembly("posts", base=base, a_beam=box([-80, -10, 40], [80, 10, 50]),
                   b_peg=box([140, -5, 0], [150, 5, 10]), c_peg=box([170, -5, 0], [180, 5, 10]),
                   d_post=box([50, -10, 0], [70, 10, 40]), e_peg=box([200, -5, 0], [210, 5, 10]))
    v = Verifier(asm, VerifierConfig(), cache_dir=tmp_path)

    def planned(dossiers, method="ida"):
        result = plan(dossiers, v, base="base", proposer=IdOrder(), method=method)
        assert result.success and revalidate(result, v, list(asm.parts)).valid
        return [e["part"] for e in verdicts(result) if e["reason"] == "unstable"], result

    mates = [LikelyMate(a="a_beam", a_direction="-z", b=b, b_direction="+z", kind="face-face",
                        score=0.8) for b in ("d_post", "base")]
    seen = DossierSet(assembly=asm.name, goal=None, backend="heuristic", dossiers_used=True,
                      part_ids=list(asm.parts), dossiers=[],
                      manual=ImplicitManual(summary="", relations=Relations(likely_mates=mates)))
    tips, result = planned(seen)
    assert tips == ["a_beam"]  # asked again only once its mate is in, and then it holds
    assert result.order == ["base", "b_peg", "c_peg", "d_post", "a_beam", "e_peg"]
    waited = [p for e in verdicts(result, "proposal") for p in e["ranking"]
              if p["part"] == "a_beam" and "waits for a likely mate" in p["rationale"]]
    assert len(waited) == 2  # behind each peg's state
    tips, result = planned(blind(asm))  # no mate known: it waits behind every other part
    assert tips == ["a_beam"] and result.order[-1] == "a_beam"
    tips, _ = planned(seen, "ida-r1")  # nothing learned from the verdict: asked at every state
    assert tips == ["a_beam"] * 3
