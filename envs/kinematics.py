"""Closed-form leg inverse and forward kinematics of the biped (Kajita et al. 2014, ch. 2).

Each leg: hip yaw (z), hip roll (x), hip pitch (y) about one hip centre; knee (y) a thigh
length below; ankle pitch (y) and ankle roll (x) about one ankle centre a shank length below
the knee; the sole centre (the foot's pole on the contact plane) ``ankle_height`` below the
ankle centre along the foot's z axis. With all angles zero the leg hangs straight down and
every link frame is parallel to the torso frame. Positive knee angle bends the knee (the
shank swings back); positive hip/ankle pitch swings the limb back.

The IK target is the sole-centre pose in the torso frame (position (3,), rotation (3, 3)
torso <- sole). :func:`leg_ik` raises ``ValueError`` (naming the side, the distance or the
joint) when the pose is out of reach or outside the joint limits; :func:`leg_ik_clipped`
is the controller's tolerant variant: it pulls an out-of-reach target onto the reach sphere
and clips to the limits, and says so in its result.

The geometry defaults match ``envs/assets/biped.xml``; :func:`geometry_from_model` reads
them from a compiled model, so edited specs stay consistent (tested against MuJoCo's own
forward kinematics in ``tests/test_kinematics.py``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs import robot
from estimation.checks import finite_array

FloatArray = NDArray[np.float64]

# Knee angles below this are treated as "straight": the IK is singular there (no unique
# ankle-pitch/hip-pitch split under small perturbations), so the clipped IK keeps it bent.
MIN_KNEE_RAD = 0.05


def _default_limits() -> FloatArray:
    return np.array([[-0.6, 0.6], [-0.5, 0.5], [-1.8, 0.7], [0.0, 2.3], [-1.0, 0.8], [-0.5, 0.5]])


@dataclass(frozen=True)
class LegGeometry:
    """Leg dimensions (m) and joint limits (rad, (6, 2) in ``robot.LEG_JOINTS`` order)."""

    hip_offset: tuple[float, float, float] = (0.0, 0.09, -0.08)  # left hip in torso frame
    thigh: float = 0.32
    shank: float = 0.32
    ankle_height: float = 0.09
    limits: FloatArray = field(default_factory=_default_limits)

    def __post_init__(self) -> None:
        # read-only (a private copy): the scalar constants below are read from it once
        limits = np.array(self.limits, dtype=np.float64)
        limits.setflags(write=False)
        object.__setattr__(self, "limits", limits)

    @functools.cached_property
    def constants(self) -> LegConstants:
        """The scalars the IK/FK use on every call, computed once per geometry (also what the
        compiled IK and FK of ``envs/kernels/kinematics.py`` read)."""
        x, y, z = (float(v) for v in self.hip_offset)
        low, high = self.limits[:, 0].tolist(), self.limits[:, 1].tolist()
        return LegConstants(
            hip={"left": (x, y, z), "right": (x, -y, z)},
            thigh=float(self.thigh),
            shank=float(self.shank),
            ankle_height=float(self.ankle_height),
            max_reach=self.max_reach,
            min_reach=abs(self.thigh - self.shank) + 1e-6,
            low=tuple(low),
            high=tuple(high),
        )

    def hip_position(self, side: str) -> FloatArray:
        """Hip centre in the torso frame (the right hip mirrors the left in y)."""
        x, y, z = self.hip_offset
        return np.array([x, y if side == "left" else -y, z])

    @property
    def max_reach(self) -> float:
        """Hip-centre-to-ankle-centre distance with the knee at ``MIN_KNEE_RAD``."""
        return _hip_ankle_distance(self.thigh, self.shank, MIN_KNEE_RAD)


def _hip_ankle_distance(thigh: float, shank: float, knee: float) -> float:
    return float(np.sqrt(thigh**2 + shank**2 + 2.0 * thigh * shank * np.cos(knee)))


@dataclass(frozen=True)
class LegConstants:
    """Per-geometry scalars of the IK/FK (:attr:`LegGeometry.constants`)."""

    hip: dict[str, tuple[float, float, float]]  # hip centre in the torso frame, per side
    thigh: float
    shank: float
    ankle_height: float
    max_reach: float
    min_reach: float
    low: tuple[float, ...]
    high: tuple[float, ...]


def geometry_from_model(model: mujoco.MjModel) -> LegGeometry:
    """Read the leg geometry and the joint limits of the left leg from a compiled model."""
    ids = robot.RobotIds.from_model(model)
    body = model.body_pos
    left = 0
    joints = ids.joint_ids[left]
    hip_body = model.jnt_bodyid[joints[0]]
    shank_body = model.jnt_bodyid[joints[3]]
    ankle_body = model.jnt_bodyid[joints[4]]
    sole_site = ids.sole_centre_sites[left]
    # sole centre below the ankle: fts body + sole body + site offsets (all welded, axis z)
    fts = ids.fts_bodies[left]
    sole = ids.sole_bodies[left]
    ankle_to_sole = body[fts] + body[sole] + model.site_pos[sole_site]
    return LegGeometry(
        hip_offset=(float(body[hip_body][0]), float(body[hip_body][1]), float(body[hip_body][2])),
        thigh=float(-body[shank_body][2]),
        shank=float(-body[ankle_body][2]),
        ankle_height=float(-ankle_to_sole[2]),
        limits=np.array(model.jnt_range[joints], dtype=np.float64),
    )


DEFAULT_GEOMETRY = LegGeometry()


def _check_side(side: str) -> None:
    if side not in robot.SIDES:
        raise ValueError(f"side must be one of {robot.SIDES}, got {side!r}")


Matrix9 = tuple[float, float, float, float, float, float, float, float, float]


def _scalars(value: ArrayLike, name: str, shape: tuple[int, ...]) -> list[float]:
    """``finite_array(value, name, shape)`` flattened to Python floats (row-major).

    Fast path for what the 100 Hz loop passes (float64 arrays of the right shape): the sum
    of the elements is finite only if every element is; anything else (or a sum that
    overflows) goes through :func:`estimation.checks.finite_array`, with its errors.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        values: list[float] = value.ravel().tolist()
        if math.isfinite(sum(values)):
            return values
    return finite_array(value, name, shape).ravel().tolist()


