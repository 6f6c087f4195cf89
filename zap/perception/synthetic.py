"""Seeded assemblies of manifold3d primitives for perception tests and benchmarks.

Perception only needs parts of varied shape and size (plates, pegs, tubes,
brackets, drilled blocks, from 1 to 12 cm), in arbitrary assembled orientations
so that staging has to find a resting face; it does not need a meaningful
product. The procedural benchmark suite (``zap.bench.suite``) sits above this
layer and builds real products; these are for measuring this stage on its own.
"""

from __future__ import annotations

import manifold3d as mf
import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from zap.assembly import Assembly, Part

SHAPES = ("plate", "peg", "tube", "bracket", "drilled", "cross")


def primitive(shape: str, size: float, rng: np.random.Generator) -> mf.Manifold:
    """One solid roughly ``size`` metres across."""
    s = size
    if shape == "plate":
        return mf.Manifold.cube([s, s * rng.uniform(0.4, 0.9), s * rng.uniform(0.08, 0.2)], True)
    if shape == "peg":
        return mf.Manifold.cylinder(s, s * rng.uniform(0.08, 0.2), circular_segments=32,
                                    center=True)
    if shape == "tube":
        outer = mf.Manifold.cylinder(s * 0.4, s * 0.5, circular_segments=48, center=True)
        return outer - mf.Manifold.cylinder(s, s * 0.33, circular_segments=48, center=True)
    if shape == "bracket":
        t = s * 0.15
        base = mf.Manifold.cube([s, s * 0.5, t], True)
        wall = mf.Manifold.cube([t, s * 0.5, s * 0.6], True).translate([(s - t) / 2, 0, s * 0.3])
        return base + wall
    if shape == "drilled":
        block = mf.Manifold.cube([s, s * 0.6, s * 0.4], True)
        for x in (-0.25 * s, 0.25 * s):
            block -= mf.Manifold.cylinder(s, s * 0.1, circular_segments=24,
                                          center=True).translate([x, 0, 0])
        return block
    bar = mf.Manifold.cube([s, s * 0.2, s * 0.2], True)
    return bar + bar.rotate([0, 0, 90])


def to_trimesh(solid: mf.Manifold) -> trimesh.Trimesh:
    mesh = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts))


def primitive_assembly(n_parts: int, seed: int = 0, size: tuple[float, float] = (0.02, 0.12),
                       name: str | None = None) -> Assembly:
    """``n_parts`` random primitives, each randomly turned, stacked along z (assembled pose)."""
    rng = np.random.default_rng(seed)
    parts: dict[str, Part] = {}
    z = 0.0
    for i in range(n_parts):
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        solid = primitive(shape, float(rng.uniform(*size)), rng)
        mesh = to_trimesh(solid)
        turn = np.eye(4)
        turn[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
        mesh.apply_transform(turn)
        mesh.apply_translation([0.0, 0.0, z - mesh.bounds[0, 2]])
        z = float(mesh.bounds[1, 2])
        parts[str(i)] = Part(id=str(i), mesh=mesh, name=shape)
    return Assembly(name=name or f"primitives-{n_parts}-{seed}", parts=parts,
                    goal="assemble the parts into one object")
