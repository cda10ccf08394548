"""Forward models of the paper's sensor hardware: true physical quantities -> raw ADC codes.

The robot's MuJoCo code reads the true foot wrenches, body rates and specific force from the
simulator and hands them to these models; the estimators (``estimation/``) only ever see
the codes. This module is pure numpy on purpose (no MuJoCo import), so the INS bench and the
unit tests can drive it with analytic truth.

Three sensors, one error sub-model each (values and their sources in ``configs/sensors.yaml``):

- :class:`FootSensorModel` - the cross-shaped strain-gauge force-torque sensor (SPEC F1-F5),
  8 channels on a 12-bit ADC.
- :class:`GyroModel` - three DUS-type spring-restrained rate gyros with potentiometric
  pick-off (SPEC I2-I4): cross-axis error, per-sign scale, bias, drift, noise, gimbal stop.
- :class:`AccelModel` - three AD-3-type accelerometers (SPEC I1).

"Ideal" sensors (:meth:`SensorErrors.ideal`) turn every error off but keep the hardware:
the output is the exact ADC code of the true value (rounded to the nearest integer and
clipped to the ADC range), so a round trip is exact within half a code.

Randomness: every model draws only from the ``numpy.random.Generator`` it is given, in a
fixed order (per-episode errors on :meth:`reset`, then per-sample noise), so the same seed
gives the same codes bit for bit.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from estimation.checks import finite_array, positive
from estimation.config import Config
from estimation.fts import FtsCalibration
from estimation.ins import ImuCalibration

FloatArray = NDArray[np.float64]

# Channel indices (0-based) of the vertical measuring beams 5..8 (SPEC F3).
VERTICAL_CHANNELS = (4, 5, 6, 7)


# --------------------------------------------------------------------------- configuration


class FtsErrors(Config):
    """Errors of one foot force-torque sensor (SPEC F1-F5); values in configs/sensors.yaml."""

    # 1-sigma relative error of each channel gain, drawn on reset
    gain_error_std: float = Field(default=0.03, ge=0.0)
    # 1-sigma error of each zero code (codes), drawn on reset
    zero_code_error_std: float = Field(default=20.0, ge=0.0)
    # white noise, RMS codes per sample
    noise_codes: float = Field(default=1.5, ge=0.0)
    # F5 mechanical stop on vertical load
    overload_stop: bool = Field(default=True)
    # vertical load (N) that closes the gap; each vertical beam stops at 1/4
    overload_fz: float = Field(default=1800.0, gt=0.0)

    @classmethod
    def ideal(cls) -> FtsErrors:
        """No gain/zero error, no noise, no overload stop (ADC quantisation and range kept)."""
        return cls(
            gain_error_std=0.0, zero_code_error_std=0.0, noise_codes=0.0, overload_stop=False
        )


class GyroErrors(Config):
    """Errors of the three DUS-type rate gyros (SPEC I2-I4); values in configs/sensors.yaml."""

    # I4 gimbal cross-axis forward model
    cross_axis: bool = Field(default=True)
    # gimbal stop at alpha_max: the sensed rate clips at +-omega_max
    gimbal_stop: bool = Field(default=True)
    # 1-sigma relative scale error per channel and per sign, drawn on reset
    scale_error_std: float = Field(default=0.005, ge=0.0)
    # 1-sigma constant bias (rad/s), drawn on reset
    bias_std: float = Field(default=0.005, ge=0.0)
    # drift process: first-order Gauss-Markov (stationary sigma rw*sqrt(tau/2)) or a random
    # walk (sigma rw*sqrt(t) after t seconds, no bound); both start at zero on reset
    drift_model: Literal["gauss_markov", "random_walk"] = "gauss_markov"
    # drift drive (rad/s/sqrt(s)): the white noise integrated (and, Gauss-Markov, decayed)
    drift_rate_rw: float = Field(default=1.2e-4, ge=0.0)
    # Gauss-Markov correlation time (s); unused by the random walk
    drift_tau_s: float = Field(default=100.0, gt=0.0)
    # white rate noise density (rad/s/sqrt(Hz)); per sample density/sqrt(dt)
    noise_density: float = Field(default=2.0e-4, ge=0.0)

    @classmethod
    def ideal(cls) -> GyroErrors:
        """No cross-axis error, no stop, no scale/bias/drift/noise (ADC kept)."""
        return cls(
            cross_axis=False,
            gimbal_stop=False,
            scale_error_std=0.0,
            bias_std=0.0,
            drift_rate_rw=0.0,
            noise_density=0.0,
        )


class AccelErrors(Config):
    """Errors of the three AD-3-type accelerometers (SPEC I1); values in configs/sensors.yaml."""

    # 1-sigma constant offset (m/s^2), drawn on reset
    offset_std: float = Field(default=0.02, ge=0.0)
    # 1-sigma relative scale error per channel, drawn on reset
    scale_error_std: float = Field(default=0.005, ge=0.0)
    # white noise, RMS m/s^2 per sample
    noise_std: float = Field(default=0.02, ge=0.0)
    # the sensor's own full scale (m/s^2): the reading clips at +-range
    range_m_s2: float = Field(default=19.62, gt=0.0)

    @classmethod
    def ideal(cls) -> AccelErrors:
        """No offset, scale error or noise; the sensor range is kept (it is the hardware)."""
        return cls(offset_std=0.0, scale_error_std=0.0, noise_std=0.0)


class SensorErrors(Config):
    """All sensor error models, one concern per sub-model (configs/sensors.yaml, ``errors``)."""

    fts: FtsErrors = Field(default_factory=FtsErrors)
    gyro: GyroErrors = Field(default_factory=GyroErrors)
    accel: AccelErrors = Field(default_factory=AccelErrors)

    @classmethod
    def ideal(cls) -> SensorErrors:
        """Every error off: each sensor gives the exact ADC code of the true value."""
        return cls(fts=FtsErrors.ideal(), gyro=GyroErrors.ideal(), accel=AccelErrors.ideal())


# --------------------------------------------------------------------------- helpers


def cross_axis_forward(omega_true: ArrayLike, k_alpha: ArrayLike) -> FloatArray:
    """Rates a DUS gyro triad reads for true body rates ``omega_true`` (SPEC I4, forward).

    ``w*_x = w_x / (1 + K_x w_z)``, ``w*_y = w_y / (1 + K_y w_z)``,
    ``w*_z = w_z / (1 + K_z w_y)``: the gyroscopic moment turns each gimbal by
    ``alpha_i = K_i w*_i`` and the turned gimbal also senses the rate about the rotor axis.
    ``estimation.ins.correct_cross_axis`` inverts this exactly.

    Parameters
    ----------
    omega_true : (3,) true body rate, rad/s.
    k_alpha : (3,) ``K_alpha_omega`` of each gyro, s (paper: -0.109, -0.109, +0.109).
    """
    omega = finite_array(omega_true, "omega_true", (3,))
    k = finite_array(k_alpha, "k_alpha", (3,))
    return _cross_axis_forward(omega, k)


def _cross_axis_forward(omega: FloatArray, k: FloatArray) -> FloatArray:
    """:func:`cross_axis_forward` without validating the (finite, (3,)) arrays."""
    w = omega.tolist()
    kx, ky, kz = k.tolist()
    denominator = (1.0 + kx * w[2], 1.0 + ky * w[2], 1.0 + kz * w[1])
    if min(abs(d) for d in denominator) < 1e-9:
        raise ValueError(f"omega_true {omega} is outside the I4 model (1 + K w = 0)")
    return omega / np.array(denominator)


# Beam i of the cross-shaped sensor (SPEC F3): its arm's unit position and its measuring
# direction. Arms at +x, +y, -x, -y; channels 1-4 horizontal (1, 3 along y; 2, 4 along x),
# 5-8 vertical.
_BEAM_ARMS = ((1, 0), (0, 1), (-1, 0), (0, -1)) * 2
_BEAM_AXES = ((0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0)) + ((0, 0, 1),) * 4


def beam_geometry(arm_length: float) -> FloatArray:
    """(6, 8) wrench of unit beam forces, from the physical layout: column i is the force
    direction ``d_i`` and its moment ``p_i × d_i`` about the sensor centre."""
    columns = []
    for (ax, ay), axis in zip(_BEAM_ARMS, _BEAM_AXES, strict=True):
        position = arm_length * np.array([ax, ay, 0.0])
        direction = np.array(axis, dtype=np.float64)
        columns.append(np.concatenate([direction, np.cross(position, direction)]))
    return np.array(columns).T


def _adc_quantise(codes: FloatArray, adc_bits: int) -> FloatArray:
    """Nearest integer code, clipped to the ADC range [0, 2**bits - 1] (saturation)."""
    # = np.clip(np.rint(codes), 0, top), without np.clip's Python-level dispatch
    return np.minimum(np.maximum(np.rint(codes), 0.0), float(2**adc_bits - 1))


# --------------------------------------------------------------------------- foot sensor


class FootSensorModel:
    """Strain-gauge foot FTS: sensor-frame wrench -> 8 ADC codes (SPEC F1-F5 in reverse).

    Elastic model: the sensor is statically indeterminate (8 beams, 6 wrench components);
    the beam forces are taken as the minimum-norm split of the wrench,
    ``P = pinv(A) w`` with ``A`` the unit-gain map of the cross's beams (:func:`beam_geometry`,
    built from the beams' positions and directions, not from the processing's F3 matrix), i.e.
    the beams are equally stiff. Then ``c = P / k_true + c0_true + noise``, rounded and
    clipped to the ADC range, where ``k_true = k_cal (1 + e_k)`` and ``c0_true = c0_cal +
    e_c`` carry the per-channel gain and zero errors drawn on :meth:`reset` (so a sensor
    read with the nominal calibration is off until it is calibrated; the drawn truth is
    exposed as :attr:`true_gains` and :attr:`true_zero_codes`).

    Overload (F5): a vertical beam whose compressive force would exceed
    ``overload_fz / 4`` rests on the stop; its force clips there and the rest of the load
    bypasses the sensor. The signal conditioning is taken to be matched to the stop, so a
    beam on the stop drives its channel to the ADC rail (``2**bits - 1`` for a positive
    gain, ``0`` for a negative one): the processing sees a saturated code and flags it.
    """

    def __init__(self, cal: FtsCalibration, errors: FtsErrors, rng: np.random.Generator) -> None:
        self.cal = cal
        self.errors = errors
        self._rng = rng
        # (8, 6): wrench -> beam forces, minimum norm
        self._split: FloatArray = np.asarray(
            np.linalg.pinv(beam_geometry(cal.arm_length)), dtype=np.float64
        )
        self._vertical = np.array(VERTICAL_CHANNELS)
        self._gains_cal = np.asarray(cal.gains, dtype=np.float64)
        self._zero_cal = np.asarray(cal.zero_codes, dtype=np.float64)
        self.true_gains = self._gains_cal.copy()
        self.true_zero_codes = self._zero_cal.copy()
        self.reset()

    @property
    def split(self) -> FloatArray:
        """(8, 6) the minimum-norm split ``pinv(A)`` of a wrench into beam forces (read-only;
        the compiled sensor models, ``envs/kernels/sensors.py``, take it)."""
        view: FloatArray = self._split.view()
        view.flags.writeable = False
        return view

    def reset(self) -> None:
        """Draw this episode's per-channel gain and zero-code errors."""
        e = self.errors
        self.true_gains = self._gains_cal * (1.0 + e.gain_error_std * self._rng.standard_normal(8))
        self.true_zero_codes = self._zero_cal + e.zero_code_error_std * self._rng.standard_normal(8)

    def beam_forces(self, wrench_sensor: ArrayLike) -> FloatArray:
        """The 8 beam forces ``P`` (N) of the minimum-norm split, before the overload stop."""
        wrench = finite_array(wrench_sensor, "wrench_sensor", (6,))
        return self._split @ wrench

    def codes(self, wrench_sensor: ArrayLike) -> FloatArray:
        """ADC codes (8,) (float array of integers) for the sensor-frame ``wrench_sensor``."""
        forces = self._split @ finite_array(wrench_sensor, "wrench_sensor", (6,))
        on_stop = None
        if self.errors.overload_stop:
            limit = self.errors.overload_fz / 4.0
            vertical = self._vertical
            loads = forces[vertical]
            if float(loads.max()) > limit:
                on_stop = np.zeros(8, dtype=bool)
                on_stop[vertical] = loads > limit
                forces[vertical] = np.minimum(loads, limit)
        raw = forces / self.true_gains + self.true_zero_codes
        if self.errors.noise_codes > 0.0:
            raw = raw + self.errors.noise_codes * self._rng.standard_normal(8)
        codes = _adc_quantise(raw, self.cal.adc_bits)
        if on_stop is not None:
            rail = np.where(self.true_gains > 0.0, float(2**self.cal.adc_bits - 1), 0.0)
            codes[on_stop] = rail[on_stop]
        return codes


