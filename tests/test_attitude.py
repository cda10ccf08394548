"""SPEC (I6-I9): the strapdown attitude estimator on synthetic trajectories with known truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from estimation.attitude import AttitudeConfig, AttitudeEstimator
from estimation.fts import FtsCalibration
from estimation.ins import ImuCalibration
from estimation.stand import stand_orientation

G = 9.80665
DT = 0.01
CONFIG_FILE = Path(__file__).resolve().parents[1] / "configs" / "estimation.yaml"
NO_CORRECTION = AttitudeConfig(vertical_correction=False)
# I8 as printed (proportional only), with the gains the I8 tests below were written for
PAPER = AttitudeConfig(vertical_gain=0.5, vertical_window_s=2.0, online_bias_gain=0.0)


def tilt_error(r_est: np.ndarray, r_true: np.ndarray) -> float:
    """Angle between the world up axis seen in each body frame (computed here, not imported)."""
    up_est, up_true = r_est.T @ [0, 0, 1.0], r_true.T @ [0, 0, 1.0]
    return float(np.arctan2(np.linalg.norm(np.cross(up_est, up_true)), up_est @ up_true))


def heading(r: np.ndarray) -> float:
    return float(np.arctan2(r[1, 0], r[0, 0]))


def sway_trajectory(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A swaying, translating torso: truth R_k, the tick rates, the true specific force.

    Roll 0.1 rad at 1 Hz, pitch 0.06 rad at 0.5 Hz, heading 0.7 rad; the torso also
    translates (5 cm at 1 Hz along x, ...), so q is not vertical at any instant.
    ``rates[k]`` is the constant body rate taking R_k to R_{k+1} over DT, and
    ``q[k] = R_kᵀ (a_k + g e_z)`` (the specific force, +g up at rest).
    """
    t = np.arange(n + 1) * DT
    w = 2 * np.pi
    zeros = np.zeros_like(t)
    rots = (
        Rotation.from_rotvec([0, 0, 0.7])
        * Rotation.from_rotvec(np.column_stack([0.1 * np.sin(w * t), zeros, zeros]))
        * Rotation.from_rotvec(np.column_stack([zeros, 0.06 * np.sin(0.5 * w * t + 0.4), zeros]))
    )
    rates = (rots[:-1].inv() * rots[1:]).as_rotvec() / DT
    accel = np.column_stack(
        [
            -(w**2) * 0.05 * np.sin(w * t),
            -((0.5 * w) ** 2) * 0.03 * np.sin(0.5 * w * t),
            -((2 * w) ** 2) * 0.01 * np.sin(2 * w * t),
        ]
    )
    r = rots.as_matrix()
    q = np.einsum("nba,nb->na", r, accel + np.array([0.0, 0.0, G]))
    return r, rates, q


def tilt_errors(cfg: AttitudeConfig, gyro_bias: np.ndarray, n: int) -> np.ndarray:
    r, rates, q = sway_trajectory(n)
    est = AttitudeEstimator(ImuCalibration(), cfg)
    est.reset(r[0])
    errors = np.empty(n)
    for k in range(n):
        out = est.update_rates(rates[k] + gyro_bias, q[k + 1], DT)
        errors[k] = tilt_error(out.rotation, r[k + 1])
    return errors


# ----------------------------------------------------------------------------- I6, I7
def test_constant_rate_is_integrated_exactly() -> None:
    omega = np.array([0.3, -0.2, 0.1])
    start = stand_orientation([0.3, 0.5, -0.2])
    est = AttitudeEstimator(ImuCalibration(), NO_CORRECTION)
    est.reset(start)
    np.testing.assert_allclose(est.rotation, start, atol=1e-12)  # I6 on the stand
    for _ in range(500):
        out = est.update_rates(omega, [0, 0, G], DT)
    truth = start @ Rotation.from_rotvec(omega * 500 * DT).as_matrix()
    np.testing.assert_allclose(out.rotation, truth, atol=1e-10)
    np.testing.assert_allclose(out.omega, omega, atol=0)


def test_stays_orthonormal_over_many_steps() -> None:
    rng = np.random.default_rng(7)
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig())
    for _ in range(10_000):
        out = est.update_rates(rng.uniform(-0.6, 0.6, 3), rng.normal([0, 0, G], 2.0), DT)
    r = out.rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(
    tilt=arrays(np.float64, 3, elements=st.floats(-1.2, 1.2)),
    yaw=st.floats(-3.0, 3.0),
)
def test_reset_level_recovers_tilt_and_heading(tilt: np.ndarray, yaw: float) -> None:
    tilt[2] = 0.0
    truth = Rotation.from_rotvec([0, 0, yaw]).as_matrix() @ Rotation.from_rotvec(tilt).as_matrix()
    static_reading = truth.T @ [0, 0, G]
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig())
    est.reset_level(static_reading, heading=heading(truth))
    # Vertical and heading fix the rotation uniquely.
    np.testing.assert_allclose(est.rotation, truth, atol=1e-9)
    est.reset_level(static_reading * 0.5)  # heading 0, same vertical
    assert tilt_error(est.rotation, truth) < 1e-9
    assert heading(est.rotation) == pytest.approx(0.0, abs=1e-9)


