"""A distribution of disturbances to train on: scenarios drawn by weight, magnitudes scaled.

A policy must generalise over magnitudes and layouts, not memorise seeds: each episode draws
one entry (by ``weight``), a magnitude factor uniformly from its ``scale`` range, and runs
that entry's scenario with every magnitude multiplied by the factor (:func:`scale_scenario`);
layouts, directions and times are drawn from the episode's seed as in any scenario.

Which parameters of a family the factor scales, and whether a factor of 0 means the family is
absent (a sensor fault: the drawn scenario leaves it out), is the family's own declaration
(``magnitudes``, ``gains``, ``vanishing`` of its ``FAMILY``, ``envs/disturbances/family.py``).

Schema (YAML, validated; unknown keys are errors naming the field)::

    name: training
    description: "..."
    include: [training.yaml]    # other distribution files (relative): their entries first;
                                #   {file: training.yaml, scale: [0.8, 1.25]} draws every
                                #   entry of it in that range instead of its own
    entries:
      - weight: 2.0             # relative probability
        scale: [0.0, 1.25]      # magnitude factor, uniform in this range
        scenario:               # a scenario in the schema of configs/scenarios/README.md
          name: tiles           #   (its episodes/first_seed are not used here)
          families:
            - family: tiles
              max_tilt_deg: 3.0
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from envs.disturbances import FamilyConfig, family_of
from envs.scenarios import Scenario
from estimation.config import Config, ConfigError, read_yaml_mapping


def scale_family(config: FamilyConfig, factor: float) -> FamilyConfig | None:
    """The family entry with each of its family's ``magnitudes`` times ``factor`` and each of
    its ``gains`` at ``1 + (gain − 1) · factor``; None for a ``vanishing`` family at a factor
    of 0 (``envs.disturbances.Family``)."""
    if not np.isfinite(factor) or factor < 0.0:
        raise ValueError(f"scale factor must be finite and >= 0, got {factor!r}")
    family = family_of(config)
    if factor == 0.0 and family.vanishing:
        return None
    values = config.to_dict()
    for name in family.magnitudes:
        values[name] = values[name] * factor
    for name in family.gains:
        values[name] = 1.0 + (values[name] - 1.0) * factor
    return type(config).from_mapping(values)


def scale_scenario(scenario: Scenario, factor: float, name: str | None = None) -> Scenario:
    """``scenario`` with every family's magnitudes times ``factor`` (module docstring)."""
    scaled = [scale_family(f, factor) for f in scenario.families]
    return scenario.model_copy(
        update={
            "name": name or scenario.name,
            "level": "custom",
            "families": [family for family in scaled if family is not None],
        }
    )


def check_scale_range(scale: tuple[float, float]) -> None:
    """A magnitude factor range ``[low, high]`` with 0 <= low <= high <= 5 (ValueError else)."""
    low, high = scale
    if not (np.isfinite(low) and np.isfinite(high) and 0.0 <= low <= high <= 5.0):
        raise ValueError(f"scale must be [low, high] with 0 <= low <= high <= 5, got {scale}")


class DistributionEntry(Config):
    """One scenario of the distribution, its weight and its magnitude range."""

    weight: float = Field(default=1.0, gt=0.0, description="relative probability")
    scale: tuple[float, float] = Field(default=(1.0, 1.0), description="magnitude factor range")
    scenario: Scenario

    @model_validator(mode="after")
    def _check_scale(self) -> DistributionEntry:
        check_scale_range(self.scale)
        scale_scenario(self.scenario, self.scale[1])  # the largest draw must be a valid scenario
        return self


class Included(Config):
    """An included distribution file whose entries are drawn in ``scale`` instead of their own."""

    file: str
    scale: tuple[float, float] | None = None

    @model_validator(mode="after")
    def _check_scale(self) -> Included:
        if self.scale is not None:
            check_scale_range(self.scale)
        return self


class DisturbanceDistribution(Config):
    """Entries drawn by weight, each with a uniformly drawn magnitude factor."""

    name: str = "distribution"
    description: str = ""
    include: list[str | Included] = Field(
        default_factory=list, description="distribution files, relative (or file and scale)"
    )
    entries: list[DistributionEntry] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_entries(self) -> DisturbanceDistribution:
        if not self.entries and not self.include:
            raise ValueError("entries: a distribution needs at least one entry or an include")
        return self

    @classmethod
    def load(cls, path: str | Path) -> DisturbanceDistribution:
        """Read and validate a distribution file and its includes, as one distribution
        (the included files' entries first, in ``include`` order; ``include`` emptied).
        Errors name the field and the file; an include cycle is an error too."""
        return _load(Path(path).resolve(), ())

    def draw(self, rng: np.random.Generator, magnitude: float = 1.0) -> tuple[Scenario, float]:
        """One episode's scenario (magnitudes scaled, named ``<entry>_x<factor>``) and factor.

        ``magnitude`` in [0, 1] multiplies the drawn factor (a curriculum's cap): the same
        entry and the same uniform draw, every magnitude ``magnitude`` times as large; 1 is
        the distribution as written."""
        if not (np.isfinite(magnitude) and 0.0 <= magnitude <= 1.0):
            raise ValueError(f"magnitude must be in [0, 1], got {magnitude!r}")
        weights = np.array([entry.weight for entry in self.entries])
        entry = self.entries[int(rng.choice(len(self.entries), p=weights / weights.sum()))]
        factor = float(rng.uniform(*entry.scale)) * magnitude  # x 1.0 is exact
        name = f"{entry.scenario.name}_x{factor:.2f}".replace(".", "p")
        return scale_scenario(entry.scenario, factor, name), factor


def _load(path: Path, stack: tuple[Path, ...]) -> DisturbanceDistribution:
    if path in stack:
        chain = " -> ".join(str(p) for p in (*stack, path))
        raise ConfigError(f"include cycle: {chain}")
    data: dict[str, Any] = read_yaml_mapping(path)
    distribution = DisturbanceDistribution.from_mapping(data, source=str(path))
    entries: list[DistributionEntry] = []
    for item in distribution.include:
        included = item if isinstance(item, Included) else Included(file=item)
        loaded = _load((path.parent / included.file).resolve(), (*stack, path)).entries
        if included.scale is not None:  # validated as the entries' own (the largest draw too)
            loaded = [
                DistributionEntry.from_mapping(
                    {**entry.to_dict(), "scale": list(included.scale)}, source=str(path)
                )
                for entry in loaded
            ]
        entries.extend(loaded)
    entries.extend(distribution.entries)
    return distribution.model_copy(update={"include": [], "entries": entries})
