"""``biped bench sim``: how fast the simulated robot runs, and where a control tick's time goes.

One run measures, side by side (``time.perf_counter``, warm-up first, the median of several
repetitions):

1. **physics limit** - the raw ``mj_step`` rate of this model while the robot walks: a
   mid-walk state (after the first lift-off) is snapshotted, the controller's actuator
   targets of the following ticks are recorded, and the physics alone is replayed from the
   snapshot with those targets (``control_substeps`` steps per tick, nothing else);
2. **the tick's cost by stage**, for the modes ``open-loop`` and ``paper``: the stages of
   ``Controller.tick`` are timed by wrapping the controller's stage methods *on the bench's
   instance only* (the production code path is untouched):

   - sensors: ``Sensing.sample_codes`` (the hardware forward models);
   - estimation: ``Sensing.estimate`` (F1-F5, I1-I8 and the frame changes);
   - correction: ``CorrectionStage.analytic`` and ``combine``;
   - plan+targets+IK: ``plan_stage``, the whole-body mapping's ``foot_targets`` and
     ``torso_target`` (the CoM fixed point, each round an IK and an ``mj_kinematics``);
   - servo feed-forward: ``WholeBodyMapping.servo_feedforward`` (``mj_rne`` + Jacobians)
     and ``PhysicsStage.actuate``;
   - physics: ``PhysicsStage.step`` (the substeps and the tick mean of the sensor vector);
   - truth+grade: ``PhysicsStage.truth`` and ``WalkGrader.update``;
   - rest: everything else in ``tick`` (disturbance hooks, result records, validation);

3. **ticks per second** (timed unwrapped), their ratio to the physics limit
   ``(ticks/s) / (mj_step/s / substeps)``, and the tick's own overhead
   ``(tick time - physics time) / physics time`` with the issue's goal: under 30 % (and the
   same ratio on the very same ticks, their physics timed alone: steadier on a busy machine);
4. **Gymnasium's Humanoid-v5** (``gymnasium.make("Humanoid-v5")``, seeded random actions)
   env steps per second as a reference, with its own physics-only rate and overhead;
5. **the online plan** (``training/tools/benchmarks/replanning.py``): µs per rebuild of the
   plan ahead, and
   the tick's overhead over a walk that rebuilds at every step against the same walk
   without a rebuild (issue 21's goal: the 30 % holds on average with rebuilds).

``--quick`` is a few-second version (the smoke test); ``--json`` prints one JSON object.
"""

from __future__ import annotations

import functools
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from rich.console import Console
from rich.table import Table

from envs import kernels
from envs.controller import Controller
from envs.correction_stage import Mode
from envs.episode import RunConfig, build_controller
from training.tools.benchmarks.replanning import measure_replan
from training.tools.benchmarks.timing import physics_timed

TARGETS = ("sim", "env", "train", "soak")
MODES: tuple[Mode, ...] = ("open-loop", "paper")
OVERHEAD_GOAL = 0.30  # the goal: the tick's own work under 30 % of its physics time
STAGES = (
    "sensors",
    "estimation",
    "correction",
    "plan+targets+IK",
    "servo feed-forward",
    "physics",
    "truth+grade",
    "rest",
)
# stage -> (object attribute path on the controller, method names)
_WRAPPED: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "sensors": (("sensing", ("sample_codes",)),),
    "estimation": (("sensing", ("estimate",)),),
    "correction": (("correction", ("analytic", "combine")),),
    "plan+targets+IK": (("", ("plan_stage",)), ("mapping", ("foot_targets", "torso_target"))),
    "servo feed-forward": (("mapping", ("servo_feedforward",)), ("physics", ("actuate",))),
    "physics": (("physics", ("step",)),),
    "truth+grade": (("physics", ("truth",)), ("walk_grader", ("update",))),
}


@dataclass(frozen=True)
class BenchSettings:
    """How much to measure (``--quick`` shrinks everything to a few seconds)."""

    repetitions: int = 5
    ticks_per_repetition: int = 150
    replay_ticks: int = 200
    humanoid_steps: int = 1000
    walk_in: bool = True  # start timing after the plan's first lift-off (mid-walk)
    seed: int = 0

    @classmethod
    def quick(cls) -> BenchSettings:
        return cls(
            repetitions=3, ticks_per_repetition=15, replay_ticks=20, humanoid_steps=100,
            walk_in=False,
        )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# stage timers (bench instance only)
# ---------------------------------------------------------------------------------------------