def _times_ry(m: Matrix9, c: float, s: float) -> Matrix9:
    """``m @ rot_y(angle)`` with ``c, s = cos, sin(angle)`` (columns 0 and 2 change)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    return (
        c * m00 - s * m02, m01, s * m00 + c * m02,
        c * m10 - s * m12, m11, s * m10 + c * m12,
        c * m20 - s * m22, m21, s * m20 + c * m22,
    )  # fmt: skip


def _times_rx(m: Matrix9, c: float, s: float) -> Matrix9:
    """``m @ rot_x(angle)`` with ``c, s = cos, sin(angle)`` (columns 1 and 2 change)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    return (
        m00, c * m01 + s * m02, c * m02 - s * m01,
        m10, c * m11 + s * m12, c * m12 - s * m11,
        m20, c * m21 + s * m22, c * m22 - s * m21,
    )  # fmt: skip


def leg_fk(
    side: str, q: ArrayLike, geometry: LegGeometry = DEFAULT_GEOMETRY
) -> tuple[FloatArray, FloatArray]:
    """Sole-centre pose in the torso frame for leg joint angles ``q`` (6,).

    ``Rz(q1) Rx(q2) Ry(q3)`` at the hip, ``Ry(q4)`` at the knee, ``Ry(q5) Rx(q6)`` at the
    ankle, the links along each frame's -z (module docstring); scalar arithmetic.

    Returns
    -------
    position (3,), rotation (3, 3) torso <- sole.
    """
    _check_side(side)
    q1, q2, q3, q4, q5, q6 = _scalars(q, "q", (6,))
    k = geometry.constants
    hx, hy, hz = k.hip[side]
    ca, sa, cb, sb = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    # rot_z(q1) @ rot_x(q2), then the hip pitch
    r_hip = _times_ry(
        (ca, -sa * cb, sa * sb, sa, ca * cb, -ca * sb, 0.0, sb, cb), math.cos(q3), math.sin(q3)
    )
    r_shank = _times_ry(r_hip, math.cos(q4), math.sin(q4))
    r_foot = _times_rx(_times_ry(r_shank, math.cos(q5), math.sin(q5)), math.cos(q6), math.sin(q6))
    thigh, shank, height = k.thigh, k.shank, k.ankle_height
    # each link hangs along its frame's -z: subtract length x the frame's third column
    x = hx - thigh * r_hip[2] - shank * r_shank[2] - height * r_foot[2]
    y = hy - thigh * r_hip[5] - shank * r_shank[5] - height * r_foot[5]
    z = hz - thigh * r_hip[8] - shank * r_shank[8] - height * r_foot[8]
    return np.array([x, y, z]), np.array(r_foot).reshape(3, 3)


@dataclass(frozen=True)
class IkResult:
    """Tolerant IK result: joint angles and what had to be changed to get them."""

    q: FloatArray
    reach_clipped: bool
    limits_clipped: bool


