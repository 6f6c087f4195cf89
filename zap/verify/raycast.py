"""Ray queries against one part's surface with Embree (through ``embreex``, as trimesh uses it).

The sweep test needs, per ray, only "does this segment *enter* the solid?", with
a per-ray length. trimesh's ray wrapper gives first hits without a length limit
or the hit distance in one call, so the Embree scene is driven directly: one
call returns ``tfar`` and the primitive id for millions of rays per second.
"""

from __future__ import annotations

import numpy as np
import trimesh
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

#: Step past an exit hit before casting on (metres; far below any tolerance).
EPS = 1e-7


class RayScene:
    """Embree BVH over one mesh in its assembled pose."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene=self.scene, vertices=np.asarray(mesh.triangles, dtype=np.float32))
        self.normals = np.asarray(mesh.face_normals, dtype=float)

    def first_hits(self, origins: np.ndarray, dirs: np.ndarray,
                   lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Primitive id (-1 for none) and distance of the first hit within each ray's length."""
        if len(origins) == 0:
            return np.zeros(0, dtype=int), np.zeros(0)
        out = self.scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                             np.ascontiguousarray(dirs, dtype=np.float32),
                             dists=np.ascontiguousarray(lengths, dtype=np.float32), output=1)
        return np.asarray(out["primID"], dtype=int), np.asarray(out["tfar"], dtype=float)

    def any_hit(self, origins: np.ndarray, dirs: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        prim, _ = self.first_hits(origins, dirs, lengths)
        return prim >= 0

    def entering(self, origins: np.ndarray, dirs: np.ndarray, lengths: np.ndarray,
                 rounds: int = 8) -> np.ndarray:
        """Mask of rays (unit ``dirs``) that cross into the solid within their length.

        A ray that starts inside (a pair may overlap in the assembled state)
        first meets a back face; it is cast on from there, so only a crossing
        from outside to inside counts.
        """
        result = np.zeros(len(origins), dtype=bool)
        idx = np.arange(len(origins))
        for _ in range(rounds):
            if len(idx) == 0:
                break
            prim, tfar = self.first_hits(origins, dirs, lengths)
            hit = prim >= 0
            facing = np.einsum("ij,ij->i", self.normals[np.where(hit, prim, 0)], dirs)
            enter = hit & (facing < 0)
            result[idx[enter]] = True
            again = hit & ~enter & (tfar + EPS < lengths)
            step = tfar[again] + EPS
            idx = idx[again]
            origins = origins[again] + dirs[again] * step[:, None]
            dirs = dirs[again]
            lengths = lengths[again] - step
        return result