class StageTimers:
    """Accumulated wall time per stage of the ticks run while :meth:`installed` is active."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(STAGES, 0.0)

    def clear(self) -> None:
        self.seconds = dict.fromkeys(STAGES, 0.0)

    def _timed(self, stage: str, method: Callable[..., Any]) -> Callable[..., Any]:
        clock = time.perf_counter

        @functools.wraps(method)
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = clock()
            try:
                return method(*args, **kwargs)
            finally:
                self.seconds[stage] += clock() - start

        return timed

    @contextmanager
    def installed(self, controller: Controller) -> Iterator[None]:
        """Shadow the stage methods with timed ones on these instances, then remove them.

        Instance attributes shadow the class's methods, so ``self.sample_codes(...)`` inside
        ``Sensing.read`` and ``mapping.torso_target(...)`` inside ``tick`` find the timed ones;
        no stage calls another wrapped stage, so nothing is counted twice.
        """
        patched: list[tuple[object, str]] = []
        try:
            for stage, groups in _WRAPPED.items():
                for path, names in groups:
                    owner = getattr(controller, path) if path else controller
                    for name in names:
                        setattr(owner, name, self._timed(stage, getattr(owner, name)))
                        patched.append((owner, name))
            yield
        finally:
            for owner, name in patched:
                delattr(owner, name)


# ---------------------------------------------------------------------------------------------
# measurements
# ---------------------------------------------------------------------------------------------


def _walk_in(controller: Controller, settings: BenchSettings) -> None:
    """Tick to the plan's first lift-off (the robot walking), or a few ticks with --quick."""
    plan = controller.plan
    swinging = ~np.all(np.asarray(plan.contact), axis=1)
    ticks = int(np.argmax(swinging)) + 5 if settings.walk_in else 5
    for _ in range(ticks):
        controller.tick()


def measure_physics(settings: BenchSettings, run: RunConfig) -> dict[str, float]:
    """Raw ``mj_step`` rate replaying a walk segment's actuator targets from its start state."""
    controller, data, _ = build_controller(run, "open-loop", settings.seed)
    _walk_in(controller, settings)
    model = controller.model
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    ctrl = np.empty((settings.replay_ticks, model.nu))
    for k in range(settings.replay_ticks):
        controller.tick()
        ctrl[k] = data.ctrl
    substeps = controller.cfg.control_substeps
    replay = mujoco.MjData(model)
    per_step: list[float] = []
    for repetition in range(settings.repetitions + 1):  # the first is the warm-up
        mujoco.mj_setState(model, replay, state, spec)
        mujoco.mj_forward(model, replay)
        start = time.perf_counter()
        for k in range(settings.replay_ticks):
            replay.ctrl[:] = ctrl[k]
            for _ in range(substeps):
                mujoco.mj_step(model, replay)
        elapsed = time.perf_counter() - start
        if repetition:
            per_step.append(elapsed / (settings.replay_ticks * substeps))
    step_s = statistics.median(per_step)
    return {
        "mj_step_us": 1e6 * step_s,
        "mj_step_per_s": 1.0 / step_s,
        "substeps": float(substeps),
        "timestep_s": float(model.opt.timestep),
        "tick_limit_per_s": 1.0 / (step_s * substeps),
        "realtime_factor": float(model.opt.timestep) / step_s,
    }


def _path_context(path: str) -> AbstractContextManager[None]:
    """The compiled kernels (``envs.kernels``) on, or the readable paths."""
    return kernels.disabled() if path == "readable" else nullcontext()


