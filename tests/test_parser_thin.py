"""Large thin parts lying flat are measured, with the D435-like noise on.

A 9 mm back panel 0.86 m long and a 29 mm table top 0.9 m long (the suite's bookcases and
tables) are thinner than the parser's coarse table slab and than one fine voxel along
their length; both used to carve to nothing ("barely observed", zero size), which sent
the planner to the wrong base. Observed by the real pipeline with sensor noise.
"""

from __future__ import annotations

import numpy as np
import pytest

from zap.assembly import Assembly, Part
from zap.bench.suite.csg import box, to_trimesh
from zap.parser import parse
from zap.perception import DepthNoise, ObserveConfig, RenderConfig, observe

pytestmark = pytest.mark.slow

SIZES = {"panel": (860.0, 580.0, 9.0), "top": (900.0, 340.0, 29.0)}


def test_a_thin_panel_and_a_table_top_are_measured_under_noise(tmp_path):
    parts = {}
    for n, (pid, size) in enumerate(SIZES.items()):
        mesh = to_trimesh(box((0.0, 700.0 * n, 0.0), (size[0], 700.0 * n + size[1], size[2])))
        mesh.apply_scale(0.001)
        parts[pid] = Part(id=pid, mesh=mesh, name=pid)
    config = ObserveConfig(render=RenderConfig(noise=DepthNoise(seed=3)))
    observe(Assembly(name="flat", parts=parts), tmp_path / "obs", config)
    by_id = parse(tmp_path / "obs").by_id()
    for pid, size in SIZES.items():
        got = np.array(by_id[pid].phys_prop.obb_dims) * 1000
        want = np.array(sorted(size, reverse=True))
        assert np.all(np.abs(got[:2] - want[:2]) <= 0.05 * want[:2]), (pid, got)
        # the thickness within the noise (tiled views see a board's edge from 1.6 m at most)
        assert 0.5 * want[2] <= got[2] <= want[2] + 10.0, (pid, got)
