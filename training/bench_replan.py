"""``biped bench sim``'s online-plan figures: what a rebuild of the plan costs (issue 21).

Measured side by side in one run (``time.perf_counter``, the median of repetitions):

1. **a rebuild** (``envs.online_plan.rebuild``): the plan ahead rebuilt from mid-swing of
   every step in turn, its touchdown moved 2 cm sideways; µs per rebuild (the earlier the
   step, the more plan there is ahead to rebuild);
2. **a walk that rebuilds at every step**: a hybrid with the step group whose step action
   moves every touchdown (the command alternates ±1 cm, so each swing rebuilds at least
   once), against the same walk at a = 0 (no rebuild, which is the paper's walk), the two
   interleaved tick for tick over the same span of the walk; the tick's overhead
   ``(tick − physics) / physics`` of each, its physics timed on the same ticks.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from envs.controller import Controller
from envs.episode import RunConfig, build_controller
from envs.online_plan import StepSchedule, rebuild, with_touchdown


def rebuild_cost(controller: Controller, repetitions: int) -> dict[str, float]:
    """µs per rebuild from mid-swing of each step (module docstring, 1)."""
    plan = controller.program.plan
    schedule = StepSchedule.of(plan)
    cases = []
    for step in range(len(plan.footsteps) - 1):
        swing = np.flatnonzero((plan.step_index == step) & np.isfinite(plan.swing_phase))
        moved = with_touchdown(
            schedule, step, schedule.footholds[step] + (0.0, 0.02, 0.0),
            float(schedule.t_lift[step]), float(schedule.t_land[step]),
        )  # fmt: skip
        cases.append((int(swing[len(swing) // 2]), moved))
    per_rebuild = []
    for repetition in range(repetitions + 1):
        start = time.perf_counter()
        for tick, moved in cases:
            rebuild(plan, tick, moved)
        if repetition:  # the first is the warm-up
            per_rebuild.append((time.perf_counter() - start) / len(cases))
    first = time.perf_counter()
    rebuild(plan, cases[0][0], cases[0][1])
    return {
        "rebuild_us": 1e6 * statistics.median(per_rebuild),
        "first_step_rebuild_us": 1e6 * (time.perf_counter() - first),
        "plan_ticks": float(len(plan)),
    }


def walk_with_rebuilds(run: RunConfig, seed: int, ticks: int | None) -> dict[str, Any]:
    """The tick's overhead with a rebuild at every step against none (module docstring, 2)."""
    steady, _, _ = build_controller(run, "hybrid", seed)
    stepping, _, _ = build_controller(run, "hybrid", seed)
    zero_foot = np.zeros((2, 6))
    span = min(len(steady.plan), ticks) if ticks is not None else len(steady.plan)
    totals = {"steady": [0.0, 0.0], "stepping": [0.0, 0.0]}  # [tick s, physics s]
    for name, controller in (("steady", steady), ("stepping", stepping)):
        _time_physics(controller, totals[name])
    clock = time.perf_counter
    for tick in range(span):
        if steady.fell or stepping.fell or tick >= len(stepping.plan) - 1:
            break
        sign = 1.0 if (stepping.online.next_step(tick) or 0) % 2 else -1.0
        for name, controller, step in (
            ("steady", steady, np.zeros(3)),
            ("stepping", stepping, np.array([0.0, sign * 0.125, 0.0])),
        ):
            start = clock()
            controller.tick(action=zero_foot, step_action=step)
            totals[name][0] += clock() - start
    out: dict[str, Any] = {"ticks": tick, "rebuilds": stepping.online.rebuilds,
                           "steps_adjusted": stepping.online.steps_adjusted}  # fmt: skip
    for name, (tick_s, physics_s) in totals.items():
        out[f"{name}_tick_us"] = 1e6 * tick_s / max(tick, 1)
        out[f"{name}_overhead"] = (tick_s - physics_s) / physics_s
    out["rebuild_share_of_tick"] = (totals["stepping"][0] - totals["steady"][0]) / totals[
        "stepping"
    ][0]
    return out


def _time_physics(controller: Controller, total: list[float]) -> None:
    """Accumulate ``PhysicsStage.step``'s seconds into ``total[1]`` (this instance only)."""
    physics = controller.physics
    step = physics.step
    clock = time.perf_counter

    def timed() -> None:
        start = clock()
        step()
        total[1] += clock() - start

    physics.step = timed  # type: ignore[method-assign]


def measure_replan(run: RunConfig, *, seed: int, repetitions: int, ticks: int | None) -> dict:
    """Both figures of the module docstring, one JSON-ready dictionary."""
    controller, _, _ = build_controller(run, "hybrid", seed)
    return {
        **rebuild_cost(controller, repetitions),
        **walk_with_rebuilds(run, seed, ticks),
    }
