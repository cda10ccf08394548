"""The sensor hardware's forward models (``envs/sensors.py`` via
``envs.sensing.Sensing.sample_codes``), compiled: the gyro with its I4 cross-axis error,
gimbal stop, drift and noise, the accelerometer, both foot sensors with the F5 overload
stop, each to its ADC codes; settings and drawn errors in a
:data:`envs.kernels.layouts.SENSORS` vector.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from envs.kernels.layouts import (
    S_ACCEL_GAIN,
    S_ACCEL_NOISE,
    S_ACCEL_NOISE_ON,
    S_ACCEL_RANGE,
    S_ACCEL_ZERO,
    S_BIAS,
    S_CROSS_AXIS,
    S_DECAY,
    S_DRIFT,
    S_FTS_GAIN,
    S_FTS_LIMIT,
    S_FTS_NOISE,
    S_FTS_NOISE_ON,
    S_FTS_TOP,
    S_FTS_ZERO,
    S_GAIN_NEG,
    S_GAIN_POS,
    S_GIMBAL_STOP,
    S_GYRO_NOISE,
    S_GYRO_NOISE_ON,
    S_GYRO_ZERO,
    S_IMU_TOP,
    S_K_ALPHA,
    S_OFFSET,
    S_OMEGA_MAX,
    S_OVERLOAD_STOP,
    S_SCALE,
    S_STEP_STD,
)
from envs.kernels.native import matvec
from envs.kernels.runtime import jit

FloatArray = NDArray[np.float64]


@jit
def _quantise(code: float, top: float) -> float:
    """``envs.sensors._adc_quantise`` of one code."""
    return min(max(np.rint(code), 0.0), top)


@jit
def sensor_codes(
    sensordata: FloatArray,
    fts_index: NDArray[np.int64],
    gyro_adr: int,
    accel_adr: int,
    p: FloatArray,
    split: FloatArray,
    normals: FloatArray,
    drift: FloatArray,
    gyro: FloatArray,
    accel: FloatArray,
    fts: FloatArray,
) -> int:
    """``Sensing.sample_codes``: the gyro, accelerometer and both foot sensors' codes.

    ``normals`` are this tick's standard normal draws in the models' order (gyro drift, gyro
    noise, accelerometer noise, left and right foot noise, each only when on); ``drift`` is
    the gyro drift, advanced in place. Returns 0, or 1 when an input is not finite or the I4
    forward model is singular (the caller runs the readable models, which raise).
    """
    k = 0
    w = np.empty(3)
    for i in range(3):
        w[i] = sensordata[gyro_adr + i]
        if not math.isfinite(w[i]) or not math.isfinite(sensordata[accel_adr + i]):
            return 1
    s = np.empty(3)
    if p[S_CROSS_AXIS] != 0.0:  # I4 forward model
        d0 = 1.0 + p[S_K_ALPHA] * w[2]
        d1 = 1.0 + p[S_K_ALPHA + 1] * w[2]
        d2 = 1.0 + p[S_K_ALPHA + 2] * w[1]
        if min(abs(d0), abs(d1), abs(d2)) < 1e-9:
            return 1
        s[0], s[1], s[2] = w[0] / d0, w[1] / d1, w[2] / d2
    else:
        s[:] = w
    if p[S_GIMBAL_STOP] != 0.0:  # gimbal stop
        for i in range(3):
            limit = p[S_OMEGA_MAX + i]
            s[i] = min(max(s[i], -limit), limit)
    if p[S_DRIFT] != 0.0:  # drift
        for i in range(3):
            drift[i] = p[S_DECAY] * drift[i] + p[S_STEP_STD] * normals[k + i]
        k += 3
    for i in range(3):
        s[i] = s[i] + p[S_BIAS + i] + drift[i]
    if p[S_GYRO_NOISE_ON] != 0.0:  # gyro white noise
        for i in range(3):
            s[i] = s[i] + p[S_GYRO_NOISE] * normals[k + i]
        k += 3
    top = p[S_IMU_TOP]
    for i in range(3):
        gain = p[S_GAIN_POS + i] if s[i] >= 0.0 else p[S_GAIN_NEG + i]
        gyro[i] = _quantise(p[S_GYRO_ZERO + i] + s[i] / gain, top)
    for i in range(3):
        s[i] = sensordata[accel_adr + i] * p[S_SCALE + i] + p[S_OFFSET + i]
    if p[S_ACCEL_NOISE_ON] != 0.0:
        for i in range(3):
            s[i] = s[i] + p[S_ACCEL_NOISE] * normals[k + i]
        k += 3
    reach = p[S_ACCEL_RANGE]
    for i in range(3):
        measured = min(max(s[i], -reach), reach)
        accel[i] = _quantise(p[S_ACCEL_ZERO + i] + measured / p[S_ACCEL_GAIN + i], top)
    wrench = np.empty(6)
    forces = np.empty(8)
    on_stop = np.zeros(8, dtype=np.bool_)
    fts_top, limit = p[S_FTS_TOP], p[S_FTS_LIMIT]
    for j in range(2):
        for i in range(6):
            wrench[i] = -sensordata[fts_index[j, i]]
            if not math.isfinite(wrench[i]):
                return 1
        matvec(split, wrench, forces)
        stopped = False
        if p[S_OVERLOAD_STOP] != 0.0:  # F5 overload stop on the vertical beams 5-8
            if max(forces[4], forces[5], forces[6], forces[7]) > limit:
                stopped = True
                for i in range(4, 8):
                    on_stop[i] = forces[i] > limit
                    forces[i] = min(forces[i], limit)
        for i in range(8):
            raw = forces[i] / p[S_FTS_GAIN + 8 * j + i] + p[S_FTS_ZERO + 8 * j + i]
            if p[S_FTS_NOISE_ON] != 0.0:
                raw = raw + p[S_FTS_NOISE] * normals[k + i]
            fts[j, i] = _quantise(raw, fts_top)
        if p[S_FTS_NOISE_ON] != 0.0:
            k += 8
        if stopped:
            for i in range(4, 8):
                if on_stop[i]:
                    fts[j, i] = fts_top if p[S_FTS_GAIN + 8 * j + i] > 0.0 else 0.0
    return 0
