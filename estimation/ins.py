"""SPEC (I1-I4): the strapdown inertial system's sensor processing (codes -> q, ω).

- I1: accelerometer codes -> specific force ``q`` in the body frame (m/s^2). Sign: ``q`` is
  what an accelerometer measures, ``q = R_nᵀ (a - g)`` with ``g = (0, 0, -9.81)`` in the
  world, so a body at rest reads ``+9.81`` along the world *up* axis. The I1 filter is held
  by the attitude estimator, not applied here.
- I2: gyro codes -> rate ``(C - C0) K`` with K chosen by the sign of ``C - C0`` (centre-tapped
  potentiometer); the bias ``ω_0`` of I2 is subtracted by the caller.
- I3: real-valued bias = mean of the last n at-rest samples (:class:`GyroBiasEstimator`).
- I4: cross-axis error of the DUS gyro and its exact correction (:func:`correct_cross_axis`).

Default calibration (a documented choice; the paper gives none): 12-bit ADC, zero code 2048
on every channel; accelerometer 0.02 m/s^2 per code (+-2047 codes = +-40.9 m/s^2 ~ +-4.2 g);
gyro 4e-4 rad/s per code both signs (+-2047 codes = +-0.82 rad/s, a little above the DUS's
measuring range ω_max = α_max/|K_αω| ~ 0.60 rad/s of I4).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, ValidationInfo, field_validator, model_validator

from estimation.checks import below_nyquist, codes_in_range, finite_array
from estimation.config import Config

#: K_αω of SPEC I4 (s), axes x, y, z, at 400 Hz rotor supply.
DEFAULT_K_ALPHA: tuple[float, float, float] = (-0.109, -0.109, 0.109)
#: Standard gravity (m/s^2): magnitude of the specific force of a body at rest.
STANDARD_GRAVITY = 9.80665
DEFAULT_IMU_ZERO_CODE = 2048.0
#: Accelerometer gain (m/s^2 per code): +-2047 codes ~ +-4.2 g.
DEFAULT_ACCEL_GAIN = 0.02
#: Gyro gain (rad/s per code): +-2047 codes ~ +-0.82 rad/s, just above ω_max ~ 0.60 rad/s.
DEFAULT_GYRO_GAIN = 4.0e-4

Vector3 = tuple[float, float, float]


def _finite_nonzero(value: Vector3, name: str) -> Vector3:
    if not all(math.isfinite(v) and v != 0.0 for v in value):
        raise ValueError(f"{name} must be finite and non-zero, got {value}")
    return value


class ImuCalibration(Config):
    """Calibration of the three accelerometers and three DUS gyros (I1-I4).

    Attributes
    ----------
    accel_zero_codes, accel_gains
        C_q0 (codes) and K_q (m/s^2 per code) of I1.
    gyro_zero_codes, gyro_gain_pos, gyro_gain_neg
        C_ω0 (codes) and K_ω (rad/s per code) for ``C - C0 >= 0`` and ``< 0`` (I2).
    k_alpha
        K_αω (s) per axis (I4); the sign follows the rotor direction.
    alpha_max_deg
        Largest gimbal deflection α_max (deg) of I4; with |k_alpha| it fixes ω_max.
    adc_bits
        ADC resolution; codes lie in ``[0, 2**adc_bits - 1]``.
    sample_hz
        Processing rate (100 Hz in the paper).
    accel_cutoff_hz
        Cut-off of the I1 "first filtering" (F1-type Butterworth biquad).
    bias_window
        n of I3: number of at-rest samples averaged into the gyro bias (100: the robot's 1 s
        standing calibration at 100 Hz; a longer window averages every sample there is, so
        the configs of earlier experiments, which said 200, walk the same).
    """

    accel_zero_codes: Vector3 = (DEFAULT_IMU_ZERO_CODE,) * 3
    accel_gains: Vector3 = (DEFAULT_ACCEL_GAIN,) * 3
    gyro_zero_codes: Vector3 = (DEFAULT_IMU_ZERO_CODE,) * 3
    gyro_gain_pos: Vector3 = (DEFAULT_GYRO_GAIN,) * 3
    gyro_gain_neg: Vector3 = (DEFAULT_GYRO_GAIN,) * 3
    k_alpha: Vector3 = DEFAULT_K_ALPHA
    alpha_max_deg: float = Field(default=3.75, gt=0.0, lt=90.0)
    adc_bits: int = Field(default=12, ge=2, le=32)
    sample_hz: float = Field(default=100.0, gt=0.0, allow_inf_nan=False)
    accel_cutoff_hz: float = Field(default=5.0, gt=0.0, allow_inf_nan=False)
    bias_window: int = Field(default=100, ge=1)

    @field_validator("accel_gains", "gyro_gain_pos", "gyro_gain_neg", "k_alpha")
    @classmethod
    def _finite_nonzero_gains(cls, value: Vector3, info: ValidationInfo) -> Vector3:
        return _finite_nonzero(value, str(info.field_name))

    @model_validator(mode="after")
    def _consistent(self) -> ImuCalibration:
        for name in ("accel_zero_codes", "gyro_zero_codes"):
            codes_in_range(getattr(self, name), self.adc_bits, name)
        below_nyquist(self.accel_cutoff_hz, self.sample_hz, "accel_cutoff_hz")
        return self

    @property
    def omega_max(self) -> NDArray[np.float64]:
        """Measuring range per axis (rad/s): ``radians(alpha_max_deg) / |k_alpha|`` (I4)."""
        return math.radians(self.alpha_max_deg) / np.abs(np.asarray(self.k_alpha))

    @property
    def full_scale_code(self) -> int:
        """Largest raw code, ``2**adc_bits - 1``."""
        return int(2**self.adc_bits - 1)


def specific_force(codes: ArrayLike, cal: ImuCalibration) -> NDArray[np.float64]:
    """SPEC (I1): ``q_i = (C_qi - C_qi0) K_qi`` (m/s^2, body frame), unfiltered.

    At rest the result is ``+9.81`` m/s^2 along the world up axis seen in the body frame.
    """
    raw = finite_array(codes, "accel_codes", (3,))
    return np.array(_specific_force(raw.tolist(), cal.accel_zero_codes, cal.accel_gains))


def gyro_rates(codes: ArrayLike, cal: ImuCalibration) -> NDArray[np.float64]:
    """SPEC (I2) without the bias: ``(C_ωi - C_ωi0) K_ωi``, K by the sign of ``C - C0``.

    ``gyro_gain_pos`` applies to ``C - C0 >= 0``, ``gyro_gain_neg`` to ``C - C0 < 0``.
    """
    raw = finite_array(codes, "gyro_codes", (3,))
    return np.array(
        _gyro_rates(raw.tolist(), cal.gyro_zero_codes, cal.gyro_gain_pos, cal.gyro_gain_neg)
    )


# The unvalidated float forms of I1, I2 and I4 (the 100 Hz attitude tick calls them on
# codes it has validated): per component exactly the operations numpy's elementwise form
# does, so the results are the same bits.


def _specific_force(raw: Sequence[float], zero: Vector3, gain: Vector3) -> list[float]:
    return [(c - c0) * k for c, c0, k in zip(raw, zero, gain, strict=True)]


def _gyro_rates(
    raw: Sequence[float], zero: Vector3, gain_pos: Vector3, gain_neg: Vector3
) -> list[float]:
    rates = []
    for c, c0, k_pos, k_neg in zip(raw, zero, gain_pos, gain_neg, strict=True):
        offset = c - c0
        rates.append(offset * (k_pos if offset >= 0.0 else k_neg))
    return rates


def _correct_cross_axis(
    measured: Sequence[float], k: Sequence[float]
) -> tuple[float, float, float]:
    """:func:`correct_cross_axis` on finite floats (no validation of the inputs)."""
    m_x, m_y, m_z = measured
    k_x, k_y, k_z = k
    alpha_x, alpha_y, alpha_z = k_x * m_x, k_y * m_y, k_z * m_z
    denominator = 1.0 - alpha_y * alpha_z
    if abs(denominator) < 1e-9:
        raise ValueError(
            f"omega_measured={list(measured)} makes the I4 correction singular (1 - α_y α_z ~ 0)"
        )
    omega_z = m_z * (1.0 + k_z * m_y) / denominator
    return (m_x + alpha_x * omega_z, m_y + alpha_y * omega_z, omega_z)


class GyroBiasEstimator:
    """SPEC (I3): ``ω_i0 = (1/n) Σ_{j=1..n} ω_ij`` over the last n at-rest samples.

    A ring buffer of the last ``window`` rates; the mean is real-valued, so the code noise's
    fractional mean is kept. Before ``window`` samples the bias is the mean of those seen
    (zero if none) and :attr:`ready` is False.
    """

    def __init__(self, window: int) -> None:
        if int(window) != window or window < 1:
            raise ValueError(f"window must be a positive integer, got {window!r}")
        self.window = int(window)
        self._samples = np.zeros((self.window, 3))
        self._count = 0

    def reset(self) -> None:
        """Forget every sample."""
        self._samples[:] = 0.0
        self._count = 0

    def add(self, rate: ArrayLike) -> None:
        """Add one at-rest rate sample (rad/s, shape ``(3,)``)."""
        self._samples[self._count % self.window] = finite_array(rate, "rate", (3,))
        self._count += 1

    @property
    def bias(self) -> NDArray[np.float64]:
        """Mean of the last ``min(seen, window)`` samples (rad/s)."""
        seen = min(self._count, self.window)
        if seen == 0:
            return np.zeros(3)
        return self._samples[:seen].mean(axis=0)

    @property
    def ready(self) -> bool:
        """True once ``window`` samples have been seen."""
        return self._count >= self.window


def correct_cross_axis(
    omega_measured: ArrayLike, k_alpha: ArrayLike = DEFAULT_K_ALPHA
) -> NDArray[np.float64]:
    """SPEC (I4): true rates from DUS rates with the cross-axis (gimbal) error.

    With ``α_i = K_αωi ω*_i``::

        ω_z = ω*_z (1 + K_αωz ω*_y) / (1 - α_y α_z)
        ω_x = ω*_x + α_x ω_z
        ω_y = ω*_y + α_y ω_z

    This inverts the forward model ``ω*_x = ω_x/(1 + K_x ω_z)``, ``ω*_y = ω_y/(1 + K_y ω_z)``,
    ``ω*_z = ω_z/(1 + K_z ω_y)`` exactly.

    Raises
    ------
    ValueError
        On a bad shape or NaN, or when ``1 - α_y α_z`` vanishes (rates far outside ω_max).
    """
    measured = finite_array(omega_measured, "omega_measured", (3,))
    k = finite_array(k_alpha, "k_alpha", (3,))
    return np.array(_correct_cross_axis(measured.tolist(), k.tolist()))


def rates_out_of_range(omega_measured: ArrayLike, omega_max: ArrayLike) -> NDArray[np.bool_]:
    """Axes whose |rate| exceeds the measuring range ω_max (scalar or per axis), I4."""
    measured = finite_array(omega_measured, "omega_measured", (3,))
    limit = np.broadcast_to(np.asarray(omega_max, dtype=np.float64), (3,))
    finite_array(limit, "omega_max", (3,))
    return np.abs(measured) > limit
