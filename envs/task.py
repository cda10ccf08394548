"""The task of ``BipedWalk-v0``: one view of each tick that the reward and the episode's end
both read (issue 23, item 4).

:class:`TaskTick` is built once per tick by the env from the controller's tick (simulator
truth: the task grades, it never informs the policy) and the applied action;
:func:`envs.rewards.reward_terms` prices it and :func:`episode_end` ends the episode on it.
Its thresholds are the env's config: the reward's weights and scales (``reward``,
``reward_scales`` in ``configs/env.yaml``); a fall itself is the grading's, shared with
``biped walk`` and ``biped evaluate`` (``controller.fall_height``, ``fall_tilt`` in
``configs/robot.yaml``), so that every mode and every tool counts the same falls.

A new reward term that needs a fact of the tick not yet here adds one field to
:class:`TaskTick` and its line in :func:`envs.walk_env.BipedWalkEnv.step`; a term made of
what is here touches ``envs/rewards.py`` and ``configs/env.yaml`` only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from envs.metrics import DoubleSupportTick

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TaskTick:
    """What the task reads of one tick.

    Attributes
    ----------
    fell, fell_now : bool
        The robot is down; it went down this tick (``envs/grading.py``).
    plan_done : bool
        The plan ended this tick (its last tick walked).
    steps_gained : int
        Steps on plan gained this tick.
    torso_tilt : float
        The true torso's tilt from the vertical, rad.
    double_support : DoubleSupportTick or None
        The paper's double-support figures of the tick (``envs/metrics.py``); None in
        single support.
    dcm_error_m : float
        The true DCM's distance from the plan's, m (``envs/privileged.py``); 0 where the
        ``capture`` term is not weighted (not computed).
    action, previous_action : ndarray
        The applied action (clipped to [-1, 1]; zeros in an analytic mode) and the one
        before it.
    """

    fell: bool
    fell_now: bool
    steps_gained: int
    torso_tilt: float
    double_support: DoubleSupportTick | None
    action: FloatArray
    previous_action: FloatArray
    plan_done: bool = False
    dcm_error_m: float = 0.0


def episode_end(tick: TaskTick) -> tuple[bool, bool]:
    """``(terminated, truncated)`` after ``tick``: a fall terminates (no value after it);
    the plan's end truncates (the walk could go on: the value bootstraps)."""
    terminated = bool(tick.fell)
    return terminated, bool(tick.plan_done) and not terminated
