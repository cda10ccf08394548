"""The estimator variants compared on the same codes (paper chain, ablations, ahrs filters).

Paper-side variants run :class:`estimation.attitude.AttitudeEstimator` on the raw codes with
parts of I3/I4/I8 switched on. The ahrs filters (Mahony, Madgwick; quaternions ``(w, x, y,
z)`` mapping body -> world, like R_n) get the I2 rates minus the I3 at-rest bias, with or
without the I4 correction, and the I1 specific force (unfiltered: both filters low-pass the
accelerometer through their own gain).

Timing: the estimate after processing sample k (taken at ``t_k``) is the attitude at
``t_k + dt/2`` (a rate sample held over a tick is a midpoint rule), so every variant starts
from the true attitude half a tick before the first motion sample and is scored against the
truth at the half-tick instants.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ahrs.filters import Madgwick, Mahony
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from estimation.attitude import AttitudeConfig, AttitudeEstimator
from estimation.ins import GyroBiasEstimator, ImuCalibration, correct_cross_axis, gyro_rates
from estimation.ins import specific_force as accel_specific_force
from training.tools.ins_stand.config import BenchConfig, MadgwickGains, MahonyGains, PaperGains

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class VariantSpec:
    """One estimator variant: a key (JSON), a label (table), and how it runs."""

    key: str
    label: str
    kind: str  # "paper" | "mahony" | "madgwick"
    bias: bool = True
    cross_axis: bool = False
    vertical: bool = False
    online_bias: bool = False


VARIANTS: tuple[VariantSpec, ...] = (
    VariantSpec("plain", "1 plain integration", "paper", bias=False),
    VariantSpec("bias", "2 + bias (I3)", "paper"),
    VariantSpec("bias_xaxis", "3 + cross-axis (I4)", "paper", cross_axis=True),
    VariantSpec("paper", "4 + vertical (I8) = paper", "paper", cross_axis=True, vertical=True),
    VariantSpec("paper_no_xaxis", "4' paper without I4", "paper", vertical=True),
    VariantSpec("mahony", "5 Mahony (I3 rates)", "mahony"),
    VariantSpec("mahony_xaxis", "5 Mahony (I3+I4 rates)", "mahony", cross_axis=True),
    VariantSpec("madgwick", "5 Madgwick (I3 rates)", "madgwick"),
    VariantSpec("madgwick_xaxis", "5 Madgwick (I3+I4 rates)", "madgwick", cross_axis=True),
    VariantSpec(
        "paper_online_bias",
        "6 paper + online bias",
        "paper",
        cross_axis=True,
        vertical=True,
        online_bias=True,
    ),
)
VARIANT_KEYS = tuple(spec.key for spec in VARIANTS)


@dataclass(frozen=True)
class RunInput:
    """What every variant sees: codes split at the end of the rest period, and the start."""

    rest_gyro_codes: FloatArray  # (r, 3) at-rest codes for I3
    gyro_codes: FloatArray  # (m, 3) motion-phase codes
    accel_codes: FloatArray  # (m, 3)
    start_rotation: FloatArray  # (3, 3) R_dat half a tick before the first motion sample
    dt: float


@dataclass(frozen=True)
class VariantResult:
    rotations: FloatArray  # (m, 3, 3) estimate after each motion sample
    saturated: NDArray[np.bool_]  # (m,) any gyro axis flagged out of range


def attitude_config(spec: VariantSpec, config: BenchConfig) -> AttitudeConfig:
    """The :class:`AttitudeConfig` of a paper-side variant: ``online_bias`` gains for variant
    6, the ``paper`` gains (I8 as printed, ``online_bias_gain`` 0) for the others."""
    gains: PaperGains = config.online_bias if spec.online_bias else config.paper
    return AttitudeConfig(
        bias_compensation=spec.bias,
        cross_axis_correction=spec.cross_axis,
        vertical_correction=spec.vertical,
        vertical_gain=gains.vertical_gain,
        vertical_window_s=gains.vertical_window_s,
        online_bias_gain=config.online_bias.online_bias_gain if spec.online_bias else 0.0,
    )


def run_paper(run: RunInput, cal: ImuCalibration, cfg: AttitudeConfig) -> VariantResult:
    """The paper's chain (I1-I8 as configured) on raw codes."""
    estimator = AttitudeEstimator(cal, cfg)
    if cfg.bias_compensation:
        estimator.calibrate_bias(run.rest_gyro_codes)
    estimator.reset(run.start_rotation)
    m = run.gyro_codes.shape[0]
    rotations = np.empty((m, 3, 3))
    saturated = np.empty(m, dtype=bool)
    for k in range(m):
        estimate = estimator.update(run.gyro_codes[k], run.accel_codes[k], run.dt)
        rotations[k] = estimate.rotation
        saturated[k] = bool(estimate.rate_saturated.any())
    return VariantResult(rotations=rotations, saturated=saturated)


