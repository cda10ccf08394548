"""The step channel's commands (``envs/stepping.py``): references, bounds, commitment."""

from __future__ import annotations

import numpy as np
import pytest

from envs.gait import GaitConfig, plan_walk
from envs.stepping import OnlinePlan, StepConfig


@pytest.fixture()
def online() -> OnlinePlan:
    return OnlinePlan(plan_walk(GaitConfig(n_steps=8), 40.0), StepConfig())


def _mid_swing(online: OnlinePlan, step: int, fraction: float = 0.3) -> int:
    plan = online.nominal
    swing = np.flatnonzero((plan.step_index == step) & np.isfinite(plan.swing_phase))
    return int(swing[int(len(swing) * fraction)])


def test_a_zero_command_keeps_the_plan_itself(online: OnlinePlan) -> None:
    for tick in range(0, len(online.nominal) - 1, 7):
        assert not online.command(tick, np.zeros(3))
    assert online.plan is online.nominal
    assert online.steps_adjusted == 0 and online.rebuilds == 0


def test_a_command_moves_the_next_touchdown_from_its_reference(online: OnlinePlan) -> None:
    step = 3
    tick = _mid_swing(online, step)
    reference = online.nominal.footsteps[step].position.copy()
    assert online.command(tick, np.array([0.02, -0.03, 0.0]))
    np.testing.assert_allclose(
        online.plan.footsteps[step].position, reference + np.array([0.02, -0.03, 0.0])
    )
    # the same command again is the same step, not a second shift
    assert not online.command(tick + online.cfg.replan_interval, np.array([0.02, -0.03, 0.0]))
    # a command back to zero brings the step back to its reference
    assert online.command(tick + online.cfg.replan_interval, np.zeros(3))
    np.testing.assert_allclose(online.plan.footsteps[step].position, reference, atol=1e-15)
    assert online.steps_adjusted == 1 and online.rebuilds == 2


def test_commands_are_bounded_and_never_cross_the_feet(online: OnlinePlan) -> None:
    cfg = online.cfg
    step = 2
    tick = _mid_swing(online, step)
    side = 0 if online.nominal.footsteps[step].side == "left" else 1
    reference = online.nominal.footsteps[step].position.copy()
    inward = 1.0 if side == 1 else -1.0  # towards the other foot
    online.command(tick, np.array([1.0, inward * 1.0, 0.0]))
    landed = online.plan.footsteps[step].position
    assert landed[0] == pytest.approx(reference[0] + cfg.max_shift_x)
    other = online.schedule.side_position_before(step, 1 - side)
    assert abs(landed[1] - other[1]) == pytest.approx(cfg.min_width)
    assert abs(landed[1] - reference[1]) <= cfg.max_shift_y + 1e-12


def test_commands_wait_for_the_replan_interval(online: OnlinePlan) -> None:
    tick = _mid_swing(online, 4, 0.1)
    assert online.command(tick, np.array([0.0, 0.03, 0.0]))
    assert not online.command(tick + 1, np.array([0.0, 0.05, 0.0]))
    assert online.command(tick + online.cfg.replan_interval, np.array([0.0, 0.05, 0.0]))


def test_a_swing_near_touchdown_is_committed(online: OnlinePlan) -> None:
    step = 3
    land = round(online.nominal.footsteps[step].t_land / online.nominal.dt)
    late = land - round(online.cfg.min_swing_left / online.nominal.dt) + 1
    assert not online.command(late, np.array([0.05, 0.05, 0.0]))
    assert online.plan is online.nominal


def test_timing_in_whole_ticks_within_its_bound(online: OnlinePlan) -> None:
    step = 3
    tick = _mid_swing(online, step, 0.2)
    planned = online.nominal.footsteps[step].t_land
    assert online.command(tick, np.array([0.0, 0.0, 0.5]))  # beyond the bound: clipped
    assert online.plan.footsteps[step].t_land == pytest.approx(planned + online.cfg.max_timing)
    assert online.command(tick + 5, np.array([0.0, 0.0, -0.034]))  # rounded to a tick
    assert online.plan.footsteps[step].t_land == pytest.approx(planned - 0.03)
    assert len(online.plan) == len(online.nominal) - 3


def test_the_reference_plan_is_the_plan_before_the_steps_own_command(online: OnlinePlan) -> None:
    step = 3
    tick = _mid_swing(online, step)
    before = online.reference_sample(tick)
    online.command(tick, np.array([0.0, 0.05, 0.0]))
    after = online.reference_sample(tick + 1)
    np.testing.assert_array_equal(after.com, online.nominal.sample(tick + 1).com)
    assert not np.array_equal(online.plan.com[tick + 30], online.nominal.com[tick + 30])
    assert before.t == tick * online.nominal.dt


@pytest.mark.parametrize(
    "field", ["max_shift_x", "max_shift_y", "max_timing", "min_width", "max_com_shift"]
)
def test_a_bound_of_the_wrong_sign_is_named(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        StepConfig(**{field: -0.05})


def test_an_earlier_touchdown_is_never_nearer_than_the_committed_time(online: OnlinePlan) -> None:
    """Mid-swing, 0.12 s before the planned touchdown, a touchdown asked 0.1 s earlier lands
    ``min_swing_left`` (0.08 s) ahead, on a tick, not 0.02 s ahead."""
    plan = online.nominal
    step = 4
    land = round(plan.footsteps[step].t_land / plan.dt)
    tick = land - 12
    assert online.command(tick, np.array([0.0, 0.0, -0.1]))
    assert online.plan.footsteps[step].t_land == pytest.approx((tick + 8) * plan.dt)
