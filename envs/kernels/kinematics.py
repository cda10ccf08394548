"""The closed-form leg IK and FK (``envs/kinematics.py``), compiled.

The whole-body mapping's IK of both legs (:func:`both_legs_ik`, for
``kernels.whole_body.torso_target``) and the sensing stage's FK (:func:`leg_fk`, for
``kernels.sensing.frame_changes``), on a :data:`envs.kernels.layouts.GEOMETRY` vector
(``layouts.leg_constants``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from envs.kernels.layouts import G_HEIGHT, G_HIGH, G_HIP, G_LOW, G_MAX, G_MIN, G_SHANK, G_THIGH
from envs.kernels.native import matmul33_at, matvec_t
from envs.kernels.runtime import jit
from envs.kernels.scalars import all_finite, hypot_311

FloatArray = NDArray[np.float64]

# ---------------------------------------------------------------------------------------------
# leg IK (envs.kinematics._solve, clip=True)
# ---------------------------------------------------------------------------------------------


@jit
def solve_clipped(side: int, p: FloatArray, rot: FloatArray, g: FloatArray, q: FloatArray) -> int:
    """``envs.kinematics._solve(side, p, rot.ravel(), geometry, clip=True)`` into ``q`` (6,).

    Returns bit 0: reach clipped, bit 1: limits clipped.
    """
    thigh, shank, height = g[G_THIGH], g[G_SHANK], g[G_HEIGHT]
    r00, r01, r02 = rot[0, 0], rot[0, 1], rot[0, 2]
    r10, r11, r12 = rot[1, 0], rot[1, 1], rot[1, 2]
    r20, r21, r22 = rot[2, 0], rot[2, 1], rot[2, 2]
    hx, hy, hz = g[G_HIP + 3 * side], g[G_HIP + 3 * side + 1], g[G_HIP + 3 * side + 2]
    dx = hx - (p[0] + height * r02)
    dy = hy - (p[1] + height * r12)
    dz = hz - (p[2] + height * r22)
    rx = r00 * dx + r10 * dy + r20 * dz
    ry = r01 * dx + r11 * dy + r21 * dz
    rz = r02 * dx + r12 * dy + r22 * dz
    distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    flags = 0
    max_reach, min_reach = g[G_MAX], g[G_MIN]
    if distance > max_reach or distance < min_reach:
        flags = 1
        scale = min(max(distance, min_reach), max_reach) / max(distance, 1e-12)
        rx, ry, rz = rx * scale, ry * scale, rz * scale
        distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    cos_knee = (distance * distance - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(max(cos_knee, -1.0), 1.0))
    flip = 1.0 if rz >= 0.0 else -1.0
    ankle_roll = math.atan2(flip * ry, flip * rz)
    u_z = flip * hypot_311(ry, rz)
    ankle_pitch = math.atan2(-thigh * math.sin(knee), thigh * math.cos(knee) + shank) - math.atan2(
        rx, u_z
    )
    c, s = math.cos(ankle_roll), -math.sin(ankle_roll)
    m01, m11, m21 = c * r01 + s * r02, c * r11 + s * r12, c * r21 + s * r22
    m22 = c * r22 - s * r21
    bend = -(knee + ankle_pitch)
    c, s = math.cos(bend), math.sin(bend)
    h20 = c * r20 - s * m22
    h22 = s * r20 + c * m22
    q[0] = math.atan2(-m01, m11)
    q[1] = math.atan2(m21, hypot_311(m01, m11))
    q[2] = math.atan2(-h20, h22)
    q[3] = knee
    q[4] = ankle_pitch
    q[5] = ankle_roll
    for i in range(6):
        low, high = g[G_LOW + i], g[G_HIGH + i]
        if q[i] < low or q[i] > high:
            flags |= 2
            q[i] = min(max(q[i], low), high)
    return flags


@jit
def both_legs_ik(
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    foot_pos: FloatArray,
    foot_rot: FloatArray,
    g: FloatArray,
    q: FloatArray,
    work: FloatArray,
) -> int:
    """``WholeBodyMapping.ik``: both legs into ``q`` (2, 6); bit 0 clipped, bit 2 non-finite.

    ``torso_rot.T @ (foot_pos[j] - torso_pos)`` and ``torso_rot.T @ foot_rot[j]`` by numpy's
    BLAS calls; ``work`` is scratch (≥ 15 floats).
    """
    delta = work[0:3]
    local_p = work[3:6]
    local_r = work[6:15].reshape(3, 3)
    clipped = 0
    for j in range(2):
        for i in range(3):
            delta[i] = foot_pos[j, i] - torso_pos[i]
        matvec_t(torso_rot, delta, local_p)
        matmul33_at(torso_rot, foot_rot[j], local_r)
        if not (all_finite(local_p) and all_finite(local_r)):
            return 4
        if solve_clipped(j, local_p, local_r, g, q[j]) != 0:
            clipped = 1
    return clipped


# ---------------------------------------------------------------------------------------------
# leg FK (envs.kinematics.leg_fk; the sensing stage's frame changes)
# ---------------------------------------------------------------------------------------------


@jit
def _times_ry(m: FloatArray, c: float, s: float, out: FloatArray) -> None:
    """``envs.kinematics._times_ry`` on a flat (9,) matrix."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        m[0],
        m[1],
        m[2],
        m[3],
        m[4],
        m[5],
        m[6],
        m[7],
        m[8],
    )
    out[0], out[1], out[2] = c * m00 - s * m02, m01, s * m00 + c * m02
    out[3], out[4], out[5] = c * m10 - s * m12, m11, s * m10 + c * m12
    out[6], out[7], out[8] = c * m20 - s * m22, m21, s * m20 + c * m22


