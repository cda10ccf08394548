"""Forward sensor models (envs/sensors.py) against SPEC formulas and the processing side."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from envs.sensors import (
    AccelErrors,
    AccelModel,
    FootSensorModel,
    FtsErrors,
    GyroErrors,
    GyroModel,
    SensorErrors,
    cross_axis_forward,
)
from estimation.config import ConfigError
from estimation.fts import FootSensorProcessor, FtsCalibration, sensor_matrix
from estimation.ins import (
    DEFAULT_K_ALPHA,
    ImuCalibration,
    correct_cross_axis,
    gyro_rates,
    specific_force,
)

ROOT = Path(__file__).resolve().parents[1]
DT = 0.01


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# ----------------------------------------------------------------------------- I4


def test_cross_axis_forward_by_hand() -> None:
    omega = np.array([0.1, 0.2, 0.5])
    k = np.array(DEFAULT_K_ALPHA)
    expected = [0.1 / (1 - 0.109 * 0.5), 0.2 / (1 - 0.109 * 0.5), 0.5 / (1 + 0.109 * 0.2)]
    np.testing.assert_allclose(cross_axis_forward(omega, k), expected, rtol=1e-15)


def test_correct_cross_axis_inverts_forward_model() -> None:
    cal = ImuCalibration()
    rng = _rng(1)
    omega_max = cal.omega_max
    for _ in range(2000):
        omega = rng.uniform(-omega_max, omega_max)
        measured = cross_axis_forward(omega, cal.k_alpha)
        np.testing.assert_allclose(correct_cross_axis(measured, cal.k_alpha), omega, atol=1e-12)


def test_cross_axis_forward_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="omega_true"):
        cross_axis_forward([0.1, np.nan, 0.0], DEFAULT_K_ALPHA)
    with pytest.raises(ValueError, match="k_alpha"):
        cross_axis_forward([0.1, 0.0, 0.0], [1.0, 2.0])


# ----------------------------------------------------------------------------- FTS


def test_beam_split_is_minimum_norm_and_exact() -> None:
    model = FootSensorModel(FtsCalibration(), FtsErrors.ideal(), _rng())
    unit = sensor_matrix(np.ones(8), FtsCalibration().arm_length)
    wrench = np.array([12.0, -7.0, 300.0, 4.0, -3.0, 1.5])
    forces = model.beam_forces(wrench)
    np.testing.assert_allclose(unit @ forces, wrench, atol=1e-9)
    # minimum norm <=> orthogonal to the null space of the unit-gain matrix
    null_space = np.linalg.svd(unit)[2][6:]
    np.testing.assert_allclose(null_space @ forces, 0.0, atol=1e-9)
    # pure vertical load: four equal vertical beams, by hand
    np.testing.assert_allclose(model.beam_forces([0, 0, 400.0, 0, 0, 0])[4:], 100.0)


def test_ideal_fts_codes_round_trip_within_quantisation() -> None:
    cal = FtsCalibration()
    model = FootSensorModel(cal, FtsErrors.ideal(), _rng())
    processor = FootSensorProcessor(cal)
    bound = 0.5 * np.abs(cal.matrix()).sum(axis=1) + 1e-9
    rng = _rng(2)
    for _ in range(200):
        wrench = rng.uniform([-80, -80, 0, -8, -8, -4], [80, 80, 500, 8, 8, 4])
        codes = model.codes(wrench)
        assert np.all(codes == np.rint(codes))
        processor.reset(codes)  # F1 filter steady at these codes
        reading = processor.update(codes)
        assert np.all(np.abs(reading.wrench - wrench) <= bound)
        assert reading.healthy


def test_fts_gain_and_zero_errors_need_calibration() -> None:
    nominal = FtsCalibration()
    model = FootSensorModel(nominal, FtsErrors(noise_codes=0.0, overload_stop=False), _rng(3))
    wrench = np.array([30.0, -20.0, 350.0, 3.0, -2.0, 1.0])
    codes = model.codes(wrench)
    uncalibrated = nominal.matrix() @ (codes - np.array(nominal.zero_codes))
    calibrated_cal = FtsCalibration(
        gains=tuple(model.true_gains), zero_codes=tuple(model.true_zero_codes)
    )
    calibrated = calibrated_cal.matrix() @ (codes - model.true_zero_codes)
    bound = 0.5 * np.abs(calibrated_cal.matrix()).sum(axis=1) + 1e-9
    assert np.all(np.abs(calibrated - wrench) <= bound)
    # 3% gains and 20-code zeros (5 N per beam): the nominal calibration is far off
    assert np.max(np.abs(uncalibrated - wrench) / bound) > 10.0


def test_overload_stop_rails_vertical_channels_and_is_flagged() -> None:
    cal = FtsCalibration()
    errors = FtsErrors.ideal().model_copy(update={"overload_stop": True, "overload_fz": 600.0})
    model = FootSensorModel(cal, errors, _rng())
    processor = FootSensorProcessor(cal)
    below = model.codes([0, 0, 590.0, 0, 0, 0])
    assert not processor.update(below).saturated.any()
    above = model.codes([0, 0, 700.0, 0, 0, 0])
    assert np.all(above[4:] == cal.full_scale_code)
    flags = processor.update(above).saturated
    np.testing.assert_array_equal(flags, [False] * 4 + [True] * 4)
    # a moment loads one edge: only the beam at +x (channel 5 carries -My/l) hits the stop
    edge = model.codes([0, 0, 400.0, 0, -4.0, 0])  # P5 = 100 + 4/(2*0.04) = 150 N (limit)
    assert edge[4] < cal.full_scale_code
    edge = model.codes([0, 0, 400.0, 0, -6.0, 0])  # P5 = 175 N > 150 N
    np.testing.assert_array_equal(edge[4:] == cal.full_scale_code, [True, False, False, False])


def test_fts_adc_range_saturates() -> None:
    cal = FtsCalibration()
    model = FootSensorModel(cal, FtsErrors.ideal(), _rng())
    codes = model.codes([2000.0, -2000.0, 0, 0, 0, 0])  # 1000 N per beam >> 512 N span
    assert codes.min() == 0.0 and codes.max() == cal.full_scale_code
    assert FootSensorProcessor(cal).update(codes).saturated[:4].all()


def test_fts_noise_statistics() -> None:
    model = FootSensorModel(
        FtsCalibration(), FtsErrors(gain_error_std=0, zero_code_error_std=0), _rng(4)
    )
    codes = np.array([model.codes(np.zeros(6)) for _ in range(4000)])
    np.testing.assert_allclose(codes.std(axis=0), np.sqrt(1.5**2 + 1 / 12), rtol=0.1)


# ----------------------------------------------------------------------------- gyros


def test_ideal_gyro_codes_round_trip_within_quantisation() -> None:
    cal = ImuCalibration()
    model = GyroModel(cal, GyroErrors.ideal(), _rng())
    rng = _rng(5)
    for _ in range(500):
        omega = rng.uniform(-0.8, 0.8, 3)
        rates = gyro_rates(model.codes(omega, DT), cal)
        assert np.all(np.abs(rates - omega) <= 0.5 * cal.gyro_gain_pos[0] + 1e-12)


def test_gyro_cross_axis_error_then_correction() -> None:
    cal = ImuCalibration()
    errors = GyroErrors.ideal().model_copy(update={"cross_axis": True})
    model = GyroModel(cal, errors, _rng())
    omega = np.array([0.3, -0.2, 0.5])
    raw = gyro_rates(model.codes(omega, DT), cal)
    assert abs(raw[0] - omega[0]) > 0.01  # 0.3 * 0.109 * 0.5 / (1 - 0.0545) ~ 0.017 rad/s
    corrected = correct_cross_axis(raw, cal.k_alpha)
    np.testing.assert_allclose(corrected, omega, atol=2.0 * cal.gyro_gain_pos[0])


def test_gyro_gimbal_stop_and_adc_range() -> None:
    cal = ImuCalibration()
    stop = GyroModel(cal, GyroErrors.ideal().model_copy(update={"gimbal_stop": True}), _rng())
    rates = gyro_rates(stop.codes([0.0, -1.5, 1.0], DT), cal)
    np.testing.assert_allclose(np.abs(rates[1:]), cal.omega_max[1:], atol=cal.gyro_gain_pos[0])
    free = GyroModel(cal, GyroErrors.ideal(), _rng())
    codes = free.codes([5.0, -5.0, 0.0], DT)
    np.testing.assert_array_equal(codes[:2], [cal.full_scale_code, 0.0])


def test_gyro_bias_per_sign_scale_and_noise() -> None:
    cal = ImuCalibration()
    ideal = GyroErrors.ideal()
    biased = GyroModel(cal, ideal.model_copy(update={"bias_std": 0.005}), _rng(6))
    assert np.linalg.norm(biased.bias) > 0.0
    rates = gyro_rates(biased.codes(np.zeros(3), DT), cal)
    np.testing.assert_allclose(rates, biased.bias, atol=0.5 * cal.gyro_gain_pos[0] + 1e-12)

    scaled = GyroModel(cal, ideal.model_copy(update={"scale_error_std": 0.01}), _rng(7))
    plus = gyro_rates(scaled.codes([0.4, 0.4, 0.4], DT), cal)
    minus = gyro_rates(scaled.codes([-0.4, -0.4, -0.4], DT), cal)
    lsb = cal.gyro_gain_pos[0]
    np.testing.assert_allclose(
        plus, 0.4 * np.array(cal.gyro_gain_pos) / scaled.true_gain_pos, atol=lsb
    )
    np.testing.assert_allclose(
        minus, -0.4 * np.array(cal.gyro_gain_neg) / scaled.true_gain_neg, atol=lsb
    )
    assert np.all(np.abs(plus + minus) > 0.0)  # the two signs read differently

    noisy = GyroModel(cal, ideal.model_copy(update={"noise_density": 2e-4}), _rng(8))
    samples = np.array([gyro_rates(noisy.codes(np.zeros(3), DT), cal) for _ in range(5000)])
    np.testing.assert_allclose(samples.std(axis=0), 2e-4 / np.sqrt(DT), rtol=0.1)


def test_gyro_drift_is_gauss_markov() -> None:
    cal = ImuCalibration()
    tau, rw = 0.2, 0.01
    errors = GyroErrors.ideal().model_copy(update={"drift_rate_rw": rw, "drift_tau_s": tau})
    model = GyroModel(cal, errors, _rng(9))
    drift = []
    for _ in range(40000):
        model.sensed_rate(np.zeros(3), DT)
        drift.append(model.drift.copy())
    x = np.array(drift)[1000:, 0]
    np.testing.assert_allclose(x.var(), rw**2 * tau / 2.0, rtol=0.15)
    lag = int(tau / DT)
    correlation = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert abs(correlation - np.exp(-1.0)) < 0.08


def _drift_paths(errors: GyroErrors, dt: float, steps: int, models: int) -> np.ndarray:
    """Drift (models * 3 axes, steps) of independent gyro triads, sampled every ``dt``."""
    rng = _rng(11)
    cal = ImuCalibration()
    paths = np.empty((models, 3, steps))
    for m in range(models):
        model = GyroModel(cal, errors, rng)
        for k in range(steps):
            model.sensed_rate(np.zeros(3), dt)
            paths[m, :, k] = model.drift
    return paths.reshape(models * 3, steps)


@pytest.mark.parametrize("dt", [0.5, 2.0])
def test_random_walk_drift_variance_grows_linearly_in_time(dt: float) -> None:
    rw = 3.6e-4  # rad/s/sqrt(s)
    errors = GyroErrors.ideal().model_copy(
        update={"drift_model": "random_walk", "drift_rate_rw": rw}
    )
    steps = round(40.0 / dt)
    paths = _drift_paths(errors, dt, steps, models=300)
    t = dt * np.arange(1, steps + 1)
    # d' = rw w(t) from zero: Var d(t) = rw^2 t, whatever the step (exact discretisation)
    for k in (steps // 4 - 1, steps // 2 - 1, steps - 1):
        assert paths[:, k].var() == pytest.approx(rw**2 * t[k], rel=0.15)
    assert abs(paths[:, -1].mean()) < 4.0 * rw * np.sqrt(t[-1] / paths.shape[0])
    # independent increments: no decay towards zero (unlike Gauss-Markov)
    early, late = paths[:, steps // 2 - 1], paths[:, -1]
    assert np.corrcoef(early, late - early)[0, 1] == pytest.approx(0.0, abs=0.1)


def test_gauss_markov_drift_from_zero_reaches_its_stationary_sigma() -> None:
    rw, tau = 1.2e-3, 100.0  # the sweep's 10x level
    errors = GyroErrors.ideal().model_copy(update={"drift_rate_rw": rw, "drift_tau_s": tau})
    paths = _drift_paths(errors, 25.0, 40, models=300)  # to t = 1000 s = 10 tau
    t = 25.0 * np.arange(1, 41)
    for k in (1, 3, 39):  # d' = -d/tau + rw w(t): Var = rw^2 tau/2 (1 - exp(-2t/tau))
        expected = rw**2 * tau / 2.0 * (1.0 - np.exp(-2.0 * t[k] / tau))
        assert paths[:, k].var() == pytest.approx(expected, rel=0.15)
    assert paths[:, -1].std() == pytest.approx(rw * np.sqrt(tau / 2.0), rel=0.08)


def test_default_drift_model_is_gauss_markov_bit_for_bit() -> None:
    explicit = GyroErrors().model_copy(update={"drift_model": "gauss_markov"})
    a = GyroModel(ImuCalibration(), GyroErrors(), _rng(3))
    b = GyroModel(ImuCalibration(), explicit, _rng(3))
    for _ in range(50):
        np.testing.assert_array_equal(a.codes([0.1, 0, 0], DT), b.codes([0.1, 0, 0], DT))


def test_bad_drift_model_names_the_field() -> None:
    with pytest.raises(ConfigError, match="drift_model"):
        GyroErrors.from_mapping({"drift_model": "brownian"})


# ----------------------------------------------------------------------------- accelerometers


def test_ideal_accel_round_trip_and_range() -> None:
    cal = ImuCalibration()
    model = AccelModel(cal, AccelErrors.ideal(), _rng())
    rng = _rng(10)
    for _ in range(300):
        force = rng.uniform(-15.0, 15.0, 3)
        measured = specific_force(model.codes(force), cal)
        assert np.all(np.abs(measured - force) <= 0.5 * cal.accel_gains[0] + 1e-12)
    clipped = specific_force(model.codes([30.0, -30.0, 9.81]), cal)
    np.testing.assert_allclose(clipped[:2], [19.62, -19.62], atol=0.5 * cal.accel_gains[0])


def test_accel_offset_and_scale() -> None:
    cal = ImuCalibration()
    errors = AccelErrors.ideal().model_copy(update={"offset_std": 0.05, "scale_error_std": 0.01})
    model = AccelModel(cal, errors, _rng(11))
    force = np.array([1.0, -2.0, 9.81])
    measured = specific_force(model.codes(force), cal)
    expected = force * model.scale + model.offset
    np.testing.assert_allclose(measured, expected, atol=0.5 * cal.accel_gains[0] + 1e-12)
    assert np.linalg.norm(measured - force) > 0.02


# ----------------------------------------------------------------------------- determinism, config


def _stream(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    errors = SensorErrors()
    imu = ImuCalibration()
    gyro = GyroModel(imu, errors.gyro, rng)
    accel = AccelModel(imu, errors.accel, rng)
    foot = FootSensorModel(FtsCalibration(), errors.fts, rng)
    rows = []
    for k in range(50):
        t = k * DT
        omega = [0.2 * np.sin(t), 0.1, 0.3 * np.cos(2 * t)]
        rows.append(
            np.concatenate(
                [
                    gyro.codes(omega, DT),
                    accel.codes([0.3, -0.2, 9.81]),
                    foot.codes([5, -3, 250 + 50 * np.sin(5 * t), 1, -1, 0.2]),
                ]
            )
        )
    return np.array(rows)


def test_same_seed_same_codes_bit_for_bit() -> None:
    np.testing.assert_array_equal(_stream(42), _stream(42))
    assert not np.array_equal(_stream(42), _stream(43))


def test_sensors_yaml_matches_embedded_defaults_and_ideal_turns_all_off() -> None:
    loaded = SensorErrors.from_yaml(ROOT / "configs" / "sensors.yaml", section="errors")
    assert loaded == SensorErrors()
    ideal = SensorErrors.ideal()
    assert not ideal.gyro.cross_axis and not ideal.gyro.gimbal_stop
    assert not ideal.fts.overload_stop
    numbers = [
        ideal.fts.gain_error_std,
        ideal.fts.zero_code_error_std,
        ideal.fts.noise_codes,
        ideal.gyro.scale_error_std,
        ideal.gyro.bias_std,
        ideal.gyro.drift_rate_rw,
        ideal.gyro.noise_density,
        ideal.accel.offset_std,
        ideal.accel.scale_error_std,
        ideal.accel.noise_std,
    ]
    assert all(value == 0.0 for value in numbers)


def test_bad_error_config_names_the_field() -> None:
    with pytest.raises(ConfigError, match="noise_density"):
        SensorErrors.from_mapping({"gyro": {"noise_density": -1.0}})
    with pytest.raises(ConfigError, match="overload_fz"):
        SensorErrors.from_mapping({"fts": {"overload_fz": 0.0}})


def test_sensors_module_does_not_import_mujoco() -> None:
    code = "import sys, envs.sensors; print('mujoco' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


def test_beam_layout_reproduces_the_corrected_f3_matrix() -> None:
    """The simulated sensor's beams (positions × directions) and the processing's F3 matrix
    (SPEC F3 rows, erratum applied) are built independently; they must agree exactly."""
    from envs.sensors import beam_geometry
    from estimation.fts import printed_sensor_matrix, sensor_matrix

    layout = beam_geometry(0.04)
    np.testing.assert_array_equal(layout, sensor_matrix(np.ones(8), 0.04))
    assert np.linalg.matrix_rank(layout) == 6
    assert not np.array_equal(layout, printed_sensor_matrix(np.ones(8), 0.04))
