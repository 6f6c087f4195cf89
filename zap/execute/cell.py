"""The robot cell as a MuJoCo model: table, fixture, staging area, cameras, UR5e + 2F-85, parts.

Frames (see docs/cell.md): the cell frame has its origin on the table top, z up. The
arm's base sits at ``CellConfig.mount`` on the table. Perception's staging frame
(its table frame, where registration poses live) is placed at ``staging_origin``;
the sub-assembly is built on a fixture whose top centre is at ``fixture_xy``, with
the base clamped in the plan's orientation (the base's lowest point on the fixture
top). Each part is a free body whose collision geometry is its convex decomposition.

The model is composed with ``MjSpec`` from the two robot files in ``assets``: the
gripper is attached at the arm's flange site. Geoms are split in two collision
classes: robot-vs-world and world-vs-world pairs are tested, and the robot's own links
against each other (the gripper against the arm too), except those joined by a joint or
driven together (base and shoulder, the gripper's linkage pieces).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from zap.assembly import Assembly
from zap.execute.convex import ConvexConfig, convex_pieces
from zap.execute.robot import ASSETS, GRIPPER, JOINTS

#: Collision bits: robot geoms collide with the world (bit 1 against the world's affinity 3) and
#: with the robot's own links (bit 4), the world's with each other; robot links joined by a joint
#: or welded together are excluded (:func:`_exclude_robot_neighbours`).
SELF_BIT = 4
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1 | SELF_BIT, SELF_BIT
#: A weld's constraint time constant (s): twice the 2 ms step, the stiffest MuJoCo keeps stable
#: (the default 0.02 s lets a welded part sag by millimetres in a second).
WELD_TIMECONST = 0.004
#: Weight of a weld's angular residual (rad) against its linear one (m): at 1, a small part
#: (centimetres) turns by degrees under its weight; at 10, by hundredths of a degree.
WELD_TORQUESCALE = 10.0
WORLD_CONTYPE, WORLD_CONAFFINITY = 2, 3


def pose_matrix(xyz: tuple[float, float, float], yaw: float = 0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    t[:3, 3] = xyz
    return t


@dataclass(frozen=True)
class CellConfig:
    """Where things are in the cell (metres, radians); every field is configurable."""

    mount_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_yaw: float = 0.0
    fixture_xy: tuple[float, float] = (0.45, 0.25)
    fixture_yaw: float = 0.0  # the fixture turned about the vertical (the plan's up is kept)
    fixture_auto: bool = True  # a product too large for fixture_xy is placed by place_fixture
    staging_origin: tuple[float, float] = (0.45, -0.30)
    regrasp_xy: tuple[float, float] = (0.0, -0.45)  # free table spot for setting a part down
    table_size: tuple[float, float] = (1.6, 1.4)  # x, y extent of the table top
    table_center: tuple[float, float] = (0.35, 0.0)
    fixture_margin: float = 0.01  # the fixture plate overhangs the base's footprint by this
    convex: ConvexConfig = field(default_factory=ConvexConfig)

    @property
    def mount(self) -> np.ndarray:
        return pose_matrix(self.mount_xyz, self.mount_yaw)

    @property
    def staging(self) -> np.ndarray:
        """Perception's staging frame -> cell frame (both have the table top at z = 0)."""
        return pose_matrix((*self.staging_origin, 0.0))


def assembly_pose(assembly: Assembly, base: str, rotation: np.ndarray, fixture_height: float,
                  config: CellConfig) -> np.ndarray:
    """Assembly frame -> cell frame: ``rotation`` applied, then ``fixture_yaw`` about the vertical,
    base's lowest point on the fixture top, the base's footprint centred on ``fixture_xy``."""
    rotation = Rotation.from_euler("z", config.fixture_yaw).as_matrix() @ np.asarray(rotation)
    verts = np.asarray(assembly.part(base).mesh.vertices) @ rotation.T
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = [config.fixture_xy[0] - (lo[0] + hi[0]) / 2, config.fixture_xy[1] - (lo[1] + hi[1]) / 2,
                fixture_height - lo[2]]
    return t


#: Farthest (m) from the arm's base axis a product's footprint may reach at ``fixture_xy``
#: before :func:`place_fixture` moves it (the UR5e reaches 0.85 m, less with the gripper
#: pointing down over the product).
FIXTURE_REACH = 0.75
#: Clearance (m) from the arm's base axis to the near side of a product placed by
#: :func:`place_fixture` (the base and shoulder links are 0.09 m in radius).
FIXTURE_KEEPOUT = 0.15


