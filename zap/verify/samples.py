"""Surface samples of a part and their inward offsets (samples of the eroded solid).

Why erosion: a motion is allowed to keep a pair's contact and its initial
overlap, but not to cut deeper than ``depth``. Point ``x`` of part B lies more
than ``depth`` inside part A exactly when ``x`` is inside A eroded by
``depth``; so instead of signed-distance queries (tens of microseconds each on
8000-face meshes), the sweep casts rays from samples of the eroded surface of
one part against the plain surface of the other, both ways. Offsetting a
sample along its inward normal is only exact on smooth regions: near edges and
in thin walls the offset point may land closer to another face, so each
offset is limited to half the wall thickness along the normal and points
that end up near another face (a star of short rays) are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from zap.verify.motions import cube_directions
from zap.verify.raycast import EPS, RayScene

#: Offsets under this share of the requested depth (walls thinner than that) are dropped.
MIN_OFFSET_SHARE = 0.5
#: A probe star of 14 directions (faces and corners of the cube), and how far it reaches.
_PROBES = np.array([d for d in cube_directions() if np.count_nonzero(d) in (1, 3)])
PROBE_REACH = 0.7


@dataclass(frozen=True)
class SurfaceSamples:
    points: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3), outward unit

    def __len__(self) -> int:
        return len(self.points)


def surface_samples(mesh: trimesh.Trimesh, count: int, seed: int) -> SurfaceSamples:
    """Vertices (they catch sharp features) plus area-uniform samples with their face normals."""
    points, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    normals = np.asarray(mesh.face_normals)[faces]
    return SurfaceSamples(np.vstack([mesh.vertices, points]),
                          np.vstack([mesh.vertex_normals, normals]))


def eroded_points(samples: SurfaceSamples, own: RayScene, depth: float) -> np.ndarray:
    """Points about ``depth`` inside the part: samples of its surface eroded by ``depth``."""
    inward = -samples.normals
    thickness = np.full(len(samples), np.inf)
    prim, tfar = own.first_hits(samples.points + inward * EPS, inward,
                                np.full(len(samples), 4 * depth))
    thickness[prim >= 0] = tfar[prim >= 0]
    offset = np.minimum(depth, 0.5 * thickness)
    keep = offset >= MIN_OFFSET_SHARE * depth
    points = samples.points[keep] + inward[keep] * offset[keep, None]
    offset = offset[keep]
    near = np.zeros(len(points), dtype=bool)
    for probe in _PROBES:
        dirs = np.broadcast_to(probe, points.shape)
        near |= own.any_hit(points, dirs, PROBE_REACH * offset)
    return points[~near]
