"""SPEC (F1-F5): foot force-torque sensor processing, against the stated sensor geometry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from estimation.config import ConfigError
from estimation.fts import (
    FootSensorProcessor,
    FtsCalibration,
    printed_sensor_matrix,
    sensor_matrix,
    shift_wrench,
    total_wrench,
)

ARM = 0.04
UNIT = np.ones(8)

# Stated geometry (SPEC F3): beam i sits on an arm at position r_i and measures the force
# along d_i. Arms +x: ch1 (y), ch5 (z); +y: ch2 (x), ch6 (z); -x: ch3 (y), ch7 (z);
# -y: ch4 (x), ch8 (z).
EX, EY, EZ = np.eye(3)
BEAM_POSITIONS = ARM * np.array([EX, EY, -EX, -EY, EX, EY, -EX, -EY])
BEAM_DIRECTIONS = np.array([EY, EX, EY, EX, EZ, EZ, EZ, EZ])


def geometric_matrix(gains: np.ndarray) -> np.ndarray:
    """Column i = k_i (d_i; r_i x d_i): the wrench about the centre of a unit beam force."""
    columns = [
        k * np.concatenate([d, np.cross(r, d)])
        for k, r, d in zip(gains, BEAM_POSITIONS, BEAM_DIRECTIONS, strict=True)
    ]
    return np.array(columns).T


vectors3 = arrays(np.float64, 3, elements=st.floats(-2.0, 2.0))
rotvecs = arrays(np.float64, 3, elements=st.floats(-np.pi, np.pi))


# ----------------------------------------------------------------------------- F3, erratum
def test_erratum_printed_matrix_has_rank_5_corrected_6() -> None:
    assert np.linalg.matrix_rank(printed_sensor_matrix(UNIT, ARM)) == 5
    assert np.linalg.matrix_rank(sensor_matrix(UNIT, ARM)) == 6
    printed = printed_sensor_matrix(UNIT, ARM)
    # The printed Mz row is l (Fy row - Fx row): that is why it is singular.
    np.testing.assert_allclose(printed[5], ARM * (printed[1] - printed[0]), atol=0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rows_follow_stated_geometry(seed: int) -> None:
    gains = np.random.default_rng(seed).uniform(0.1, 0.6, size=8)
    np.testing.assert_allclose(sensor_matrix(gains, ARM), geometric_matrix(gains), atol=1e-15)


def test_hand_computed_loads() -> None:
    gains = np.array([0.5, 0.25, 0.5, 0.25, 1.0, 1.0, 1.0, 1.0])
    k = sensor_matrix(gains, ARM)
    # Only channel 1 (+x arm, force along y): Fy = 0.5*10 = 5 N, Mz = x Fy = 0.04*5 = 0.2.
    c = np.zeros(8)
    c[0] = 10.0
    np.testing.assert_allclose(k @ c, [0, 5.0, 0, 0, 0, 0.2], atol=1e-15)
    # Channels 2 (+y arm, along x) and 4 (-y arm, along x), 8 codes each: Fx = 4 N,
    # Mz = -y Fx at +y (-0.04*2) plus at -y (+0.04*2) = 0: a pure force, no twist.
    c = np.zeros(8)
    c[[1, 3]] = 8.0
    np.testing.assert_allclose(k @ c, [4.0, 0, 0, 0, 0, 0], atol=1e-15)
    # Channels 2 and 4 opposite: a pure twist Mz = -0.04*2 - 0.04*2 = -0.16 N m.
    c[3] = -8.0
    np.testing.assert_allclose(k @ c, [0, 0, 0, 0, 0, -0.16], atol=1e-15)
    # Vertical load on +y arm only (ch6, 20 codes): Fz = 20, Mx = y Fz = 0.8, My = 0.
    c = np.zeros(8)
    c[5] = 20.0
    np.testing.assert_allclose(k @ c, [0, 0, 20.0, 0.8, 0, 0], atol=1e-15)
    # Vertical load on +x arm only (ch5): My = -x Fz = -0.04*20 = -0.8.
    c = np.zeros(8)
    c[4] = 20.0
    np.testing.assert_allclose(k @ c, [0, 0, 20.0, 0, -0.8, 0], atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(
    force=arrays(np.float64, 3, elements=st.floats(-150.0, 150.0)),
    moment=arrays(np.float64, 3, elements=st.floats(-4.0, 4.0)),
    gains=arrays(np.float64, 8, elements=st.floats(0.1, 0.5)),
)
def test_wrench_codes_wrench_round_trip(
    force: np.ndarray, moment: np.ndarray, gains: np.ndarray
) -> None:
    wrench = np.concatenate([force, moment])
    cal = FtsCalibration(gains=tuple(gains), zero_codes=(2048.0,) * 8)
    # Minimum-norm split of the wrench over the beams, then the ideal codes, quantised.
    beam_forces = np.linalg.pinv(sensor_matrix(UNIT, ARM)) @ wrench
    codes = np.round(2048.0 + beam_forces / gains)
    assert np.all((codes > 0) & (codes < 4095))
    proc = FootSensorProcessor(cal)
    proc.reset(codes)
    out = proc.update(codes)
    # Quantisation moves each code by at most 0.5, so row r is off by <= 0.5 sum_i |K_ri|.
    bound = 0.5 * np.abs(geometric_matrix(gains)).sum(axis=1)
    assert np.all(np.abs(out.wrench - wrench) <= bound + 1e-9)
    np.testing.assert_allclose(out.beam_forces, gains * (codes - 2048.0), atol=1e-9)
    assert out.healthy


def test_filter_runs_on_code_offsets_and_settles() -> None:
    cal = FtsCalibration(zero_codes=(2000.0,) * 8)
    proc = FootSensorProcessor(cal)
    codes = np.full(8, 2000.0)
    codes[4:] = 2100.0  # 100 codes on every vertical channel: Fz = 4 * 0.25 * 100 = 100 N
    first = proc.update(codes).wrench[2]
    for _ in range(100):
        last = proc.update(codes).wrench
    assert 0.0 < first < 100.0  # started at zero load, then filtered (F1)
    np.testing.assert_allclose(last, [0, 0, 100.0, 0, 0, 0], atol=1e-8)
    proc.reset()  # back to steady at the zero codes
    np.testing.assert_allclose(proc.update(np.full(8, 2000.0)).wrench, np.zeros(6), atol=1e-12)


# ----------------------------------------------------------------------------- F5
def test_saturated_codes_are_flagged() -> None:
    proc = FootSensorProcessor(FtsCalibration())
    codes = np.full(8, 2048.0)
    codes[4] = 4095.0
    codes[6] = 0.0
    out = proc.update(codes)
    np.testing.assert_array_equal(out.saturated, [0, 0, 0, 0, 1, 0, 1, 0])
    assert not out.healthy
    codes[4] = 4094.0
    codes[6] = 1.0
    assert not proc.update(codes).saturated.any()


def test_stuck_detection_flags_frozen_channel_only() -> None:
    rng = np.random.default_rng(3)
    proc = FootSensorProcessor(FtsCalibration(stuck_ticks=5))
    flags = []
    for tick in range(12):
        # Live channels: noise plus a ramp, so none repeats two ticks running.
        codes = 2048.0 + 3.0 * tick + rng.integers(0, 3, size=8)
        codes[2] = 2100.0  # frozen channel
        flags.append(proc.update(codes).stuck.copy())
    flags_arr = np.array(flags)
    # Tick t (0-based) has seen t unchanged transitions of channel 3: flagged from t = 5.
    assert not flags_arr[:5, 2].any()
    assert flags_arr[5:, 2].all()
    assert not flags_arr[:, [0, 1, 3, 4, 5, 6, 7]].any()


def test_stuck_detection_off_by_default_and_reset_forgets() -> None:
    proc = FootSensorProcessor(FtsCalibration())
    for _ in range(50):
        out = proc.update(np.full(8, 2048.0))
    assert not out.stuck.any() and out.healthy
    proc = FootSensorProcessor(FtsCalibration(stuck_ticks=3))
    for _ in range(4):
        out = proc.update(np.full(8, 2048.0))
    assert out.stuck.all()
    proc.reset()
    assert not proc.update(np.full(8, 2048.0)).stuck.any()


# ----------------------------------------------------------------------------- F4
def point_force_readings(
    force: np.ndarray, point: np.ndarray, rotation: np.ndarray, origin: np.ndarray
) -> np.ndarray:
    """What a sensor at ``origin`` (frame ``rotation``) reads for a world point force."""
    return np.concatenate([rotation.T @ force, rotation.T @ np.cross(point - origin, force)])


@settings(max_examples=50, deadline=None)
@given(
    forces=arrays(np.float64, (2, 3), elements=st.floats(-100.0, 100.0)),
    points=arrays(np.float64, (2, 3), elements=st.floats(-1.0, 1.0)),
    origins=arrays(np.float64, (2, 3), elements=st.floats(-1.0, 1.0)),
    rv=arrays(np.float64, (2, 3), elements=st.floats(-3.0, 3.0)),
    pole=vectors3,
)
def test_total_wrench_of_point_forces(
    forces: np.ndarray, points: np.ndarray, origins: np.ndarray, rv: np.ndarray, pole: np.ndarray
) -> None:
    rotations = Rotation.from_rotvec(rv).as_matrix()
    readings = np.array(
        [point_force_readings(forces[j], points[j], rotations[j], origins[j]) for j in range(2)]
    )
    truth_force = forces.sum(axis=0)
    truth_moment = sum(np.cross(points[j] - pole, forces[j]) for j in range(2))
    out = total_wrench(readings, rotations, origins, pole)
    np.testing.assert_allclose(out, np.concatenate([truth_force, truth_moment]), atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(
    wrenches=arrays(np.float64, (2, 6), elements=st.floats(-100.0, 100.0)),
    origins=arrays(np.float64, (2, 3), elements=st.floats(-1.0, 1.0)),
    rv=arrays(np.float64, (2, 3), elements=st.floats(-3.0, 3.0)),
    pole1=vectors3,
    pole2=vectors3,
    move_rv=rotvecs,
    move_t=vectors3,
)
def test_total_wrench_pole_change_and_rigid_motion(
    wrenches: np.ndarray,
    origins: np.ndarray,
    rv: np.ndarray,
    pole1: np.ndarray,
    pole2: np.ndarray,
    move_rv: np.ndarray,
    move_t: np.ndarray,
) -> None:
    rotations = Rotation.from_rotvec(rv).as_matrix()
    about1 = total_wrench(wrenches, rotations, origins, pole1)
    about2 = total_wrench(wrenches, rotations, origins, pole2)
    # Same forces; moments differ exactly by the lever arm (p1 - p2) x F.
    np.testing.assert_allclose(about2[:3], about1[:3], atol=1e-9)
    lever = np.cross(pole1 - pole2, about1[:3])
    np.testing.assert_allclose(about2[3:], about1[3:] + lever, atol=1e-8)
    np.testing.assert_allclose(shift_wrench(about1, pole1, pole2), about2, atol=1e-8)
    # Rotating and translating feet and pole together rotates the result.
    q = Rotation.from_rotvec(move_rv).as_matrix()
    moved = total_wrench(wrenches, q @ rotations, origins @ q.T + move_t, q @ pole1 + move_t)
    np.testing.assert_allclose(moved[:3], q @ about1[:3], atol=1e-8)
    np.testing.assert_allclose(moved[3:], q @ about1[3:], atol=1e-8)


def test_shift_wrench_by_hand() -> None:
    # 10 N along x applied about the origin; about (0, 1, 0) the moment is
    # (from - to) x F = (0, -1, 0) x (10, 0, 0) = (0, 0, 10).
    out = shift_wrench([10.0, 0, 0, 0, 0, 0], [0, 0, 0], [0, 1.0, 0])
    np.testing.assert_allclose(out, [10.0, 0, 0, 0, 0, 10.0], atol=1e-15)


# ----------------------------------------------------------------------------- validation
def test_bad_inputs_name_the_argument() -> None:
    proc = FootSensorProcessor(FtsCalibration())
    with pytest.raises(ValueError, match="codes must have shape"):
        proc.update(np.full(7, 2048.0))
    with pytest.raises(ValueError, match="codes contains NaN"):
        proc.update([2048.0] * 7 + [np.nan])
    with pytest.raises(ValueError, match="gains"):
        sensor_matrix(np.ones(6), ARM)
    with pytest.raises(ValueError, match="arm_length"):
        sensor_matrix(UNIT, 0.0)
    with pytest.raises(ValueError, match="rotations"):
        total_wrench(np.zeros((2, 6)), np.zeros((1, 3, 3)), np.zeros((2, 3)), np.zeros(3))
    with pytest.raises(ValueError, match="pole"):
        total_wrench(np.zeros((1, 6)), np.eye(3)[None], np.zeros((1, 3)), [0.0, np.nan, 0.0])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("cutoff_hz", 50.0),
        ("cutoff_hz", 0.0),
        ("gains", [0.25] * 7),
        ("gains", [0.25] * 7 + [0.0]),
        ("zero_codes", [2048.0] * 7 + [5000.0]),
        ("arm_length", -0.01),
        ("stuck_ticks", -1),
        ("sample_hz", 0.0),
    ],
)
def test_calibration_validation_names_field(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=field):
        FtsCalibration.from_mapping({field: value})
