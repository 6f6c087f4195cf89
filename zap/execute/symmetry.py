"""A part's rotational symmetries: the turns of its mesh that map it onto itself.

Why execution needs them: a symmetric part's turn about its axis is neither observable
nor physical. An axle lying on the table with any roll is the same object in the same
place, and registration reports whichever roll its alignment converged to. The plan's
grasp is fixed in the part's frame, so picking the axle from above needs the roll in
which that grasp comes from above; a set-down of it likewise. Each symmetry ``S`` gives
an equivalent description ``pose @ S`` of the part lying at ``pose``: the same occupied
space, so the insertion (which puts the part's frame on the verified path) is unchanged.

Written here because no library we depend on detects it from geometry: trimesh's
``Trimesh.symmetry`` reads only the principal moments of inertia (a cube and a cylinder
look alike to it), and an equal pair of moments does not make a part round.

A turn about a principal axis through the centre of mass is a symmetry when every vertex
and a sample of surface points land within :func:`tolerance` of the surface; products
of symmetries are symmetries, so the set is closed under composition.
"""

from __future__ import annotations

import hashlib

import numpy as np
import trimesh

from zap.execute.grasps import Grasp

#: Turns tried about each principal axis (degrees): every 15°, and the 5-fold ones.
ANGLES = tuple(sorted({round(360.0 * k / n, 6) for n in (2, 3, 4, 5, 6, 8, 12, 24) for k in range(1, n)}))
#: Surface points checked besides the vertices, and the few tested first (most turns fail at once).
SAMPLES, QUICK = 300, 24
#: Vertices checked at most (a random subset of a large mesh's).
CORNERS = 400
#: Two principal moments within this share of each other: the part may be round about the third axis.
MOMENT_SHARE = 0.02
#: Descriptions of a symmetric part's pose tried for one grasp (:func:`descriptions`).
DESCRIPTIONS = 6
#: Most symmetries kept (a round part: its turns, with and without the flip end over end).
LIMIT = 96


def tolerance(mesh: trimesh.Trimesh) -> float:
    """How far (m) a turned point may land from the surface: 2 % of the part's smallest
    extent, within 0.05–0.5 mm. A 24-sided axle of 7 mm turned by 7.5° moves its vertices
    0.03 mm off its facets; a 0.5 mm flat on it (a D-shaft) is no symmetry."""
    return float(np.clip(0.02 * float(np.min(mesh.extents)), 5e-5, 5e-4))


def symmetries(mesh: trimesh.Trimesh) -> np.ndarray:
    """The part's symmetries as (k, 4, 4) transforms in its mesh frame, the identity first
    (computed once per mesh geometry)."""
    digest = hashlib.sha1(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes()
                          + np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes()).hexdigest()
    if digest not in _FOUND:
        _FOUND[digest] = _find(mesh)
    return _FOUND[digest].copy()


_FOUND: dict[str, np.ndarray] = {}


def _find(mesh: trimesh.Trimesh) -> np.ndarray:
    centre = mesh.center_mass if mesh.is_watertight else mesh.centroid
    rng = np.random.default_rng(0)
    corners = np.asarray(mesh.vertices)
    corners = corners[rng.choice(len(corners), size=min(CORNERS, len(corners)), replace=False)]
    points = np.vstack([corners, trimesh.sample.sample_surface(mesh, SAMPLES, seed=0)[0]])
    quick = points[rng.choice(len(points), size=min(QUICK, len(points)), replace=False)]
    tol = tolerance(mesh)

    def maps_onto_itself(turn: np.ndarray) -> bool:
        for batch in (quick, points):
            _, distance, _ = trimesh.proximity.closest_point(mesh, trimesh.transform_points(batch, turn))
            if float(distance.max()) > tol:
                return False
        return True

    moments = np.asarray(mesh.principal_inertia_components, dtype=float)
    found = [np.eye(4)]
    for i, axis in enumerate(np.asarray(mesh.principal_inertia_vectors)):
        # a turn other than a half turn keeps the inertia only if the other two moments agree
        a, b = np.delete(moments, i)
        round_about = abs(a - b) <= MOMENT_SHARE * max(a, b, 1e-30)
        passed: list[float] = []
        for degrees in ANGLES if round_about else (180.0,):
            if any(abs(degrees / p - round(degrees / p)) < 1e-6 for p in passed):
                continue  # a multiple of a turn found: the closure has it
            turn = trimesh.transformations.rotation_matrix(np.radians(degrees), axis, centre)
            if maps_onto_itself(turn):
                found.append(turn)
                passed.append(degrees)
                if degrees == min(ANGLES):
                    break  # round to the finest turn tried: enough to choose a grasp's roll
    return _closure(found)


def _closure(generators: list[np.ndarray]) -> np.ndarray:
    """Every product of the generators (a finite group, up to rounding), at most LIMIT."""
    def key(t: np.ndarray) -> tuple:
        return tuple(np.round(t[:3, :3], 4).ravel())

    group = {key(g): g for g in generators}
    frontier = list(group.values())
    while frontier and len(group) < LIMIT:
        fresh = []
        for a in frontier:
            for b in generators:
                c = a @ b
                if key(c) not in group and len(group) < LIMIT:
                    group[key(c)] = c
                    fresh.append(c)
        frontier = fresh
    identity = key(np.eye(4))
    return np.array([group[identity], *(t for k, t in group.items() if k != identity)])


def equivalent_poses(mesh: trimesh.Trimesh, pose: np.ndarray) -> np.ndarray:
    """``pose @ S`` for every symmetry ``S``: the descriptions of the part lying at ``pose``
    (cell frame), the given one first."""
    return np.asarray(pose) @ symmetries(mesh)


def descriptions(mesh: trimesh.Trimesh, pose: np.ndarray, grasp: Grasp, limit: int = DESCRIPTIONS,
                 ) -> list[np.ndarray]:
    """The part lying at ``pose`` as its symmetries describe it, ``grasp`` most from above first
    (ties: the given description first). Descriptions that put the grasp's TCP in the same
    place (within 2 mm and 5°) are one; at most ``limit`` are kept."""
    poses = equivalent_poses(mesh, pose)
    down = [float((p[:3, :3] @ np.asarray(grasp.approach))[2]) for p in poses]
    kept: list[np.ndarray] = []
    tcps: list[np.ndarray] = []
    for k in sorted(range(len(poses)), key=lambda k: (round(down[k], 2), k)):
        tcp = poses[k] @ grasp.tcp_in_part()
        if not any(np.linalg.norm(tcp[:3, 3] - t[:3, 3]) < 2e-3
                   and np.trace(tcp[:3, :3].T @ t[:3, :3]) > 1 + 2 * np.cos(np.radians(5.0)) for t in tcps):
            kept.append(poses[k])
            tcps.append(tcp)
        if len(kept) == limit:
            break
    return kept
