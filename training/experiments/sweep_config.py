"""A sweep's configuration (``configs/sweep/<name>.yaml``), validated, and its trial list.

A sweep is ``modes`` x ``seeds`` x configurations, a configuration being one value for each
entry of ``parameters``: a dotted path into a training config (``ppo.learning_rate``,
``env.residual.max_translation``, ``env.reward.fall``, ``policy.log_std_init``, ...) with a
``grid`` of values or a distribution (``choice``, ``uniform``, ``loguniform``, ``randint``).
The configurations are the grid's product, crossed with ``search.samples`` draws of the
distributions from ``search.seed``; they are drawn here, once, not by Tune's searcher, so
every seed and mode of a configuration trains with the same values (the seeds replicate a
configuration) and a resumed sweep has the same trials. Each (mode, configuration) is an
arm ``<mode>_c<k>`` of the report, trained over the seeds.

A trial's training config is the mode's file (``train``), the sweep's ``overrides`` (whole
top-level fields, as ``biped compare``'s arms), the sweep's ``timesteps``, then each
parameter set at its path, the rest of its section kept: ``env.reward.fall`` changes the
fall weight of the env's resolved reward weights (``configs/env.yaml`` under the run's env
fields), ``env.residual.max_translation`` the action unit of ``corrector.yaml``'s residual.
Loading checks every parameter at its grid values or its bounds in every mode: a path that
is not a field, or a value its field refuses, is a :class:`ConfigError` naming
``parameters.<path>``.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, field_validator, model_validator

from envs.resources import CONFIG_DIR
from estimation.config import Config, ConfigError, read_yaml_mapping
from training.experiments.compare_config import ArmConfig, CompareConfig, EvaluationConfig
from training.rl.train_config import PolicyMode, TrainConfig

KINDS = ("grid", "choice", "uniform", "loguniform", "randint")


class ParameterConfig(Config):
    """One swept value: exactly one of a grid, a choice or a distribution's bounds."""

    grid: list[Any] | None = Field(default=None, min_length=1, description="every value")
    choice: list[Any] | None = Field(default=None, min_length=1, description="one, uniformly")
    uniform: tuple[float, float] | None = None
    loguniform: tuple[float, float] | None = None
    randint: tuple[int, int] | None = Field(default=None, description="[low, high)")

    @model_validator(mode="after")
    def _one(self) -> ParameterConfig:
        given = [kind for kind in KINDS if getattr(self, kind) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of {list(KINDS)}, got {given or 'none'}")
        kind = given[0]
        if kind in ("uniform", "loguniform", "randint"):
            low, high = getattr(self, kind)
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ValueError(f"{kind}: needs finite low < high, got [{low}, {high}]")
            if kind == "loguniform" and low <= 0:
                raise ValueError(f"loguniform: needs low > 0, got {low}")
        return self

    @property
    def kind(self) -> str:
        return next(kind for kind in KINDS if getattr(self, kind) is not None)

    @property
    def random(self) -> bool:
        return self.kind != "grid"

    def candidates(self) -> list[Any]:
        """Values every trial's config is checked with on load: the grid's or choice's
        values, a distribution's bounds (``randint``'s largest value is ``high - 1``)."""
        if self.grid is not None:
            return list(self.grid)
        if self.choice is not None:
            return list(self.choice)
        if self.randint is not None:
            return [self.randint[0], self.randint[1] - 1]
        low, high = self.uniform or self.loguniform or (0.0, 0.0)
        return [low, high]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value of a random parameter (a plain Python value, for YAML and JSON)."""
        if self.choice is not None:
            return copy.deepcopy(self.choice[int(rng.integers(len(self.choice)))])
        if self.uniform is not None:
            return float(rng.uniform(*self.uniform))
        if self.loguniform is not None:
            low, high = self.loguniform
            return float(math.exp(rng.uniform(math.log(low), math.log(high))))
        if self.randint is not None:
            return int(rng.integers(*self.randint))
        raise ValueError("a grid has no draw")


class SearchConfig(Config):
    """How many draws of the random parameters, and from which seed."""

    samples: int = Field(default=1, ge=1, description="draws, each crossed with the grid")
    seed: int = Field(default=0, ge=0)


class ResourcesConfig(Config):
    """What one trial reserves from Ray (a 2-worker PPO run: 2 CPUs)."""

    cpu: float = Field(default=2.0, gt=0.0)
    gpu: float = Field(default=0.0, ge=0.0)


@dataclass(frozen=True)
class Trial:
    """One (mode, configuration, seed): a ``train()`` run and its evaluation."""

    arm: str
    mode: str
    configuration: int
    seed: int
    values: dict[str, Any]
    train: dict[str, Any]  # the resolved TrainConfig, as plain data

    @property
    def key(self) -> str:
        return f"{self.arm}-{self.seed}"


class SweepConfig(Config):
    """Modes x seeds x configurations of named training-config values (module docstring)."""

    name: str = Field(pattern=r"^[a-z0-9_]+$")
    description: str = ""
    train: dict[PolicyMode, str] = Field(
        min_length=1, description="mode -> training config, relative to configs/"
    )
    modes: tuple[PolicyMode, ...] | None = Field(default=None, description="default: train's")
    seeds: tuple[int, ...] = Field(min_length=1)
    timesteps: int = Field(ge=1, description="every trial's budget")
    overrides: dict[str, Any] = Field(default_factory=dict, description="top-level fields")
    parameters: dict[str, ParameterConfig] = Field(min_length=1)
    search: SearchConfig = Field(default_factory=SearchConfig)
    resources: ResourcesConfig = Field(default_factory=ResourcesConfig)
    max_concurrent: int | None = Field(default=None, ge=1, description="null: as resources allow")
    analytic: tuple[str, ...] = ("paper",)
    reference: str = Field(default="paper", description="an analytic mode: P(improvement)'s")
    evaluation: EvaluationConfig = Field(default_factory=EvaluationConfig)
    jobs: int = Field(default=1, ge=1, description="evaluation workers (a trial: <= its CPUs)")

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, value: tuple[int, ...]) -> tuple[int, ...]:
        if len(set(value)) != len(value) or min(value) < 0:
            raise ValueError(f"seeds must be distinct and >= 0, got {list(value)}")
        return value

    @field_validator("parameters")
    @classmethod
    def _paths(cls, value: dict[str, ParameterConfig]) -> dict[str, ParameterConfig]:
        for path in value:
            parts = path.split(".")
            if not all(parts) or parts[0] in ("mode", "timesteps"):
                raise ValueError(
                    f"parameters.{path}: not a dotted path into the training config (mode "
                    "and timesteps are the sweep's own)"
                )
        return value

    @model_validator(mode="after")
    def _consistent(self) -> SweepConfig:
        missing = [m for m in self.sweep_modes if m not in self.train]
        if missing:
            raise ValueError(f"modes {missing} have no training config in train")
        if self.search.samples > 1 and not any(p.random for p in self.parameters.values()):
            raise ValueError("search.samples > 1 draws nothing new: every parameter is a grid")
        if "mode" in self.overrides or "timesteps" in self.overrides:
            raise ValueError("overrides: mode and timesteps are the sweep's own fields")
        if self.reference not in self.analytic:
            raise ValueError(f"reference {self.reference!r} is not among analytic {self.analytic}")
        CompareConfig.from_mapping(self._compare_mapping(["hybrid_c0"]))  # the analytic modes
        return self

    @property
    def sweep_modes(self) -> tuple[str, ...]:
        return self.modes if self.modes is not None else tuple(self.train)

    # ------------------------------------------------------------------ configurations

    def configurations(self) -> list[dict[str, Any]]:
        """Every configuration (path -> value): the grid's product for each draw."""
        grid = {path: p.grid for path, p in self.parameters.items() if p.grid is not None}
        random = {path: p for path, p in self.parameters.items() if p.random}
        rng = np.random.default_rng(self.search.seed)
        result = []
        for _ in range(self.search.samples):
            drawn = {path: p.draw(rng) for path, p in random.items()}
            for combination in itertools.product(*grid.values()):
                values = {**dict(zip(grid, combination, strict=True)), **drawn}
                result.append({path: values[path] for path in self.parameters})  # config order
        return result

    def train_mapping(self, mode: str, values: dict[str, Any]) -> dict[str, Any]:
        """A trial's training config as data (module docstring), not yet validated."""
        base = read_yaml_mapping(CONFIG_DIR / self.train[mode])  # type: ignore[index]
        data = copy.deepcopy({**base, **self.overrides, "mode": mode, "timesteps": self.timesteps})
        for path, value in values.items():
            _set_path(data, path.split("."), copy.deepcopy(value))
        return data

    def train_config(self, mode: str, values: dict[str, Any], source: str = "") -> TrainConfig:
        """A trial's validated training config (its files checked)."""
        cfg = TrainConfig.from_mapping(self.train_mapping(mode, values), source=source)
        cfg.check_files(source=source)
        return cfg

    def trials(self) -> list[Trial]:
        """Every trial: configurations outer, then modes, then seeds."""
        trials = []
        for k, values in enumerate(self.configurations()):
            for mode in self.sweep_modes:
                train = self.train_config(mode, values).to_dict()
                for seed in self.seeds:
                    trials.append(Trial(f"{mode}_c{k}", mode, k, seed, values, train))
        return trials

    def compare_config(self, arms: list[str]) -> CompareConfig:
        """The comparison ``training.experiments.compare_report.write_report`` writes for
        these arms."""
        return CompareConfig.from_mapping(self._compare_mapping(arms))

    def _compare_mapping(self, arms: list[str]) -> dict[str, Any]:
        train = next(iter(self.train.values()))
        return {
            "name": self.name,
            "description": self.description,
            "seeds": list(self.seeds),
            "timesteps": self.timesteps,
            "arms": [ArmConfig(name=a, train=train).to_dict() for a in arms],
            "analytic": list(self.analytic),
            "reference": self.reference,
            "evaluation": self.evaluation.to_dict(),
            "jobs": self.jobs,
        }

    # ------------------------------------------------------------------ loading

    @classmethod
    def load(cls, path: str | Path) -> SweepConfig:
        """Read and validate ``path``; every parameter checked in every mode (docstring)."""
        file = Path(path)
        cfg = cls.from_mapping(read_yaml_mapping(file), source=str(file))
        for train_mode, train in cfg.train.items():
            if not (CONFIG_DIR / train).is_file():
                raise ConfigError(f"train.{train_mode} in {file}: no such file {train}")
        suite = CONFIG_DIR / cfg.evaluation.suite
        if not suite.is_file():
            raise ConfigError(f"evaluation.suite in {file}: no such file {suite}")
        for mode in cfg.sweep_modes:
            try:
                base = cfg.train_config(mode, {}, source=f"train.{mode}")
            except ConfigError as error:
                raise ConfigError(f"train.{mode} with the overrides in {file}: {error}") from None
            if base.validation is None:
                raise ConfigError(
                    f"train.{mode} in {file}: validation is null, and a sweep ranks its trials "
                    "by the validation score"
                )
            for name, parameter in cfg.parameters.items():
                for value in parameter.candidates():
                    try:
                        trial = cfg.train_config(mode, {name: value})
                    except ConfigError as error:
                        raise ConfigError(
                            f"parameters.{name} = {value!r} in {file} ({mode}): {error}"
                        ) from None
                    if trial.processes > cfg.resources.cpu:
                        raise ConfigError(
                            f"resources.cpu in {file}: {cfg.resources.cpu:g} CPUs per trial "
                            f"for {trial.processes} env worker processes (n_envs, workers): "
                            "give one per worker"
                        )
        return cfg


def _set_path(data: dict[str, Any], parts: list[str], value: Any) -> None:
    """Set ``data[parts[0]][parts[1]]... = value``; an ``env.<section>`` missing from the
    run's env fields starts from its resolved value (module docstring)."""
    node = data
    for depth, key in enumerate(parts[:-1]):
        child = node.get(key)
        if child is None and depth == 1 and parts[0] == "env":
            child = _env_section(data, key)
        elif child is None:
            child = {}
        if not isinstance(child, dict):
            raise ConfigError(
                f"parameters.{'.'.join(parts)}: {'.'.join(parts[: depth + 1])} is "
                f"{child!r}, not a section"
            )
        node[key] = child
        node = child
    node[parts[-1]] = value


def _env_section(data: dict[str, Any], section: str) -> Any:
    """The env's resolved ``section`` under the run's env fields (``configs/env.yaml`` as
    the env itself resolves it); ``residual: null`` is ``corrector.yaml``'s residual."""
    from envs.env_config import EnvConfig

    env = EnvConfig.resolve(None, {**(data.get("env") or {}), "mode": data["mode"]})
    resolved = env.to_dict()
    if section not in resolved:
        return {}  # not an env field: the validation names it
    value = resolved[section]
    if value is None and section == "residual":
        from envs.episode import RunConfig

        return RunConfig.load(env.configs).correction.residual.to_dict()
    return value