def place_fixture(assembly: Assembly, base: str, rotation: np.ndarray, config: CellConfig) -> CellConfig:
    """The cell with the fixture where the arm reaches the whole product (in the plan's orientation).

    At ``fixture_xy`` (0.45, 0.25) the far side of a product 0.7-1 m long (furniture) is out
    of the UR5e's reach. Such a product (footprint reaching past :data:`FIXTURE_REACH`
    from the arm's base axis there) is turned about the vertical so that its long side
    faces the arm, and set on the far side of the arm from the staging area (+y), its near
    side :data:`FIXTURE_KEEPOUT` from the arm's base axis: a 0.78 x 0.34 m bookcase then
    reaches 0.59 m at its far corners instead of 0.91 m. A product that fits, or an explicit
    ``fixture_xy`` (``fixture_auto`` False), is left where it is. The plan's up is kept:
    turning about the vertical changes nothing the planner checked."""
    if not config.fixture_auto:
        return config
    rot = np.asarray(rotation, dtype=float)
    verts = np.vstack([np.asarray(assembly.part(p).mesh.vertices) for p in assembly.ids]) @ rot.T
    base_verts = np.asarray(assembly.part(base).mesh.vertices) @ rot.T
    mount = np.asarray(config.mount_xyz[:2])

    def footprint(yaw: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        turn = Rotation.from_euler("z", yaw).as_matrix()[:2, :2]
        xy, bxy = verts[:, :2] @ turn.T, base_verts[:, :2] @ turn.T
        return xy.min(axis=0), xy.max(axis=0), (bxy.min(axis=0) + bxy.max(axis=0)) / 2

    lo, hi, centre = footprint(config.fixture_yaw)
    shift = np.asarray(config.fixture_xy) - centre  # the product's footprint moves with the base's
    corners = np.array([[x, y] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])]) + shift
    if np.linalg.norm(corners - mount, axis=1).max() <= FIXTURE_REACH:
        return config
    extents = hi - lo
    yaw = config.fixture_yaw + (0.0 if extents[0] >= extents[1] else np.pi / 2)  # long side along x
    lo, hi, centre = footprint(yaw)
    middle = np.array([mount[0], mount[1] + FIXTURE_KEEPOUT + (hi[1] - lo[1]) / 2])
    xy = middle + centre - (lo + hi) / 2
    return replace(config, fixture_xy=(float(xy[0]), float(xy[1])), fixture_yaw=float(yaw))


