"""The ``step_state`` observation group (envs/observations.py) against simulator truth and
the step channel's own records.

- its DCM error estimate (the capture-point stepper's, from R_n and the commanded legs,
  ``correction/capture_point.py``) follows the true DCM error (the simulator's CoM and its
  velocity, about the true stance sole, against the plan's ξ = c + ċ/ω) under a push;
- without a stepper (``paper``) the estimate is the stepper's own (``paper-step``), tick
  for tick until the stepper first moves a foot; the stepper's shift is the controller's;
- a commanded step reads back as the touchdown's adjustment (m and s, in step units), and
  the time to touchdown counts down with the plan's clock to the plan's own touchdown.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from envs.episode import RunConfig
from envs.observations import DCM_SCALE_M
from envs.scenarios import Scenario
from envs.stepping import StepConfig
from envs.walk_env import BipedWalkEnv

PUSH = Scenario(
    name="push_right",
    level="severe",
    families=[
        {"family": "push", "force_n": 150.0, "duration_s": 0.1, "azimuth_deg": 270.0,
         "start_s": 1.25}
    ],
)  # fmt: skip
GROUPS = ["loading", "step_state"]
STEP_UNIT = StepConfig().step_scale


def _walk(
    configs: Path,
    ticks: int,
    policy_action: NDArray[np.float32] | None = None,
    scenario: Scenario | None = PUSH,
    **fields: Any,
):
    """Per tick: (plan sample, the step_state group, the true DCM about each sole (2, 2),
    the controller's analytic step)."""
    env = BipedWalkEnv(
        config_dir=str(configs), disturbances=None,
        observation={"groups": GROUPS, "privileged": ["capture_point"]}, **fields,
    )  # fmt: skip
    options: dict[str, Any] = {"seed": 3} if scenario is None else {"seed": 3, "scenario": scenario}
    obs, _ = env.reset(seed=0, options=options)
    where, n = env.observation_structure["step_state"], env.actor_size
    act = np.zeros(env.action_size, np.float32) if policy_action is None else policy_action
    out = []
    for _ in range(ticks):
        c = env.controller
        sample = c.plan.sample(min(c.tick_index, len(c.plan) - 1))
        truth = obs[n : n + 4].reshape(2, 2).astype(np.float64) * DCM_SCALE_M
        out.append((sample, obs[where].astype(np.float64), truth, c.analytic_step.copy()))
        obs, _, terminated, truncated, _ = env.step(act)
        if terminated or truncated:
            break
    return out


def _true_dcm_error(sample: Any, dcm_about_soles: np.ndarray) -> np.ndarray | None:
    """The true DCM error about the stance sole, as the stepper defines its estimate;
    None in double support."""
    if sample.support == "double":
        return None
    stance = 0 if sample.support == "left" else 1
    omega = math.sqrt(9.81 / float(sample.com[2]))
    planned = (
        np.asarray(sample.com[:2]) + np.asarray(sample.com_vel[:2]) / omega
        - np.asarray(sample.foot_pos[stance][:2])
    )  # fmt: skip
    return dcm_about_soles[stance] - planned


def test_the_dcm_error_estimate_follows_the_true_dcm_under_a_push(short_configs: Path) -> None:
    """Paper mode (no stepper: the observation's own estimate). Before the push the error
    is about zero, estimated within a centimetre sideways and 3-4 cm forward (the torso's
    pitch sway read through R_n as if the whole robot turned: capture_point.py's deadband
    note); in the 0.35 s after the 150 N push to the right the DCM runs over 8 cm right of
    the plan's and the estimate follows it within a centimetre or two."""
    rows = []
    for sample, state, truth, _ in _walk(short_configs, 160, mode="paper"):
        true = _true_dcm_error(sample, truth)
        if true is not None:
            rows.append((sample.t, *(state[:2] * DCM_SCALE_M), *true))
    a = np.array(rows)
    before = (a[:, 0] >= 0.5) & (a[:, 0] < 1.25)
    after = (a[:, 0] >= 1.25) & (a[:, 0] < 1.6)
    assert before.sum() >= 8 and after.sum() >= 25
    error = np.abs(a[:, 1:3] - a[:, 3:5])
    assert np.all(np.abs(a[before, 1:3]) < [0.04, 0.02])
    assert np.all(error[before] < [0.04, 0.015])
    assert a[after, 2].min() < -0.08 and a[after, 4].min() < -0.08  # to the right (−y)
    assert np.corrcoef(a[after, 2], a[after, 4])[0, 1] > 0.98
    assert error[after, 1].mean() < 0.015 and error[after, 1].max() < 0.03
    assert error[after, 0].mean() < 0.03


def test_without_a_stepper_the_estimate_is_the_stepper_s_own(short_configs: Path) -> None:
    paper = _walk(short_configs, 160, mode="paper")
    stepping = _walk(short_configs, 160, mode="paper-step")
    moved = next(k for k, row in enumerate(stepping) if np.any(row[3] != 0.0))
    assert moved > 50  # the stepper steps only after the push
    for (_, a, *_), (_, b, *_) in zip(paper[:moved], stepping[:moved], strict=True):
        np.testing.assert_array_equal(a[:2], b[:2])
    for _, state, _, shift in stepping:
        np.testing.assert_allclose(state[2:4], shift[:2] / STEP_UNIT[:2], rtol=1e-6, atol=1e-7)
    for _, state, *_ in paper:
        np.testing.assert_array_equal(state[2:4], 0.0)  # no stepper, no shift


@pytest.mark.parametrize("command", [(0.5, 0.0, 0.0), (0.0, 0.0, 0.5)], ids=["place", "time"])
def test_a_commanded_step_reads_back_as_its_adjustment(
    short_configs: Path, command: tuple[float, float, float]
) -> None:
    """A steady step action of half a unit (4 cm forward, or 0.05 s later) on a flat walk:
    once the plan has taken it, the next touchdown's adjustment is that half unit; the time
    to touchdown falls by one tick a tick to the touchdown, and jumps only there or, for a
    timing command, by that delay once a step when the plan takes it."""
    action = np.concatenate((np.zeros(12), command)).astype(np.float32)
    rows = _walk(
        short_configs, 250, action, None, mode="hybrid", action={"groups": ["foot", "step"]}
    )  # fmt: skip
    states = np.array([state for _, state, *_ in rows])
    single = np.array([sample.support != "double" for sample, *_ in rows])
    taken = states[single & np.any(states[:, 4:7] != 0.0, axis=1)]
    assert len(taken) > 20
    np.testing.assert_allclose(taken[:, 4:7] - np.asarray(command), 0.0, atol=1e-6)
    gait = RunConfig.load(short_configs).gait
    step_time, dt = gait.step_time, 0.01
    ttd = states[:, 7] * step_time
    change = np.diff(ttd)
    counting = change < 0.0  # a touchdown makes the next step the target: a jump up
    np.testing.assert_allclose(change[counting], -dt, atol=1e-6)
    assert counting.mean() > 0.9
    delay = command[2] * STEP_UNIT[2]  # a retime moves the touchdown this much, once
    touchdowns = 0
    for k in np.flatnonzero(~counting):
        if ttd[k] == pytest.approx(dt, abs=1e-6):  # the touchdown was one tick ahead
            touchdowns += 1
        else:
            assert delay > 0 and change[k] == pytest.approx(delay - dt, abs=1e-6)
    assert touchdowns >= 2
