"""The whole estimation stage (``envs.sensing.Sensing.estimate``), compiled: the attitude
tick, both feet's F1-F3/F5 processing, then the frame changes (leg FK, R_n times it, F4 of
each foot about its sole centre), into one :data:`envs.kernels.layouts.ESTIMATE` buffer and
one of :data:`~envs.kernels.layouts.FLAGS`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.kernels.attitude import attitude_step, attitude_valid
from envs.kernels.fts import fts_step
from envs.kernels.kinematics import leg_fk
from envs.kernels.layouts import (
    B_LEFT_SATURATED,
    B_LEFT_STUCK,
    B_RATE,
    B_RIGHT_SATURATED,
    B_RIGHT_STUCK,
    E_BIAS,
    E_GEOMETRY,
    E_IMU,
    E_LEFT_BEAMS,
    E_LEFT_WRENCH,
    E_OFFSET,
    E_OMEGA,
    E_Q,
    E_RIGHT_BEAMS,
    E_RIGHT_WRENCH,
    E_ROTATION,
    E_SOLE_POS,
    E_SOLE_ROT,
    E_WORLD,
    GEOMETRY_SIZE,
)
from envs.kernels.runtime import jit
from envs.kernels.scalars import all_finite

FloatArray = NDArray[np.float64]


@jit
def frame_changes(
    rotation: FloatArray,
    imu: FloatArray,
    joint_targets: FloatArray,
    g: FloatArray,
    sensor_offset: FloatArray,
    wrench_left: FloatArray,
    wrench_right: FloatArray,
    sole_pos: FloatArray,
    sole_rot: FloatArray,
    wrench_world: FloatArray,
) -> int:
    """The frame changes of ``Sensing.estimate``: leg FK, R_n times it, each sensor wrench
    rotated into the world and carried to its sole centre. Returns 1 (nothing written) when
    a joint target is not finite (the readable path raises), else 0."""
    if not all_finite(joint_targets):
        return 1
    n = rotation.ravel()
    n00, n01, n02, n10, n11, n12, n20, n21, n22 = (
        n[0],
        n[1],
        n[2],
        n[3],
        n[4],
        n[5],
        n[6],
        n[7],
        n[8],
    )
    p = np.empty(3)
    t = np.empty(9)
    for j in range(2):
        leg_fk(j, joint_targets[j], g, p, t)
        px, py, pz = p[0] - imu[0], p[1] - imu[1], p[2] - imu[2]
        sole_pos[j, 0] = n00 * px + n01 * py + n02 * pz
        sole_pos[j, 1] = n10 * px + n11 * py + n12 * pz
        sole_pos[j, 2] = n20 * px + n21 * py + n22 * pz
        r = sole_rot[j].ravel()
        r[0] = n00 * t[0] + n01 * t[3] + n02 * t[6]
        r[1] = n00 * t[1] + n01 * t[4] + n02 * t[7]
        r[2] = n00 * t[2] + n01 * t[5] + n02 * t[8]
        r[3] = n10 * t[0] + n11 * t[3] + n12 * t[6]
        r[4] = n10 * t[1] + n11 * t[4] + n12 * t[7]
        r[5] = n10 * t[2] + n11 * t[5] + n12 * t[8]
        r[6] = n20 * t[0] + n21 * t[3] + n22 * t[6]
        r[7] = n20 * t[1] + n21 * t[4] + n22 * t[7]
        r[8] = n20 * t[2] + n21 * t[5] + n22 * t[8]
        w = wrench_left if j == 0 else wrench_right
        fx, fy, fz, mx, my, mz = w[0], w[1], w[2], w[3], w[4], w[5]
        ox, oy, oz = sensor_offset[j, 0], sensor_offset[j, 1], sensor_offset[j, 2]
        wx = r[0] * fx + r[1] * fy + r[2] * fz
        wy = r[3] * fx + r[4] * fy + r[5] * fz
        wz = r[6] * fx + r[7] * fy + r[8] * fz
        lx = r[0] * ox + r[1] * oy + r[2] * oz
        ly = r[3] * ox + r[4] * oy + r[5] * oz
        lz = r[6] * ox + r[7] * oy + r[8] * oz
        wrench_world[j, 0] = wx
        wrench_world[j, 1] = wy
        wrench_world[j, 2] = wz
        wrench_world[j, 3] = (r[0] * mx + r[1] * my + r[2] * mz) + (ly * wz - lz * wy)
        wrench_world[j, 4] = (r[3] * mx + r[4] * my + r[5] * mz) + (lz * wx - lx * wz)
        wrench_world[j, 5] = (r[6] * mx + r[7] * my + r[8] * mz) + (lx * wy - ly * wx)
    return 0


@jit
def estimate_tick(
    gyro_codes: FloatArray,
    accel_codes: FloatArray,
    fts_codes: FloatArray,
    joint_targets: FloatArray,
    dt: float,
    attitude_p: FloatArray,
    accel_sections: FloatArray,
    attitude_state: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray],
    fts_p: FloatArray,
    fts_sections: FloatArray,
    left_state: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64]],
    right_state: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64]],
    frame_p: FloatArray,
    out: FloatArray,
    flags: NDArray[np.bool_],
) -> int:
    """``Sensing.estimate``: :func:`attitude_step`, :func:`fts_step` of each foot, then
    :func:`frame_changes`, on the estimators' public states (advanced in place), into the
    ``out`` (:data:`~envs.kernels.layouts.ESTIMATE`) and ``flags``
    (:data:`~envs.kernels.layouts.FLAGS`) buffers.

    ``attitude_state`` is (R_n, q̄, b̂, I3 bias, z1, z2) and each foot's state (z1, z2, last
    codes, unchanged counts). Returns 0, or 1 (nothing changed) when an input is not finite
    or I4 is singular: the caller runs the readable stage, which raises its error.
    """
    if not (
        attitude_valid(gyro_codes, accel_codes, attitude_p)
        and all_finite(fts_codes)
        and all_finite(joint_targets)
    ):
        return 1
    rotation, q_bar, online_bias, static_bias, z1, z2 = attitude_state
    attitude_step(
        gyro_codes, accel_codes, dt, attitude_p, accel_sections, rotation, q_bar, online_bias,
        static_bias, z1, z2, out[E_ROTATION : E_ROTATION + 9].reshape(3, 3),
        out[E_OMEGA : E_OMEGA + 3], out[E_Q : E_Q + 3], out[E_BIAS : E_BIAS + 3],
        flags[B_RATE : B_RATE + 3],
    )  # fmt: skip
    for j in range(2):
        state = left_state if j == 0 else right_state
        if j == 0:
            w, b, s, k = E_LEFT_WRENCH, E_LEFT_BEAMS, B_LEFT_SATURATED, B_LEFT_STUCK
        else:
            w, b, s, k = E_RIGHT_WRENCH, E_RIGHT_BEAMS, B_RIGHT_SATURATED, B_RIGHT_STUCK
        fts_step(
            fts_codes[j], fts_p[j], fts_sections, state[0], state[1], state[2], state[3],
            out[w : w + 6], out[b : b + 8], flags[s : s + 8], flags[k : k + 8],
        )  # fmt: skip
    frame_changes(
        out[E_ROTATION : E_ROTATION + 9].reshape(3, 3), frame_p[E_IMU : E_IMU + 3],
        joint_targets, frame_p[E_GEOMETRY : E_GEOMETRY + GEOMETRY_SIZE],
        frame_p[E_OFFSET : E_OFFSET + 6].reshape(2, 3), out[E_LEFT_WRENCH : E_LEFT_WRENCH + 6],
        out[E_RIGHT_WRENCH : E_RIGHT_WRENCH + 6], out[E_SOLE_POS : E_SOLE_POS + 6].reshape(2, 3),
        out[E_SOLE_ROT : E_SOLE_ROT + 18].reshape(2, 3, 3),
        out[E_WORLD : E_WORLD + 12].reshape(2, 6),
    )  # fmt: skip
    return 0
