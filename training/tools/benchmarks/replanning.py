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
from training.tools.benchmarks.timing import physics_timed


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
    span = min(len(steady.plan), ticks) if ticks is not None else len(steady.plan)
    ticked = {"steady": 0.0, "stepping": 0.0}  # s
    with physics_timed(steady) as steady_physics, physics_timed(stepping) as stepping_physics:
        tick = _walk_both(steady, stepping, span, ticked)
    physics = {"steady": steady_physics[0], "stepping": stepping_physics[0]}
    out: dict[str, Any] = {"ticks": tick, "rebuilds": stepping.online.rebuilds,
                           "steps_adjusted": stepping.online.steps_adjusted}  # fmt: skip
    for name, tick_s in ticked.items():
        out[f"{name}_tick_us"] = 1e6 * tick_s / max(tick, 1)
        out[f"{name}_overhead"] = (tick_s - physics[name]) / physics[name]
    out["rebuild_share_of_tick"] = (ticked["stepping"] - ticked["steady"]) / ticked["stepping"]
    return out


def _walk_both(
    steady: Controller, stepping: Controller, span: int, ticked: dict[str, float]
) -> int:
    """Tick both walks in lockstep (module docstring, 2), each tick's time into ``ticked``;
    the ticks walked."""
    zero_foot = np.zeros((2, 6))
    clock = time.perf_counter
    tick = 0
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
            ticked[name] += clock() - start
    return tick


def measure_replan(run: RunConfig, *, seed: int, repetitions: int, ticks: int | None) -> dict:
    """Both figures of the module docstring, one JSON-ready dictionary."""
    controller, _, _ = build_controller(run, "hybrid", seed)
    return {
        **rebuild_cost(controller, repetitions),
        **walk_with_rebuilds(run, seed, ticks),
    }