@dataclass
class CellModel:
    """A compiled cell: the MuJoCo model and data, and the geom ids of each kind of thing."""

    model: mujoco.MjModel
    data: mujoco.MjData
    arm_qpos: np.ndarray  # qpos addresses of the 6 arm joints
    finger_qpos: list[tuple[int, float]]  # (qpos address, factor) of the gripper linkage
    part_qpos: dict[str, int]  # free-joint qpos address of each part
    part_of_geom: dict[int, str]  # collision geom -> part id
    robot_geoms: set[int]
    gripper_geoms: set[int]
    fixed_geoms: dict[int, str]  # table / fixture geoms -> "table" | "fixture"
    meshes: dict[str, trimesh.Trimesh] = field(default_factory=dict)  # true part meshes

    def set_arm(self, q: np.ndarray) -> None:
        self.data.qpos[self.arm_qpos] = q

    def set_gripper(self, width: float) -> None:
        angle = GRIPPER.angle_for(width)
        for adr, factor in self.finger_qpos:
            self.data.qpos[adr] = factor * angle

    def set_part(self, part: str, pose: np.ndarray) -> None:
        adr = self.part_qpos[part]
        self.data.qpos[adr:adr + 3] = pose[:3, 3]
        quat = Rotation.from_matrix(pose[:3, :3]).as_quat()  # x, y, z, w
        self.data.qpos[adr + 3:adr + 7] = [quat[3], *quat[:3]]

    def part_pose(self, part: str) -> np.ndarray:
        adr = self.part_qpos[part]
        t = np.eye(4)
        w, x, y, z = self.data.qpos[adr + 3:adr + 7]
        t[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
        t[:3, 3] = self.data.qpos[adr:adr + 3]
        return t

    def site_pose(self, name: str) -> np.ndarray:
        sid = self.model.site(name).id
        t = np.eye(4)
        t[:3, :3] = self.data.site_xmat[sid].reshape(3, 3)
        t[:3, 3] = self.data.site_xpos[sid]
        return t

    def label(self, geom: int) -> str:
        """'robot', 'gripper', 'table', 'fixture' or 'part:<id>'."""
        if geom in self.gripper_geoms:
            return "gripper"
        if geom in self.robot_geoms:
            return "robot"
        if geom in self.fixed_geoms:
            return self.fixed_geoms[geom]
        return f"part:{self.part_of_geom[geom]}"

    def contacts(self, depth: float = 0.0, keep=None, first: bool = False) -> list[tuple[str, str, float]]:
        """Contacts deeper than ``depth`` at the current qpos: (label, label, penetration in metres).

        A part collides as convex pieces that may bulge past its real surface (into a hood,
        a hole); a contact whose point lies outside a part's real mesh by more than
        ``depth`` is such an artefact and is dropped. ``keep(label, label)`` selects the
        pairs wanted before that test (a signed distance to the mesh, the costly part), and
        ``first`` stops at the first contact kept: a validity check needs no more.
        """
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        out = []
        con = self.data.contact  # arrays over the ncon contacts
        for k in np.flatnonzero(con.dist < -depth):
            g1, g2 = int(con.geom1[k]), int(con.geom2[k])
            a, b = self.label(g1), self.label(g2)
            if keep is not None and not keep(a, b):
                continue
            if any(self.outside_mesh(g, con.pos[k], depth) for g in (g1, g2)):
                continue
            out.append((a, b, float(-con.dist[k])))
            if first:
                break
        return out

    def world_collides_with(self, part: str | None) -> None:
        """Let the world's geoms collide with the robot and with ``part`` only (None: no part),
        not with each other: motion checks judge what the robot moves, and the scene's own
        contacts (parts resting on the table, mates in the assembly) would only cost time.
        :func:`build_cell` leaves every world pair on; this is for the motion planner's model."""
        m = self.model
        for g, pid in self.part_of_geom.items():
            m.geom_contype[g] = WORLD_CONTYPE | (ROBOT_CONTYPE if pid == part else 0)
        for g in [*self.part_of_geom, *self.fixed_geoms]:
            m.geom_conaffinity[g] = WORLD_CONAFFINITY & ROBOT_CONTYPE
        # MuJoCo's broad phase filters bodies first, by the union of their geoms' bits
        bodies = {int(m.geom_bodyid[g]) for g in [*self.part_of_geom, *self.fixed_geoms]}
        for body in bodies:
            geoms = np.flatnonzero(m.geom_bodyid == body)
            m.body_contype[body] = np.bitwise_or.reduce(m.geom_contype[geoms])
            m.body_conaffinity[body] = np.bitwise_or.reduce(m.geom_conaffinity[geoms])

    def outside_mesh(self, geom: int, point: np.ndarray, depth: float) -> bool:
        pid = self.part_of_geom.get(geom)
        if pid is None or pid not in self.meshes:
            return False
        body = self.model.geom_bodyid[geom]
        local = self.data.xmat[body].reshape(3, 3).T @ (point - self.data.xpos[body])
        mesh = self.meshes[pid]
        if not mesh.is_watertight:
            return False
        # trimesh: positive inside; the contact midpoint of a real penetration is inside
        return float(trimesh.proximity.signed_distance(mesh, local[None])[0]) < -max(depth, 1e-4)


def _add_part(spec: mujoco.MjSpec, assembly: Assembly, pid: str, index: int,
              convex: ConvexConfig, pose: np.ndarray | None = None, clamped: bool = False) -> None:
    """A part body at ``pose`` (identity when None): free (its starting pose), or clamped there."""
    mesh = assembly.part(pid).mesh
    t = np.eye(4) if pose is None else pose
    q = Rotation.from_matrix(t[:3, :3]).as_quat()
    body = spec.worldbody.add_body(name=f"part/{pid}", pos=t[:3, 3], quat=[q[3], *q[:3]])
    if not clamped:
        body.add_freejoint(name=f"part/{pid}/free")
    visual = spec.add_mesh(name=f"part/{pid}/visual")
    visual.uservert = np.asarray(mesh.vertices, dtype=np.float32).ravel().tolist()
    visual.userface = np.asarray(mesh.faces, dtype=np.int32).ravel().tolist()
    colour = [*np.array(_PALETTE[index % len(_PALETTE)]) / 255.0, 1.0]
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"part/{pid}/visual", contype=0,
                  conaffinity=0, group=1, rgba=colour, density=0.0)
    volume = abs(float(mesh.volume)) if mesh.is_watertight else float(mesh.convex_hull.volume)
    pieces = convex_pieces(mesh, convex)
    hull_volume = sum(float(_hull_volume(p)) for p in pieces) or 1.0
    density = 700.0 * volume / hull_volume  # wood-like, spread over the pieces' volume
    for k, verts in enumerate(pieces):
        m = spec.add_mesh(name=f"part/{pid}/convex{k}")
        m.uservert = np.asarray(verts, dtype=np.float32).ravel().tolist()
        body.add_geom(name=f"part/{pid}/col{k}", type=mujoco.mjtGeom.mjGEOM_MESH,
                      meshname=f"part/{pid}/convex{k}", contype=WORLD_CONTYPE,
                      conaffinity=WORLD_CONAFFINITY, group=3, rgba=colour, density=density,
                      friction=[0.5, 0.005, 0.0001])


