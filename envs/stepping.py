"""The step channel: commands that move the next touchdown, and the online plan they rebuild.

A step command is ``(Δx, Δy, Δt)``: the next touchdown's position (plan frame, m) and time
(s) relative to its **reference**, the touchdown the plan had when that step became the
next one (the previous foot had just landed; earlier adjustments, which move every later
step with them, included). So a command of zero asks for the step as it stood, and a
steady command asks for one step, not a drift.

- **Placement** is bounded by ``max_shift_x``/``max_shift_y``, and the landing foot keeps at
  least ``min_width`` between the sole centres laterally (no crossing step).
- **Timing**, whole ticks, bounded by ``max_timing``: in double support it moves the
  coming lift-off and touchdown together (a positive value holds the double support
  longer); in single support it moves the touchdown (ends the swing earlier or later). A
  touchdown is never moved to less than ``min_swing_left`` ahead, and within that time of
  its landing a step is no longer changed (the swing foot is committed).
- **Rebuilds**: when the commanded touchdown differs from the plan's by more than
  ``tolerance`` (or by a tick), the plan ahead is rebuilt from the next tick
  (``envs/online_plan.py``), at most once every ``replan_interval`` ticks (a policy's noisy
  command would otherwise rebuild every tick). Later steps move with the adjusted one.

The controller runs the channel after each tick's actuation (``envs/controller.py``), so
a command decided on tick ``i``'s observation shapes the plan from tick ``i + 1`` on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from envs.gait import _TIME_EPS, PlanSample, WalkingPlan
from envs.online_plan import StepSchedule, rebuild, with_touchdown
from estimation.config import Config

FloatArray = NDArray[np.float64]


class StepConfig(Config):
    """Bounds of the step and CoM channels (``configs/corrector.yaml``, section ``step``)."""

    max_shift_x: float = Field(default=0.08, gt=0.0, le=0.3, description="m, touchdown Δx bound")
    max_shift_y: float = Field(default=0.08, gt=0.0, le=0.3, description="m, touchdown Δy bound")
    max_timing: float = Field(default=0.1, gt=0.0, le=0.3, description="s, touchdown Δt bound")
    min_width: float = Field(
        default=0.14, gt=0.0, description="m, least lateral sole-centre distance at touchdown"
    )
    min_swing_left: float = Field(
        default=0.08, gt=0.0, description="s, a touchdown nearer than this is committed"
    )
    tolerance: float = Field(
        default=0.002, gt=0.0, description="m, a smaller change of a foothold is no rebuild"
    )
    replan_interval: int = Field(default=5, ge=1, description="ticks, least between rebuilds")
    max_com_shift: float = Field(
        default=0.03, gt=0.0, le=0.1, description="m, bound of the CoM reference offset (Δx, Δy)"
    )

    @property
    def step_scale(self) -> FloatArray:
        """(3,) one unit of a step action: m, m, s."""
        return np.array([self.max_shift_x, self.max_shift_y, self.max_timing])


@dataclass(frozen=True)
class StepState:
    """The step channel as the controller knows it at a tick (estimators and plan only).

    ``dcm_error`` (2,) m: the DCM error estimate the capture-point stepper reads (robot
    minus plan about the stance sole, ``correction.capture_point``); ``analytic_shift``
    (2,) m: the stepper's shift of the next touchdown (zeros without a stepper);
    ``adjustment`` (3,): the next touchdown's (Δx m, Δy m, Δt s) from its reference so far
    (:meth:`OnlinePlan.adjustment`); ``time_to_touchdown`` s (nan after the last step).
    """

    dcm_error: FloatArray
    analytic_shift: FloatArray
    adjustment: FloatArray
    time_to_touchdown: float


class OnlinePlan:
    """The plan the controller walks, and the step commands that rebuild it (module doc)."""

    def __init__(self, nominal: WalkingPlan, cfg: StepConfig) -> None:
        self.nominal = nominal
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        self.plan = self.nominal
        self.schedule = StepSchedule.of(self.nominal)
        self.rebuilds = 0
        self._adjusted: set[int] = set()
        self._last_rebuild = -(10**9)
        self._step = -1  # the step whose reference is held
        self._reference_plan = self.nominal
        self._reference: tuple[FloatArray, float, float] | None = None

    @property
    def steps_adjusted(self) -> int:
        """Steps whose touchdown or timing a command changed."""
        return len(self._adjusted)

    def next_step(self, tick: int) -> int | None:
        """The step whose touchdown comes next after tick ``tick`` (None after the last)."""
        t = tick * self.plan.dt
        later = np.flatnonzero(self.schedule.t_land > t + _TIME_EPS)
        return int(later[0]) if later.size else None

    def reference_sample(self, tick: int) -> PlanSample:
        """Tick ``tick`` of the plan as it stood when the next step became next: what a
        stepper compares the robot with (the rebuilt plan already follows its command)."""
        self._hold_reference(tick)
        plan = self._reference_plan
        return plan.sample(min(tick, len(plan) - 1))

    def time_to_touchdown(self, tick: int) -> float:
        """s from tick ``tick`` to the next touchdown (nan after the last)."""
        step = self.next_step(tick)
        if step is None:
            return math.nan
        return float(self.schedule.t_land[step]) - tick * self.plan.dt

    def adjustment(self, tick: int) -> FloatArray:
        """(3,) how the next touchdown after tick ``tick`` now differs from its reference:
        (Δx m, Δy m, Δt s), what the commands so far have made of it (zeros after the last)."""
        step = self._hold_reference(tick)
        if step is None or self._reference is None:
            return np.zeros(3)
        ref_pos, _, ref_land = self._reference
        moved = self.schedule.footholds[step][:2] - ref_pos[:2]
        return np.array([moved[0], moved[1], float(self.schedule.t_land[step]) - ref_land])

    def command(self, tick: int, shift: FloatArray) -> bool:
        """Ask for the next touchdown moved by ``shift`` = (Δx m, Δy m, Δt s) from its
        reference, after tick ``tick`` has been played; True if the plan was rebuilt."""
        step = self._hold_reference(tick)
        if step is None or self._reference is None:
            return False
        cfg, schedule, dt = self.cfg, self.schedule, self.plan.dt
        t_now = tick * dt
        if schedule.t_land[step] - t_now < cfg.min_swing_left - _TIME_EPS:
            return False  # committed
        ref_pos, ref_lift, ref_land = self._reference
        dx = min(max(float(shift[0]), -cfg.max_shift_x), cfg.max_shift_x)
        dy = min(max(float(shift[1]), -cfg.max_shift_y), cfg.max_shift_y)
        delay = round(min(max(float(shift[2]), -cfg.max_timing), cfg.max_timing) / dt) * dt
        foothold = ref_pos + np.array([dx, dy, 0.0])
        side = int(schedule.swing_side[step])
        other = schedule.side_position_before(step, 1 - side)
        if side == 0:  # left foot: +y of the other
            foothold[1] = max(foothold[1], other[1] + cfg.min_width)
        else:
            foothold[1] = min(foothold[1], other[1] - cfg.min_width)
        lifted = schedule.t_lift[step] <= t_now + _TIME_EPS
        earliest = t_now + cfg.min_swing_left
        if lifted:
            t_lift = float(schedule.t_lift[step])
            t_land = max(ref_land + delay, math.ceil(earliest / dt - _TIME_EPS) * dt)
        else:
            t_lift = max(ref_lift + delay, t_now + dt)
            t_land = t_lift + (ref_land - ref_lift)
        moved = float(np.max(np.abs(foothold - schedule.footholds[step])))
        retimed = abs(t_land - schedule.t_land[step]) > dt / 2 or (
            abs(t_lift - schedule.t_lift[step]) > dt / 2
        )
        if moved <= cfg.tolerance and not retimed:
            return False
        if tick - self._last_rebuild < cfg.replan_interval or tick + 1 >= len(self.plan):
            return False
        self.schedule = with_touchdown(schedule, step, foothold, t_lift, t_land)
        self.plan = rebuild(self.plan, tick + 1, self.schedule)
        self.rebuilds += 1
        self._last_rebuild = tick
        self._adjusted.add(step)
        return True

    def _hold_reference(self, tick: int) -> int | None:
        """The next step after ``tick``; its reference taken when it first became next."""
        step = self.next_step(tick)
        if step is not None and step != self._step:
            self._step = step
            self._reference_plan = self.plan
            schedule = self.schedule
            self._reference = (
                schedule.footholds[step].copy(),
                float(schedule.t_lift[step]),
                float(schedule.t_land[step]),
            )
        return step