def measure_mode(mode: Mode, settings: BenchSettings, run: RunConfig) -> dict[str, Any]:
    """Unwrapped tick time and the per-stage split (wrapped), interleaved per repetition.

    Where the compiled kernels (``envs.kernels``) are enabled, the readable paths are measured
    beside them in the same run: a second controller from the same seed, ticked in lockstep
    with the first inside ``kernels.disabled()`` (both paths give the same bits, so the two
    controllers walk the same states), the two alternating within every repetition. The
    readable path's figures are under ``"readable"``, and ``"speedup"`` is readable / compiled
    per stage and for the tick.

    The untimed ticks time their physics alone (one clock pair per tick), so that
    ``"overhead_same_ticks"`` is the overhead of the very ticks it divides (on a busy machine
    the load changes between the untimed and the wrapped ticks that ``"overhead"`` combines).
    """
    paths = ("compiled", "readable") if kernels.enabled() else ("readable",)
    controllers: dict[str, Controller] = {}
    for path in paths:
        with _path_context(path):
            controllers[path], _, _ = build_controller(run, mode, settings.seed)
            _walk_in(controllers[path], settings)
    timers = StageTimers()
    n = settings.ticks_per_repetition
    tick_s: dict[str, list[float]] = {path: [] for path in paths}
    wrapped_s: dict[str, list[float]] = {path: [] for path in paths}
    stage_s: dict[str, dict[str, list[float]]] = {
        path: {stage: [] for stage in STAGES} for path in paths
    }
    same_ticks: dict[str, list[float]] = {path: [] for path in paths}
    for repetition in range(settings.repetitions + 1):  # the first is the warm-up
        order = paths if repetition % 2 else paths[::-1]
        for path in order:
            controller = controllers[path]
            with _path_context(path), physics_timed(controller) as physics_s:
                start = time.perf_counter()
                for _ in range(n):
                    controller.tick()
                plain = (time.perf_counter() - start) / n
            with _path_context(path):
                timers.clear()
                with timers.installed(controller):
                    start = time.perf_counter()
                    for _ in range(n):
                        controller.tick()
                    wrapped = (time.perf_counter() - start) / n
            if not repetition:
                continue
            tick_s[path].append(plain)
            same_ticks[path].append((plain * n - physics_s[0]) / physics_s[0])
            wrapped_s[path].append(wrapped)
            timed = 0.0
            for stage in STAGES[:-1]:
                stage_s[path][stage].append(timers.seconds[stage] / n)
                timed += timers.seconds[stage] / n
            stage_s[path]["rest"].append(wrapped - timed)
    results = {
        path: _mode_result(controllers[path], tick_s[path], wrapped_s[path], stage_s[path])
        for path in paths
    }
    for path in paths:
        results[path]["overhead_same_ticks"] = statistics.median(same_ticks[path])
    result = results[paths[0]]
    result["path"] = paths[0]
    if "compiled" in results:
        readable = results["readable"]
        result["readable"] = readable
        result["speedup"] = {
            "tick": readable["tick_us"] / result["tick_us"],
            **{
                stage: readable["stages_us"][stage] / result["stages_us"][stage] for stage in STAGES
            },
        }
    return result


def _mode_result(
    controller: Controller,
    tick_s: list[float],
    wrapped_s: list[float],
    stage_s: dict[str, list[float]],
) -> dict[str, Any]:
    tick = statistics.median(tick_s)
    wrapped_tick = statistics.median(wrapped_s)
    stages_us = {stage: 1e6 * statistics.median(values) for stage, values in stage_s.items()}
    physics_us = stages_us["physics"]
    return {
        "tick_us": 1e6 * tick,
        "ticks_per_s": 1.0 / tick,
        "wrapped_tick_us": 1e6 * wrapped_tick,
        "stages_us": stages_us,
        # per-stage medians; shares of their sum (the median total is another repetition's)
        "stages_share": {stage: us / sum(stages_us.values()) for stage, us in stages_us.items()},
        "physics_us": physics_us,
        "overhead": (1e6 * tick - physics_us) / physics_us,
        "fell": controller.fell,
        "ticks_run": controller.tick_index,
    }


def measure_humanoid(settings: BenchSettings) -> dict[str, float]:
    """Gymnasium Humanoid-v5 env steps/s (seeded uniform actions), and its physics share.

    The env's physics (``_step_mujoco_simulation``: ``frame_skip`` ``mj_step`` and the
    ``mj_rnePostConstraint`` it does) is timed inside the same steps by the same kind of
    instance-only wrapper as the controller's stages.
    """
    import gymnasium as gym

    env = gym.make("Humanoid-v5")
    inner: Any = env.unwrapped
    physics_s = [0.0]
    simulate = inner._step_mujoco_simulation

    def timed_simulation(*args: Any) -> None:
        start = time.perf_counter()
        simulate(*args)
        physics_s[0] += time.perf_counter() - start

    inner._step_mujoco_simulation = timed_simulation
    try:
        env.reset(seed=settings.seed)
        space = env.action_space
        if not isinstance(space, gym.spaces.Box):
            raise TypeError(f"Humanoid-v5 action space is not a Box: {space}")
        rng = np.random.default_rng(settings.seed)
        low = np.asarray(space.low, dtype=np.float64)
        high = np.asarray(space.high, dtype=np.float64)
        actions = rng.uniform(low, high, (settings.humanoid_steps, low.size)).astype(np.float32)
        per_step: list[float] = []
        physics: list[float] = []
        for repetition in range(settings.repetitions + 1):  # the first is the warm-up
            elapsed = 0.0
            physics_s[0] = 0.0
            for action in actions:  # only env.step is timed (resets after a fall are not)
                start = time.perf_counter()
                _, _, terminated, truncated, _ = env.step(action)
                elapsed += time.perf_counter() - start
                if terminated or truncated:
                    env.reset()
            if repetition:
                per_step.append(elapsed / len(actions))
                physics.append(physics_s[0] / len(actions))
        frame_skip = int(inner.frame_skip)
    finally:
        del inner._step_mujoco_simulation
        env.close()
    step_s = statistics.median(per_step)
    physics_step_s = statistics.median(physics)
    return {
        "env_step_us": 1e6 * step_s,
        "env_steps_per_s": 1.0 / step_s,
        "frame_skip": float(frame_skip),
        "physics_us": 1e6 * physics_step_s,
        "mj_step_per_s": frame_skip / physics_step_s,
        "overhead": (step_s - physics_step_s) / physics_step_s,
    }


