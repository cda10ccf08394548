"""Scenario files: which disturbances act, how strongly, over how many seeded episodes.

Schema (YAML; every model forbids unknown keys, so a typo fails on load naming the field
and the file)::

    name: pushes                  # suite name
    description: "..."            # optional
    include: [flat.yaml]          # optional: other scenario files, relative to this one;
                                  # their scenarios come first, in order
    scenarios:
      - name: push_mild           # unique in the suite; lowercase letters, digits, _
        level: mild               # nominal | mild | hard | custom (for tables)
        description: "..."        # optional
        episodes: 6               # seeds first_seed, first_seed + 1, ...
        first_seed: 0
        families:                 # empty list = nominal walk
          - family: push          # one of the families below, then its parameters
            force_n: 60.0
            duration_s: 0.1

Families and their parameters (defaults in brackets; magnitudes must be ≥ 0):

- ``tiles`` (:class:`envs.terrain.TilesConfig`): ``max_tilt_deg`` [0], ``max_step_m`` [0],
  ``tile_length_m`` [0.25], ``tile_width_m`` [0.2], region ``start_x_m`` [0.3],
  ``length_m`` [4], ``width_m`` [0.8], ``y_centre_m`` [0], ``pad_m`` [1.5].
- ``heightfield`` (:class:`envs.terrain.HeightfieldConfig`): ``amplitude_m`` (required),
  ``wavelength_m`` [0.4], ``resolution_m`` [0.02], ``ramp_m`` [0.3], region as for tiles.
- ``push`` (:class:`envs.disturbances.PushConfig`): ``force_n``, ``duration_s`` (required),
  ``azimuth_deg`` [random], ``start_s`` [random in ``start_window_s`` = (2, 8)],
  ``repeat_period_s`` [none], ``body`` [torso].
- ``mass_errors`` (:class:`envs.disturbances.MassErrorsConfig`): ``added_mass_kg`` [0],
  ``com_offset_m`` [0], ``com_azimuth_deg`` [random], ``inertia_fraction`` [0],
  ``sign`` [random | plus | minus], ``body`` [torso].
- ``drive_errors`` (:class:`envs.disturbances.DriveErrorsConfig`): ``servo_lag_s`` [0],
  ``kp_scale`` [1], ``spread_fraction`` [0].
- ``landing_errors`` (:class:`envs.disturbances.LandingErrorsConfig`): ``position_m`` [0],
  ``height_m`` [0], ``tilt_deg`` [0], ``yaw_deg`` [0], ``ramp_start`` [0.5],
  ``ramp_end`` [0.95] (swing phases).

At most one terrain family (tiles or heightfield) per scenario; a family may appear more than
once otherwise (two pushes), except ``drive_errors``. Angles are in degrees in files (they are
read by people) and radians in code. Episode ``i`` of a scenario runs with
``np.random.default_rng(first_seed + i)``; scenarios that share seeds share random
directions and layouts, so mild and hard levels differ only in magnitude (common random
numbers, which makes level comparisons less noisy).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import mujoco
import numpy as np
import yaml
from pydantic import Field, model_validator

from envs import robot
from envs.disturbances import (
    CompositeDisturbance,
    Disturbance,
    DriveErrors,
    DriveErrorsConfig,
    LandingErrors,
    LandingErrorsConfig,
    MassErrors,
    MassErrorsConfig,
    PushConfig,
    Pushes,
    apply_robot_overrides,
)
from envs.gait import GaitConfig
from envs.terrain import HeightfieldConfig, HeightfieldTerrain, TilesConfig, TileTerrain
from estimation.config import Config, ConfigError

FamilyConfig = Annotated[
    TilesConfig
    | HeightfieldConfig
    | PushConfig
    | MassErrorsConfig
    | DriveErrorsConfig
    | LandingErrorsConfig,
    Field(discriminator="family"),
]
"""One family entry of a scenario, chosen by its ``family`` key."""

FAMILIES: tuple[str, ...] = (
    "tiles",
    "heightfield",
    "push",
    "mass_errors",
    "drive_errors",
    "landing_errors",
)
TERRAIN_FAMILIES = frozenset({"tiles", "heightfield"})
SINGLE_FAMILIES = TERRAIN_FAMILIES | {"drive_errors", "mass_errors"}


class Scenario(Config):
    """One disturbance setting run over ``episodes`` seeds (module docstring)."""

    name: str = Field(pattern=r"^[a-z0-9_]+$", description="unique name in the suite")
    level: Literal["nominal", "mild", "hard", "custom"] = "custom"
    description: str = ""
    episodes: int = Field(default=6, ge=1, le=10_000, description="number of seeded episodes")
    first_seed: int = Field(default=0, ge=0, description="episode i uses seed first_seed + i")
    families: list[FamilyConfig] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_families(self) -> Scenario:
        kinds: list[str] = [f.family for f in self.families]
        terrains = [k for k in kinds if k in TERRAIN_FAMILIES]
        if len(terrains) > 1:
            raise ValueError(f"families: at most one terrain family, got {terrains}")
        for kind in SINGLE_FAMILIES - TERRAIN_FAMILIES:
            if kinds.count(kind) > 1:
                raise ValueError(f"families: {kind!r} given {kinds.count(kind)} times")
        return self

    @property
    def seeds(self) -> list[int]:
        """The episode seeds, in order."""
        return [self.first_seed + i for i in range(self.episodes)]


class Suite(Config):
    """A list of scenarios, inline and/or from included scenario files."""

    name: str = Field(min_length=1)
    description: str = ""
    include: list[str] = Field(default_factory=list, description="scenario files, relative")
    scenarios: list[Scenario] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_names(self) -> Suite:
        names = [s.name for s in self.scenarios]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"scenarios: names repeated: {repeated}")
        return self

    def scenario(self, name: str) -> Scenario:
        """The scenario called ``name``; ``KeyError`` listing the known names otherwise."""
        for scenario in self.scenarios:
            if scenario.name == name:
                return scenario
        known = ", ".join(s.name for s in self.scenarios)
        raise KeyError(f"no scenario {name!r} in suite {self.name!r} (known: {known})")


def load_suite(path: str | Path) -> Suite:
    """Load a scenario file and every file it includes, as one :class:`Suite`.

    Included files' scenarios come first (in ``include`` order), then the file's own; the
    result has ``include`` emptied. Errors (:class:`ConfigError`) name the field and the file;
    an include cycle or repeated scenario names across files is an error too.
    """
    return _load(Path(path).resolve(), ())


def _load(path: Path, stack: tuple[Path, ...]) -> Suite:
    if path in stack:
        chain = " -> ".join(str(p) for p in (*stack, path))
        raise ConfigError(f"include cycle: {chain}")
    suite = Suite.from_yaml(path)
    scenarios: list[Scenario] = []
    for entry in suite.include:
        scenarios.extend(_load((path.parent / entry).resolve(), (*stack, path)).scenarios)
    scenarios.extend(suite.scenarios)
    merged = {**suite.to_dict(), "include": [], "scenarios": [s.to_dict() for s in scenarios]}
    return Suite.from_mapping(merged, source=str(path))


def _family(config: FamilyConfig, rng: np.random.Generator) -> Disturbance:
    if isinstance(config, TilesConfig):
        return TileTerrain(config)
    if isinstance(config, HeightfieldConfig):
        return HeightfieldTerrain(config)
    if isinstance(config, PushConfig):
        return Pushes(config)
    if isinstance(config, MassErrorsConfig):
        return MassErrors(config)
    if isinstance(config, DriveErrorsConfig):
        return DriveErrors(config, rng)
    return LandingErrors(config)


def build_disturbance(scenario: Scenario, rng: np.random.Generator) -> CompositeDisturbance:
    """The disturbance of one episode of ``scenario`` (nominal when it has no families).

    ``rng`` is the episode's generator (``np.random.default_rng(seed)``); each family gets a
    child stream of it. Hand the same generator to the hooks that take one
    (``apply_to_spec``, ``reset``), in the order of :mod:`envs.disturbances`.
    """
    children = rng.spawn(len(scenario.families))
    return CompositeDisturbance(
        [_family(config, child) for config, child in zip(scenario.families, children, strict=True)]
    )


def dump_suite(suite: Suite) -> str:
    """YAML text of ``suite`` (for saving the resolved scenarios beside a run's outputs)."""
    return yaml.safe_dump(suite.to_dict(), sort_keys=False)


# --------------------------------------------------------------------------------------------
# Open-loop runs: the calibration of the levels (python -m envs.scenarios).


@dataclass(frozen=True)
class OpenLoopResult:
    """One open-loop (uncorrected) walk of a scenario episode, graded on truth."""

    scenario: str
    seed: int
    fell: bool
    fall_time: float  # s of plan time, nan if it did not fall
    steps_completed: int
    steps_planned: int
    description: str


def run_open_loop_episode(
    scenario: Scenario,
    seed: int,
    robot_cfg: robot.RobotConfig,
    gait_cfg: GaitConfig,
) -> OpenLoopResult:
    """Walk the programmed motion under one seeded episode of ``scenario``, no corrector.

    The controller (plan, IK, CoM mapping, servo feed-forward) works on the nominal robot
    config and model on flat ground; the disturbance acts on the simulated robot only. Push
    times are plan times (``sample.t``); landing errors are added to the commanded foot
    poses as the controller's foot correction.
    """
    from envs.controller import Controller  # the loop imports the envs stack: load on use

    rng = np.random.default_rng(seed)
    disturbance = build_disturbance(scenario, rng)
    nominal = robot.load_model(robot_cfg)  # what the plan, the IK and the CoM mapping assume
    spec = robot.build_spec(apply_robot_overrides(robot_cfg, disturbance.robot_overrides()))
    disturbance.apply_to_spec(spec, rng)
    model = spec.compile()
    # The controller gets the nominal config and model: it must not know the disturbance.
    controller = Controller(model, robot_cfg, gait_cfg, internal_model=nominal)
    plan = controller.plan
    data = mujoco.MjData(model)
    controller.reset(data, rng)
    disturbance.reset(model, data, rng)
    fall_time = math.nan
    for i in range(len(plan)):
        sample = plan.sample(i)
        disturbance.before_substeps(data, sample.t)
        result = controller.tick(foot_correction=disturbance.foot_offset(sample))
        if result.fell:
            fall_time = sample.t
            break
    return OpenLoopResult(
        scenario=scenario.name,
        seed=seed,
        fell=controller.fell,
        fall_time=fall_time,
        steps_completed=controller.steps_completed,
        steps_planned=gait_cfg.n_steps,
        description=disturbance.describe(),
    )


def main(argv: list[str] | None = None) -> int:
    """Open-loop fall rates per scenario of a suite (the calibration of the levels)."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--suite", default="configs/scenarios/suite.yaml")
    parser.add_argument("--only", nargs="*", default=None, help="scenario names to run")
    parser.add_argument("--episodes", type=int, default=None, help="override episodes")
    parser.add_argument("--robot", default="configs/robot.yaml")
    parser.add_argument("--gait", default="configs/gait.yaml")
    parser.add_argument("--verbose", action="store_true", help="one line per episode")
    args = parser.parse_args(argv)
    suite = load_suite(args.suite)
    robot_cfg = robot.RobotConfig.from_yaml(args.robot)
    gait_cfg = GaitConfig.from_yaml(args.gait)
    print(f"{'scenario':<22} {'level':<8} {'falls':>7} {'steps (mean)':>12} {'fall t (s)':>20}")
    for scenario in suite.scenarios:
        if args.only and scenario.name not in args.only:
            continue
        seeds = scenario.seeds[: args.episodes] if args.episodes else scenario.seeds
        if args.episodes and args.episodes > len(seeds):
            seeds = [scenario.first_seed + i for i in range(args.episodes)]
        results = [run_open_loop_episode(scenario, s, robot_cfg, gait_cfg) for s in seeds]
        falls = sum(r.fell for r in results)
        steps = float(np.mean([r.steps_completed for r in results]))
        times = " ".join(f"{r.fall_time:.1f}" for r in results if r.fell)
        print(
            f"{scenario.name:<22} {scenario.level:<8} {falls:>3}/{len(results):<3} "
            f"{steps:>7.1f}/{gait_cfg.n_steps:<4} {times:>20}"
        )
        if args.verbose:
            for r in results:
                print(
                    f"    seed {r.seed}: fell={r.fell} steps={r.steps_completed}  {r.description}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