def _hull_volume(verts: np.ndarray) -> float:
    from scipy.spatial import ConvexHull

    try:
        return float(ConvexHull(verts).volume)
    except Exception:  # degenerate (flat) piece: no volume  # noqa: BLE001
        return 0.0


_PALETTE = [(230, 159, 0), (86, 180, 233), (0, 158, 115), (240, 228, 66), (0, 114, 178),
            (213, 94, 0), (204, 121, 167), (150, 150, 150)]


#: MuJoCo's arena (bytes). MuJoCo sizes it from the model, too small once many convex
#: pieces touch (a 10-part toy: 322 contacts, 1330 constraints overflowed 15 MB); the
#: gravity second grows it when a step runs out (:func:`zap.execute.rehearse.gravity_drift`).
ARENA = 64 << 20


def build_cell(assembly: Assembly, asm_pose: np.ndarray, base: str, config: CellConfig,
               fixture_height: float = 0.0, cameras: dict[str, np.ndarray] | None = None,
               robot: bool = True, parts: list[str] | None = None,
               fixed: dict[str, np.ndarray] | None = None,
               start: dict[str, np.ndarray] | None = None,
               welds: list[tuple[str, str]] = (), memory: int = ARENA) -> CellModel:
    """Compose the cell for ``assembly`` (parts start at the origin; place them with set_part).

    ``asm_pose`` maps the assembly frame to the cell frame (see :func:`assembly_pose`);
    the fixture plate is sized to the base's footprint in that pose. ``cameras`` maps a
    view name to its camera-to-cell 4x4 (OpenCV axes: z forward, y down). ``parts`` limits
    the parts modelled (default all); those in ``fixed`` (id -> pose) are clamped there.
    ``start`` gives free parts their initial pose (the model's ``qpos0``); ``welds`` pairs
    of parts get a MuJoCo weld equality holding their relative pose at ``qpos0`` (so give
    both a ``start`` or ``fixed`` pose) and no contact between them. ``memory`` is MuJoCo's
    arena in bytes.
    """
    fixed = fixed or {}
    part_ids = [pid for pid in assembly.ids if parts is None or pid in parts]
    spec = mujoco.MjSpec()
    spec.memory = memory
    spec.option.timestep = 0.002
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.option.noslip_iterations = 3
    world = spec.worldbody
    tx, ty = config.table_center
    sx, sy = config.table_size
    world.add_light(pos=[tx, ty, 2.5], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx / 2, sy / 2, 0.02],
                   pos=[tx, ty, -0.02], rgba=[0.75, 0.7, 0.62, 1], contype=WORLD_CONTYPE,
                   conaffinity=WORLD_CONAFFINITY, friction=[0.5, 0.005, 0.0001])
    statics = {"table": "table"}
    if fixture_height > 0:
        verts = np.asarray(assembly.part(base).mesh.vertices) @ asm_pose[:3, :3].T + asm_pose[:3, 3]
        lo, hi = verts.min(axis=0) - config.fixture_margin, verts.max(axis=0) + config.fixture_margin
        world.add_geom(name="fixture", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, fixture_height / 2],
                       pos=[(hi[0] + lo[0]) / 2, (hi[1] + lo[1]) / 2, fixture_height / 2],
                       rgba=[0.3, 0.3, 0.35, 1], contype=WORLD_CONTYPE, conaffinity=WORLD_CONAFFINITY)
        statics["fixture"] = "fixture"
    for name, cam in (cameras or {}).items():
        # MuJoCo cameras look along -z with y up; OpenCV's look along +z with y down
        rot = cam[:3, :3] @ np.diag([1.0, -1.0, -1.0])
        q = Rotation.from_matrix(rot).as_quat()
        world.add_camera(name=f"cam/{name}", pos=cam[:3, 3], quat=[q[3], *q[:3]], fovy=42)
    world.add_camera(name="overview", pos=[1.55, -1.05, 1.05], xyaxes=[0.6, 0.8, 0, -0.33, 0.25, 0.91],
                     fovy=45)
    if robot:
        arm = mujoco.MjSpec.from_file(str(ASSETS / "ur5e" / "ur5e.xml"))
        grip = mujoco.MjSpec.from_file(str(ASSETS / "robotiq_2f85" / "robotiq_2f85.xml"))
        mount = config.mount
        q = Rotation.from_matrix(mount[:3, :3]).as_quat()
        frame = world.add_frame(pos=mount[:3, 3], quat=[q[3], *q[:3]])
        spec.attach(arm, prefix="arm/", frame=frame)
        spec.attach(grip, prefix="grip/", site=spec.site("arm/flange"))
    for pid in part_ids:
        _add_part(spec, assembly, pid, assembly.ids.index(pid), config.convex,
                  fixed.get(pid, (start or {}).get(pid)), pid in fixed)
    for a, b in welds:
        weld = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                                 name1=f"part/{a}", name2=f"part/{b}", solref=[WELD_TIMECONST, 1.0])
        # anchor 0, relative pose all zeros (= taken from qpos0), torque scale: spec's default
        # data is a joint equality's polynomial, which would shift the anchor
        weld.data = np.array([0.0] * 10 + [WELD_TORQUESCALE, 0.0])
        spec.add_exclude(bodyname1=f"part/{a}", bodyname2=f"part/{b}")  # one rigid body now
    for g in spec.geoms:
        if g.name == "arm/base_col":  # bolted to the table: its contact with it is the mount
            g.contype, g.conaffinity = SELF_BIT, SELF_BIT
        elif g.name.startswith(("arm/", "grip/")):
            g.contype, g.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    if robot:
        _exclude_robot_neighbours(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    robot_geoms, gripper_geoms, part_of_geom, fixed_geoms = set(), set(), {}, {}
    for gid in range(model.ngeom):
        name = model.geom(gid).name
        if name.startswith("arm/"):
            robot_geoms.add(gid)
        elif name.startswith("grip/"):
            robot_geoms.add(gid)
            gripper_geoms.add(gid)
        elif name.startswith("part/"):
            part_of_geom[gid] = name.split("/")[1]
        elif name in statics:
            fixed_geoms[gid] = statics[name]
    arm_qpos = np.array([model.joint(f"arm/{j}").qposadr[0] for j in JOINTS]) if robot else np.array([], int)
    fingers = [(int(model.joint(f"grip/{j}").qposadr[0]), f) for j, f in GRIPPER.linkage] if robot else []
    part_qpos = {pid: int(model.joint(f"part/{pid}/free").qposadr[0]) for pid in part_ids if pid not in fixed}
    return CellModel(model, data, arm_qpos, fingers, part_qpos, part_of_geom, robot_geoms,
                     gripper_geoms, fixed_geoms, {pid: assembly.part(pid).mesh for pid in part_ids})


def _exclude_robot_neighbours(spec: mujoco.MjSpec) -> None:
    """No self-contact between robot links that always touch: the base and the shoulder
    (joined by the pan joint; MuJoCo's parent filter skips them only when the parent moves,
    and the base is welded to the world), and the 2F-85's linkage pieces among themselves
    (driven together, their hulls overlap at the pivots). Every other pair of robot links,
    the gripper against the arm included, is checked: the arm must not fold into itself."""
    spec.add_exclude(bodyname1="arm/base", bodyname2="arm/shoulder_link")
    grip = [b.name for b in spec.bodies if b.name.startswith("grip/")]
    for k, a in enumerate(grip):
        for b in grip[k + 1:]:
            spec.add_exclude(bodyname1=a, bodyname2=b)


def load_cameras(obs_dir: Path, config: CellConfig) -> dict[str, np.ndarray]:
    """Perception's cameras (``cameras.json``: world_to_camera in the staging frame) in the cell."""
    import json

    path = obs_dir / "cameras.json"
    if not path.exists():
        return {}
    data = json.loads(path.read_text())
    return {view: config.staging @ np.linalg.inv(np.asarray(cam["world_to_camera"], dtype=float))
            for view, cam in data.items()}
