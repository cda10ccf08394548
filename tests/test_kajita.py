"""Kajita 2010 / hrpsys foot damping and foot force difference control, checked by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from correction.kajita import KajitaConfig, KajitaStabiliser, wanted_moment_from_cop
from estimation.config import ConfigError
from estimation.rotations import rot_x, rot_z

YAML = Path(__file__).resolve().parents[1] / "configs" / "corrector.yaml"
DT = 0.01
LOADED = np.array([0.0, 0.0, 400.0, 0.0, 0.0, 0.0])

# hrpsys-base's gains (the hand-worked expectations below use them; the shipped defaults
# are tuned for this robot, configs/corrector.yaml)
HRPSYS = KajitaConfig(
    rot_damping=(100.0, 100.0), rot_time_constant=1.5, pos_damping=35000.0, pos_time_constant=1.5
)


def wrench(fz: float = 400.0, mx: float = 0.0, my: float = 0.0) -> np.ndarray:
    return np.array([0.0, 0.0, fz, mx, my, 0.0])


def test_damping_first_step_and_steady_state() -> None:
    cfg = HRPSYS  # D = 100 N·m·s/rad, T = 1.5 s
    stabiliser = KajitaStabiliser(cfg)
    left, _ = stabiliser.update(wrench(mx=5.0, my=-3.0), LOADED, 400, 400, True, True, DT)
    # θ₁ = dt (τ_d − τ)/D = 0.01 · (−5, 3)/100; output (−θ_x, −θ_y) in the world
    np.testing.assert_allclose(left[3:5], [5e-4, -3e-4], rtol=1e-12)
    for _ in range(3000):
        left, _ = stabiliser.update(wrench(mx=5.0, my=-3.0), LOADED, 400, 400, True, True, DT)
    # θ = T (τ_d − τ)/D = 1.5 (−5, 3)/100
    np.testing.assert_allclose(stabiliser.theta["left"], [-0.075, 0.045], rtol=1e-6)
    # Sign: an excess +M_x (the +y edge pressed harder) must lift that edge: +Δα.
    assert left[3] == pytest.approx(0.075, rel=1e-6)
    assert left[5] == 0.0


def test_wanted_moment_cancels_the_drive() -> None:
    stabiliser = KajitaStabiliser(HRPSYS)
    tau = wanted_moment_from_cop([0.03, -0.01], 400.0)
    np.testing.assert_allclose(tau, [-4.0, -12.0])  # (y F, −x F)
    for _ in range(10):
        left, _ = stabiliser.update(
            wrench(mx=-4.0, my=-12.0), LOADED, 400, 400, True, True, DT, tau_d_left=tau
        )
    assert not left[3:].any()


def test_damping_leaks_without_contact() -> None:
    stabiliser = KajitaStabiliser(KajitaConfig(rot_time_constant=0.5))
    for _ in range(50):
        stabiliser.update(wrench(mx=5.0), LOADED, 400, 400, True, True, DT)
    start = stabiliser.theta["left"].copy()
    for _ in range(10):
        stabiliser.update(wrench(mx=50.0), LOADED, 0, 400, False, True, DT)  # moment ignored
    np.testing.assert_allclose(stabiliser.theta["left"], start * (1 - DT / 0.5) ** 10, rtol=1e-12)


def test_limits_hold() -> None:
    stabiliser = KajitaStabiliser(HRPSYS)
    for _ in range(500):
        left, right = stabiliser.update(
            wrench(mx=500.0, my=-500.0), wrench(fz=2000.0), 400, 400, True, True, DT
        )
    np.testing.assert_allclose(np.abs(left[3:5]), np.deg2rad(10.0))
    assert abs(stabiliser.z) == pytest.approx(0.025)
    assert right[2] - left[2] == pytest.approx(0.025)  # the overloaded right foot rises


def test_force_difference_sign_and_steady_state() -> None:
    """Left foot overloaded (500 N against 300 N, 400/400 planned): the left foot must rise
    and the right sink, equally; z → T_z (ΔF_d − ΔF)/D_z = 1.5 (0 − 200)/35000."""
    stabiliser = KajitaStabiliser(HRPSYS)
    for _ in range(3000):
        left, right = stabiliser.update(wrench(500.0), wrench(300.0), 400, 400, True, True, DT)
    z = 1.5 * (0.0 - 200.0) / 35000.0
    assert stabiliser.z == pytest.approx(z, rel=1e-6)
    assert left[2] == pytest.approx(-z / 2) and left[2] > 0.0
    assert right[2] == pytest.approx(z / 2) and right[2] < 0.0
    # planned forces equal to the measured ones: nothing to do
    stabiliser.reset()
    left, right = stabiliser.update(wrench(500.0), wrench(300.0), 500, 300, True, True, DT)
    assert left[2] == 0.0 and right[2] == 0.0


def test_force_difference_only_in_double_support_and_uses_world_vertical() -> None:
    stabiliser = KajitaStabiliser(HRPSYS)
    _, right = stabiliser.update(wrench(800.0), wrench(0.0), 800, 0, True, False, DT)
    assert stabiliser.z == 0.0 and right[2] == 0.0
    # A sole tilted by 0.3 rad about x carrying a foot-frame force whose world vertical part
    # is 400 N: balanced with the right foot's 400 N, so no correction.
    tilt = rot_x(0.3)
    foot_force = tilt.T @ np.array([0.0, 0.0, 400.0])
    w_tilted = np.concatenate([foot_force, np.zeros(3)])
    stabiliser.update(w_tilted, wrench(400.0), 400, 400, True, True, DT, R_left=tilt)
    assert stabiliser.z == pytest.approx(0.0, abs=1e-15)


def test_rotation_is_expressed_in_the_world() -> None:
    stabiliser = KajitaStabiliser(HRPSYS)
    left, _ = stabiliser.update(
        wrench(mx=5.0), LOADED, 400, 400, True, True, DT, R_left=rot_z(np.pi / 2)
    )
    # foot x is world y under a 90° yaw: Δα_foot = +5e-4 becomes a world-y rotation
    np.testing.assert_allclose(left[3:], [0.0, 5e-4, 0.0], atol=1e-15)


def test_bad_input_names_the_argument() -> None:
    stabiliser = KajitaStabiliser(HRPSYS)
    with pytest.raises(ValueError, match="w_left"):
        stabiliser.update(np.zeros(5), LOADED, 400, 400, True, True, DT)
    with pytest.raises(ValueError, match="dt"):
        stabiliser.update(LOADED, LOADED, 400, 400, True, True, -DT)
    with pytest.raises(ValueError, match="fz_right_planned"):
        stabiliser.update(LOADED, LOADED, 400, np.nan, True, True, DT)
    with pytest.raises(ValueError, match="tau_d_right"):
        stabiliser.update(LOADED, LOADED, 400, 400, True, True, DT, tau_d_right=[1.0])
    with pytest.raises(ConfigError, match="rot_damping"):
        KajitaConfig.from_mapping({"rot_damping": [100.0, 0.0]})


def test_yaml_writes_out_the_defaults() -> None:
    assert KajitaConfig.from_yaml(YAML, "kajita") == KajitaConfig()