# --------------------------------------------------------------------------- gyros


class GyroModel:
    """DUS-type rate gyro triad: true body rate -> 3 ADC codes (SPEC I2-I4 in reverse).

    Per sample: I4 cross-axis forward model (:func:`cross_axis_forward`); the gimbal stop
    (the frame cannot turn past ``alpha_max``, so the sensed rate clips at
    ``+-omega_max``); plus bias (constant per episode), drift (first-order Gauss-Markov or
    random walk, ``GyroErrors.drift_model``, starting at zero on :meth:`reset`; exact
    discretisations, so its statistics do not depend on ``dt``) and white noise
    (``noise_density / sqrt(dt)`` RMS per sample); then the per-sign potentiometer scale
    ``K_true = K_cal (1 + e)`` with ``e`` drawn per channel and per sign; codes
    ``c0 + w / K_true``, rounded and clipped to the ADC range.
    """

    def __init__(self, cal: ImuCalibration, errors: GyroErrors, rng: np.random.Generator) -> None:
        self.cal = cal
        self.errors = errors
        self._rng = rng
        self._zero = np.asarray(cal.gyro_zero_codes, dtype=np.float64)
        self._gain_pos_cal = np.asarray(cal.gyro_gain_pos, dtype=np.float64)
        self._gain_neg_cal = np.asarray(cal.gyro_gain_neg, dtype=np.float64)
        self._k_alpha = np.asarray(cal.k_alpha, dtype=np.float64)
        self._omega_max = np.asarray(cal.omega_max, dtype=np.float64)
        self.true_gain_pos = self._gain_pos_cal.copy()
        self.true_gain_neg = self._gain_neg_cal.copy()
        self.bias = np.zeros(3)
        self.drift = np.zeros(3)
        # (dt, drift decay, drift step std, noise per sample) of the last dt
        self._factors: tuple[float, Any, Any, Any] = (math.nan, 0.0, 0.0, 0.0)
        self.reset()

    def reset(self) -> None:
        """Draw this episode's bias and per-sign scale errors; the drift restarts at zero."""
        e = self.errors
        self.bias = e.bias_std * self._rng.standard_normal(3)
        self.true_gain_pos = self._gain_pos_cal * (
            1.0 + e.scale_error_std * self._rng.standard_normal(3)
        )
        self.true_gain_neg = self._gain_neg_cal * (
            1.0 + e.scale_error_std * self._rng.standard_normal(3)
        )
        self.drift = np.zeros(3)

    def step_factors(self, dt: float) -> tuple[Any, Any, Any]:
        """(drift decay, drift step std, white noise per sample) over a step ``dt``."""
        if self._factors[0] != dt:  # the same numpy expressions, once per dt
            e = self.errors
            if e.drift_model == "random_walk":  # variance rw^2 dt per step, no decay
                decay, step_std = np.float64(1.0), e.drift_rate_rw * np.sqrt(dt)
            else:  # exact first-order Gauss-Markov step
                decay = np.exp(-dt / e.drift_tau_s)
                step_std = e.drift_rate_rw * np.sqrt(0.5 * e.drift_tau_s * (1.0 - decay**2))
            self._factors = (dt, decay, step_std, e.noise_density / np.sqrt(dt))
        return self._factors[1], self._factors[2], self._factors[3]

    def sensed_rate(self, omega_true_body: ArrayLike, dt: float) -> FloatArray:
        """The rate the pick-offs sense (rad/s), before scaling and quantisation."""
        omega = finite_array(omega_true_body, "omega_true_body", (3,))
        dt = positive(dt, "dt")
        e = self.errors
        sensed = _cross_axis_forward(omega, self._k_alpha) if e.cross_axis else omega.copy()
        if e.gimbal_stop:
            sensed = np.minimum(np.maximum(sensed, -self._omega_max), self._omega_max)
        decay, step_std, noise = self.step_factors(dt)
        if e.drift_rate_rw > 0.0:
            self.drift = decay * self.drift + step_std * self._rng.standard_normal(3)
        sensed = sensed + self.bias + self.drift
        if e.noise_density > 0.0:
            sensed = sensed + noise * self._rng.standard_normal(3)
        return sensed

    def codes(self, omega_true_body: ArrayLike, dt: float) -> FloatArray:
        """ADC codes (3,) for the true body rate ``omega_true_body`` over a step ``dt``."""
        sensed = self.sensed_rate(omega_true_body, dt)
        gain = np.where(sensed >= 0.0, self.true_gain_pos, self.true_gain_neg)
        return _adc_quantise(self._zero + sensed / gain, self.cal.adc_bits)


