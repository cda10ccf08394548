"""The attitude tick (``estimation.attitude.AttitudeEstimator.update``), compiled: SPEC
I1-I8 with the online bias, no I9 heading (the loop never passes one); settings in an
:data:`envs.kernels.layouts.ATTITUDE` vector.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from envs.kernels.filters import biquad_step
from envs.kernels.layouts import (
    A_ACCEL_GAIN,
    A_ACCEL_ZERO,
    A_BIAS_COMPENSATION,
    A_BIAS_GAIN,
    A_BIAS_LIMIT,
    A_CROSS_AXIS,
    A_FULL_SCALE,
    A_GAIN,
    A_GAIN_NEG,
    A_GAIN_POS,
    A_GYRO_ZERO,
    A_K_ALPHA,
    A_OMEGA_MAX,
    A_VERTICAL,
    A_WINDOW,
)
from envs.kernels.native import dot, gram33, matmul33, matvec, matvec_t
from envs.kernels.runtime import jit
from envs.kernels.scalars import exp_so3_into

FloatArray = NDArray[np.float64]


@jit
def attitude_valid(gyro_codes: FloatArray, accel_codes: FloatArray, p: FloatArray) -> bool:
    """Whether :func:`attitude_step` accepts the codes: all finite and I4 not singular (the
    readable estimator raises on exactly these)."""
    for i in range(3):
        if not (math.isfinite(gyro_codes[i]) and math.isfinite(accel_codes[i])):
            return False
    if p[A_CROSS_AXIS] == 0.0:
        return True
    rate = np.empty(3)
    _gyro_rates_into(gyro_codes, p, rate)
    return abs(1.0 - (p[A_K_ALPHA + 1] * rate[1]) * (p[A_K_ALPHA + 2] * rate[2])) >= 1e-9


@jit
def _gyro_rates_into(gyro_codes: FloatArray, p: FloatArray, rate: FloatArray) -> None:
    """I2 (``estimation.ins._gyro_rates``)."""
    for i in range(3):
        offset = gyro_codes[i] - p[A_GYRO_ZERO + i]
        rate[i] = offset * (p[A_GAIN_POS + i] if offset >= 0.0 else p[A_GAIN_NEG + i])


@jit
def attitude_step(
    gyro_codes: FloatArray,
    accel_codes: FloatArray,
    dt: float,
    p: FloatArray,
    sections: FloatArray,
    rotation: FloatArray,
    q_bar: FloatArray,
    online_bias: FloatArray,
    static_bias: FloatArray,
    z1: FloatArray,
    z2: FloatArray,
    out_rotation: FloatArray,
    omega: FloatArray,
    q: FloatArray,
    bias: FloatArray,
    saturated: NDArray[np.bool_],
) -> int:
    """One ``AttitudeEstimator.update`` without a heading, on the estimator's public state
    (``AttitudeEstimator.state``: R_n, q̄, b̂, the I3 bias and the I1 filter's delays ``z1``,
    ``z2``), advanced in place; writes the estimate (R_n again, ω, q, the total bias, the
    range flags) into ``out_rotation``, ``omega``, ``q``, ``bias``, ``saturated``.

    Returns 0, or 1 (nothing changed) when a code is not finite or I4 is singular (the
    caller runs the readable estimator, which raises).
    """
    if not attitude_valid(gyro_codes, accel_codes, p):
        return 1
    rate = np.empty(3)
    _gyro_rates_into(gyro_codes, p, rate)  # I2
    for i in range(3):  # I3 and the range check
        if p[A_BIAS_COMPENSATION] != 0.0:
            rate[i] = rate[i] - static_bias[i]
        c = gyro_codes[i]
        saturated[i] = c <= 0.0 or c >= p[A_FULL_SCALE] or abs(rate[i]) > p[A_OMEGA_MAX + i]
    if p[A_CROSS_AXIS] != 0.0:  # I4 (estimation.ins._correct_cross_axis)
        m_x, m_y, m_z = rate[0], rate[1], rate[2]
        k_x, k_y, k_z = p[A_K_ALPHA], p[A_K_ALPHA + 1], p[A_K_ALPHA + 2]
        alpha_x, alpha_y, alpha_z = k_x * m_x, k_y * m_y, k_z * m_z
        denominator = 1.0 - alpha_y * alpha_z
        omega_z = m_z * (1.0 + k_z * m_y) / denominator
        rate[0], rate[1], rate[2] = m_x + alpha_x * omega_z, m_y + alpha_y * omega_z, omega_z
    for i in range(3):  # I1 and its filter
        q[i] = (accel_codes[i] - p[A_ACCEL_ZERO + i]) * p[A_ACCEL_GAIN + i]
    biquad_step(sections, z1, z2, q)
    # _step: I7 and the I8 average
    for i in range(3):
        omega[i] = rate[i] - online_bias[i]
    increment = np.empty((3, 3))
    exp_so3_into(omega[0] * dt, omega[1] * dt, omega[2] * dt, increment)
    turned = np.empty((3, 3))
    matmul33(rotation, increment, turned)
    carried = np.empty(3)
    matvec_t(increment, q_bar, carried)
    blend = 1.0 - math.exp(-dt / p[A_WINDOW])
    for i in range(3):
        q_bar[i] = carried[i] + blend * (q[i] - carried[i])
    if p[A_VERTICAL] != 0.0:  # I8 (_correct_vertical)
        norm = math.sqrt(dot(q_bar, q_bar))
        if norm >= 1e-6:
            up = np.empty(3)
            matvec(turned, q_bar, up)
            implied_x, implied_y = up[0] / norm, up[1] / norm
            gain = min(p[A_GAIN] * dt, 1.0)
            turn = np.empty((3, 3))
            exp_so3_into(gain * implied_y, gain * -implied_x, gain * 0.0, turn)
            vertical = np.empty((3, 3))
            matmul33(turn, turned, vertical)
            turned[:, :] = vertical
            if p[A_BIAS_GAIN] > 0.0:  # b̂ <- clip(b̂ - k_b dt R_nᵀ e, ±limit)
                error_world = np.empty(3)
                error_world[0], error_world[1], error_world[2] = implied_y, -implied_x, 0.0
                error_body = np.empty(3)
                matvec_t(vertical, error_world, error_body)
                step = p[A_BIAS_GAIN] * dt
                limit = p[A_BIAS_LIMIT]
                for i in range(3):
                    online_bias[i] = min(max(online_bias[i] - step * error_body[i], -limit), limit)
    # _renormalise: 0.5 R (3 I - RᵀR)
    gram = np.empty((3, 3))
    gram33(turned, gram)
    half = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            half[i, j] = 0.5 * turned[i, j]
            gram[i, j] = (3.0 if i == j else 0.0) - gram[i, j]
    matmul33(half, gram, rotation)
    out_rotation[:, :] = rotation
    for i in range(3):
        bias[i] = static_bias[i] + online_bias[i]
    return 0