@jit
def _times_rx(m: FloatArray, c: float, s: float, out: FloatArray) -> None:
    """``envs.kinematics._times_rx`` on a flat (9,) matrix."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        m[0],
        m[1],
        m[2],
        m[3],
        m[4],
        m[5],
        m[6],
        m[7],
        m[8],
    )
    out[0], out[1], out[2] = m00, c * m01 + s * m02, c * m02 - s * m01
    out[3], out[4], out[5] = m10, c * m11 + s * m12, c * m12 - s * m11
    out[6], out[7], out[8] = m20, c * m21 + s * m22, c * m22 - s * m21


@jit
def leg_fk(side: int, q: FloatArray, g: FloatArray, pos: FloatArray, rot: FloatArray) -> None:
    """``envs.kinematics.leg_fk`` into ``pos`` (3,) and ``rot`` (9,), row-major."""
    hx, hy, hz = g[G_HIP + 3 * side], g[G_HIP + 3 * side + 1], g[G_HIP + 3 * side + 2]
    ca, sa, cb, sb = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    base = np.empty(9)
    base[0], base[1], base[2] = ca, -sa * cb, sa * sb
    base[3], base[4], base[5] = sa, ca * cb, -ca * sb
    base[6], base[7], base[8] = 0.0, sb, cb
    r_hip, r_shank, r_ankle = np.empty(9), np.empty(9), np.empty(9)
    _times_ry(base, math.cos(q[2]), math.sin(q[2]), r_hip)
    _times_ry(r_hip, math.cos(q[3]), math.sin(q[3]), r_shank)
    _times_ry(r_shank, math.cos(q[4]), math.sin(q[4]), r_ankle)
    _times_rx(r_ankle, math.cos(q[5]), math.sin(q[5]), rot)
    thigh, shank, height = g[G_THIGH], g[G_SHANK], g[G_HEIGHT]
    pos[0] = hx - thigh * r_hip[2] - shank * r_shank[2] - height * rot[2]
    pos[1] = hy - thigh * r_hip[5] - shank * r_shank[5] - height * rot[5]
    pos[2] = hz - thigh * r_hip[8] - shank * r_shank[8] - height * rot[8]
