"""Scenario files: which disturbances act, how strongly, over how many seeded episodes.

Schema (YAML; every model forbids unknown keys, so a typo fails on load naming the field
and the file)::

    name: pushes                  # suite name
    description: "..."            # optional
    include: [flat.yaml]          # optional: other scenario files, relative to this one;
                                  # their scenarios come first, in order
    levels: [nominal, severe]     # optional: keep only scenarios of these levels (included
                                  # ones too); empty or absent = all
    scenarios:
      - name: push_mild           # unique in the suite; lowercase letters, digits, _
        level: mild               # nominal | mild | hard | severe | custom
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
numbers, which makes level comparisons less noisy). The levels: ``mild`` and ``hard`` are
calibrated on the open-loop walk, ``severe`` on the paper's corrector (``configs/scenarios/
suite.yaml`` states both calibrations); ``custom`` is anything else.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import Field, model_validator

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
)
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

Level = Literal["nominal", "mild", "hard", "severe", "custom"]
"""A scenario's level, for tables and for a suite's ``levels`` filter (module docstring)."""


class Scenario(Config):
    """One disturbance setting run over ``episodes`` seeds (module docstring)."""

    name: str = Field(pattern=r"^[a-z0-9_]+$", description="unique name in the suite")
    level: Level = "custom"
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
    levels: list[Level] = Field(
        default_factory=list, description="keep only scenarios of these levels; [] = all"
    )
    scenarios: list[Scenario] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_names(self) -> Suite:
        names = [s.name for s in self.scenarios]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"scenarios: names repeated: {repeated}")
        return self

    def scenario(self, name: str) -> Scenario:
        """The scenario called ``name``; ``ValueError`` listing the known names otherwise."""
        for scenario in self.scenarios:
            if scenario.name == name:
                return scenario
        known = ", ".join(s.name for s in self.scenarios)
        raise ValueError(f"no scenario {name!r} in suite {self.name!r} (known: {known})")


def load_suite(path: str | Path) -> Suite:
    """Load a scenario file and every file it includes, as one :class:`Suite`.

    Included files' scenarios come first (in ``include`` order), then the file's own; then,
    if the file names ``levels``, only the scenarios of those levels are kept (an included
    file's own ``levels`` applies to it first). The result has ``include`` emptied. Errors
    (:class:`ConfigError`) name the field and the file; an include cycle or repeated scenario
    names across files (among the scenarios kept) is an error too.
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
    if suite.levels:
        scenarios = [s for s in scenarios if s.level in suite.levels]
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
