"""SPEC (I1-I4): accelerometer and gyro processing, bias, DUS cross-axis correction."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from estimation.config import ConfigError
from estimation.ins import (
    DEFAULT_K_ALPHA,
    GyroBiasEstimator,
    ImuCalibration,
    correct_cross_axis,
    gyro_rates,
    rates_out_of_range,
    specific_force,
)


def forward_cross_axis(omega: np.ndarray, k: tuple[float, float, float]) -> np.ndarray:
    """SPEC I4 forward model, true rate -> measured rate, written out independently."""
    wx, wy, wz = omega
    kx, ky, kz = k
    return np.array([wx / (1 + kx * wz), wy / (1 + ky * wz), wz / (1 + kz * wy)])


def test_specific_force_by_hand() -> None:
    cal = ImuCalibration()
    # (2148 - 2048) * 0.02 = 2.0; 0; (1548 - 2048) * 0.02 = -10.0
    np.testing.assert_allclose(
        specific_force([2148, 2048, 1548], cal), [2.0, 0.0, -10.0], atol=1e-12
    )


def test_gyro_gain_depends_on_sign() -> None:
    cal = ImuCalibration(
        gyro_zero_codes=(2000.0, 2048.0, 2100.0),
        gyro_gain_pos=(1e-3, 2e-3, 3e-3),
        gyro_gain_neg=(4e-3, 5e-3, 6e-3),
    )
    np.testing.assert_allclose(gyro_rates([2010, 2058, 2110], cal), [0.01, 0.02, 0.03])
    np.testing.assert_allclose(gyro_rates([1990, 2038, 2090], cal), [-0.04, -0.05, -0.06])
    np.testing.assert_allclose(gyro_rates([2000, 2048, 2100], cal), [0.0, 0.0, 0.0])


def test_default_ranges() -> None:
    cal = ImuCalibration()
    omega_max = math.radians(3.75) / 0.109  # SPEC I4: ~0.60 rad/s
    np.testing.assert_allclose(cal.omega_max, [omega_max] * 3, rtol=1e-12)
    assert 0.600 < omega_max < 0.601
    # Gyro full scale (2047 codes) a little above omega_max; accel full scale about 4 g.
    full_rate = 2047 * np.asarray(cal.gyro_gain_pos)
    assert np.all(full_rate > cal.omega_max) and np.all(full_rate < 1.5 * cal.omega_max)
    assert 3.9 < 2047 * cal.accel_gains[0] / 9.80665 < 4.3


def test_bias_is_mean_of_exactly_last_n() -> None:
    est = GyroBiasEstimator(window=5)
    samples = np.arange(24, dtype=float).reshape(8, 3) * 0.1 + np.array([0.0, 0.01, -0.02])
    np.testing.assert_array_equal(est.bias, np.zeros(3))
    for i, sample in enumerate(samples):
        est.add(sample)
        assert est.ready == (i >= 4)
        if i == 1:  # before the window is full: mean of what was seen
            np.testing.assert_allclose(est.bias, samples[:2].mean(axis=0), atol=1e-15)
    # Hand mean of samples 3..7 (the last five): rows 3..7 of 0.1*(3i, 3i+1, 3i+2).
    last_five = samples[3:].sum(axis=0) / 5.0
    np.testing.assert_allclose(est.bias, last_five, atol=1e-15)
    np.testing.assert_allclose(est.bias, [1.5, 1.61, 1.68], atol=1e-12)
    est.reset()
    assert not est.ready
    np.testing.assert_array_equal(est.bias, np.zeros(3))


def test_bias_keeps_fractional_mean_of_integer_codes() -> None:
    # I3: code noise with a fractional mean -> a real-valued bias, not a code step.
    cal = ImuCalibration()
    est = GyroBiasEstimator(window=4)
    for code in (2048, 2049, 2049, 2049):
        est.add(gyro_rates([code, 2048, 2048], cal))
    assert est.bias[0] == pytest.approx(0.75 * 4e-4, rel=1e-12)


limit = 0.6
rates = arrays(np.float64, 3, elements=st.floats(-limit, limit))


@settings(max_examples=300, deadline=None)
@given(omega=rates)
def test_cross_axis_correction_inverts_forward_model(omega: np.ndarray) -> None:
    measured = forward_cross_axis(omega, DEFAULT_K_ALPHA)
    np.testing.assert_allclose(correct_cross_axis(measured), omega, rtol=0, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(omega=rates, k=arrays(np.float64, 3, elements=st.floats(-0.2, 0.2)))
def test_cross_axis_correction_inverts_any_k(omega: np.ndarray, k: np.ndarray) -> None:
    kk = (float(k[0]), float(k[1]), float(k[2]))
    measured = forward_cross_axis(omega, kk)
    np.testing.assert_allclose(correct_cross_axis(measured, kk), omega, rtol=0, atol=1e-12)


def test_cross_axis_correction_by_hand() -> None:
    # ω* = (0.2, 0, 0.5): α_x = -0.0218, α_y = 0, ω_z = 0.5 (ω*_y = 0), ω_x = 0.2 - 0.0109.
    np.testing.assert_allclose(correct_cross_axis([0.2, 0.0, 0.5]), [0.1891, 0.0, 0.5])


def test_rates_out_of_range() -> None:
    flags = rates_out_of_range([0.7, -0.61, 0.59], 0.6)
    np.testing.assert_array_equal(flags, [True, True, False])
    flags = rates_out_of_range([0.7, -0.61, 0.59], [1.0, 0.6, 0.5])
    np.testing.assert_array_equal(flags, [False, True, True])


def test_bad_inputs_name_the_argument() -> None:
    cal = ImuCalibration()
    with pytest.raises(ValueError, match="accel_codes must have shape"):
        specific_force([1.0, 2.0], cal)
    with pytest.raises(ValueError, match="gyro_codes contains NaN"):
        gyro_rates([2048.0, np.nan, 2048.0], cal)
    with pytest.raises(ValueError, match="omega_measured"):
        correct_cross_axis([0.1, 0.2])
    with pytest.raises(ValueError, match="window"):
        GyroBiasEstimator(0)
    with pytest.raises(ValueError, match="rate"):
        GyroBiasEstimator(3).add([0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="singular"):
        correct_cross_axis([0.0, 1.0, 1.0], (1.0, 1.0, 1.0))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("accel_gains", [0.02, 0.0, 0.02]),
        ("gyro_gain_neg", [0.1, 0.1]),
        ("gyro_zero_codes", [2048.0, 2048.0, 4096.0]),
        ("accel_cutoff_hz", 55.0),
        ("bias_window", 0),
        ("k_alpha", [0.0, 0.1, 0.1]),
        ("alpha_max_deg", -1.0),
    ],
)
def test_calibration_validation_names_field(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        ImuCalibration.from_mapping({field: value})