def bench_sim(settings: BenchSettings, run: RunConfig | None = None) -> dict[str, Any]:
    """Everything of ``biped bench sim`` as one JSON-ready dictionary."""
    run = run if run is not None else RunConfig.load()
    wall = time.perf_counter()
    physics = measure_physics(settings, run)
    modes: dict[str, Any] = {}
    for mode in MODES:
        result = measure_mode(mode, settings, run)
        for figures in (result, result.get("readable")):
            if figures is None:
                continue
            figures["ratio_to_physics_limit"] = figures["ticks_per_s"] / physics["tick_limit_per_s"]
            figures["overhead_vs_raw_physics"] = (
                figures["tick_us"] - physics["mj_step_us"] * physics["substeps"]
            ) / (physics["mj_step_us"] * physics["substeps"])
            figures["overhead_goal_met"] = bool(figures["overhead"] < OVERHEAD_GOAL)
        modes[mode] = result
    humanoid = measure_humanoid(settings)
    replan = measure_replan(
        run, seed=settings.seed, repetitions=settings.repetitions,
        ticks=None if settings.walk_in else 20 * settings.ticks_per_repetition,
    )  # fmt: skip
    replan["overhead_goal_met"] = bool(replan["stepping_overhead"] < OVERHEAD_GOAL)
    return {
        "target": "sim",
        "settings": {
            "repetitions": settings.repetitions,
            "ticks_per_repetition": settings.ticks_per_repetition,
            "replay_ticks": settings.replay_ticks,
            "humanoid_steps": settings.humanoid_steps,
            "mid_walk": settings.walk_in,
            "seed": settings.seed,
        },
        "physics": physics,
        "kernels": kernels.enabled(),
        "modes": modes,
        "humanoid_v5": humanoid,
        "replan": replan,
        "overhead_goal": OVERHEAD_GOAL,
        "overhead_goal_met": all(m["overhead_goal_met"] for m in modes.values()),
        "wall_s": time.perf_counter() - wall,
    }


# ---------------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------------


