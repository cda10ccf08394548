"""The online plan (``envs/online_plan.py``): a rebuild from any tick continues the plan.

Independent truths: the plan itself (a rebuild with its own schedule gives it back), the
cart-table model (the rebuilt CoM's ZMP ``C x`` follows the new reference as the nominal
plan's follows its own), the lever rule of F* (its centre of pressure is the reference ZMP in
double support, its sum the weight) and continuity (no jump of the swing foot or the CoM
beyond one tick's motion).
"""

from __future__ import annotations

import numpy as np
import pytest

from envs.gait import GaitConfig, plan_walk
from envs.online_plan import StepSchedule, rebuild, with_touchdown

MASS = 40.0


@pytest.fixture(scope="module")
def plan():
    return plan_walk(GaitConfig(n_steps=8), MASS)


def _swing_ticks(plan, step: int) -> np.ndarray:
    return np.flatnonzero((plan.step_index == step) & np.isfinite(plan.swing_phase))


@pytest.mark.parametrize("start", [1, 60, 137, 190, 301, 455])
def test_a_rebuild_with_the_plans_own_schedule_is_the_plan(plan, start: int) -> None:
    again = rebuild(plan, start, StepSchedule.of(plan))
    assert len(again) == len(plan)
    for name in ("contact", "support", "old_foot", "step_index"):
        np.testing.assert_array_equal(getattr(again, name), getattr(plan, name), err_msg=name)
    for name in ("com", "com_vel", "com_acc", "zmp", "zmp_cart", "foot_pos", "swing_phase"):
        np.testing.assert_allclose(
            getattr(again, name), getattr(plan, name), atol=1e-9, err_msg=name
        )
    np.testing.assert_allclose(again.normal_force_pred, plan.normal_force_pred, atol=1e-8)
    # the ticks already played are the plan's own, bit for bit
    np.testing.assert_array_equal(again.com[:start], plan.com[:start])


def _moved(plan, step: int, start: int, shift, delay: float = 0.0):
    schedule = StepSchedule.of(plan)
    foothold = schedule.footholds[step] + np.asarray(shift, dtype=float)
    t_lift = float(schedule.t_lift[step])
    t_land = float(schedule.t_land[step]) + delay
    if t_lift > start * plan.dt:  # not lifted yet: the lift-off moves with the landing
        t_lift += delay
    return rebuild(plan, start, with_touchdown(schedule, step, foothold, t_lift, t_land))


