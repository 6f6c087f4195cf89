"""Axes worth trying: principal axes, and screw axes fitted to where two parts meet.

Pins, legs and threads are rarely axis-aligned (the FurnitureBench stool's
legs are tilted 15 degrees), so besides the cube directions each part gets the
axes of its mating regions. A mating region that can slide on itself under a
screw motion (a cylinder, a hole, a thread, a seat face around them) has
normal lines in a *linear line complex*: with velocity field v(x) = abar + a x x
of the screw, every normal n at x satisfies n . abar + (x x n) . a = 0. Fitting
(a, abar) by least squares with |a| = 1 (Pottmann and Randrup's kinematic
surface fitting) gives the axis direction a, a point a x abar and the pitch
2*pi*(a . abar) in one linear solve, and a thread's flanks fix the pitch that a
plain cylinder leaves free. It is a 6x6 eigenproblem, written out here because
no maintained library offers it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from zap.verify.samples import SurfaceSamples

#: Too few samples in a mating region give no trustworthy axis.
MIN_REGION_SAMPLES = 30
#: Region normals must spread over two dimensions (not one flat face) to define an axis.
MIN_SPREAD = 0.1
#: Share of region samples whose normal is within ~11 degrees of perpendicular to the motion.
MIN_FIT_SHARE = 0.6
#: Normals whose sideways spread is below this leave the pitch free (a plain cylinder).
MIN_AXIAL_SPREAD = 0.02
#: Samples whose normal has at least this axial component are thread flanks (not cylinder).
MIN_FLANK = 0.15


@dataclass(frozen=True)
class MatingAxis:
    """Screw axis of a mating region on the moving part, with its radius and pitch estimate."""

    direction: np.ndarray  # unit
    point: np.ndarray  # on the axis, near the region's centre
    radius: float  # largest distance of the region's samples from the axis
    pitch_estimate: float | None  # signed (right-handed > 0); None when the pitch is free
    fit_share: float  # share of region normals consistent with the fitted screw


def principal_axes(vertices: np.ndarray) -> list[np.ndarray]:
    """Principal directions of the vertex cloud (an elongated part slides along its long axis)."""
    centred = vertices - vertices.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    return [vecs[:, k] for k in range(3)]


def mating_region(moving: SurfaceSamples, fixed_tree: cKDTree, reach: float) -> np.ndarray:
    """Indices of the moving part's samples within ``reach`` of the fixed part's samples."""
    dist, _ = fixed_tree.query(moving.points, distance_upper_bound=reach)
    return np.flatnonzero(np.isfinite(dist))


def fit_axis(points: np.ndarray, normals: np.ndarray) -> MatingAxis | None:
    """Least-squares screw axis of a region, or None when the region is flat or too small."""
    if len(points) < MIN_REGION_SAMPLES:
        return None
    spread = np.linalg.eigvalsh(normals.T @ normals / len(normals))
    if spread[1] < MIN_SPREAD:
        return None
    centre = points.mean(axis=0)
    scale = float(np.linalg.norm(points - centre, axis=1).max()) or 1.0
    x = (points - centre) / scale
    moment = np.cross(x, normals)
    big_a, big_b, big_c = normals.T @ normals, normals.T @ moment, moment.T @ moment
    pinv = np.linalg.pinv(big_a, rcond=1e-6)
    reduced = big_c - big_b.T @ pinv @ big_b
    _, vecs = np.linalg.eigh(0.5 * (reduced + reduced.T))
    a = vecs[:, 0]
    abar = -pinv @ big_b @ a
    velocity = abar[None, :] + np.cross(a, x)
    speed = np.linalg.norm(velocity, axis=1)
    residual = np.abs(np.einsum("ij,ij->i", normals, velocity)) / np.maximum(speed, 1e-12)
    share = float(np.mean(residual < 0.2))
    if share < MIN_FIT_SHARE:
        return None
    point = centre + scale * np.cross(a, abar)
    rel = points - point
    radial = rel - np.outer(rel @ a, a)
    radius = float(np.linalg.norm(radial, axis=1).max())
    pitch = None
    axial_spread = float(np.linalg.eigvalsh(big_a / len(normals))[0])
    h = float(a @ abar) * scale  # translation per radian, metres
    if axial_spread >= MIN_AXIAL_SPREAD and abs(h) > 1e-9:
        pitch = 2 * np.pi * h
    return MatingAxis(direction=a, point=point, radius=radius, pitch_estimate=pitch,
                      fit_share=share)


def snapped(axis: MatingAxis, points: np.ndarray, normals: np.ndarray,
            directions: list[np.ndarray], degrees: float) -> list[MatingAxis]:
    """The fitted axis moved onto any of ``directions`` within ``degrees`` (point and pitch refit).

    Tessellated threads bias the free fit by a few tenths of a degree, which over
    a long engagement is more than the tolerance; CAD threads almost always run
    along a principal or coordinate axis, so those are tried first.
    """
    found = []
    limit = np.cos(np.radians(degrees))
    for d in directions:
        d = np.asarray(d, dtype=float) / np.linalg.norm(d)
        d = d if d @ axis.direction >= 0 else -d
        if d @ axis.direction < limit or np.allclose(d, axis.direction, atol=1e-12):
            continue
        if any(np.allclose(d, f.direction) for f in found):
            continue
        point = axis_point(points, normals, d)
        rel = points - point
        radius = float(np.linalg.norm(rel - np.outer(rel @ d, d), axis=1).max())
        found.append(MatingAxis(direction=d, point=point, radius=radius,
                                pitch_estimate=flank_pitch(points, normals, d, point),
                                fit_share=axis.fit_share))
    return found


def axis_point(points: np.ndarray, normals: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Point nearest (least squares) to the normal lines projected across ``direction``.

    Flank normals of a thread miss the axis sideways (by the helix angle), so the
    cylindrical samples are used where there are enough of them.
    """
    plain = np.abs(normals @ direction) <= MIN_FLANK
    if plain.sum() >= MIN_REGION_SAMPLES:
        points, normals = points[plain], normals[plain]
    proj = normals - np.outer(normals @ direction, direction)
    lengths = np.linalg.norm(proj, axis=1)
    ok = lengths > 1e-6
    m, x = proj[ok] / lengths[ok, None], points[ok]
    lhs = len(m) * np.eye(3) - m.T @ m + np.outer(direction, direction)
    rhs = (x - np.einsum("ij,ij->i", x, m)[:, None] * m).sum(axis=0)
    rhs += direction * (points.mean(axis=0) @ direction)
    # Least squares, not solve: when every normal in the region points the same way
    # sideways (a flat face seen as the region) the system is singular; the minimum-norm
    # point then still lies on the fitted line family and the screw search simply fails.
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]


def flank_pitch(points: np.ndarray, normals: np.ndarray, direction: np.ndarray,
                point: np.ndarray) -> float | None:
    """Pitch fixed by the region's flanks about a given axis (n.a + k n.(a x (x - c)) = 0).

    Only flank samples count: on a faceted cylinder n.a = 0 but the lever is not
    (facet normals are radial only at facet centres), which would bias k to 0.
    """
    axial = normals @ direction
    flank = np.abs(axial) > MIN_FLANK
    points, normals, axial = points[flank], normals[flank], axial[flank]
    lever = np.einsum("ij,ij->i", normals, np.cross(direction, points - point))
    denom = float(lever @ lever)
    if denom <= 1e-12:
        return None
    k = -float(axial @ lever) / denom
    return 2 * np.pi / k if abs(k) > 1e-9 else None