# --------------------------------------------------------------------------- accelerometers


class AccelModel:
    """AD-3-type accelerometer triad: true specific force (body) -> 3 ADC codes (SPEC I1).

    ``f_meas = clip(f (1 + e_s) + offset + noise, +-range)``, codes ``c0 + f_meas / K``,
    rounded and clipped to the ADC range; ``e_s`` and ``offset`` are drawn per channel on
    :meth:`reset`. The specific force is ``R^T (a - g)``: +9.81 m/s^2 up at rest.
    """

    def __init__(self, cal: ImuCalibration, errors: AccelErrors, rng: np.random.Generator) -> None:
        self.cal = cal
        self.errors = errors
        self._rng = rng
        self._zero = np.asarray(cal.accel_zero_codes, dtype=np.float64)
        self._gains = np.asarray(cal.accel_gains, dtype=np.float64)
        self.offset = np.zeros(3)
        self.scale = np.ones(3)
        self.reset()

    def reset(self) -> None:
        """Draw this episode's offsets and scale errors."""
        e = self.errors
        self.offset = e.offset_std * self._rng.standard_normal(3)
        self.scale = 1.0 + e.scale_error_std * self._rng.standard_normal(3)

    def codes(self, specific_force_true_body: ArrayLike) -> FloatArray:
        """ADC codes (3,) for the true body-frame specific force (m/s^2)."""
        force = finite_array(specific_force_true_body, "specific_force_true_body", (3,))
        e = self.errors
        measured = force * self.scale + self.offset
        if e.noise_std > 0.0:
            measured = measured + e.noise_std * self._rng.standard_normal(3)
        measured = np.minimum(np.maximum(measured, -e.range_m_s2), e.range_m_s2)
        return _adc_quantise(self._zero + measured / self._gains, self.cal.adc_bits)