# ----------------------------------------------------------------------------- I8
def test_vertical_correction_bounds_tilt_where_plain_integration_drifts() -> None:
    bias = np.array([0.01, -0.008, 0.005])  # rad/s, ~0.5 deg/s on the tilt axes
    plain = tilt_errors(NO_CORRECTION, bias, 4000)
    corrected = tilt_errors(PAPER, bias, 4000)
    assert plain[-1] > 0.3  # 40 s of bias: ~0.5 rad of tilt
    assert np.all(np.diff(plain[::500]) > 0)  # and still growing
    # With I8 the error settles near |b_tilt| (1/k_v + τ) = 0.0128 * 4 = 0.05 rad.
    bound = np.hypot(0.01, 0.008) * (1 / PAPER.vertical_gain + PAPER.vertical_window_s)
    assert corrected.max() < 1.2 * bound
    assert corrected[2000:].max() < 1.2 * bound
    assert corrected[2000:].min() > 0.5 * bound  # and it stays: proportional only


def test_vertical_correction_is_not_fooled_by_sway() -> None:
    errors = tilt_errors(PAPER, np.zeros(3), 2000)
    assert errors.max() < 0.01  # rad, with 2 m/s^2 of horizontal sway acceleration


@pytest.mark.parametrize(
    "cfg",
    [
        PAPER.model_copy(update={"online_bias_gain": 0.05}),
        AttitudeConfig(vertical_gain=1.0, vertical_window_s=1.0, online_bias_gain=1.0),
    ],
    ids=["k_b 0.05", "bench variant 6"],
)
def test_online_bias_removes_the_steady_tilt_error(cfg: AttitudeConfig) -> None:
    bias = np.array([0.01, -0.008, 0.005])
    with_bias = tilt_errors(cfg, bias, 6000)[-2000:]
    without = tilt_errors(cfg, np.zeros(3), 6000)[-2000:]
    rms = np.sqrt(np.mean(with_bias**2))
    # the proportional chain would stand at |b_tilt| (1/k_v + τ) (test above)
    standing = np.hypot(0.01, 0.008) * (1 / cfg.vertical_gain + cfg.vertical_window_s)
    assert rms < 0.2 * standing
    # after 40 s the bias is gone: what is left is the sway error of the same gains
    assert rms < 1.1 * np.sqrt(np.mean(without**2)) + 1e-4


def test_shipped_defaults_are_the_drift_sweeps_choice() -> None:
    """The embedded defaults are configs/estimation.yaml's chain: I3, I4, I8 plus the online
    bias (variant 6 of the INS bench; tests/test_ins_bench.py binds it to the bench's rule)."""
    shipped = AttitudeConfig()
    assert shipped == AttitudeConfig.from_yaml(CONFIG_FILE, "attitude")
    assert shipped.vertical_correction and shipped.online_bias_gain > 0.0


# ----------------------------------------------------------------------------- I9
def test_heading_input_pulls_heading() -> None:
    start = Rotation.from_rotvec([0.1, -0.05, 0.0]).as_matrix()
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig(heading_gain=0.5))
    est.reset(start)
    for _ in range(1000):  # 10 s = 5 time constants
        out = est.update_rates(np.zeros(3), start.T @ [0, 0, G], DT, heading=0.8)
    assert heading(out.rotation) == pytest.approx(0.8, abs=0.8 * np.exp(-5) * 1.2)
    assert tilt_error(out.rotation, start) < 1e-9  # heading correction leaves tilt alone
    before = heading(out.rotation)
    for _ in range(100):  # no heading passed: heading holds
        out = est.update_rates(np.zeros(3), start.T @ [0, 0, G], DT)
    assert heading(out.rotation) == pytest.approx(before, abs=1e-12)


def test_heading_wraps_the_short_way() -> None:
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig(heading_gain=1.0))
    est.reset(Rotation.from_rotvec([0, 0, 3.0]).as_matrix())
    out = est.update_rates(np.zeros(3), [0, 0, G], DT, heading=-3.0)
    # From 3.0 to -3.0 the short way is +0.283 rad (through pi), step k_h dt of it.
    assert heading(out.rotation) == pytest.approx(3.0 + 0.01 * (2 * np.pi - 6.0), abs=1e-9)


