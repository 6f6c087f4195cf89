"""Perception on the procedural suite's furniture: the cases that used to lose parts.

Before the layout and segmentation fixes (docs/perception.md, "Procedural suite"),
``bookcase`` with 9 parts lost its 4 dowels (laid 29 cm apart from panels, they
shrank to a few pixels and fell under the noise floor) and ``chest`` with 9 parts
lost its 3 dowels (staged behind the drawers, hidden from all three cameras).
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np
import pytest

from zap.assembly import Assembly, Part
from zap.bench.suite import generate
from zap.perception import DepthNoise, ObserveConfig, RenderConfig, StagingConfig, observe, stage
from zap.perception.synthetic import to_trimesh

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("family", "n_parts", "seed"), [("bookcase", 9, 0), ("chest", 9, 1)])
def test_furniture_with_dowels_is_fully_observed(tmp_path, family, n_parts, seed):
    assembly = generate(family, n_parts, seed)
    seg = observe(assembly, tmp_path).segmentation
    assert (seg["missed"], seg["merged"], seg["split"]) == (0, 0, 0), seg
    assert seg["association"]["errors"] == 0, seg["association"]
    assert seg["clusters"] == len(assembly)
    # the 6 mm back panel no longer tilts the fitted table and lifts the height cut
    assert seg["height_threshold_m"] < 0.002


def box(pid: str, size: tuple[float, float, float]) -> Part:
    return Part(id=pid, mesh=to_trimesh(mf.Manifold.cube(list(size), True)), name=pid)


def test_layout_keeps_small_parts_in_view_and_the_gap_in_scale():
    kit = Assembly("kit", {"panel": box("panel", (0.8, 0.6, 0.006)),
                           "carcass": box("carcass", (0.5, 0.45, 0.4)),
                           "shelf": box("shelf", (0.6, 0.25, 0.018)),
                           **{f"dowel{i}": box(f"dowel{i}", (0.024, 0.008, 0.008)) for i in range(2)}})
    staged = stage(kit)
    # spacing 0.5 x the median footprint (0.6 m) would be 30 cm: capped, yet >= 2 % of the layout
    extent = staged.bounds[1, :2] - staged.bounds[0, :2]
    assert 0.02 * extent.max() - 1e-9 <= staged.gap <= StagingConfig().max_gap
    where = {p.id: p.mesh.bounds for p in staged.parts}
    carcass = where["carcass"]
    for i in range(2):
        dowel = where[f"dowel{i}"]
        # no dowel behind the carcass for the front/top cameras (-y) or the side camera (+x)
        behind_y = dowel[0, 1] >= carcass[1, 1] and dowel[1, 0] > carcass[0, 0] \
            and dowel[0, 0] < carcass[1, 0]
        behind_x = dowel[1, 0] <= carcass[0, 0] and dowel[1, 1] > carcass[0, 1] \
            and dowel[0, 1] < carcass[1, 1]
        assert not behind_y and not behind_x, (dowel, carcass)
    assert np.all([p.mesh.bounds[0, 2] == pytest.approx(0, abs=1e-9) for p in staged.parts])


def test_table_legs_seen_at_two_metres_are_named(tmp_path):
    """Suite slot 129 (``table`` 12 parts), D435-like noise on: stray points widened two 42 mm
    legs' footprints to 73 mm, past the size test, and they were left unmatched."""
    assembly = generate("table", 12, 584160037)
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise()))
    seg = observe(assembly, tmp_path, config).segmentation
    assert seg["association"]["errors"] == 0, seg["association"]
