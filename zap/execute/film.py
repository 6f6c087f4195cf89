"""Filming the rehearsal: MuJoCo's offscreen OpenGL renderer, else the project's CPU ray caster.

MuJoCo draws through OpenGL (on these machines Mesa's software EGL). Where no OpenGL
context can be created (no EGL, no OSMesa, no display) the video still comes out:
:class:`CpuRenderer` turns the geoms MuJoCo would draw (groups 0-2, not transparent)
into triangle meshes at each frame's poses (``data.geom_xpos`` / ``geom_xmat``) and
ray casts them with perception's Embree :class:`zap.perception.render.SceneRenderer`
from the same camera, in the geoms' own colours. Lambert shading, no shadows: plainer
and slower than OpenGL (docs/cell.md gives the seconds per frame), the same picture of
what moves where.
"""

from __future__ import annotations

import mujoco
import numpy as np
import trimesh

from zap.perception.camera import Camera
from zap.perception.render import RenderConfig, SceneRenderer

#: MuJoCo's default scene shows geom groups 0, 1 and 2 (collision pieces of parts are group 3).
VISIBLE_GROUPS = 3
RENDERERS = ("auto", "mujoco", "cpu")


class MujocoRenderer:
    """MuJoCo's offscreen renderer; raises when no OpenGL context can be created."""

    name = "mujoco"

    def __init__(self, model: mujoco.MjModel, height: int, width: int, camera: str):
        self._renderer = mujoco.Renderer(model, height, width)
        self.camera = camera

    def render(self, data: mujoco.MjData) -> np.ndarray:
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()


class CpuRenderer:
    """The visible geoms ray cast on the CPU from a model camera (no OpenGL, GPU or display)."""

    name = "cpu"

    def __init__(self, model: mujoco.MjModel, height: int, width: int, camera: str):
        self.model, self.height, self.width = model, height, width
        self.camera_id = model.camera(camera).id
        self.geoms: list[tuple[int, np.ndarray, np.ndarray]] = []  # geom, local vertices, faces
        colours = []
        for g in range(model.ngeom):
            rgba = model.mat_rgba[model.geom_matid[g]] if model.geom_matid[g] >= 0 else model.geom_rgba[g]
            if model.geom_group[g] >= VISIBLE_GROUPS or rgba[3] <= 0:
                continue
            local = geom_mesh(model, g)
            if local is not None:
                self.geoms.append((g, np.asarray(local.vertices), np.asarray(local.faces)))
                colours.append(rgba[:3])
        self.colours = np.array(colours, dtype=float)
        self.config = RenderConfig(table=False)  # the table is a geom of the cell

    def render(self, data: mujoco.MjData) -> np.ndarray:
        meshes = [trimesh.Trimesh(verts @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g], faces,
                                  process=False) for g, verts, faces in self.geoms]
        return SceneRenderer(meshes, self.config, self.colours).render(self._camera(data)).rgb

    def _camera(self, data: mujoco.MjData) -> Camera:
        """The model camera as perception's pinhole: MuJoCo's looks along -z with y up, the
        OpenCV convention along +z with y down; ``fovy`` is vertical, pixels are square."""
        c = self.camera_id
        to_world = np.eye(4)
        to_world[:3, :3] = data.cam_xmat[c].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        to_world[:3, 3] = data.cam_xpos[c]
        f = 0.5 * self.height / np.tan(np.radians(self.model.cam_fovy[c]) / 2)
        k = np.array([[f, 0.0, self.width / 2], [0.0, f, self.height / 2], [0.0, 0.0, 1.0]])
        return Camera(self.width, self.height, k, np.linalg.inv(to_world))


def geom_mesh(model: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
    """Geom ``g`` as triangles in its own frame (None for planes and height fields)."""
    kind, size = model.geom_type[g], model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        m = model.geom_dataid[g]
        verts = model.mesh_vert[model.mesh_vertadr[m]:model.mesh_vertadr[m] + model.mesh_vertnum[m]]
        faces = model.mesh_face[model.mesh_faceadr[m]:model.mesh_faceadr[m] + model.mesh_facenum[m]]
        return trimesh.Trimesh(verts, faces, process=False)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[12, 12])
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=2)
        sphere.vertices *= size
        return sphere
    return None


def frame_renderer(model: mujoco.MjModel, height: int, width: int, camera: str = "overview",
                   kind: str = "auto") -> tuple[MujocoRenderer | CpuRenderer, str | None]:
    """The renderer of ``kind`` (``auto``: MuJoCo's when an OpenGL context can be created, else
    the CPU one) and why OpenGL was not used (None when it was, or was not asked for)."""
    if kind not in RENDERERS:
        raise ValueError(f"renderer {kind!r}: one of {', '.join(RENDERERS)}")
    if kind == "cpu":
        return CpuRenderer(model, height, width, camera), None
    try:
        return MujocoRenderer(model, height, width, camera), None
    except Exception as exc:  # no OpenGL at all: the CPU renderer films it  # noqa: BLE001
        if kind == "mujoco":
            raise
        return CpuRenderer(model, height, width, camera), f"{type(exc).__name__}: {exc}"