# ----------------------------------------------------------------------------- from codes
def test_codes_path_applies_bias_and_cross_axis_correction() -> None:
    cal = ImuCalibration()
    gain = cal.gyro_gain_pos[0]
    k = cal.k_alpha
    omega_true = np.array([0.2, -0.1, 0.3])
    # I4 forward model (SPEC), then the gyro's constant bias, then to codes (I2 inverse).
    measured = np.array(
        [
            omega_true[0] / (1 + k[0] * omega_true[2]),
            omega_true[1] / (1 + k[1] * omega_true[2]),
            omega_true[2] / (1 + k[2] * omega_true[1]),
        ]
    )
    bias_codes = np.array([3.25, -2.5, 1.75])
    gyro_codes = 2048.0 + bias_codes + measured / gain
    accel_codes = 2048.0 + np.array([0.0, 0.0, G]) / cal.accel_gains[0]
    est = AttitudeEstimator(cal, NO_CORRECTION)
    est.calibrate_bias(np.tile(2048.0 + bias_codes, (250, 1)))
    np.testing.assert_allclose(est.bias, bias_codes * gain, atol=1e-15)
    est.reset(np.eye(3))
    for _ in range(100):
        out = est.update(gyro_codes, accel_codes, DT)
    np.testing.assert_allclose(out.omega, omega_true, atol=1e-12)
    truth = Rotation.from_rotvec(omega_true * 100 * DT).as_matrix()
    np.testing.assert_allclose(out.rotation, truth, atol=1e-9)
    np.testing.assert_allclose(out.specific_force, [0, 0, G], atol=1e-9)  # steady filter
    assert not out.rate_saturated.any()
    # Without I4 the same codes give the uncorrected rate.
    raw = AttitudeEstimator(cal, AttitudeConfig(cross_axis_correction=False))
    raw.calibrate_bias(np.tile(2048.0 + bias_codes, (10, 1)))
    np.testing.assert_allclose(raw.update(gyro_codes, accel_codes, DT).omega, measured, atol=1e-12)


def test_calibrate_bias_uses_last_window_rows() -> None:
    cal = ImuCalibration(bias_window=4)
    est = AttitudeEstimator(cal, AttitudeConfig())
    rows = np.array([[2100.0] * 3] * 6 + [[2050.0] * 3, [2049.0] * 3, [2049.0] * 3, [2048.0] * 3])
    est.calibrate_bias(rows)
    np.testing.assert_allclose(est.bias, [1.0 * 4e-4] * 3, atol=1e-15)  # mean of 2, 1, 1, 0


def test_saturated_gyro_codes_are_flagged() -> None:
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig())
    out = est.update([4095.0, 2048.0, 2048.0 - 1600.0], [2048.0, 2048.0, 2538.0], DT)
    # Axis x at full scale; axis z at 1600 codes = 0.64 rad/s > omega_max ~ 0.60.
    np.testing.assert_array_equal(out.rate_saturated, [True, False, True])
    out = est.update_rates([0.1, -0.7, 0.0], [0, 0, G], DT)
    np.testing.assert_array_equal(out.rate_saturated, [False, True, False])


# ----------------------------------------------------------------------------- validation
def test_bad_inputs_name_the_argument() -> None:
    est = AttitudeEstimator(ImuCalibration(), AttitudeConfig())
    with pytest.raises(ValueError, match="dt"):
        est.update_rates(np.zeros(3), [0, 0, G], 0.0)
    with pytest.raises(ValueError, match="dt"):
        est.update([2048.0] * 3, [2048.0] * 3, -0.01)
    with pytest.raises(ValueError, match="omega must have shape"):
        est.update_rates(np.zeros(2), [0, 0, G], DT)
    with pytest.raises(ValueError, match="specific_force contains NaN"):
        est.update_rates(np.zeros(3), [0, np.nan, G], DT)
    with pytest.raises(ValueError, match="gyro_codes"):
        est.update([2048.0] * 4, [2048.0] * 3, DT)
    with pytest.raises(ValueError, match="rotation"):
        est.reset(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="rotation"):
        est.reset(2.0 * np.eye(3))
    with pytest.raises(ValueError, match="specific_force"):
        est.reset_level(np.zeros(3))
    with pytest.raises(ValueError, match="gyro_codes_at_rest"):
        est.calibrate_bias(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="heading"):
        est.update_rates(np.zeros(3), [0, 0, G], DT, heading=float("nan"))


# ----------------------------------------------------------------------------- config file
def test_config_file_validates_and_equals_embedded_defaults() -> None:
    assert FtsCalibration.from_yaml(CONFIG_FILE, "fts") == FtsCalibration()
    assert ImuCalibration.from_yaml(CONFIG_FILE, "imu") == ImuCalibration()
    assert AttitudeConfig.from_yaml(CONFIG_FILE, "attitude") == AttitudeConfig()


def test_attitude_config_validation_names_field() -> None:
    from estimation.config import ConfigError

    with pytest.raises(ConfigError, match="vertical_window_s"):
        AttitudeConfig.from_mapping({"vertical_window_s": 0.0})
    with pytest.raises(ConfigError, match="vertical_gain"):
        AttitudeConfig.from_mapping({"vertical_gain": -1.0})
    with pytest.raises(ConfigError, match="unknown_field"):
        AttitudeConfig.from_mapping({"unknown_field": 1.0})