def processed_inputs(
    run: RunInput, cal: ImuCalibration, cross_axis: bool
) -> tuple[FloatArray, FloatArray]:
    """I2 rates minus the I3 at-rest bias (optionally I4-corrected) and I1 specific force."""
    bias_estimator = GyroBiasEstimator(cal.bias_window)
    for row in run.rest_gyro_codes[-cal.bias_window :]:
        bias_estimator.add(gyro_rates(row, cal))
    bias = bias_estimator.bias
    rates = np.array([gyro_rates(row, cal) for row in run.gyro_codes]) - bias
    if cross_axis:
        rates = np.array([correct_cross_axis(row, cal.k_alpha) for row in rates])
    forces = np.array([accel_specific_force(row, cal) for row in run.accel_codes])
    return rates, forces


def quaternion_from_matrix(rotation: FloatArray) -> FloatArray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (ahrs's order)."""
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return np.array([w, x, y, z])


def matrices_from_quaternions(quaternions: FloatArray) -> FloatArray:
    """Rotation matrices (n, 3, 3) of quaternions (n, 4) in (w, x, y, z) order."""
    return Rotation.from_quat(quaternions[:, [1, 2, 3, 0]]).as_matrix()


def run_ahrs(
    run: RunInput,
    cal: ImuCalibration,
    make_filter: Callable[[], Mahony | Madgwick],
    cross_axis: bool,
) -> VariantResult:
    """An ahrs filter fed sample by sample with ``updateIMU`` on the processed inputs."""
    rates, forces = processed_inputs(run, cal, cross_axis)
    flt = make_filter()
    q = quaternion_from_matrix(run.start_rotation)
    quaternions = np.empty((rates.shape[0], 4))
    for k in range(rates.shape[0]):
        q = flt.updateIMU(q, gyr=rates[k], acc=forces[k], dt=run.dt)
        quaternions[k] = q
    saturated = np.any(np.abs(rates) > cal.omega_max, axis=1)
    return VariantResult(rotations=matrices_from_quaternions(quaternions), saturated=saturated)


def mahony_factory(gains: MahonyGains, sample_hz: float) -> Callable[[], Mahony]:
    def make() -> Mahony:
        # ahrs rejects k_I = 0 in its constructor; the update uses the attribute, so set it
        flt = Mahony(frequency=sample_hz, k_P=gains.k_p, k_I=1.0)
        flt.k_I = gains.k_i
        return flt

    return make


def madgwick_factory(gains: MadgwickGains, sample_hz: float) -> Callable[[], Madgwick]:
    def make() -> Madgwick:
        return Madgwick(frequency=sample_hz, gain=gains.gain)

    return make


def run_variant(spec: VariantSpec, run: RunInput, config: BenchConfig) -> VariantResult:
    """Run one variant with the gains of ``config``."""
    cal = config.imu_calibration
    if spec.kind == "paper":
        return run_paper(run, cal, attitude_config(spec, config))
    if spec.kind == "mahony":
        return run_ahrs(run, cal, mahony_factory(config.mahony, cal.sample_hz), spec.cross_axis)
    if spec.kind == "madgwick":
        return run_ahrs(run, cal, madgwick_factory(config.madgwick, cal.sample_hz), spec.cross_axis)
    raise ValueError(f"unknown variant kind {spec.kind!r}")
