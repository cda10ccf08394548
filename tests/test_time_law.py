"""The time law of correction/time_law.py against its closed-form solutions and limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from correction.time_law import CorrectionIntegrator, TimeLawConfig
from estimation.config import ConfigError

DT = 0.01


def loose(**fields: float) -> TimeLawConfig:
    """A time law whose limits never bite, to compare with the linear closed forms."""
    limits = {"max_displacement": 1e3, "max_rotation": 1e3, "max_rate": 1e6}
    return TimeLawConfig.from_mapping({**limits, "max_angular_rate": 1e6, **fields})


def test_step_response_is_the_continuous_first_order_solution() -> None:
    gain, leak = 8.0, 0.5
    integrator = CorrectionIntegrator(loose(gain=gain, leak_time=leak))
    target = np.array([1e-3, -2e-3, 3e-3, 0.01, -0.02, 0.03])
    for tick in range(1, 201):
        state = integrator.update(target, DT, active=True)
        t = tick * DT
        # dS/dt = g u − S/T from S(0) = 0: S(t) = g T (1 − e^{−t/T}) u
        np.testing.assert_allclose(
            state, gain * leak * (1 - np.exp(-t / leak)) * target, rtol=1e-12
        )


def test_decays_to_zero_when_inactive() -> None:
    integrator = CorrectionIntegrator(loose(release_time=0.2))
    for _ in range(50):
        integrator.update(np.full(6, 1e-3), DT, active=True)
    start = integrator.state
    for tick in range(1, 101):
        state = integrator.update(np.full(6, 99.0), DT, active=False)  # target ignored
        np.testing.assert_allclose(state, start * np.exp(-tick * DT / 0.2), rtol=1e-12)
    assert np.abs(state).max() < 0.01 * np.abs(start).max()  # five time constants: e^-5


def test_reset_mode_zeroes_at_once_and_reset_clears() -> None:
    integrator = CorrectionIntegrator(TimeLawConfig(inactive="reset"))
    integrator.update(np.full(6, 1e-3), DT, active=True)
    assert integrator.state.any()
    assert not integrator.update(np.zeros(6), DT, active=False).any()
    integrator.update(np.full(6, 1e-3), DT, active=True)
    integrator.reset()
    assert not integrator.state.any()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.booleans())
def test_limits_and_rate_limits_hold(target: list[float], flip: bool) -> None:
    cfg = TimeLawConfig(
        gain=50.0, max_displacement=0.004, max_rotation=0.03, max_rate=0.02, max_angular_rate=0.2
    )
    integrator = CorrectionIntegrator(cfg)
    limit = np.repeat([0.004, 0.03], 3)
    max_step = np.repeat([0.02, 0.2], 3) * DT
    previous = np.zeros(6)
    goal = np.array(target)
    for tick in range(300):
        if flip and tick == 150:
            goal = -goal  # a reversal must also respect the rate limits
        state = integrator.update(goal, DT, active=tick < 250)
        assert np.all(np.abs(state) <= limit + 1e-15)
        assert np.all(np.abs(state - previous) <= max_step + 1e-15)
        previous = state


def test_saturates_at_the_limit_and_first_step_is_rate_limited() -> None:
    cfg = TimeLawConfig(max_displacement=0.004, max_rotation=0.03, max_rate=0.02)
    integrator = CorrectionIntegrator(cfg)
    first = integrator.update(np.array([1.0, -1.0, 0, 0, 0, 0]), DT, active=True)
    np.testing.assert_allclose(first[:2], [0.02 * DT, -0.02 * DT])
    for _ in range(200):
        state = integrator.update(np.array([1.0, -1.0, 0, 0, 0, 0]), DT, active=True)
    np.testing.assert_allclose(state[:2], [0.004, -0.004])


def test_closed_loop_residual_is_one_over_one_plus_gain_leak() -> None:
    """With the target ΔS₀ − S (the excess measured after the correction), S settles at
    ΔS₀ gT/(1 + gT): the documented residual of the leak."""
    cfg = loose(gain=10.0, leak_time=1.5)
    integrator = CorrectionIntegrator(cfg)
    wanted = np.array([1e-3, 0, -2e-3, 0.01, 0, 0])
    state = np.zeros(6)
    for _ in range(400):
        state = integrator.update(wanted - state, DT, active=True)
    np.testing.assert_allclose(state, wanted * 15.0 / 16.0, rtol=1e-6)


def test_bad_input_names_the_argument() -> None:
    integrator = CorrectionIntegrator(TimeLawConfig())
    with pytest.raises(ValueError, match="dt"):
        integrator.update(np.zeros(6), 0.0, active=True)
    with pytest.raises(ValueError, match="target"):
        integrator.update(np.zeros(5), DT, active=True)
    with pytest.raises(ValueError, match="target"):
        integrator.update(np.full(6, np.nan), DT, active=True)
    with pytest.raises(ConfigError, match="leak_time"):
        TimeLawConfig.from_mapping({"leak_time": -1.0})
    with pytest.raises(ConfigError, match="inactive"):
        TimeLawConfig.from_mapping({"inactive": "hold"})
