"""The critic's privileged observation: simulator truth that the actor never sees (issue 22).

An asymmetric actor-critic (Pinto et al. 2017, arXiv 1710.06542; legged_gym's
``num_privileged_obs``) gives the value function what decides a fall but what the robot
cannot measure, so that credit reaches the tick where a step or a foot pose decided it;
the actor still acts on the estimators' outputs and the plan alone. These groups are
appended after the actor's (``observation.privileged`` in the env config); the policy
(``training/rl/asymmetric.py``) feeds only the actor's part to the action, and a saved
policy's action, its ONNX export and ``biped evaluate --model`` never read them.

=================  ====  ===============================================================
group              size  content, units, bound
=================  ====  ===============================================================
com_error          6     true CoM − planned CoM (x, y, z) / 0.1 m, then its velocity
                         (backward difference over the tick) − the plan's / (1 m/s); ±10
capture_point      4     the true DCM ξ = c + ċ/ω (ω = √(g / planned CoM height)),
                         (x, y) relative to each true sole centre [left, right] / 0.1 m;
                         ±10
contact_forces     2     the ideal FTS normal force per foot [left, right] / (m g); ±10
torso_tilt         2     the true torso up-axis against the plan's, a horizontal rotation
                         vector (x, y), rad; ±1
push               3     the external force on the torso now (a push) / 100 N; ±10
feet               6     true sole centre − planned sole centre [left, right] (x, y, z)
                         / 0.05 m (landing errors, the terrain's height); ±10
=================  ====  ===============================================================
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from correction.attitude import tilt_error
from envs.gait import PlanSample
from envs.truth import TruthRecord

FloatArray = NDArray[np.float64]
GRAVITY = 9.81
COM_SCALE_M = 0.1
VELOCITY_SCALE = 1.0  # m/s
PUSH_SCALE_N = 100.0
FEET_SCALE_M = 0.05


@dataclass(frozen=True)
class PrivilegedGroup:
    size: int
    bound: float
    units: str


PRIVILEGED_GROUPS: dict[str, PrivilegedGroup] = {
    "com_error": PrivilegedGroup(6, 10.0, "true − planned CoM / 0.1 m, velocity / (1 m/s)"),
    "capture_point": PrivilegedGroup(4, 10.0, "true DCM − each true sole centre / 0.1 m"),
    "contact_forces": PrivilegedGroup(2, 10.0, "ideal FTS F_z per foot / (m g)"),
    "torso_tilt": PrivilegedGroup(2, 1.0, "true torso tilt against the plan, rad"),
    "push": PrivilegedGroup(3, 10.0, "external force on the torso / 100 N"),
    "feet": PrivilegedGroup(6, 10.0, "true − planned sole centres / 0.05 m"),
}


def check_groups(groups: Sequence[str]) -> tuple[str, ...]:
    """``groups`` as a tuple; a ValueError naming an unknown or repeated group."""
    unknown = [g for g in groups if g not in PRIVILEGED_GROUPS]
    if unknown:
        raise ValueError(f"unknown privileged group(s) {unknown}; known: {list(PRIVILEGED_GROUPS)}")
    if len(set(groups)) != len(groups):
        raise ValueError(f"privileged groups repeat: {list(groups)}")
    return tuple(groups)


@dataclass(frozen=True)
class TruthInputs:
    """What one privileged observation is made of: this tick's truth and plan sample, the
    tick's length and the external force on the torso (N, world)."""

    truth: TruthRecord
    sample: PlanSample
    dt: float
    push_force: FloatArray


class TrueCom:
    """The true CoM and its velocity, a backward difference over the tick (the first tick of
    an episode: the plan's velocity); :meth:`reset` at each episode's start."""

    def __init__(self) -> None:
        self._previous: FloatArray | None = None

    def reset(self) -> None:
        self._previous = None

    def update(
        self, truth: TruthRecord, sample: PlanSample, dt: float
    ) -> tuple[FloatArray, FloatArray]:
        com = np.array(truth.com, dtype=np.float64)
        if self._previous is None:
            velocity = np.array(sample.com_vel, dtype=np.float64)
        else:
            velocity = (com - self._previous) / dt
        self._previous = com
        return com, velocity


def divergent_component(com: FloatArray, velocity: FloatArray, sample: PlanSample) -> FloatArray:
    """The DCM (capture point) ξ = c + ċ/ω in the ground plane, ω = √(g / planned CoM height)."""
    omega = math.sqrt(GRAVITY / max(float(sample.com[2]), 1e-3))
    return com[:2] + velocity[:2] / omega


class PrivilegedObservations:
    """Builds the configured privileged groups (module docstring) tick by tick; the CoM
    velocity is a backward difference, so :meth:`reset` at each episode's start."""

    def __init__(self, groups: Sequence[str], *, body_weight: float) -> None:
        self.groups = check_groups(groups)
        self.sizes = {g: PRIVILEGED_GROUPS[g].size for g in self.groups}
        self.size = sum(self.sizes.values())
        self.bound = np.concatenate(
            [np.full(self.sizes[g], PRIVILEGED_GROUPS[g].bound) for g in self.groups]
        ) if self.groups else np.zeros(0)  # fmt: skip
        self._weight = body_weight
        self._com = TrueCom()

    @property
    def units(self) -> dict[str, str]:
        return {g: PRIVILEGED_GROUPS[g].units for g in self.groups}

    def reset(self) -> None:
        self._com.reset()

    def build(self, inputs: TruthInputs) -> NDArray[np.float32]:
        truth, sample = inputs.truth, inputs.sample
        com, velocity = self._com.update(truth, sample, inputs.dt)
        parts: list[FloatArray] = []
        for group in self.groups:
            if group == "com_error":
                parts.append(
                    np.concatenate(
                        [
                            (com - sample.com) / COM_SCALE_M,
                            (velocity - sample.com_vel) / VELOCITY_SCALE,
                        ]
                    )
                )
            elif group == "capture_point":
                dcm = divergent_component(com, velocity, sample)
                parts.append(((dcm - truth.foot_pos[:, :2]) / COM_SCALE_M).ravel())
            elif group == "contact_forces":
                parts.append(truth.fts_wrench[:, 2] / self._weight)
            elif group == "torso_tilt":
                parts.append(tilt_error(truth.torso_rot, sample.torso_rot)[:2])
            elif group == "push":
                parts.append(np.asarray(inputs.push_force, dtype=np.float64) / PUSH_SCALE_N)
            else:  # feet
                parts.append(((truth.foot_pos - sample.foot_pos) / FEET_SCALE_M).ravel())
        if not parts:
            return np.zeros(0, dtype=np.float32)
        out = np.clip(np.concatenate(parts), -self.bound, self.bound)
        return out.astype(np.float32)


def dcm_error_m(com: FloatArray, velocity: FloatArray, sample: PlanSample) -> float:
    """How far (m) the true DCM is from the plan's own, ξ_plan = c_plan + ċ_plan/ω: zero on
    the walk as planned, large the tick a push moves the CoM, before any fall."""
    planned = divergent_component(np.asarray(sample.com), np.asarray(sample.com_vel), sample)
    return float(np.hypot(*(divergent_component(com, velocity, sample) - planned)))
