"""The UR5e arm and the Robotiq 2F-85 gripper: limits, analytic IK, finger opening.

Every robot limit of the cell is written here once. Joint speed and acceleration
are the URScript ``movej`` defaults (1.05 rad/s, 1.4 rad/s^2), well inside the
UR5e's hardware maxima (pi rad/s on every joint): a first program on a new cell
runs slowly. Inverse kinematics is the analytic solver of ``ur-analytic-ik``
(UR's published DH parameters); the MuJoCo model in ``assets/ur5e`` uses the same
link lengths, and its base frame is the DH base turned by pi about z (the UR
convention: ``base`` vs ``base_link``), which :data:`MJ_FROM_DH` records.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import ur_analytic_ik

from zap.verify.gripper import FINGER_ANGLES, PAD_TRACK, STROKE

ASSETS = Path(__file__).parent / "assets"
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
          "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


@dataclass(frozen=True)
class ArmLimits:
    """UR5e joint ranges (rad), and the speeds the cell's programs use."""

    lower: tuple[float, ...] = (-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi)
    upper: tuple[float, ...] = (2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)
    joint_speed: float = 1.05  # rad/s, URScript movej default
    joint_accel: float = 1.4  # rad/s^2, URScript movej default
    joint_jerk: float = 10.0  # rad/s^3, smooths ruckig's profiles
    tool_speed: float = 0.1  # m/s for movel near parts (URScript default 0.25)
    tool_accel: float = 0.5  # m/s^2
    reach: float = 0.85  # m, UR5e datasheet

    def within(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= np.array(self.lower) - 1e-9) and np.all(q <= np.array(self.upper) + 1e-9))


@dataclass(frozen=True)
class GripperSpec:
    """Robotiq 2F-85: 85 mm stroke (the twin's, :data:`zap.verify.gripper.STROKE`); TCP 145 mm
    from the flange along the flange's z."""

    stroke: float = STROKE
    tcp_offset: float = 0.145
    # finger_joint angle (rad) -> opening between the pads (m), measured on the MJCF linkage
    # (:data:`zap.verify.gripper.PAD_TRACK`, the verifier's gripper boxes follow the same table)
    angles: tuple[float, ...] = FINGER_ANGLES
    widths: tuple[float, ...] = tuple(2 * x for x, _ in PAD_TRACK)
    # the mimic joints of the 2F-85 linkage, as (joint, factor) on finger_joint
    linkage: tuple[tuple[str, float], ...] = (
        ("finger_joint", 1.0), ("right_outer_knuckle_joint", 1.0),
        ("left_inner_knuckle_joint", 1.0), ("right_inner_knuckle_joint", 1.0),
        ("left_inner_finger_joint", -1.0), ("right_inner_finger_joint", -1.0))

    def angle_for(self, width: float) -> float:
        """Finger angle that opens the pads to ``width`` (clipped to the stroke)."""
        return float(np.interp(width, self.widths[::-1], self.angles[::-1]))

    def tool_in_flange(self) -> np.ndarray:
        """TCP frame in the flange frame: z along the fingers, x along the closing line."""
        t = np.eye(4)
        t[:3, :3] = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        t[2, 3] = self.tcp_offset
        return t


ARM = ArmLimits()
GRIPPER = GripperSpec()
#: MuJoCo model base frame -> DH base frame of ur-analytic-ik (a half turn about z).
MJ_FROM_DH = np.diag([-1.0, -1.0, 1.0, 1.0])


def forward(q: np.ndarray, mount: np.ndarray) -> np.ndarray:
    """Flange pose in the cell frame for joint angles ``q``, arm base at ``mount`` (4x4)."""
    return mount @ MJ_FROM_DH @ ur_analytic_ik.ur5e.forward_kinematics(*map(float, q))


def tcp_pose(q: np.ndarray, mount: np.ndarray) -> np.ndarray:
    return forward(q, mount) @ GRIPPER.tool_in_flange()


def ik_solutions(tcp: np.ndarray, mount: np.ndarray, q_ref: np.ndarray | None = None,
                 limits: ArmLimits = ARM) -> list[np.ndarray]:
    """The (up to 8) analytic IK branches that put the TCP at ``tcp`` (cell frame), within limits.

    The solver returns angles in (-pi, pi]; joints with a +-2 pi range reach each angle on
    two turns, and each joint takes the turn nearest ``q_ref`` (the arm's current joints),
    so that following a path never unwinds a joint for nothing.
    """
    ref = np.zeros(6) if q_ref is None else np.asarray(q_ref, dtype=float)
    tcp = np.array(tcp, dtype=float)
    u, _, vt = np.linalg.svd(tcp[:3, :3])  # the solver rejects rotations that are not exactly orthonormal
    tcp[:3, :3] = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    flange = np.linalg.inv(MJ_FROM_DH) @ np.linalg.inv(mount) @ tcp @ np.linalg.inv(GRIPPER.tool_in_flange())
    out: list[np.ndarray] = []
    for q in ur_analytic_ik.ur5e.inverse_kinematics(np.ascontiguousarray(flange)):
        q = np.asarray(q, dtype=float)
        if not np.all(np.isfinite(q)):
            continue
        best = []
        for a, r, lo, hi in zip(q, ref, limits.lower, limits.upper, strict=True):
            turns = [b for b in (a, a - 2 * np.pi, a + 2 * np.pi) if lo <= b <= hi]
            best.append(min(turns, key=lambda b, r=r: abs(b - r)) if turns else np.nan)
        if np.all(np.isfinite(best)):
            out.append(np.array(best))
    return out


def nearest_solution(tcp: np.ndarray, mount: np.ndarray, q_ref: np.ndarray,
                     limits: ArmLimits = ARM) -> np.ndarray | None:
    """The IK solution closest to ``q_ref`` (largest single-joint change), or None if unreachable."""
    sols = ik_solutions(tcp, mount, q_ref, limits)
    if not sols:
        return None
    return min(sols, key=lambda q: float(np.abs(q - q_ref).max()))
