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

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs import robot
from estimation.checks import finite_array
from estimation.rotations import rot_x, rot_y, rot_z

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


def _checked(value: ArrayLike, name: str, shape: tuple[int, ...]) -> FloatArray:
    """``finite_array`` with a fast path for what the 100 Hz loop passes (float64 arrays).

    Same acceptance and the same errors: anything else, or a non-finite value, goes through
    :func:`estimation.checks.finite_array`.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.shape == shape
        and np.isfinite(value).all()
    ):
        return value
    return finite_array(value, name, shape)


def leg_fk(
    side: str, q: ArrayLike, geometry: LegGeometry = DEFAULT_GEOMETRY
) -> tuple[FloatArray, FloatArray]:
    """Sole-centre pose in the torso frame for leg joint angles ``q`` (6,).

    Returns
    -------
    position (3,), rotation (3, 3) torso <- sole.
    """
    _check_side(side)
    q1, q2, q3, q4, q5, q6 = _checked(q, "q", (6,))
    r_hip = rot_z(q1) @ rot_x(q2) @ rot_y(q3)
    knee = geometry.hip_position(side) + r_hip @ np.array([0.0, 0.0, -geometry.thigh])
    r_shank = r_hip @ rot_y(q4)
    ankle = knee + r_shank @ np.array([0.0, 0.0, -geometry.shank])
    r_foot = r_shank @ rot_y(q5) @ rot_x(q6)
    sole = ankle + r_foot @ np.array([0.0, 0.0, -geometry.ankle_height])
    return sole, r_foot


@dataclass(frozen=True)
class IkResult:
    """Tolerant IK result: joint angles and what had to be changed to get them."""

    q: FloatArray
    reach_clipped: bool
    limits_clipped: bool


def _solve(
    side: str, foot_pos: FloatArray, foot_rot: FloatArray, geometry: LegGeometry, clip: bool
) -> IkResult:
    thigh, shank = geometry.thigh, geometry.shank
    ankle = foot_pos + foot_rot @ np.array([0.0, 0.0, geometry.ankle_height])
    # hip centre seen from the ankle, in foot axes
    r = foot_rot.T @ (geometry.hip_position(side) - ankle)
    distance = math.sqrt(float(r @ r))  # = np.linalg.norm(r) (sqrt of the dot), cheaper
    reach_clipped = False
    max_reach = geometry.max_reach
    min_reach = abs(thigh - shank) + 1e-6
    if distance > max_reach or distance < min_reach:
        if not clip:
            raise ValueError(
                f"{side} leg cannot reach the foot pose: hip-ankle distance {distance:.4f} m "
                f"outside [{min_reach:.4f}, {max_reach:.4f}] m"
            )
        reach_clipped = True
        r = r * (np.clip(distance, min_reach, max_reach) / max(distance, 1e-12))
        distance = math.sqrt(float(r @ r))
    cos_knee = (distance**2 - thigh**2 - shank**2) / (2.0 * thigh * shank)
    knee = float(np.arccos(min(max(cos_knee, -1.0), 1.0)))  # scalar clip (NaN stays NaN)
    # r = Rx(-roll) (u_x, 0, u_z) with |roll| < 90°, so u_z takes the sign of r_z (negative
    # only when the hip is below the ankle in foot axes: a deep-squat, foot-tilted pose)
    flip = 1.0 if r[2] >= 0.0 else -1.0
    ankle_roll = float(np.arctan2(flip * r[1], flip * r[2]))
    u_z = flip * float(np.hypot(r[1], r[2]))
    ankle_pitch = float(
        np.arctan2(-thigh * np.sin(knee), thigh * np.cos(knee) + shank) - np.arctan2(r[0], u_z)
    )
    # hip rotation = Rz(yaw) Rx(roll) Ry(pitch)
    r_hip = foot_rot @ rot_x(-ankle_roll) @ rot_y(-(knee + ankle_pitch))
    hip_yaw = float(np.arctan2(-r_hip[0, 1], r_hip[1, 1]))
    hip_roll = float(np.arctan2(r_hip[2, 1], np.hypot(r_hip[0, 1], r_hip[1, 1])))
    hip_pitch = float(np.arctan2(-r_hip[2, 0], r_hip[2, 2]))
    q = np.array([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll])
    low, high = geometry.limits[:, 0], geometry.limits[:, 1]
    outside = (q < low) | (q > high)
    any_outside = bool(outside.any())
    if any_outside:
        if not clip:
            bad = [
                f"{robot.LEG_JOINTS[i]}={q[i]:.4f} rad not in [{low[i]:.3f}, {high[i]:.3f}]"
                for i in np.flatnonzero(outside)
            ]
            raise ValueError(f"{side} leg IK violates joint limits: " + ", ".join(bad))
        q = np.clip(q, low, high)
    return IkResult(q=q, reach_clipped=reach_clipped, limits_clipped=any_outside)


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
    pos = finite_array(foot_pos_torso, "foot_pos_torso", (3,))
    rot = finite_array(foot_rot_torso, "foot_rot_torso", (3, 3))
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
    pos = _checked(foot_pos_torso, "foot_pos_torso", (3,))
    rot = _checked(foot_rot_torso, "foot_rot_torso", (3, 3))
    return _solve(side, pos, rot, geometry, clip=True)
