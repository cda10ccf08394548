"""``steps_planned`` of a walk shortened by ``--seconds``: the planned steps within its time.

The shipped gait (configs/gait.yaml): 1.0 s standing, then steps of 0.6 s, each 0.15 s of
double support before a 0.45 s swing, so the first foot lands at 1.6 s and one lands every
0.6 s after it, 24 in all; a landing is graded 0.05 s later (configs/robot.yaml). A walk of
10 s (ticks 0-999) grades the landings at 1.6 + 0.6 k s with 1.6 + 0.6 k + 0.05 <= 9.99,
k = 0..13: 14 steps planned.
"""

from __future__ import annotations

import numpy as np
import pytest

from envs.gait import GaitConfig, plan_walk
from envs.grading import planned_touchdowns
from envs.resources import CONFIG_DIR


def test_touchdowns_counted_until_their_check_tick() -> None:
    # left lifts at 2 and lands at 4, right lifts at 5 and lands at 8
    contact = np.ones((12, 2), dtype=bool)
    contact[2:4, 0] = False
    contact[5:8, 1] = False
    # a landing at tick t is graded at t + 3: inside a walk of n ticks when t + 3 <= n - 1
    assert planned_touchdowns(contact, 12, 3) == 2
    assert planned_touchdowns(contact, 11, 3) == 1  # landing 8 checked at 11: outside
    assert planned_touchdowns(contact, 8, 3) == 1  # landing 4 checked at 7: inside
    assert planned_touchdowns(contact, 7, 3) == 0
    assert planned_touchdowns(contact, 12, 0) == 2
    assert planned_touchdowns(contact, 0, 3) == 0


def test_standing_from_the_start_is_no_touchdown() -> None:
    assert planned_touchdowns(np.ones((50, 2), dtype=bool), 50, 5) == 0


def test_bad_contact_is_a_named_error() -> None:
    with pytest.raises(ValueError, match="contact must be"):
        planned_touchdowns(np.ones(10, dtype=bool), 10, 5)
    with pytest.raises(ValueError, match="ticks and check_ticks"):
        planned_touchdowns(np.ones((10, 2), dtype=bool), -1, 5)


def test_the_shipped_gait_plans_14_steps_in_10_s_and_24_in_all() -> None:
    gait = GaitConfig.from_yaml(CONFIG_DIR / "gait.yaml")
    plan = plan_walk(gait, 40.0)
    assert planned_touchdowns(plan.contact, len(plan), 5) == gait.n_steps == 24
    assert planned_touchdowns(plan.contact, 1000, 5) == 14
    assert planned_touchdowns(plan.contact, 166, 5) == 1  # 1.60 s landing, checked at 1.65 s
    assert planned_touchdowns(plan.contact, 165, 5) == 0


@pytest.mark.slow
def test_a_10_s_walk_records_the_steps_it_planned() -> None:
    """Open loop, ideal sensors, flat ground takes every planned step (README, The walk):
    a 10 s walk's record says 14 of 14 planned, the same count as its table."""
    from envs.episode import RunConfig, run_episode

    run = RunConfig.load(CONFIG_DIR, ideal_sensors=True)
    report = run_episode(run, "open-loop", 0, seconds=10.0)
    assert not report.fell
    assert report.steps_planned == 14
    assert report.steps_taken == report.steps_on_plan == 14
