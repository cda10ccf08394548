"""Scenario files: which disturbances act, how strongly, over how many seeded episodes.

The file format (suite and scenario keys, every family's parameters and defaults, the
rules on repeated families and on seeds) is described once, in
``configs/scenarios/README.md``; the pydantic models below and the registered families'
parameter classes (:class:`envs.disturbances.tiles.TilesConfig`,
:class:`envs.disturbances.push.PushConfig`, ...; the registry is
``envs/disturbances/family.py``) validate it on load. :func:`load_suite` reads a file with
its includes, :func:`build_disturbance` turns one episode of a :class:`Scenario` into a
:class:`envs.disturbances.CompositeDisturbance`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
import yaml
from pydantic import Field, model_validator

from envs.disturbances import CompositeDisturbance, FamilyEntry, family_of
from estimation.config import Config, ConfigError

Level = Literal["nominal", "mild", "hard", "severe", "custom"]
"""A scenario's level, for tables and for a suite's ``levels`` filter (module docstring)."""


class Scenario(Config):
    """One disturbance setting run over ``episodes`` seeds (module docstring)."""

    name: str = Field(pattern=r"^[a-z0-9_]+$", description="unique name in the suite")
    level: Level = "custom"
    description: str = ""
    episodes: int = Field(default=6, ge=1, le=10_000, description="number of seeded episodes")
    first_seed: int = Field(default=0, ge=0, description="episode i uses seed first_seed + i")
    families: list[FamilyEntry] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_families(self) -> Scenario:
        """Each family's ``kind`` (``envs.disturbances.FamilyKind``) says how often it may
        appear: at most one terrain of any name, at most once for a ``single`` one."""
        listed = [family_of(config) for config in self.families]
        terrains = [family.name for family in listed if family.kind == "terrain"]
        if len(terrains) > 1:
            raise ValueError(f"families: at most one terrain family, got {terrains}")
        names = [family.name for family in listed]
        for family in listed:
            count = names.count(family.name)
            if family.kind == "single" and count > 1:
                raise ValueError(f"families: {family.name!r} given {count} times")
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


def build_disturbance(scenario: Scenario, rng: np.random.Generator) -> CompositeDisturbance:
    """The disturbance of one episode of ``scenario`` (nominal when it has no families).

    ``rng`` is the episode's generator (``np.random.default_rng(seed)``); each family gets a
    child stream of it. Hand the same generator to the hooks that take one
    (``apply_to_spec``, ``reset``), in the order of :mod:`envs.disturbances`.
    """
    children = rng.spawn(len(scenario.families))
    return CompositeDisturbance(
        [
            family_of(config).build(config, child)
            for config, child in zip(scenario.families, children, strict=True)
        ]
    )


def dump_suite(suite: Suite) -> str:
    """YAML text of ``suite`` (for saving the resolved scenarios beside a run's outputs)."""
    return yaml.safe_dump(suite.to_dict(), sort_keys=False)