def _solve(
    side: str, p: list[float], rot: list[float], geometry: LegGeometry, clip: bool
) -> IkResult:
    """The closed-form IK on scalars: ``p`` (3,) and ``rot`` (9, row-major) torso <- sole."""
    k = geometry.constants
    thigh, shank, height = k.thigh, k.shank, k.ankle_height
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    hx, hy, hz = k.hip[side]
    # hip centre seen from the ankle centre (height above the sole along the foot z), in
    # foot axes: rot.T @ (hip - ankle)
    dx = hx - (p[0] + height * r02)
    dy = hy - (p[1] + height * r12)
    dz = hz - (p[2] + height * r22)
    rx = r00 * dx + r10 * dy + r20 * dz
    ry = r01 * dx + r11 * dy + r21 * dz
    rz = r02 * dx + r12 * dy + r22 * dz
    distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    reach_clipped = False
    max_reach, min_reach = k.max_reach, k.min_reach
    if distance > max_reach or distance < min_reach:
        if not clip:
            raise ValueError(
                f"{side} leg cannot reach the foot pose: hip-ankle distance {distance:.4f} m "
                f"outside [{min_reach:.4f}, {max_reach:.4f}] m"
            )
        reach_clipped = True
        scale = min(max(distance, min_reach), max_reach) / max(distance, 1e-12)
        rx, ry, rz = rx * scale, ry * scale, rz * scale
        distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    cos_knee = (distance * distance - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(max(cos_knee, -1.0), 1.0))
    # r = Rx(-roll) (u_x, 0, u_z) with |roll| < 90°, so u_z takes the sign of r_z (negative
    # only when the hip is below the ankle in foot axes: a deep-squat, foot-tilted pose)
    flip = 1.0 if rz >= 0.0 else -1.0
    ankle_roll = math.atan2(flip * ry, flip * rz)
    u_z = flip * math.hypot(ry, rz)
    ankle_pitch = math.atan2(-thigh * math.sin(knee), thigh * math.cos(knee) + shank) - math.atan2(
        rx, u_z
    )
    # hip rotation = rot @ Rx(-ankle_roll) @ Ry(-(knee + ankle_pitch)) = Rz(yaw) Rx(roll)
    # Ry(pitch); only its column 1 and its row 2 are needed
    c, s = math.cos(ankle_roll), -math.sin(ankle_roll)
    m01, m11, m21 = c * r01 + s * r02, c * r11 + s * r12, c * r21 + s * r22
    m22 = c * r22 - s * r21
    bend = -(knee + ankle_pitch)
    c, s = math.cos(bend), math.sin(bend)
    h20 = c * r20 - s * m22
    h22 = s * r20 + c * m22
    hip_yaw = math.atan2(-m01, m11)
    hip_roll = math.atan2(m21, math.hypot(m01, m11))
    hip_pitch = math.atan2(-h20, h22)
    q = [hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll]
    low, high = k.low, k.high
    outside = [i for i in range(6) if q[i] < low[i] or q[i] > high[i]]
    if outside:
        if not clip:
            bad = [
                f"{robot.LEG_JOINTS[i]}={q[i]:.4f} rad not in [{low[i]:.3f}, {high[i]:.3f}]"
                for i in outside
            ]
            raise ValueError(f"{side} leg IK violates joint limits: " + ", ".join(bad))
        for i in outside:
            q[i] = min(max(q[i], low[i]), high[i])
    return IkResult(q=np.array(q), reach_clipped=reach_clipped, limits_clipped=bool(outside))


def leg_ik(
    side: str,
    foot_pos_torso: ArrayLike,
    foot_rot_torso: ArrayLike,
    geometry: LegGeometry = DEFAULT_GEOMETRY,
) -> FloatArray:
    """Joint angles (6,) putting the sole centre at the given pose in the torso frame.

    Raises
    ------
    ValueError
        naming the side and the distance if the pose is out of reach (hip-ankle distance
        beyond the knee at ``MIN_KNEE_RAD``), or naming the joint if a joint limit is violated.
    """
    _check_side(side)
    pos = _scalars(foot_pos_torso, "foot_pos_torso", (3,))
    rot = _scalars(foot_rot_torso, "foot_rot_torso", (3, 3))
    return _solve(side, pos, rot, geometry, clip=False).q


def leg_ik_clipped(
    side: str,
    foot_pos_torso: ArrayLike,
    foot_rot_torso: ArrayLike,
    geometry: LegGeometry = DEFAULT_GEOMETRY,
) -> IkResult:
    """Like :func:`leg_ik`, but an out-of-reach target is pulled onto the reach sphere and
    the angles are clipped to the joint limits; the result's flags say which happened."""
    _check_side(side)
    pos = _scalars(foot_pos_torso, "foot_pos_torso", (3,))
    rot = _scalars(foot_rot_torso, "foot_rot_torso", (3, 3))
    return _solve(side, pos, rot, geometry, clip=True)
