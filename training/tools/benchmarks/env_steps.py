"""``biped bench env``: what the Gymnasium env costs beside the bare controller and the physics.

One run measures, side by side (``time.perf_counter``, warm-up first, medians of
interleaved repetitions), on the same nominal model and seed:

1. the physics limit (``bench sim``'s replay of a walk segment: ``mj_step`` alone);
2. the bare controller tick in ``hybrid`` mode with seeded random actions
   (``Controller.tick(action=...)``, no grading beyond the loop's own);
3. ``BipedWalkEnv.step`` in ``hybrid`` mode with the same actions (observation, reward terms,
   episode grading);
4. the reset: ``BipedWalkEnv.reset`` (model build or compile, settle, sensor calibration) on
   flat ground and on draws of the training distribution, and its share of a full-length
   episode ``reset / (reset + ticks · step)``; and the reset of a training draw whose episode
   ``prepare_next_episode()`` built beforehand (untimed), as ``BatchedSubprocVecEnv``'s
   workers build it while the learner updates: what is left of the reset on the rollout's
   path when the build is done in idle time (``reset_prepared_s``,
   ``reset_share_prepared``). The goal is judged on the inline resets: the build still
   costs its CPU, and an env without idle time (one process, evaluation) pays it inline.

Goals (issue "The Gymnasium environment"): the env adds ≤ 10 % to the bare tick; reset ≤ 5 %
of an episode's wall time.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from envs.episode import RunConfig, build_controller
from envs.walk_env import BipedWalkEnv

ENV_OVERHEAD_GOAL = 0.10
RESET_SHARE_GOAL = 0.05


def _walk_in_ticks(env: BipedWalkEnv, walk_in: bool) -> int:
    swinging = ~np.all(np.asarray(env.program.plan.contact), axis=1)
    return int(np.argmax(swinging)) + 5 if walk_in else 5


def measure(
    *, repetitions: int, ticks: int, resets: int, walk_in: bool, seed: int, physics_tick_us: float
) -> dict[str, Any]:
    """The env bench's figures (module docstring); ``physics_tick_us`` from ``bench sim``."""
    run = RunConfig.load()
    env = BipedWalkEnv(mode="hybrid", disturbances=None)
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (ticks, 12)).astype(np.float32)
    pin: dict[str, Any] = {"options": {"seed": seed}}
    tick_s: list[float] = []
    step_s: list[float] = []
    for repetition in range(repetitions + 1):  # the first is the warm-up
        controller, _, _ = build_controller(run, "hybrid", seed)
        env.reset(**pin)
        for _ in range(_walk_in_ticks(env, walk_in)):
            zero = np.zeros((2, 6))
            controller.tick(action=zero)
            env.step(zero.ravel().astype(np.float32))
        start = time.perf_counter()
        for action in actions:
            controller.tick(action=action.reshape(2, 6).astype(np.float64))
        bare = (time.perf_counter() - start) / ticks
        start = time.perf_counter()
        for action in actions:
            env.step(action)
        stepped = (time.perf_counter() - start) / ticks
        if repetition:
            tick_s.append(bare)
            step_s.append(stepped)
    tick, step = statistics.median(tick_s), statistics.median(step_s)

    flat_reset, drawn_reset = [], []
    trained = BipedWalkEnv(mode="hybrid")
    trained.reset(seed=seed)  # warm-up: the program and the distribution are built once
    for k in range(resets):
        start = time.perf_counter()
        env.reset(options={"seed": seed + k})
        flat_reset.append(time.perf_counter() - start)
        start = time.perf_counter()
        trained.reset()
        drawn_reset.append(time.perf_counter() - start)
    prepared_reset = []
    for _ in range(resets):
        trained.prepare_next_episode()
        if not trained.next_episode_prepared:  # pragma: no cover - BipedWalkEnv's contract
            raise RuntimeError("prepare_next_episode() left the next episode unbuilt")
        start = time.perf_counter()
        trained.reset()
        prepared_reset.append(time.perf_counter() - start)
    episode_ticks = len(env.program.plan)

    def share(reset_s: float) -> float:
        return reset_s / (reset_s + episode_ticks * step)

    flat, drawn = statistics.median(flat_reset), statistics.median(drawn_reset)
    prepared = statistics.median(prepared_reset)
    env.close()
    trained.close()
    return {
        "physics_tick_us": physics_tick_us,
        "controller_tick_us": 1e6 * tick,
        "env_step_us": 1e6 * step,
        "env_steps_per_s": 1.0 / step,
        "env_overhead": step / tick - 1.0,
        "env_overhead_goal_met": step / tick - 1.0 <= ENV_OVERHEAD_GOAL,
        "controller_over_physics": 1e6 * tick / physics_tick_us - 1.0,
        "episode_ticks": episode_ticks,
        "reset_flat_s": flat,
        "reset_training_s": drawn,
        "reset_share_flat": share(flat),
        "reset_share_training": share(drawn),
        "reset_share_goal_met": max(share(flat), share(drawn)) <= RESET_SHARE_GOAL,
        "reset_prepared_s": prepared,
        "reset_share_prepared": share(prepared),
    }


def report_rows(result: dict[str, Any]) -> list[dict[str, str]]:
    """The figures as (figure, value) rows for ``print_table``."""
    return [
        {"figure": "physics limit, µs a tick", "value": f"{result['physics_tick_us']:.0f}"},
        {"figure": "controller tick (hybrid), µs", "value": f"{result['controller_tick_us']:.0f}"},
        {"figure": "env step (hybrid), µs", "value": f"{result['env_step_us']:.0f}"},
        {"figure": "env steps/s", "value": f"{result['env_steps_per_s']:.0f}"},
        {
            "figure": f"env overhead on the tick (goal ≤ {ENV_OVERHEAD_GOAL:.0%})",
            "value": f"{result['env_overhead']:+.1%}",
        },
        {"figure": "reset, flat / training draw, s",
         "value": f"{result['reset_flat_s']:.3f} / {result['reset_training_s']:.3f}"},
        {
            "figure": f"reset share of a {result['episode_ticks']}-tick episode (goal ≤ "
            f"{RESET_SHARE_GOAL:.0%}), flat / training",
            "value": f"{result['reset_share_flat']:.1%} / {result['reset_share_training']:.1%}",
        },
        {"figure": "reset of a training draw built ahead (prepare_next_episode), s / share",
         "value": f"{result['reset_prepared_s']:.4f} / {result['reset_share_prepared']:.2%}"},
    ]  # fmt: skip
