"""Each observation group against its documented units and bound (envs/observations.py's
table), on a hand-built tick whose right answer is worked out here, not read off the code.

A wrong scale (a moment divided by m g instead of m g · 0.1 m, an action unit inverted), a
swapped foot or column, or a clip on one side only would each leave the Box's shape and
bounds intact and pass every shape test while the policy sees numbers of another meaning.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from envs.observations import GROUPS, ObservationInputs, Observations
from envs.stepping import StepState

BODY_WEIGHT = 400.0  # N
UNIT = np.array([0.003, 0.003, 0.003, 0.015, 0.015, 0.015])  # one action unit: m, m, m, rad x3
STEP_UNIT = np.array([0.08, 0.06, 0.1])  # one step-action unit: m, m, s (unequal x, y: no swap)
PLAN = SimpleNamespace(
    config=SimpleNamespace(settle_time=0.5, step_time=0.8, n_steps=4), duration=4.0
)


def _observe(groups: list[str], **tick: Any) -> dict[str, np.ndarray]:
    """One observation of ``groups`` for the tick described by ``tick``, split by group."""
    yaw = math.radians(30.0)
    c, s = math.cos(yaw), math.sin(yaw)
    values: dict[str, Any] = {
        "rotation": np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
        "omega": np.array([0.1, -0.2, 0.3]),
        "wrench_world": np.zeros((2, 6)),
        "healthy": (True, True),
        "t": 1.0,
        "normal_force_pred": (200.0, 200.0),
        "support": "double",
        "contact": (True, True),
        "analytic": np.zeros((2, 6)),
        "last_action": np.zeros(12),
        "step_state": None,
    }
    values.update(tick)
    estimates = SimpleNamespace(
        attitude=SimpleNamespace(rotation=values["rotation"], omega=values["omega"]),
        wrench_world=values["wrench_world"],
        feet=[SimpleNamespace(healthy=h) for h in values["healthy"]],
    )
    sample = SimpleNamespace(
        t=values["t"],
        normal_force_pred=values["normal_force_pred"],
        support=values["support"],
        contact=values["contact"],
    )
    observations = Observations(
        groups, plan=PLAN, body_weight=BODY_WEIGHT, residual_scale=UNIT,  # type: ignore[arg-type]
        step_scale=STEP_UNIT,
    )  # fmt: skip
    inputs = ObservationInputs(
        sample,
        estimates,
        values["analytic"],
        values["last_action"],
        values["step_state"],  # type: ignore[arg-type]
    )
    vector = observations.build(inputs)
    assert vector.dtype == np.float32 and vector.shape == (observations.size,)
    return {name: vector[where] for name, where in observations.structure.items()}


def test_attitude_is_r_n_first_column_then_second() -> None:
    """R_n = Rz(30°): columns (cos, sin, 0) and (−sin, cos, 0)."""
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    got = _observe(["attitude"])["attitude"]
    np.testing.assert_allclose(got, [c, s, 0.0, -s, c, 0.0], atol=1e-7)


def test_foot_wrenches_are_forces_per_body_weight_and_moments_per_weight_times_0_1_m() -> None:
    wrench = np.array(
        [[40.0, -80.0, 200.0, 4.0, -8.0, 2.0], [5000.0, -5000.0, 0.0, 500.0, -500.0, 0.0]]
    )
    got = _observe(["foot_wrenches"], wrench_world=wrench)["foot_wrenches"]
    left = [40 / 400, -80 / 400, 200 / 400, 4 / 40, -8 / 40, 2 / 40]
    right = [10.0, -10.0, 0.0, 10.0, -10.0, 0.0]  # 12.5 m g and 12.5 m g · 0.1 m: clipped at ±10
    np.testing.assert_allclose(got, left + right, rtol=1e-6)


@pytest.mark.parametrize(
    ("forces", "support", "k"),
    [((300.0, 100.0), "double", (0.75, 0.25)), ((0.0, 350.0), "right", (0.0, 1.0)),
     ((0.0, 0.0), "double", (0.0, 0.0))],
)  # fmt: skip
def test_loading_is_each_foots_share_of_the_planned_normal_force(
    forces: tuple[float, float], support: str, k: tuple[float, float]
) -> None:
    """D2's k per foot [left, right]: planned normal force over the total, (0, 0) in flight."""
    got = _observe(["loading"], normal_force_pred=forces, support=support)["loading"]
    np.testing.assert_allclose(got, k)


@pytest.mark.parametrize(
    ("t", "expected"),
    [(0.3, (0.0, 0.0, 0.075)),  # before the first step: no clock
     (0.5, (0.0, 1.0, 0.125)),  # the first step's start: the clock at 0
     (0.7, (1.0, 0.0, 0.175)),  # a quarter into step 1
     (1.7, (0.0, -1.0, 0.425)),  # half-way through step 2
     (3.7, (0.0, 0.0, 0.925))],  # after the last step (settle 0.5 + 4 x 0.8)
)  # fmt: skip
def test_phase_is_the_step_clock_and_the_plans_elapsed_fraction(
    t: float, expected: tuple[float, float, float]
) -> None:
    np.testing.assert_allclose(_observe(["phase"], t=t)["phase"], expected, atol=1e-6)