def test_a_touchdown_moved_mid_swing_lands_there_smoothly(plan) -> None:
    step = 3
    swing = _swing_ticks(plan, step)
    start = int(swing[len(swing) // 3])
    side = 0 if plan.footsteps[step].side == "left" else 1
    shift = (0.02, -0.05, 0.0)
    moved = _moved(plan, step, start, shift)
    target = plan.footsteps[step].position + shift
    land = round(plan.footsteps[step].t_land / plan.dt)
    np.testing.assert_allclose(moved.foot_pos[land:, side][:5], np.tile(target, (5, 1)), atol=1e-12)
    np.testing.assert_allclose(moved.footsteps[step].position, target)
    # every later foothold moves with it: the walk ahead keeps its geometry
    for k in range(step + 1, len(plan.footsteps)):
        np.testing.assert_allclose(
            moved.footsteps[k].position - plan.footsteps[k].position, shift, atol=1e-12
        )
    # continuous: position, velocity and acceleration of the swing foot stay those of one tick
    path = moved.foot_pos[start - 3 : land + 1, side]
    old = plan.foot_pos[start - 3 : start + 1, side]
    np.testing.assert_array_equal(path[:3], old[:3])
    velocity = np.diff(path, axis=0) / plan.dt
    acceleration = np.diff(velocity, axis=0) / plan.dt
    nominal_acc = np.diff(plan.foot_pos[swing, side], n=2, axis=0) / plan.dt**2
    assert np.max(np.abs(np.diff(acceleration, axis=0))) * plan.dt < 3.0  # no jump in acc
    assert np.max(np.abs(acceleration)) < 2.5 * np.max(np.abs(nominal_acc))
    # the swing foot keeps clear of the ground until it lands
    assert np.all(moved.foot_pos[swing[swing >= start][:-1], side, 2] > 0.0)


def test_the_rebuilt_com_follows_the_new_reference_as_the_plan_follows_its_own(plan) -> None:
    step = 4
    start = int(_swing_ticks(plan, step)[5])
    moved = _moved(plan, step, start, (0.0, 0.06, 0.0))
    nominal_error = np.max(np.linalg.norm(plan.zmp_cart - plan.zmp, axis=1))
    error = np.linalg.norm(moved.zmp_cart - moved.zmp, axis=1)
    # a reference moved with less notice than the preview's horizon is followed late, and
    # once the moved step has landed and a step more, as closely as the plan's own
    settled = round((moved.footsteps[step + 1].t_land) / plan.dt)
    assert np.max(error[settled:]) < 1.2 * nominal_error
    assert np.max(error) < 0.5 * 0.06
    # the single support after the moved step stands on the moved foothold
    later = step + 1
    single = np.flatnonzero((moved.step_index == later) & np.isfinite(moved.swing_phase))
    np.testing.assert_allclose(
        moved.zmp[single],
        np.tile(moved.footsteps[step].position[:2], (len(single), 1)),
        atol=1e-12,
    )
    # the CoM is continuous: no step beyond a tick's motion at the rebuild
    jump = np.abs(np.diff(moved.com[start - 2 : start + 2, :2], axis=0))
    assert np.max(jump) < 0.01
    np.testing.assert_allclose(
        np.diff(moved.com_acc[start - 1 : start + 1, :2], axis=0), 0.0, atol=0.05
    )
    # it ends standing between the moved final feet
    final = moved.com[-1, :2]
    feet_end = moved.foot_pos[-1, :, :2].mean(axis=0)
    assert np.linalg.norm(final - feet_end) < 0.01


def test_rebuilt_forces_keep_the_lever_rule(plan) -> None:
    step = 2
    start = int(_swing_ticks(plan, step)[10])
    moved = _moved(plan, step, start, (0.03, -0.04, 0.0))
    weight = MASS * plan.config.gravity
    np.testing.assert_allclose(moved.normal_force_pred.sum(axis=1)[start:], weight, rtol=1e-12)
    double = np.flatnonzero(np.all(moved.contact, axis=1))
    double = double[double >= start]
    f = moved.normal_force_pred[double]
    cop = f[:, :1] * moved.foot_pos[double, 0, :2] + f[:, 1:] * moved.foot_pos[double, 1, :2]
    cop /= f.sum(axis=1, keepdims=True)
    # the CoP of the two normal forces is the reference ZMP projected on the line of the feet
    left, right = moved.foot_pos[double, 0, :2], moved.foot_pos[double, 1, :2]
    d = left - right
    share = np.clip(
        np.einsum("ij,ij->i", moved.zmp[double] - right, d) / np.einsum("ij,ij->i", d, d), 0, 1
    )
    np.testing.assert_allclose(cop, right + share[:, None] * d, atol=1e-12)


def test_a_later_touchdown_delays_the_rest_of_the_walk(plan) -> None:
    step = 3
    start = int(_swing_ticks(plan, step)[4])
    moved = _moved(plan, step, start, (0.0, 0.0, 0.0), delay=0.05)
    assert len(moved) == len(plan) + 5
    for k in range(step, len(plan.footsteps)):
        assert moved.footsteps[k].t_land == pytest.approx(plan.footsteps[k].t_land + 0.05)
    side = 0 if plan.footsteps[step].side == "left" else 1
    land = round(moved.footsteps[step].t_land / plan.dt)
    assert not moved.contact[land - 1, side] and moved.contact[land, side]
    assert moved.swing_phase[land - 1] < 1.0
    # the lift-off already played stays where it was
    assert moved.liftoff_times[step] == plan.liftoff_times[step]


def test_a_held_double_support_lifts_off_later(plan) -> None:
    step = 5
    start_of_step = int(np.flatnonzero(plan.step_index == step)[0])
    start = start_of_step + 2
    moved = _moved(plan, step, start, (0.0, 0.0, 0.0), delay=0.08)
    lift = round(moved.liftoff_times[step] / plan.dt)
    assert moved.liftoff_times[step] == pytest.approx(plan.liftoff_times[step] + 0.08)
    assert np.all(moved.contact[start:lift]) and not np.all(moved.contact[lift])
    # the weight shift of a longer double support is slower, and still ends on the new foot
    assert moved.support[lift] != 0


def test_a_bad_rebuild_is_named(plan) -> None:
    schedule = StepSchedule.of(plan)
    with pytest.raises(ValueError, match="start"):
        rebuild(plan, 0, schedule)
    late = with_touchdown(
        schedule,
        2,
        schedule.footholds[2],
        float(schedule.t_land[2]) + 0.1,
        float(schedule.t_land[2]),
    )
    with pytest.raises(ValueError, match="lift off"):
        rebuild(plan, 10, late)


def test_the_continued_preview_is_the_recursion_from_the_plans_state(plan) -> None:
    """Superposition (the plan's run plus the servo's impulse response to the reference's
    change) against the preview law run tick by tick from the plan's state at ``start``."""
    from envs.online_plan import continue_preview, preview_run

    start = 250
    rng = np.random.default_rng(4)
    reference = plan.zmp[start:] + np.cumsum(rng.normal(0.0, 1e-3, (len(plan) - start, 2)), axis=0)
    states, jerks = continue_preview(plan, start, reference)
    for axis in (0, 1):
        state = np.array(
            [plan.com[start, axis], plan.com_vel[start, axis], plan.com_acc[start, axis]]
        )
        before = np.array(
            [
                plan.com[start - 1, axis],
                plan.com_vel[start - 1, axis],
                plan.com_acc[start - 1, axis],
            ]
        )
        direct, direct_jerk = preview_run(
            plan.gains,
            reference[:, axis : axis + 1],
            state,
            state - before,
            float(plan.com_jerk[start - 1, axis]),
        )
        np.testing.assert_allclose(states[:, :, axis], direct[:, :, 0], atol=1e-10)
        np.testing.assert_allclose(jerks[:, axis], direct_jerk[:, 0], atol=1e-8)