def _columns(modes: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(label, figures) of every measured path: each mode, and its readable path beside it."""
    columns: list[tuple[str, dict[str, Any]]] = []
    for mode, m in modes.items():
        if "readable" in m:
            columns += [(f"{mode} (compiled)", m), (f"{mode} (readable)", m["readable"])]
        else:
            columns.append((mode, m))
    return columns


def print_report(result: dict[str, Any], console: Console) -> None:
    physics, modes, humanoid = result["physics"], result["modes"], result["humanoid_v5"]
    substeps = int(physics["substeps"])
    rates = Table(title="biped bench sim: rates (median of repetitions)")
    rates.add_column("what")
    rates.add_column("µs each", justify="right")
    rates.add_column("per s", justify="right")
    rates.add_column("× real time", justify="right")
    rates.add_column("vs physics limit", justify="right")
    rates.add_row(
        "mj_step, this robot walking (replay)",
        f"{physics['mj_step_us']:.1f}",
        f"{physics['mj_step_per_s']:,.0f}",
        f"{physics['realtime_factor']:.1f}",
        "",
    )
    rates.add_row(
        f"physics limit, ticks ({substeps} substeps)",
        f"{1e6 / physics['tick_limit_per_s']:.0f}",
        f"{physics['tick_limit_per_s']:,.0f}",
        f"{physics['tick_limit_per_s'] * physics['timestep_s'] * substeps:.1f}",
        "1.00",
    )
    columns = _columns(modes)
    for label, m in columns:
        rates.add_row(
            f"controller tick, {label}",
            f"{m['tick_us']:.0f}",
            f"{m['ticks_per_s']:,.0f}",
            f"{m['ticks_per_s'] * physics['timestep_s'] * substeps:.1f}",
            f"{m['ratio_to_physics_limit']:.3f}",
        )
    rates.add_row(
        f"Humanoid-v5 env step (frame_skip {int(humanoid['frame_skip'])})",
        f"{humanoid['env_step_us']:.0f}",
        f"{humanoid['env_steps_per_s']:,.0f}",
        "",
        f"{1.0 / (1.0 + humanoid['overhead']):.3f}",
    )
    rates.add_row(
        "Humanoid-v5 mj_step", "", f"{humanoid['mj_step_per_s']:,.0f}", "", ""
    )  # fmt: skip
    console.print(rates)

    stages = Table(title="tick cost by stage: µs per tick (share of the tick)")
    stages.add_column("stage")
    for label, _ in columns:
        stages.add_column(label, justify="right")
    speedups = [(mode, m["speedup"]) for mode, m in modes.items() if "speedup" in m]
    for mode, _ in speedups:
        stages.add_column(f"{mode}: readable / compiled", justify="right")
    for stage in STAGES:
        stages.add_row(
            stage,
            *(
                f"{m['stages_us'][stage]:.0f} ({100 * m['stages_share'][stage]:.1f} %)"
                for _, m in columns
            ),
            *(f"{speedup[stage]:.2f}" for _, speedup in speedups),
        )
    stages.add_row(
        "total (timed)",
        *(f"{m['wrapped_tick_us']:.0f}" for _, m in columns),
        *("" for _ in speedups),
    )
    stages.add_row(
        "total (untimed)",
        *(f"{m['tick_us']:.0f}" for _, m in columns),
        *(f"{speedup['tick']:.2f}" for _, speedup in speedups),
    )
    console.print(stages)

    goal = 100 * result["overhead_goal"]
    for label, m in columns:
        verdict = "[green]holds[/]" if m["overhead_goal_met"] else "[red]fails[/]"
        console.print(
            f"{label}: overhead (tick - physics) / physics = {100 * m['overhead']:.0f} % "
            f"(on the same ticks {100 * m['overhead_same_ticks']:.0f} %, "
            f"vs raw replay physics {100 * m['overhead_vs_raw_physics']:.0f} %); "
            f"goal < {goal:.0f} %: {verdict}"
        )
    replan = result["replan"]
    verdict = "[green]holds[/]" if replan["overhead_goal_met"] else "[red]fails[/]"
    console.print(
        f"online plan: a rebuild {replan['rebuild_us'] / 1000:.2f} ms (from the first step "
        f"{replan['first_step_rebuild_us'] / 1000:.2f} ms, a plan of {replan['plan_ticks']:.0f} "
        f"ticks); a walk of {replan['ticks']} ticks with {replan['rebuilds']} rebuilds "
        f"({replan['steps_adjusted']} steps moved): overhead "
        f"{100 * replan['stepping_overhead']:.0f} % against {100 * replan['steady_overhead']:.0f} "
        f"% without (rebuilds {100 * replan['rebuild_share_of_tick']:.1f} % of its ticks' time); "
        f"goal < {goal:.0f} %: {verdict}"
    )
    console.print(
        f"Humanoid-v5 overhead (env step - physics) / physics = {100 * humanoid['overhead']:.0f} %"
        f"; bench wall time {result['wall_s']:.1f} s"
    )


# ---------------------------------------------------------------------------------------------
# command
# ---------------------------------------------------------------------------------------------


def bench_env(settings: BenchSettings) -> dict[str, Any]:
    """``biped bench env`` (``training/tools/benchmarks/env_steps.py``), with this run's
    physics limit."""
    from training.tools.benchmarks import env_steps as env_bench

    start = time.perf_counter()
    physics = measure_physics(settings, RunConfig.load())
    result = env_bench.measure(
        repetitions=settings.repetitions,
        ticks=settings.ticks_per_repetition,
        resets=max(2, settings.repetitions),
        walk_in=settings.walk_in,
        seed=settings.seed,
        physics_tick_us=1e6 / physics["tick_limit_per_s"],
    )
    return {"target": "env", **result, "wall_s": time.perf_counter() - start}