@pytest.mark.parametrize(
    ("support", "contact", "expected"),
    [("double", (True, True), [1.0, 0.0, 0.0, 1.0, 1.0]),
     ("left", (True, False), [0.0, 1.0, 0.0, 1.0, 0.0]),
     ("right", (False, True), [0.0, 0.0, 1.0, 0.0, 1.0])],
)  # fmt: skip
def test_support_is_the_planned_one_hot_then_contact(
    support: str, contact: tuple[bool, bool], expected: list[float]
) -> None:
    got = _observe(["support"], support=support, contact=contact)["support"]
    np.testing.assert_array_equal(got, expected)


def test_body_rate_is_the_estimate_in_rad_s_clipped_at_10_and_zero_before_one_exists() -> None:
    got = _observe(["body_rate"], omega=np.array([0.1, -25.0, 12.0]))["body_rate"]
    np.testing.assert_allclose(got, [0.1, -10.0, 10.0], rtol=1e-6)
    np.testing.assert_array_equal(_observe(["body_rate"], omega=None)["body_rate"], np.zeros(3))


def test_analytic_correction_is_in_action_units() -> None:
    """ΔS / one unit: 1.5 mm is half a 3 mm unit, 0.0075 rad half a 0.015 rad unit."""
    analytic = np.array(
        [[0.0015, -0.003, 0.006, 0.0075, -0.015, 0.03], [0.1, -0.1, 0.0, 0.0, 0.0, 0.0]]
    )
    got = _observe(["analytic_correction"], analytic=analytic)["analytic_correction"]
    expected = [0.5, -1.0, 2.0, 0.5, -1.0, 2.0, 10.0, -10.0, 0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(got, expected, rtol=1e-6)


def test_last_action_is_the_action_applied_last_tick() -> None:
    action = np.linspace(-1.0, 1.0, 12)
    np.testing.assert_allclose(_observe(["last_action"], last_action=action)["last_action"], action)


def test_sensor_health_is_one_per_unflagged_foot() -> None:
    got = _observe(["sensor_health"], healthy=(True, False))["sensor_health"]
    np.testing.assert_array_equal(got, [1.0, 0.0])


def test_step_state_is_the_dcm_error_per_0_1_m_then_step_units_then_the_time_per_step() -> None:
    """A DCM error of (4 cm, -1 cm); the stepper's shift (2 cm, 3 cm); the touchdown moved
    (-4 cm, 1.2 cm) and held 0.05 s; 0.2 s to touchdown with steps of 0.8 s. The x/y step
    units differ (8 and 6 cm), so a swapped axis shows."""
    state = StepState(
        dcm_error=np.array([0.04, -0.01]), analytic_shift=np.array([0.02, 0.03]),
        adjustment=np.array([-0.04, 0.012, 0.05]), time_to_touchdown=0.2,
    )  # fmt: skip
    got = _observe(["step_state"], step_state=state)["step_state"]
    want = [0.4, -0.1, 0.25, 0.5, -0.5, 0.2, 0.5, 0.25]
    np.testing.assert_allclose(got, want, rtol=1e-6)


def test_step_state_after_the_last_step_reads_no_time_and_a_far_error_is_clipped() -> None:
    state = StepState(
        dcm_error=np.array([2.0, 0.0]), analytic_shift=np.zeros(2), adjustment=np.zeros(3),
        time_to_touchdown=math.nan,
    )  # fmt: skip
    got = _observe(["step_state"], step_state=state)["step_state"]
    np.testing.assert_array_equal(got, [10.0] + [0.0] * 7)  # 2 m / 0.1 m = 20: at its bound


def test_step_state_without_its_input_or_with_a_bad_scale_is_named() -> None:
    with pytest.raises(ValueError, match="step_state"):
        _observe(["step_state"])
    with pytest.raises(ValueError, match="step_scale"):
        Observations(
            ["loading"], plan=PLAN, body_weight=BODY_WEIGHT, residual_scale=UNIT,  # type: ignore[arg-type]
            step_scale=np.array([0.08, 0.0, 0.1]),
        )  # fmt: skip


def test_groups_sit_in_the_order_asked_and_the_bounds_are_the_tables() -> None:
    groups = ["loading", "attitude", "body_rate"]
    observations = Observations(groups, plan=PLAN, body_weight=BODY_WEIGHT, residual_scale=UNIT)  # type: ignore[arg-type]
    assert observations.structure == {
        "loading": slice(0, 2), "attitude": slice(2, 8), "body_rate": slice(8, 11)
    }  # fmt: skip
    np.testing.assert_array_equal(observations.low, [0.0] * 2 + [-1.0] * 6 + [-10.0] * 3)
    np.testing.assert_array_equal(observations.high, [1.0] * 2 + [1.0] * 6 + [10.0] * 3)
    table = {"attitude": 6, "foot_wrenches": 12, "loading": 2, "phase": 3, "support": 5,
             "body_rate": 3, "analytic_correction": 12, "last_action": 12,
             "sensor_health": 2, "step_state": 8}  # fmt: skip
    assert {name: group.size for name, group in GROUPS.items()} == table


def test_an_unknown_or_repeated_group_is_named() -> None:
    with pytest.raises(ValueError, match=r"unknown observation group\(s\) \['tilt'\]"):
        Observations(["tilt"], plan=PLAN, body_weight=BODY_WEIGHT, residual_scale=UNIT)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="repeat"):
        Observations(
            ["loading", "loading"], plan=PLAN, body_weight=BODY_WEIGHT, residual_scale=UNIT
        )  # type: ignore[arg-type]
