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
upright      sat(torso tilt / 0.05 rad)
mutual_force sat(|F_ln − F_lo| / (0.1 m g)) in double support (D4's objective)
twist        sat(ΔM_l / 2 N·m) in double support (D6)
moment_n     sat(√(M_no² + M_nn²) / 2 N·m) in double support (D8)
rocking      sat(mean loaded-sole tilt against the ground / 1°) in double support
slip         −(1 − exp(−path / 1 mm)), the loaded soles' horizontal path this tick, in
             double support
action       −mean(a²)              (a in [-1, 1])
smoothness   −mean((a − a_previous)²) / 4
fall         −1 on the tick the robot falls (the episode then terminates)
===========  ===================================================================

``sat(u) = −(1 − exp(−u²))``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from envs.metrics import DoubleSupportTick
from estimation.config import Config

FloatArray = NDArray[np.float64]
TILT_SCALE_RAD = 0.05
MUTUAL_FORCE_SHARE = 0.1  # of the body weight
MOMENT_SCALE_NM = 2.0
ROCKING_SCALE_RAD = math.radians(1.0)
SLIP_SCALE_M = 1e-3


class RewardWeights(Config):
    """Weight of each reward term (module docstring); 0 switches a term off."""

    alive: float = Field(default=1.0, ge=0.0)
    progress: float = Field(default=10.0, ge=0.0)
    upright: float = Field(default=0.2, ge=0.0)
    mutual_force: float = Field(default=0.2, ge=0.0)
    twist: float = Field(default=0.05, ge=0.0)
    moment_n: float = Field(default=0.05, ge=0.0)
    rocking: float = Field(default=0.05, ge=0.0)
    slip: float = Field(default=0.1, ge=0.0)
    action: float = Field(default=0.05, ge=0.0)
    smoothness: float = Field(default=0.1, ge=0.0)
    fall: float = Field(default=100.0, ge=0.0)


TERMS: tuple[str, ...] = tuple(RewardWeights.model_fields)
_INFO_KEYS = {name: f"reward_{name}" for name in TERMS}


def _saturated(ratio: float) -> float:
    return -(1.0 - math.exp(-ratio * ratio))


def reward_terms(
    *,
    fell: bool,
    fell_now: bool,
    steps_gained: int,
    torso_tilt: float,
    double_support: DoubleSupportTick | None,
    body_weight: float,
    action: FloatArray,
    previous_action: FloatArray,
) -> dict[str, float]:
    """The unweighted terms of one tick (module docstring)."""
    terms = dict.fromkeys(TERMS, 0.0)
    terms["alive"] = 0.0 if fell else 1.0
    terms["progress"] = float(steps_gained)
    terms["upright"] = _saturated(torso_tilt / TILT_SCALE_RAD)
    if double_support is not None:
        ds = double_support
        terms["mutual_force"] = _saturated(ds.mutual_force_l / (MUTUAL_FORCE_SHARE * body_weight))
        terms["twist"] = _saturated(ds.twist_l / MOMENT_SCALE_NM)
        terms["moment_n"] = _saturated(ds.moment_n / MOMENT_SCALE_NM)
        if ds.rocking:  # one or two soles: summed in order, as np.mean sums so few
            terms["rocking"] = _saturated(sum(ds.rocking) / len(ds.rocking) / ROCKING_SCALE_RAD)
        terms["slip"] = -(1.0 - math.exp(-sum(ds.slip) / SLIP_SCALE_M))
    terms["action"] = -_mean_square(action)
    terms["smoothness"] = -_mean_square(action - previous_action) / 4.0
    terms["fall"] = -1.0 if fell_now else 0.0
    return terms


def _mean_square(values: FloatArray) -> float:
    """``np.mean(np.square(values))`` of a 1-D float64 array: the same sum and division
    without np.mean's dispatch (it runs twice per 100 Hz tick)."""
    return float(np.add.reduce(np.square(values))) / values.size


def weighted(terms: dict[str, float], weights: RewardWeights) -> dict[str, float]:
    """Each term times its weight, keyed ``reward_<term>``."""
    return {_INFO_KEYS[name]: getattr(weights, name) * value for name, value in terms.items()}
