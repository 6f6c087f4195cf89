"""Small suite scenes that used to fail registration with "instance 0 matches no twin part".

``table`` 3/7: a leg's second tenon (its riser faces no camera) came apart from the leg
4.4 mm away in plan, but fragment joining measured the gap between points thinned to the
5 mm voxel on both sides and read 8.5 mm, over the 8 mm radius: the tenon became an
instance no part fits. ``brick_build`` 4/7: a 3 mm baseplate's top fell inside the table
plane's first band, tilted the fit and put the height cut at 4.7 mm: the plate vanished
and the bricks lost their lowest 5 mm.
"""

from __future__ import annotations

import pytest

from zap.bench.suite import generate
from zap.perception import ObserveConfig, observe


@pytest.mark.parametrize(("family", "n_parts", "seed"), [("table", 3, 7), ("brick_build", 4, 7)])
def test_small_clean_scene_is_segmented_and_registered(tmp_path, family, n_parts, seed):
    assembly = generate(family, n_parts, seed)
    seg = observe(assembly, tmp_path, ObserveConfig()).segmentation
    assert seg["clusters"] == len(assembly), seg
    assert (seg["missed"], seg["merged"], seg["split"]) == (0, 0, 0), seg
    assoc = seg["association"]
    assert assoc["errors"] == 0 and assoc["identity_accuracy"] == 1.0, assoc
    # the fitted table is the table, not a mixture with the plate's top
    assert seg["height_threshold_m"] < 0.002
