"""The environment's observation: named groups built from the estimators and the plan only.

Every group is a function of this tick's :class:`envs.sensing.Estimates` (the paper's
processing of the raw sensor codes), the plan sample, the mode's analytic ΔS (itself a
function of those two) and the policy's own last action: never of simulator truth
(CONTRIBUTING.md, Rules). Each group is scaled to order one and clipped to a stated bound,
so the Box has finite bounds.

=====================  ====  ==========================================================
group                  size  content, units, bound
=====================  ====  ==========================================================
attitude (default)     6     R_n (world <- torso, I6-I8) as its first two columns (the
                             continuous 6-D representation of a rotation); ±1
foot_wrenches (def.)   12    both feet [left, right], (F_x, F_y, F_z) / (m g) then
                             (M_x, M_y, M_z) / (m g · 0.1 m): the FTS wrench (F1-F4) in
                             world axes about each sole centre; ±10
loading (default)      2     k_н per foot [left, right]: D2's k_o, k_n mapped to the sides
                             in double support, (1, 0)/(0, 1) in single support; [0, 1]
phase                  3     the step clock sin, cos of 2π (t − settle)/step_time (zeros
                             before the first and after the last step), and the plan's
                             elapsed fraction; ±1
support                5     planned support one-hot (double, left, right) and planned
                             contact [left, right]; [0, 1]
body_rate              3     estimated body rate ω (I2-I4), rad/s; ±10
analytic_correction    12    this tick's analytic ΔS [left, right] (Δx, Δy, Δz, Δα, Δβ, Δγ)
                             divided by the residual scale (one action unit); ±10
last_action            n     the action applied last tick (n = the action's size, 12 for
                             the default foot group); ±1
sensor_health          2     1 when a foot's FTS has no saturated or stuck channel (F5);
                             [0, 1]
step_state             8     the step channel (``envs.stepping.StepState``): the DCM error
                             estimate (x, y) / 0.1 m that the capture-point stepper reads
                             (from R_n and the commanded legs); the stepper's shift of the
                             next touchdown (x, y) and the touchdown's adjustment so far
                             (x, y, t), each in step-action units (``step`` bounds); the
                             time to the next touchdown / step time (0 after the last); ±10
=====================  ====  ==========================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from envs.correction_stage import planned_loading
from envs.gait import PlanSample, WalkingPlan
from envs.sensing import Estimates
from envs.stepping import StepConfig, StepState

FloatArray = NDArray[np.float64]
MOMENT_ARM_M = 0.1  # m; the moments' scale is (m g) x this arm
WRENCH_BOUND = 10.0
RATE_BOUND = 10.0  # rad/s
CORRECTION_BOUND = 10.0  # action units
DCM_SCALE_M = 0.1  # m: the DCM error's unit (the deadbands are 1.5-4 cm, a fall ~10 cm)
STEP_STATE_BOUND = 10.0

DEFAULT_GROUPS: tuple[str, ...] = ("attitude", "foot_wrenches", "loading")


@dataclass(frozen=True)
class ObservationInputs:
    """What one observation is made of (none of it simulator truth)."""

    sample: PlanSample
    estimates: Estimates
    analytic: FloatArray  # (2, 6) the mode's analytic ΔS
    last_action: FloatArray  # (12,)
    step_state: StepState | None = None  # read by the step_state group only


@dataclass(frozen=True)
class Group:
    """One observation group: its size, bound, units and how it is computed."""

    size: int
    bound: float
    low: float
    units: str
    compute: Callable[[Observations, ObservationInputs], Sequence[float] | FloatArray]


class Observations:
    """Builds the observation vector of the configured groups (module docstring).

    Parameters
    ----------
    groups : names from :data:`GROUPS`, in the order they appear in the vector.
    plan : the walk (step clock, duration).
    body_weight : N, the wrench scale.
    residual_scale : (6,) one action unit per ΔS component (translations m, rotations rad).
    action_size : the action's size (the ``last_action`` group's).
    step_scale : (3,) one step-action unit (m, m, s; ``StepConfig.step_scale``), the
        ``step_state`` group's scale.
    """

    def __init__(
        self,
        groups: Sequence[str],
        *,
        plan: WalkingPlan,
        body_weight: float,
        residual_scale: FloatArray,
        action_size: int = 12,
        step_scale: FloatArray | None = None,
    ) -> None:
        unknown = [g for g in groups if g not in GROUPS]
        if unknown:
            raise ValueError(f"unknown observation group(s) {unknown}; known: {list(GROUPS)}")
        if len(set(groups)) != len(groups):
            raise ValueError(f"observation groups repeat: {list(groups)}")
        self.groups = tuple(groups)
        self._plan = plan
        gait = plan.config
        self._settle, self._step_time, self._steps = gait.settle_time, gait.step_time, gait.n_steps
        self._scale = np.array([1.0 / body_weight] * 3 + [1.0 / (body_weight * MOMENT_ARM_M)] * 3)
        self._per_unit = 1.0 / np.tile(np.asarray(residual_scale, dtype=np.float64), 2)
        scale = StepConfig().step_scale if step_scale is None else np.asarray(step_scale, float)
        if scale.shape != (3,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0.0):
            raise ValueError(f"step_scale must be 3 positive numbers (m, m, s), got {scale!r}")
        self._per_step_unit = 1.0 / scale
        sizes = {g: action_size if g == "last_action" else GROUPS[g].size for g in self.groups}
        self.structure: dict[str, slice] = {}
        start = 0
        for name in self.groups:
            self.structure[name] = slice(start, start + sizes[name])
            start += sizes[name]
        self.size = start
        self.low = np.concatenate([np.full(sizes[g], GROUPS[g].low) for g in self.groups])
        self.high = np.concatenate([np.full(sizes[g], GROUPS[g].bound) for g in self.groups])
        self.low = self.low.astype(np.float32)
        self.high = self.high.astype(np.float32)
        # build's per-tick work: the groups' slices and functions in order, the bounds as
        # float64 (what np.clip of the float64 vector promotes them to), one buffer
        self._computes = tuple((self.structure[g], GROUPS[g].compute) for g in self.groups)
        self._low64 = self.low.astype(np.float64)
        self._high64 = self.high.astype(np.float64)
        self._buffer = np.empty(self.size)

    @property
    def units(self) -> dict[str, str]:
        return {name: GROUPS[name].units for name in self.groups}

    def build(self, inputs: ObservationInputs) -> NDArray[np.float32]:
        """The observation vector (float32), each group clipped to its bound."""
        out = self._buffer
        for where, compute in self._computes:
            out[where] = compute(self, inputs)
        # np.clip(out, low, high) is max-then-min; its ufunc calls without np.clip's dispatch
        np.maximum(out, self._low64, out=out)
        np.minimum(out, self._high64, out=out)
        return out.astype(np.float32)

    # ------------------------------------------------------------------ groups

    def _attitude(self, inputs: ObservationInputs) -> tuple[float, ...]:
        (r00, r01, _), (r10, r11, _), (r20, r21, _) = inputs.estimates.attitude.rotation.tolist()
        return r00, r10, r20, r01, r11, r21  # the first column, then the second

    def _foot_wrenches(self, inputs: ObservationInputs) -> FloatArray:
        return (inputs.estimates.wrench_world * self._scale).ravel()

    def _loading(self, inputs: ObservationInputs) -> tuple[float, float]:
        return planned_loading(inputs.sample)

    def _phase(self, inputs: ObservationInputs) -> tuple[float, float, float]:
        t = inputs.sample.t
        cycles = (t - self._settle) / self._step_time
        elapsed = t / self._plan.duration
        if not 0.0 <= cycles < self._steps:
            return 0.0, 0.0, elapsed
        angle = 2.0 * math.pi * (cycles % 1.0)
        return math.sin(angle), math.cos(angle), elapsed

    def _support(self, inputs: ObservationInputs) -> list[float]:
        sample = inputs.sample
        one_hot = [float(sample.support == s) for s in ("double", "left", "right")]
        return one_hot + [float(c) for c in sample.contact]

    def _body_rate(self, inputs: ObservationInputs) -> FloatArray:
        omega = inputs.estimates.attitude.omega
        return np.zeros(3) if omega is None else np.asarray(omega, dtype=np.float64)

    def _analytic(self, inputs: ObservationInputs) -> FloatArray:
        return np.asarray(inputs.analytic, dtype=np.float64).ravel() * self._per_unit

    def _last_action(self, inputs: ObservationInputs) -> FloatArray:
        return inputs.last_action

    def _sensor_health(self, inputs: ObservationInputs) -> list[float]:
        return [float(foot.healthy) for foot in inputs.estimates.feet]

    def _step_state(self, inputs: ObservationInputs) -> FloatArray:
        state = inputs.step_state
        if state is None:
            raise ValueError("the step_state observation group needs ObservationInputs.step_state")
        ttd = state.time_to_touchdown
        return np.concatenate((
            np.asarray(state.dcm_error, dtype=np.float64) / DCM_SCALE_M,
            np.asarray(state.analytic_shift, dtype=np.float64) * self._per_step_unit[:2],
            np.asarray(state.adjustment, dtype=np.float64) * self._per_step_unit,
            [ttd / self._step_time if math.isfinite(ttd) else 0.0],
        ))  # fmt: skip


GROUPS: dict[str, Group] = {
    "attitude": Group(6, 1.0, -1.0, "R_n columns 1-2 (world <- torso)", Observations._attitude),
    "foot_wrenches": Group(
        12, WRENCH_BOUND, -WRENCH_BOUND,
        "[left, right] F/(m g), M/(m g 0.1 m); world axes, about each sole centre",
        Observations._foot_wrenches,
    ),
    "loading": Group(2, 1.0, 0.0, "D2 k per foot [left, right]", Observations._loading),
    "phase": Group(3, 1.0, -1.0, "step clock sin, cos; plan elapsed fraction", Observations._phase),
    "support": Group(
        5, 1.0, 0.0, "planned support (double, left, right), contact [left, right]",
        Observations._support,
    ),
    "body_rate": Group(3, RATE_BOUND, -RATE_BOUND, "rad/s, body frame", Observations._body_rate),
    "analytic_correction": Group(
        12, CORRECTION_BOUND, -CORRECTION_BOUND, "analytic ΔS [left, right] / residual scale",
        Observations._analytic,
    ),
    "last_action": Group(12, 1.0, -1.0, "last action, [-1, 1]", Observations._last_action),
    "sensor_health": Group(
        2, 1.0, 0.0, "F5: 1 = no flagged channel [left, right]", Observations._sensor_health
    ),
    "step_state": Group(
        8, STEP_STATE_BOUND, -STEP_STATE_BOUND,
        "DCM error (x, y) / 0.1 m; stepper shift (x, y), touchdown adjustment (x, y, t) / step "
        "bounds; time to touchdown / step time",
        Observations._step_state,
    ),
}  # fmt: skip
