"""Sensor synthesis for the bench: stand truth -> gyro and accelerometer codes (seeded).

The codes come from the same forward models the robot uses (:mod:`envs.sensors`), sampled
at the bench rate at the sample instants ``t_k``. Each profile draws from its own generator,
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
from training.ins_bench.stand import StandMotion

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
    motion: StandMotion, cal: ImuCalibration, errors: SensorErrors, rng: np.random.Generator
) -> SensorRecord:
    """Codes of the gyro and accelerometer triads along ``motion`` (one draw of the errors)."""
    gyro = GyroModel(cal, errors.gyro, rng)
    accel = AccelModel(cal, errors.accel, rng)
    n = motion.t.shape[0]
    dt = 1.0 / cal.sample_hz
    gyro_codes = np.empty((n, 3))
    accel_codes = np.empty((n, 3))
    for k in range(n):
        gyro_codes[k] = gyro.codes(motion.omega_body[k], dt)
        accel_codes[k] = accel.codes(motion.specific_force[k])
    return SensorRecord(gyro_codes=gyro_codes, accel_codes=accel_codes)
