"""Sensor synthesis for the bench: true motion -> gyro and accelerometer codes (seeded).

The codes come from the same forward models the robot uses (:mod:`envs.sensors`), one
sample per bench tick, from the true body rate and specific force of that tick (a stand
profile's values at the sample instants ``t_k``, or a recorded robot walk's tick means).
Each profile draws from its own generator,
``default_rng([seed, crc32(profile name)])``, so a profile's data do not depend on which
other profiles run or in what order.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from envs.sensors import AccelModel, GyroModel, SensorErrors
from estimation.ins import ImuCalibration

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SensorRecord:
    """Raw codes of one run, one row per sample."""

    gyro_codes: FloatArray  # (n, 3)
    accel_codes: FloatArray  # (n, 3)


def profile_rng(seed: int, profile_name: str) -> np.random.Generator:
    """The generator of one profile's sensor errors and noise."""
    return np.random.default_rng([seed, zlib.crc32(profile_name.encode())])


def synthesize(
    *,
    omega_body: FloatArray,
    specific_force: FloatArray,
    cal: ImuCalibration,
    errors: SensorErrors,
    rng: np.random.Generator,
) -> SensorRecord:
    """Codes of the gyro and accelerometer triads, one row per tick of the true body rate
    ``omega_body`` (n, 3, rad/s) and specific force ``specific_force`` (n, 3, m/s^2), both in
    the body frame (one draw of the errors; the drift starts at the first row)."""
    omega = np.asarray(omega_body, dtype=np.float64)
    force = np.asarray(specific_force, dtype=np.float64)
    if omega.ndim != 2 or omega.shape[1] != 3 or force.shape != omega.shape:
        raise ValueError(
            f"omega_body {omega.shape} and specific_force {force.shape} must both be (n, 3)"
        )
    gyro = GyroModel(cal, errors.gyro, rng)
    accel = AccelModel(cal, errors.accel, rng)
    n = omega.shape[0]
    dt = 1.0 / cal.sample_hz
    gyro_codes = np.empty((n, 3))
    accel_codes = np.empty((n, 3))
    for k in range(n):
        gyro_codes[k] = gyro.codes(omega[k], dt)
        accel_codes[k] = accel.codes(force[k])
    return SensorRecord(gyro_codes=gyro_codes, accel_codes=accel_codes)
