"""One graded episode of the walking loop: build the (disturbed) robot, walk, grade on truth.

Every command that walks — ``biped walk``, ``biped evaluate``, the demo (and, next, the
Gymnasium env's evaluation) — goes through :func:`build_controller` and :func:`run_episode`,
so a figure printed by one means the same as the figure printed by another.

The run's configuration (:class:`RunConfig`) is read fresh from ``configs/`` (or any
directory with the same files): ``robot.yaml``, ``gait.yaml``, ``sensors.yaml`` (section
``errors``), ``estimation.yaml`` (``fts``, ``imu``, ``attitude``) and ``corrector.yaml``
(``foot_stiffness``, ``lmn``, ``attitude``, ``kajita``). A missing file means the embedded
defaults for that concern.

Grading (truth, never an observation) is ``envs/grading.py``'s, shared with the env: steps
taken and steps on plan, fall and its time, distance and mean speed of the CoM, torso tilt,
the estimators' errors against truth, and the paper's double-support quality figures
(:class:`envs.grading.EpisodeReport`).

A simulation that diverges (MuJoCo flags a bad ``qpos``, ``qvel`` or ``qacc`` and resets the
state: ``envs.physics.PhysicsStage.diverged``) ends the episode at that tick, without an
exception: the report covers the ticks before it and says ``physics_diverged`` (an outcome of
its own, neither a fall nor a standing walk; ``biped evaluate`` counts it apart).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import robot
from envs.controller import Controller, TickResult, WalkProgram
from envs.correction_stage import CorrectionConfig, Mode
from envs.disturbances import Disturbance, apply_robot_overrides
from envs.gait import GaitConfig, PlanSample
from envs.grading import EpisodeGrader, EpisodeReport, planned_touchdowns
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, build_disturbance
from envs.sensing import Estimates, SensingConfig
from estimation.checks import positive
from estimation.config import ConfigError, ConfigT, read_yaml_mapping

FloatArray = NDArray[np.float64]
# a policy sees only what the controller observes: the plan sample, the estimates, the analytic ΔS
Policy = Callable[[PlanSample, Estimates, FloatArray], FloatArray]
__all__ = ["CONFIG_DIR", "EpisodeReport", "Policy", "RunConfig", "build_controller", "run_episode"]


def _whole(cls: type[ConfigT], path: Path) -> ConfigT:
    return cls.from_yaml(path) if path.exists() else cls()


def _sections(path: Path, known: tuple[str, ...]) -> dict[str, Any]:
    """The top-level sections of a sectioned file; an unknown (misspelt) one is an error."""
    if not path.exists():
        return {}
    data = read_yaml_mapping(path)
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{path}: unknown section(s) {unknown}; known: {list(known)}")
    return data


@dataclass(frozen=True)
class RunConfig:
    """Every concern's configuration for one run (saved with the run's outputs)."""

    robot: robot.RobotConfig = field(default_factory=robot.RobotConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    correction: CorrectionConfig = field(default_factory=CorrectionConfig)

    @classmethod
    def load(cls, config_dir: str | Path = CONFIG_DIR, ideal_sensors: bool = False) -> RunConfig:
        """Read the YAML files of ``config_dir`` (missing file: embedded defaults)."""
        d = Path(config_dir)
        if not d.is_dir():
            raise FileNotFoundError(f"config directory not found: {d}")
        sensing = SensingConfig.from_mapping(
            {
                "ideal": ideal_sensors,
                **_sections(d / "estimation.yaml", ("fts", "imu", "attitude")),
                **_sections(d / "sensors.yaml", ("errors",)),
            },
            source=f"{d / 'estimation.yaml'} + {d / 'sensors.yaml'}",
        )
        corrector_file = d / "corrector.yaml"
        correction = CorrectionConfig.from_mapping(
            _sections(corrector_file, tuple(CorrectionConfig.model_fields)),
            source=str(corrector_file),
        )
        return cls(
            robot=_whole(robot.RobotConfig, d / "robot.yaml"),
            gait=_whole(GaitConfig, d / "gait.yaml"),
            sensing=sensing,
            correction=correction,
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot.to_dict(),
            "gait": self.gait.to_dict(),
            "sensing": self.sensing.to_dict(),
            "correction": self.correction.to_dict(),
        }


def walk_program(run: RunConfig) -> WalkProgram:
    """The :class:`envs.controller.WalkProgram` of ``run``'s robot and walk, built once.

    Programs hold no episode state, so one per (robot, gait) configuration serves every
    episode of a process (``biped evaluate``'s workers, the env's resets).
    """
    key = json.dumps({"robot": run.robot.to_dict(), "gait": run.gait.to_dict()}, sort_keys=True)
    program = _PROGRAMS.get(key)
    if program is None:
        if len(_PROGRAMS) >= _PROGRAMS_KEPT:
            _PROGRAMS.pop(next(iter(_PROGRAMS)))
        program = _PROGRAMS[key] = WalkProgram.build(run.robot, run.gait)
    return program


_PROGRAMS: dict[str, WalkProgram] = {}
_PROGRAMS_KEPT = 4


def build_controller(
    run: RunConfig,
    mode: Mode,
    seed: int,
    scenario: Scenario | None = None,
) -> tuple[Controller, mujoco.MjData, np.random.Generator]:
    """The robot of this episode (disturbances compiled in) and its controller, reset.

    The controller works on the nominal robot configuration and model (plan, IK, CoM
    mapping, servo feed-forward: :func:`walk_program`): it does not know the disturbance.
    One generator seeded with ``seed`` draws everything, in a fixed order: the disturbance,
    the model edits, the reset noise, the sensor errors, the disturbance's schedule.
    """
    rng = np.random.default_rng(seed)
    program = walk_program(run)
    disturbance: Disturbance | None = None
    model = program.internal_model
    if scenario is not None and scenario.families:
        disturbance = build_disturbance(scenario, rng)
        disturbed_cfg = apply_robot_overrides(run.robot, disturbance.robot_overrides())
        spec = robot.build_spec(disturbed_cfg)
        disturbance.apply_to_spec(spec, rng)
        model = spec.compile()
    controller = Controller(
        model,
        program,
        sensing=run.sensing,
        mode=mode,
        correction=run.correction,
        disturbance=disturbance,
    )
    data = mujoco.MjData(model)
    controller.reset(data, rng)
    return controller, data, rng


def episode_grader(controller: Controller) -> EpisodeGrader:
    """The :class:`envs.grading.EpisodeGrader` of a controller just reset."""
    return EpisodeGrader(
        plan=controller.plan,
        body_weight=controller.mass * 9.81,
        sensor_offset=robot.sensor_offsets(controller.model, controller.ids),
        ground_normal=controller.disturbance.ground_normal,
        start=controller.truth(),
    )


def planned_within(controller: Controller, ticks: int) -> int:
    """The steps the controller's plan has within its first ``ticks`` ticks, as its walk
    grader grades them (:func:`envs.grading.planned_touchdowns`): ``n_steps`` for the
    whole plan, fewer for a walk shortened by ``seconds``."""
    return planned_touchdowns(controller.plan.contact, ticks, controller.walk_grader.check_ticks)


def run_episode(
    run: RunConfig,
    mode: Mode,
    seed: int,
    scenario: Scenario | None = None,
    *,
    seconds: float | None = None,
    policy: Policy | None = None,
    stop_on_fall: bool = True,
    on_tick: Callable[[Controller, TickResult], None] | None = None,
) -> EpisodeReport:
    """Walk one seeded episode in ``mode`` (the whole plan, or ``seconds`` of it) and grade it.

    ``policy`` gives the action of the ``learned``/``hybrid`` modes from what the controller
    observes (``controller.observe()``: plan sample, estimates, analytic ΔS — never truth);
    ``on_tick`` sees every graded tick (video frames). A tick in which the simulation
    diverged ends the walk ungraded (module docstring), whatever ``stop_on_fall`` says.
    """
    if seconds is not None:
        positive(seconds, "seconds")
    controller, _, _ = build_controller(run, mode, seed, scenario)
    if controller.correction.needs_action and policy is None:
        raise ValueError(f"mode {mode!r} needs a policy")
    limit = None if seconds is None else max(1, round(seconds / controller.plan.dt))
    grader = episode_grader(controller)
    fall_time = math.nan
    diverged = False
    wall = time.perf_counter()
    ticks = 0
    # the plan's length is the walk's, and a step command can rebuild it longer or shorter
    while ticks < len(controller.plan) and (limit is None or ticks < limit):
        action = policy(*controller.observe()) if policy is not None else None
        result = controller.tick(action=action)
        ticks += 1
        if result.physics_diverged:  # its truth is not the robot's: not graded
            diverged = True
            break
        grader.add(result.sample, result.estimates, result.truth)
        if on_tick is not None:
            on_tick(controller, result)
        if result.fell and math.isnan(fall_time):
            fall_time = result.sample.t
            if stop_on_fall:
                break
    return grader.report(
        mode=mode,
        scenario=scenario.name if scenario is not None else "flat",
        seed=seed,
        walk=controller.walk_grader,
        steps_planned=planned_within(
            controller, len(controller.plan) if limit is None else min(limit, len(controller.plan))
        ),
        fall_time=fall_time,
        wall_time=time.perf_counter() - wall,
        description=controller.disturbance.describe(),
        physics_diverged=diverged,
        plan=controller.plan,
        steps_adjusted=controller.online.steps_adjusted,
    )
