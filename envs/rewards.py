"""The environment's reward: small named terms times configured weights (truth grades).

The reward may read simulator truth: it grades, it never informs the policy. Each term is a
dimensionless number per tick, a bonus ≥ 0 or a cost in [-1, 0]; the reward is exactly
``Σ weight_t · term_t`` and ``info`` carries every ``reward_<t>`` (already weighted). The
double-support terms are the paper's objective, computed by the same
:func:`envs.metrics.double_support_tick` as the quality meter.

Costs saturate, ``−(1 − exp(−(x/scale)²))``: a quadratic cost grows without bound as the
robot tips over (on 3.5° tiles the paper's corrector averaged −5.8 a tick of tilt cost
before falling, against +1 for standing), which teaches a policy to fall early and stop
paying. Bounded costs whose weights sum below ``alive`` keep every tick standing worth
more than falling.

===========  ===================================================================
term         per tick
===========  ===================================================================
alive        1 while standing
progress     steps on plan gained this tick (``envs/grading.py``)
upright      sat(torso tilt / tilt_rad)
mutual_force sat(|F_ln − F_lo| / (mutual_force_share · m g)) in double support (D4's
             objective)
twist        sat(ΔM_l / twist_nm) in double support (D6)
moment_n     sat(√(M_no² + M_nn²) / moment_n_nm) in double support (D8)
rocking      sat(mean loaded-sole tilt against the ground / rocking_deg) in double support
slip         −(1 − exp(−path / slip_m)), the loaded soles' horizontal path this tick, in
             double support
action       −mean(a²)              (a in [-1, 1])
smoothness   −mean((a − a_previous)²) / 4
fall         −1 on the tick the robot falls (the episode then terminates)
capture      sat(|ξ − ξ_plan| / capture_m), the true DCM's distance from the plan's
             (``envs/privileged.py``): a cost that exists the tick a push or a step
             decides a fall, not a second later when it happens (issue 22, item 3);
             weight 0 by default
===========  ===================================================================

``sat(u) = −(1 − exp(−u²))``; its slope is largest at u = 0.71 and nearly gone past
u = 2, so a scale (:class:`RewardScales`, defaults 0.05 rad, 0.1 m g, 4 N·m, 4 N·m, 1°,
1 mm) says where a term stops teaching. The twist and moment scales sit above the paper's
own operating point (on flat ground ~2 N·m RMS each, u = 0.5): with the first reward's
2 N·m a residual that doubled them (5.5 and 4.0 N·m) was at u ≈ 2-2.7, where the costs had
no slope left, and nothing pulled it back (``docs/results/compare-reward1/README.md``).
The default weights (double-support 0.3 / 0.1 / 0.1, action 0.1; the costs' weights sum to
0.9) were chosen on the validation suite against the first reward's (0.2 / 0.05 / 0.05,
action 0.05, upright 0.2, smoothness 0.1): one 400k-step hybrid run each, on the validation
suite's flat and severe-like scenarios (36 episodes, seeds 5000-5003) the new one fell 2
times (paper 2, the first reward 4) and held the mutual force nearer the paper's (43.9 N
RMS, the first 46.1, paper 39.2); ``docs/results/reward_pilot/``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from envs.task import TaskTick
from estimation.config import Config

FloatArray = NDArray[np.float64]


class RewardScales(Config):
    """Where each saturating cost reaches u = 1 (module docstring); every scale > 0."""

    tilt_rad: float = Field(default=0.05, gt=0.0)
    mutual_force_share: float = Field(default=0.1, gt=0.0, description="of the body weight")
    twist_nm: float = Field(default=4.0, gt=0.0)
    moment_n_nm: float = Field(default=4.0, gt=0.0)
    rocking_deg: float = Field(default=1.0, gt=0.0)
    slip_m: float = Field(default=1e-3, gt=0.0)
    capture_m: float = Field(default=0.05, gt=0.0)


DEFAULT_SCALES = RewardScales()


class RewardWeights(Config):
    """Weight of each reward term (module docstring); 0 switches a term off."""

    alive: float = Field(default=1.0, ge=0.0)
    progress: float = Field(default=10.0, ge=0.0)
    upright: float = Field(default=0.1, ge=0.0)
    mutual_force: float = Field(default=0.3, ge=0.0)
    twist: float = Field(default=0.1, ge=0.0)
    moment_n: float = Field(default=0.1, ge=0.0)
    rocking: float = Field(default=0.05, ge=0.0)
    slip: float = Field(default=0.1, ge=0.0)
    action: float = Field(default=0.1, ge=0.0)
    smoothness: float = Field(default=0.05, ge=0.0)
    fall: float = Field(default=100.0, ge=0.0)
    capture: float = Field(default=0.0, ge=0.0)


TERMS: tuple[str, ...] = tuple(RewardWeights.model_fields)
_INFO_KEYS = {name: f"reward_{name}" for name in TERMS}


def _saturated(ratio: float) -> float:
    return -(1.0 - math.exp(-ratio * ratio))


def reward_terms(
    tick: TaskTick, *, body_weight: float, scales: RewardScales = DEFAULT_SCALES
) -> dict[str, float]:
    """The unweighted terms of one tick (module docstring), read from its task view
    (``envs/task.py``); ``body_weight`` (N) scales the mutual force."""
    terms = dict.fromkeys(TERMS, 0.0)
    terms["alive"] = 0.0 if tick.fell else 1.0
    terms["progress"] = float(tick.steps_gained)
    terms["upright"] = _saturated(tick.torso_tilt / scales.tilt_rad)
    ds = tick.double_support
    if ds is not None:
        force_scale = scales.mutual_force_share * body_weight
        terms["mutual_force"] = _saturated(ds.mutual_force_l / force_scale)
        terms["twist"] = _saturated(ds.twist_l / scales.twist_nm)
        terms["moment_n"] = _saturated(ds.moment_n / scales.moment_n_nm)
        if ds.rocking:  # one or two soles: summed in order, as np.mean sums so few
            rocking_rad = math.radians(scales.rocking_deg)
            terms["rocking"] = _saturated(sum(ds.rocking) / len(ds.rocking) / rocking_rad)
        terms["slip"] = -(1.0 - math.exp(-sum(ds.slip) / scales.slip_m))
    terms["action"] = -_mean_square(tick.action)
    terms["smoothness"] = -_mean_square(tick.action - tick.previous_action) / 4.0
    terms["fall"] = -1.0 if tick.fell_now else 0.0
    terms["capture"] = _saturated(tick.dcm_error_m / scales.capture_m)
    return terms


def _mean_square(values: FloatArray) -> float:
    """``np.mean(np.square(values))`` of a 1-D float64 array: the same sum and division
    without np.mean's dispatch (it runs twice per 100 Hz tick)."""
    return float(np.add.reduce(np.square(values))) / values.size


def weighted(terms: dict[str, float], weights: RewardWeights) -> dict[str, float]:
    """Each term times its weight, keyed ``reward_<term>``."""
    return {_INFO_KEYS[name]: getattr(weights, name) * value for name, value in terms.items()}
