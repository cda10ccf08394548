"""One graded episode of the walking loop: build the (disturbed) robot, walk, grade on truth.

Every command that walks — ``biped walk``, ``biped evaluate``, the demo (and, next, the
Gymnasium env's evaluation) — goes through :func:`build_controller` and :func:`run_episode`,
so a figure printed by one means the same as the figure printed by another.

The run's configuration (:class:`RunConfig`) is read fresh from ``configs/`` (or any
directory with the same files): ``robot.yaml``, ``gait.yaml``, ``sensors.yaml`` (section
``errors``), ``estimation.yaml`` (``fts``, ``imu``, ``attitude``) and ``corrector.yaml``
(``foot_stiffness``, ``lmn``, ``attitude``, ``kajita``). A missing file means the embedded
defaults for that concern.

Grading (truth, never an observation):

- walk figures: steps completed, fall and its time, distance and mean speed of the CoM, torso
  tilt RMS and max (:class:`EpisodeReport`);
- estimator errors: R_n's tilt error against the true torso orientation, and the foot sensor
  force error against the true ground-on-foot force (% of body weight), both compared at
  the instant the sensors sampled;
- the paper's double-support quality figures (:class:`envs.metrics.QualityMeter`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import robot
from envs.controller import Controller, TickResult
from envs.correction_stage import CorrectionConfig, Mode
from envs.disturbances import Disturbance, apply_robot_overrides
from envs.gait import GaitConfig, PlanSample
from envs.metrics import QualityMeter
from envs.scenarios import Scenario, build_disturbance
from envs.sensing import Estimates, SensingConfig
from envs.truth import TruthRecord
from estimation.checks import positive
from estimation.config import ConfigError, ConfigT, read_yaml_mapping
from estimation.rotations import heading_of, tilt_between

FloatArray = NDArray[np.float64]
CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
# a policy sees only what the controller observes: the plan sample, the estimates, the analytic ΔS
Policy = Callable[[PlanSample, Estimates, FloatArray], FloatArray]
_UP = np.eye(3)
_NO_WRENCHES = np.zeros((2, 6))
_NO_WRENCHES.setflags(write=False)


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


def build_controller(
    run: RunConfig,
    mode: Mode,
    seed: int,
    scenario: Scenario | None = None,
) -> tuple[Controller, mujoco.MjData, np.random.Generator]:
    """The robot of this episode (disturbances compiled in) and its controller, reset.

    The controller works on the nominal robot configuration and model (plan, IK, CoM
    mapping, servo feed-forward): it does not know the disturbance. One generator seeded
    with ``seed`` draws everything, in a fixed order: the disturbance, the model edits, the
    reset noise, the sensor errors, the disturbance's schedule.
    """
    rng = np.random.default_rng(seed)
    nominal = robot.load_model(run.robot)
    disturbance: Disturbance | None = None
    model = nominal
    if scenario is not None and scenario.families:
        disturbance = build_disturbance(scenario, rng)
        disturbed_cfg = apply_robot_overrides(run.robot, disturbance.robot_overrides())
        spec = robot.build_spec(disturbed_cfg)
        disturbance.apply_to_spec(spec, rng)
        model = spec.compile()
    controller = Controller(
        model,
        run.robot,
        run.gait,
        internal_model=nominal,
        sensing=run.sensing,
        mode=mode,
        correction=run.correction,
        disturbance=disturbance,
    )
    data = mujoco.MjData(model)
    controller.reset(data, rng)
    return controller, data, rng


@dataclass(frozen=True)
class EpisodeReport:
    """Truth-graded figures of one episode (module docstring)."""

    mode: str
    scenario: str
    seed: int
    steps_completed: int
    steps_planned: int
    fell: bool
    fall_time: float  # s of plan time, nan if it did not fall
    distance: float  # m, CoM forward displacement from the start to the end
    mean_speed: float  # m/s, CoM forward displacement over the stepping phase / its duration
    tilt_rms_deg: float
    tilt_max_deg: float
    heading_deg: float
    attitude_error_rms_deg: float  # R_n tilt error
    attitude_error_max_deg: float
    foot_force_error_rms_pct: float  # |F_est - F_true| RMS, % of body weight
    foot_moment_error_rms: float  # |M_est - M_true| RMS about the sensor centre, N·m
    quality: dict[str, float]
    phases: list[dict[str, float]]  # the quality figures of each double-support phase
    ticks: int
    wall_time: float
    description: str

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Grader:
    """Accumulates an episode's truth-graded figures tick by tick."""

    def __init__(self, controller: Controller, start: TruthRecord) -> None:
        self.controller = controller
        self.weight = controller.mass * 9.81
        model, ids = controller.model, controller.ids
        self._sensor_offset = robot.sensor_offsets(model, ids)
        self.quality = QualityMeter()
        # what later ticks need of the truth, not the records (a held record has its
        # contact wrenches computed before the next step, :class:`envs.truth.TruthRecord`)
        self.previous_torso_rot = start.torso_rot
        self.previous_fts_wrench = start.fts_wrench
        self.start_com_x = float(start.com[0])
        self.com_x: list[float] = []
        self.tilts: list[float] = []
        self.attitude_errors: list[float] = []
        self.force_errors: list[float] = []
        self.moment_errors: list[float] = []

    def _world_wrenches(self, truth: TruthRecord) -> FloatArray:
        """True ground-on-foot wrenches, world axes, about each sole centre."""
        out = np.empty((2, 6))
        for j in range(2):
            rot = truth.foot_rot[j]
            force = rot @ truth.contact_wrench[j, :3]
            moment = rot @ truth.contact_wrench[j, 3:]
            out[j, :3] = force
            out[j, 3:] = moment + np.cross(rot @ self._sensor_offset[j], force)
        return out

    def add(self, result: TickResult) -> None:
        truth, est = result.truth, result.estimates
        # the estimates were made from the sensors sampled at the end of the previous tick
        self.attitude_errors.append(tilt_between(est.attitude.rotation, self.previous_torso_rot))
        errors = [est.feet[j].wrench - self.previous_fts_wrench[j] for j in range(2)]
        self.force_errors.append(float(np.mean([e[:3] @ e[:3] for e in errors])))
        self.moment_errors.append(float(np.mean([e[3:] @ e[3:] for e in errors])))
        self.previous_torso_rot, self.previous_fts_wrench = truth.torso_rot, truth.fts_wrench
        self.com_x.append(float(truth.com[0]))
        self.tilts.append(tilt_between(truth.torso_rot, _UP))
        sample = result.sample
        disturbance = self.controller.disturbance
        normals = np.array(
            [disturbance.ground_normal(*truth.foot_pos[j, :2]) for j in range(2)], dtype=float
        )
        # the meter reads the wrenches only in double support (an old foot): outside it,
        # skip the contact solver's decoding (zeros stand in, unread)
        wrenches = _NO_WRENCHES if sample.old_foot is None else self._world_wrenches(truth)
        self.quality.update(
            sample.old_foot,
            sample.step_index,
            np.asarray(sample.normal_force_pred),
            wrenches,
            truth.foot_pos,
            truth.foot_rot,
            normals,
        )

    def report(
        self, mode: str, scenario: str, seed: int, fall_time: float, wall: float
    ) -> EpisodeReport:
        controller = self.controller
        plan = controller.plan
        ticks = len(self.com_x)
        swinging = np.asarray(~np.all(plan.contact, axis=1), dtype=bool)
        first_swing = int(np.argmax(swinging))
        last_swing = len(plan) - 1 - int(np.argmax(swinging[::-1]))
        end = ticks - 1
        stepping_end = min(last_swing, end)
        duration = (stepping_end - first_swing) * plan.dt
        speed = (
            (self.com_x[stepping_end] - self.com_x[first_swing]) / duration
            if duration > 0 and end >= first_swing
            else 0.0
        )
        tilt = np.degrees(np.asarray(self.tilts))
        attitude = np.degrees(np.asarray(self.attitude_errors))
        return EpisodeReport(
            mode=mode,
            scenario=scenario,
            seed=seed,
            steps_completed=controller.steps_completed,
            steps_planned=controller.gait_cfg.n_steps,
            fell=controller.fell,
            fall_time=fall_time,
            distance=float(self.com_x[end] - self.start_com_x),
            mean_speed=float(speed),
            tilt_rms_deg=float(np.sqrt(np.mean(tilt**2))),
            tilt_max_deg=float(tilt.max()),
            heading_deg=float(np.degrees(heading_of(self.previous_torso_rot))),
            attitude_error_rms_deg=float(np.sqrt(np.mean(attitude**2))),
            attitude_error_max_deg=float(attitude.max()),
            foot_force_error_rms_pct=float(
                100.0 * np.sqrt(np.mean(self.force_errors)) / self.weight
            ),
            foot_moment_error_rms=float(np.sqrt(np.mean(self.moment_errors))),
            quality=self.quality.summary(),
            phases=[asdict(phase) for phase in self.quality.phases],
            ticks=ticks,
            wall_time=wall,
            description=controller.disturbance.describe(),
        )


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
    ``on_tick`` sees every tick (video frames).
    """
    if seconds is not None:
        positive(seconds, "seconds")
    controller, _, _ = build_controller(run, mode, seed, scenario)
    if controller.correction.needs_action and policy is None:
        raise ValueError(f"mode {mode!r} needs a policy")
    plan = controller.plan
    ticks = len(plan) if seconds is None else min(len(plan), max(1, round(seconds / plan.dt)))
    grader = _Grader(controller, controller.truth())
    fall_time = math.nan
    wall = time.perf_counter()
    for _ in range(ticks):
        action = policy(*controller.observe()) if policy is not None else None
        result = controller.tick(action=action)
        grader.add(result)
        if on_tick is not None:
            on_tick(controller, result)
        if result.fell and math.isnan(fall_time):
            fall_time = result.sample.t
            if stop_on_fall:
                break
        del result  # held through the next tick, its truth's contact wrenches would be computed
    wall = time.perf_counter() - wall
    name = scenario.name if scenario is not None else "flat"
    return grader.report(mode, name, seed, fall_time, wall)
