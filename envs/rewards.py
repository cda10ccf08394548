"""The environment's reward: small named terms times configured weights (truth grades).

The reward may read simulator truth: it grades, it never informs the policy. Each term is a
dimensionless number per tick (a bonus ≥ 0 or a cost ≤ 0, scaled by the constants below);
the reward is exactly ``Σ weight_t · term_t`` and ``info`` carries every ``reward_<t>``
(already weighted). The double-support terms are the paper's objective, computed by the
same :func:`envs.metrics.double_support_tick` as the quality meter.

===========  ===================================================================
term         per tick
===========  ===================================================================
alive        1 while standing
progress     steps on plan gained this tick (``envs/grading.py``)
upright      −(torso tilt / 0.05 rad)²
mutual_force −(|F_ln − F_lo| / (0.1 m g))² in double support (D4's objective)
twist        −(ΔM_l / 2 N·m)² in double support (D6)
moment_n     −(√(M_no² + M_nn²) / 2 N·m)² in double support (D8)
rocking      −(mean loaded-sole tilt against the ground / 1°)² in double support
slip         −(loaded soles' horizontal path this tick / 1 mm) in double support
action       −mean(a²)
smoothness   −mean((a − a_previous)²)
fall         −1 on the tick the robot falls (the episode then terminates)
===========  ===================================================================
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
    upright: float = Field(default=0.5, ge=0.0)
    mutual_force: float = Field(default=0.5, ge=0.0)
    twist: float = Field(default=0.1, ge=0.0)
    moment_n: float = Field(default=0.1, ge=0.0)
    rocking: float = Field(default=0.1, ge=0.0)
    slip: float = Field(default=0.5, ge=0.0)
    action: float = Field(default=0.1, ge=0.0)
    smoothness: float = Field(default=0.5, ge=0.0)
    fall: float = Field(default=100.0, ge=0.0)


TERMS: tuple[str, ...] = tuple(RewardWeights.model_fields)
_INFO_KEYS = {name: f"reward_{name}" for name in TERMS}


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
    terms["upright"] = -((torso_tilt / TILT_SCALE_RAD) ** 2)
    if double_support is not None:
        ds = double_support
        terms["mutual_force"] = -((ds.mutual_force_l / (MUTUAL_FORCE_SHARE * body_weight)) ** 2)
        terms["twist"] = -((ds.twist_l / MOMENT_SCALE_NM) ** 2)
        terms["moment_n"] = -((ds.moment_n / MOMENT_SCALE_NM) ** 2)
        if ds.rocking:  # one or two soles: summed in order, as np.mean sums so few
            terms["rocking"] = -((sum(ds.rocking) / len(ds.rocking) / ROCKING_SCALE_RAD) ** 2)
        terms["slip"] = -sum(ds.slip) / SLIP_SCALE_M
    terms["action"] = -_mean_square(action)
    terms["smoothness"] = -_mean_square(action - previous_action)
    terms["fall"] = -1.0 if fell_now else 0.0
    return terms


def _mean_square(values: FloatArray) -> float:
    """``np.mean(np.square(values))`` of a 1-D float64 array: the same sum and division
    without np.mean's dispatch (it runs twice per 100 Hz tick)."""
    return float(np.add.reduce(np.square(values))) / values.size


def weighted(terms: dict[str, float], weights: RewardWeights) -> dict[str, float]:
    """Each term times its weight, keyed ``reward_<term>``."""
    return {_INFO_KEYS[name]: getattr(weights, name) * value for name, value in terms.items()}
