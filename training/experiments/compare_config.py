"""A comparison experiment's configuration (``configs/compare/<name>.yaml``), validated.

Trains every ``arms`` entry (a training config, possibly with env overrides: the observation
ablation is an arm) over ``seeds``, then evaluates the trained policies with the analytic
modes on an evaluation suite whose seeds no training or validation run saw.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, field_validator, model_validator

from envs.correction_stage import MODES, POLICY_MODES
from envs.resources import CONFIG_DIR
from envs.scenarios import Level, Scenario, Suite
from estimation.config import Config, ConfigError, read_yaml_mapping
from training.rl.train_config import TrainConfig


class ArmConfig(Config):
    """One trained contender: a training config file and overrides of its fields."""

    name: str = Field(
        pattern=r"^(hybrid|learned)(_[a-z0-9]+)*$", description="hybrid_<x>, learned_<x>"
    )
    train: str = Field(description="training config, relative to configs/")
    overrides: dict[str, Any] = Field(default_factory=dict)
    seeds: tuple[int, ...] | None = Field(default=None, description="default: the experiment's")


class EvaluationConfig(Config):
    """The held-out evaluation: a suite (seeds disjoint from validation's 5000+)."""

    suite: str = "scenarios/severe.yaml"
    only: tuple[str, ...] | None = None
    episodes: int | None = Field(default=None, ge=1, description="per scenario; null = file")
    episodes_by_level: dict[Level, Annotated[int, Field(ge=1)]] = Field(
        default_factory=dict,
        description="per scenario at these levels instead (e.g. {severe: 24}: the level the "
        "comparison is decided on, walked on more seeds)",
    )
    bootstrap_reps: int = Field(default=2000, ge=100)

    def episodes_to_walk(
        self, suite: Suite, contenders: Sequence[str]
    ) -> list[tuple[str, Scenario, int]]:
        """Every (contender, scenario, seed) of this evaluation of ``suite``, in order."""
        from training.experiments.evaluate import episode_list

        return episode_list(
            suite, contenders, self.only, self.episodes, episodes_by_level=self.episodes_by_level
        )


class CompareConfig(Config):
    """Arms x seeds trained with the same budget, and the analytic baselines."""

    name: str = Field(pattern=r"^[a-z0-9_]+$")
    description: str = ""
    seeds: tuple[int, ...] = Field(min_length=1)
    timesteps: int = Field(ge=1, description="every arm's budget (the same for all)")
    arms: list[ArmConfig] = Field(min_length=1)
    analytic: tuple[str, ...] = ("paper", "kajita", "open-loop")
    reference: str = Field(default="paper", description="the baseline P(improvement) is against")
    also_against: tuple[str, ...] = Field(
        default=(),
        description="further contenders every arm's falls are paired against by level (the "
        "analytic stepper for an arm that walks over it)",
    )
    evaluation: EvaluationConfig = Field(default_factory=EvaluationConfig)
    jobs: int = Field(default=2, ge=1)

    @field_validator("analytic")
    @classmethod
    def _analytic(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        bad = [m for m in value if m not in MODES or m in POLICY_MODES]
        if bad:
            analytic = [m for m in MODES if m not in POLICY_MODES]
            raise ValueError(f"analytic modes {bad} are not among {analytic}")
        return value

    @model_validator(mode="after")
    def _names(self) -> CompareConfig:
        names = [a.name for a in self.arms]
        if len(set(names)) != len(names):
            raise ValueError(f"arms: names repeat: {names}")
        if self.reference not in (*self.analytic, *names):
            raise ValueError(f"reference {self.reference!r} is neither an analytic mode nor an arm")
        unknown = [c for c in self.also_against if c not in (*self.analytic, *names)]
        if unknown:
            raise ValueError(f"also_against {unknown}: neither analytic modes nor arms")
        if self.reference in self.also_against:
            raise ValueError(f"also_against repeats the reference {self.reference!r}")
        return self

    def arm_seeds(self, arm: ArmConfig) -> tuple[int, ...]:
        return arm.seeds if arm.seeds is not None else self.seeds

    def train_config(self, arm: ArmConfig, configs: Path = CONFIG_DIR) -> TrainConfig:
        """The arm's training config (from ``configs``) with the experiment's budget, its
        overrides, and the env reading ``configs``."""
        path = configs / arm.train
        base = TrainConfig.load(path, {**arm.overrides, "timesteps": self.timesteps})
        env = {**base.env, "config_dir": str(configs.resolve())}
        return TrainConfig.load(path, {**arm.overrides, "timesteps": self.timesteps, "env": env})

    @classmethod
    def load(cls, path: str | Path) -> CompareConfig:
        file = Path(path)
        cfg = cls.from_mapping(read_yaml_mapping(file), source=str(file))
        suite = CONFIG_DIR / cfg.evaluation.suite
        if not suite.is_file():
            raise ConfigError(f"evaluation.suite in {file}: no such file {suite}")
        for arm in cfg.arms:
            if not (CONFIG_DIR / arm.train).is_file():
                raise ConfigError(f"arms.{arm.name}.train in {file}: no such file {arm.train}")
            try:
                cfg.train_config(arm)
            except ConfigError as error:
                raise ConfigError(f"arms.{arm.name} in {file}: {error}") from None
        return cfg
