"""The capture-point stepper (``correction/capture_point.py``) against the linear inverted
pendulum it is derived from: the DCM ξ = c + ċ/ω of a pendulum standing on its foot grows
as exp(ω t), so the predicted shift is where the simulated pendulum's DCM is at touchdown."""

from __future__ import annotations

import math

import numpy as np
import pytest

from correction.capture_point import CapturePointStepper, StepperConfig

OMEGA = math.sqrt(9.81 / 0.7)
DT = 0.01


def _pendulum(c0: np.ndarray, v0: np.ndarray, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """The LIP c̈ = ω² c about its foot at the origin, closed form: (c, ċ) after ``seconds``."""
    ch, sh = math.cosh(OMEGA * seconds), math.sinh(OMEGA * seconds)
    return c0 * ch + v0 / OMEGA * sh, c0 * OMEGA * sh + v0 * ch


def _run(
    stepper: CapturePointStepper,
    deviations: list[np.ndarray],
    t_touchdown: float,
    single: bool = True,
    stance: int = 0,
) -> np.ndarray:
    shift = np.zeros(2)
    for i, deviation in enumerate(deviations):
        shift = stepper.update(
            stance=stance,
            single_support=single,
            com_from_stance=deviation,
            planned_com_from_stance=np.zeros(2),
            time_to_touchdown=t_touchdown - i * DT,
            omega=OMEGA,
            dt=DT,
        )
    return shift


def test_the_shift_is_the_pendulums_dcm_error_at_touchdown() -> None:
    """A pendulum pushed off its plan (plan: standing over the foot, ξ_plan = 0): the
    stepper's shift, once its velocity filter has settled, is the simulated pendulum's DCM at
    the touchdown time, minus the deadband, times the gain."""
    cfg = StepperConfig(gain=1.0, deadband_x=0.0, deadband_y=0.0, velocity_time_constant=1e-4)
    stepper = CapturePointStepper(cfg)
    c0, v0 = np.array([0.004, -0.01]), np.array([0.02, -0.12])
    ticks = 30
    states = [_pendulum(c0, v0, i * DT) for i in range(ticks)]
    t_touchdown = 0.45
    shift = _run(stepper, [c for c, _ in states], t_touchdown)
    now = (ticks - 1) * DT
    c_td, v_td = _pendulum(c0, v0, t_touchdown)
    dcm_at_touchdown = c_td + v_td / OMEGA
    # the backward difference lags half a tick: a relative error of about ω dt / 2
    np.testing.assert_allclose(shift, dcm_at_touchdown, rtol=0.03)
    np.testing.assert_allclose(
        stepper.dcm_error * math.exp(OMEGA * (t_touchdown - now)), dcm_at_touchdown, rtol=0.03
    )


@pytest.mark.parametrize("gain", [0.5, 1.0, 2.0])
def test_the_deadband_and_the_gain_as_written(gain: float) -> None:
    """A still error e (no velocity): shift = gain · sign(e) · max(|e| − band, 0) · exp(ωT)."""
    cfg = StepperConfig(gain=gain, deadband_x=0.03, deadband_y=0.01)
    stepper = CapturePointStepper(cfg)
    error = np.array([0.02, -0.025])
    t = 0.3
    shift = _run(stepper, [error] * 5, t + 4 * DT)
    expected = gain * np.array([0.0, -(0.025 - 0.01)]) * math.exp(OMEGA * t)
    np.testing.assert_allclose(shift, expected, rtol=1e-12, atol=1e-15)


def test_no_shift_in_double_support_and_none_within_the_band() -> None:
    stepper = CapturePointStepper(StepperConfig())
    assert not np.any(_run(stepper, [np.array([0.2, 0.2])] * 3, 0.5, single=False))
    stepper.reset()
    assert not np.any(_run(stepper, [np.array([0.01, -0.012])] * 3, 0.5))


def test_a_new_stance_foot_is_no_velocity() -> None:
    """At a change of stance the position relative to the new foot jumps; the velocity
    filter re-bases instead of reading the jump as a velocity."""
    cfg = StepperConfig(deadband_x=0.0, deadband_y=0.0)
    stepper = CapturePointStepper(cfg)
    for i in range(5):
        stepper.update(
            stance=0,
            single_support=True,
            com_from_stance=np.zeros(2),
            planned_com_from_stance=np.zeros(2),
            time_to_touchdown=0.3 - i * DT,
            omega=OMEGA,
            dt=DT,
        )
    shift = stepper.update(
        stance=1,
        single_support=True,
        com_from_stance=np.array([0.0, 0.18]),
        planned_com_from_stance=np.array([0.0, 0.18]),
        time_to_touchdown=0.4,
        omega=OMEGA,
        dt=DT,
    )
    np.testing.assert_array_equal(shift, np.zeros(2))


def test_lateral_only_keeps_the_forward_placement() -> None:
    stepper = CapturePointStepper(StepperConfig(lateral_only=True, deadband_x=0, deadband_y=0))
    shift = _run(stepper, [np.array([0.05, 0.05])] * 3, 0.3)
    assert shift[0] == 0.0 and shift[1] > 0.05


def test_a_bad_setting_is_named() -> None:
    with pytest.raises(ValueError, match="gain"):
        StepperConfig(gain=-1.0)
    with pytest.raises(ValueError, match="velocity_time_constant"):
        StepperConfig(velocity_time_constant=0.0)
