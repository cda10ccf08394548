"""S1–S2: the attitude stabiliser's signs, axes, sharing and limits, reasoned by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from correction.attitude import AttitudeStabiliser, AttitudeStabiliserConfig, tilt_error
from estimation.rotations import rot_x, rot_y, rot_z

YAML = Path(__file__).resolve().parents[1] / "configs" / "corrector.yaml"
DT = 0.01
K_Z = 1e5  # one rubber cube
C_ALPHA = K_Z * 4 * 0.05**2  # Σ y² over corners (±0.1, ±0.05): about x
C_BETA = K_Z * 4 * 0.1**2  # Σ x²: about y
STIFFNESS = np.diag([1.33e5, 1.33e5, 4 * K_Z, C_ALPHA, C_BETA, 1.67e3])
UNLIMITED = AttitudeStabiliserConfig(
    kp=100.0, kd=10.0, max_moment=1e6, max_rotation=10.0, max_rate=1e6
)


def test_zero_error_gives_zero_output() -> None:
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    tilted = Rotation.from_rotvec([0.1, -0.2, 0.7]).as_matrix()
    left, right = stabiliser.update(tilted, tilted, np.zeros(3), 0.5, 0.5, DT)
    assert not left.any() and not right.any()
    # a heading difference alone is not an error (heading untouched)
    left, right = stabiliser.update(rot_z(0.6), np.eye(3), np.zeros(3), 0.5, 0.5, DT)
    np.testing.assert_allclose(np.concatenate([left, right]), 0.0, atol=1e-15)


def test_tilt_error_hand_values() -> None:
    # rot_y(+θ) puts the torso top towards +x (forward pitch): error +θ about world y
    np.testing.assert_allclose(tilt_error(rot_y(0.05), np.eye(3)), [0.0, 0.05, 0.0], atol=1e-12)
    np.testing.assert_allclose(tilt_error(rot_x(-0.03), np.eye(3)), [-0.03, 0.0, 0.0], atol=1e-12)


def _sole_moment_change(rotation: np.ndarray) -> np.ndarray:
    """Ground moment change on a sole on four vertical springs at (±0.1, ±0.05) when it turns
    by the small world rotation (Δα, Δβ): corner (x, y) rises by Δα y − Δβ x."""
    change = np.zeros(3)
    for x in (-0.1, 0.1):
        for y in (-0.05, 0.05):
            force = -K_Z * (rotation[0] * y - rotation[1] * x)
            change += np.cross([x, y, 0.0], [0.0, 0.0, force])
    return change


def test_forward_pitch_turns_the_support_foot_toe_down() -> None:
    """Sign reasoning: the torso leans forward (top towards +x, error +θ about y). To push it
    back, the centre of pressure must move forward (towards the toe); a vertical force at
    x > 0 has ground moment M_y = −x F < 0. Pressing the toe means turning the foot toe-down,
    a positive rotation about y (rot_y(+β) lowers points at x > 0). So Δβ > 0, of size
    k_p θ / C_β, about world y only; the spring sole confirms the moment change is negative."""
    theta = 0.05
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    left, right = stabiliser.update(rot_y(theta), np.eye(3), np.zeros(3), 1.0, 0.0, DT)
    expected = np.zeros(6)
    expected[4] = 100.0 * theta / C_BETA
    np.testing.assert_allclose(left, expected, atol=1e-15)
    assert not right.any()  # swing foot: share 0
    assert _sole_moment_change(left[3:])[1] == pytest.approx(-100.0 * theta)


def test_roll_error_turns_the_foot_about_x() -> None:
    # rot_x(+φ) sends the torso top towards −y: error +φ about x, CoP must move to −y,
    # M_x = y F < 0, pressing the −y edge = positive rotation about x (lifts +y edge).
    phi = 0.04
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    left, _ = stabiliser.update(rot_x(phi), np.eye(3), np.zeros(3), 1.0, 0.0, DT)
    np.testing.assert_allclose(left[3:], [100.0 * phi / C_ALPHA, 0.0, 0.0], atol=1e-15)
    assert _sole_moment_change(left[3:])[0] == pytest.approx(-100.0 * phi)


def test_rate_term_uses_the_world_body_rate() -> None:
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    # body yawed by 90°: a body-x rate is a world-y rate (pitching forward at 0.2 rad/s)
    left, _ = stabiliser.update(rot_z(np.pi / 2), rot_z(np.pi / 2), [0.2, 0, 0], 1.0, 0.0, DT)
    np.testing.assert_allclose(left[3:], [0.0, 10.0 * 0.2 / C_BETA, 0.0], atol=1e-12)


def test_rate_by_finite_difference_without_omega() -> None:
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    stabiliser.update(rot_y(0.01), np.eye(3), None, 1.0, 0.0, DT)
    left, _ = stabiliser.update(rot_y(0.012), np.eye(3), None, 1.0, 0.0, DT)
    expected = (100.0 * 0.012 + 10.0 * 0.002 / DT) / C_BETA
    assert left[4] == pytest.approx(expected)


def test_moment_is_shared_by_the_loading_coefficients() -> None:
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    whole, _ = stabiliser.update(rot_y(0.03) @ rot_x(0.02), np.eye(3), None, 1.0, 0.0, DT)
    stabiliser.reset()
    left, right = stabiliser.update(rot_y(0.03) @ rot_x(0.02), np.eye(3), None, 0.25, 0.75, DT)
    np.testing.assert_allclose(left, 0.25 * whole, atol=1e-15)
    np.testing.assert_allclose(right, 0.75 * whole, atol=1e-15)


def test_foot_frame_stiffness_is_used() -> None:
    # A foot yawed by 90°: its x axis is world y, so a world pitch moment meets C_α.
    stabiliser = AttitudeStabiliser(UNLIMITED, STIFFNESS)
    left, _ = stabiliser.update(
        rot_y(0.05), np.eye(3), np.zeros(3), 1.0, 0.0, DT, R_left=rot_z(np.pi / 2)
    )
    np.testing.assert_allclose(left[3:], [0.0, 100.0 * 0.05 / C_ALPHA, 0.0], atol=1e-12)


def test_limits_hold() -> None:
    cfg = AttitudeStabiliserConfig(
        kp=1e5, kd=0.0, max_moment=20.0, max_rotation=0.004, max_rate=0.1
    )
    stabiliser = AttitudeStabiliser(cfg, STIFFNESS)
    previous = np.zeros(6)
    for _ in range(20):
        left, _ = stabiliser.update(rot_x(0.3), np.eye(3), np.zeros(3), 1.0, 0.0, DT)
        assert np.abs(left[3:] - previous[3:]).max() <= 0.1 * DT + 1e-15
        previous = left
    assert np.linalg.norm(stabiliser.last_moment) == pytest.approx(20.0)
    # 20 N·m on C_α = 1000 N·m/rad wants 0.02 rad: clipped to 0.004
    np.testing.assert_allclose(left[3:], [0.004, 0.0, 0.0])


def test_bad_input_names_the_argument() -> None:
    stabiliser = AttitudeStabiliser(AttitudeStabiliserConfig(), STIFFNESS)
    with pytest.raises(ValueError, match="k_left"):
        stabiliser.update(np.eye(3), np.eye(3), None, 1.5, 0.0, DT)
    with pytest.raises(ValueError, match="k_left \\+ k_right"):
        stabiliser.update(np.eye(3), np.eye(3), None, 0.6, 0.6, DT)
    with pytest.raises(ValueError, match="dt"):
        stabiliser.update(np.eye(3), np.eye(3), None, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="R_n"):
        stabiliser.update(2 * np.eye(3), np.eye(3), None, 1.0, 0.0, DT)
    with pytest.raises(ValueError, match="omega"):
        stabiliser.update(np.eye(3), np.eye(3), [0.0, np.nan, 0.0], 1.0, 0.0, DT)
    with pytest.raises(ValueError, match="stiffness"):
        AttitudeStabiliser(AttitudeStabiliserConfig(), np.zeros((6, 6)))


def test_yaml_writes_out_the_defaults() -> None:
    assert AttitudeStabiliserConfig.from_yaml(YAML, "attitude") == AttitudeStabiliserConfig()
