"""The Gymnasium env's configuration (``configs/env.yaml``), one validated model.

Every constructor argument of :class:`envs.walk_env.BipedWalkEnv` is a field here, so the
env's parameters live in one place; ``BipedWalkEnv(mode="hybrid", ...)`` overrides fields of
the file (or of the embedded defaults).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator

from envs.actions import ActionConfig
from envs.correction_stage import MODES, Mode, ResidualConfig
from envs.observations import DEFAULT_GROUPS, GROUPS
from envs.privileged import check_groups
from envs.resources import CONFIG_DIR
from envs.rewards import RewardScales, RewardWeights
from envs.stepping import StepConfig
from estimation.config import Config, read_yaml_mapping

ENV_FILE = CONFIG_DIR / "env.yaml"


class ObservationConfig(Config):
    """Which observation groups, in order (``envs/observations.py``); ``history``: the
    actor's vector is its groups over the last N ticks, oldest first (a memory; 1: this
    tick's alone); ``privileged``: the critic's truth groups (``envs/privileged.py``),
    appended after the actor's, none by default (then the critic sees what the actor sees)."""

    groups: tuple[str, ...] = DEFAULT_GROUPS
    privileged: tuple[str, ...] = ()
    history: int = Field(
        default=1, ge=1, le=16, description="the actor's last N ticks of its groups, oldest first"
    )

    @field_validator("privileged")
    @classmethod
    def _known_privileged(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        return check_groups(value)

    @field_validator("groups")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        unknown = [g for g in value if g not in GROUPS]
        if unknown:
            raise ValueError(f"unknown observation group(s) {unknown}; known: {list(GROUPS)}")
        if not value or len(set(value)) != len(value):
            raise ValueError(f"observation groups must be non-empty and distinct, got {value}")
        return value


class EnvConfig(Config):
    """Everything :class:`envs.walk_env.BipedWalkEnv` is built from.

    ``config_dir``: the robot, gait, sensor, estimator and corrector files (default: the
    shipped ``configs/``). ``disturbances``: a distribution file (``envs/distribution.py``),
    relative paths against ``config_dir``; ``null`` = flat ground. ``residual``: one action
    unit in metres and radians (default: ``corrector.yaml``'s ``residual`` section).
    ``action``: the action groups (``envs/actions.py``); ``step``: the step and CoM
    channels' bounds (default: ``corrector.yaml``'s ``step`` section); ``hybrid_base``: what
    a hybrid's residual refines, ``paper`` or the stepping mode ``paper-step`` (default:
    ``corrector.yaml``'s ``hybrid_base``).
    """

    mode: Mode = "hybrid"
    config_dir: str | None = None
    ideal_sensors: bool = False
    disturbances: str | None = "disturbances/training.yaml"
    observation: ObservationConfig = Field(default_factory=ObservationConfig)
    reward: RewardWeights = Field(default_factory=RewardWeights)
    reward_scales: RewardScales = Field(default_factory=RewardScales)
    residual: ResidualConfig | None = None
    action: ActionConfig = Field(default_factory=ActionConfig)
    step: StepConfig | None = None
    hybrid_base: Literal["paper", "paper-step"] | None = None
    episode_figures: bool = Field(
        default=True, description="grade the episode as run_episode does (info at the end)"
    )
    render_width: int = Field(default=320, ge=16, le=4096)
    render_height: int = Field(default=240, ge=16, le=4096)

    @field_validator("mode")
    @classmethod
    def _mode(cls, value: str) -> str:
        if value not in MODES:  # pragma: no cover - the Literal already says so
            raise ValueError(f"mode must be one of {MODES}")
        return value

    @property
    def configs(self) -> Path:
        return Path(self.config_dir) if self.config_dir else CONFIG_DIR

    @property
    def disturbance_file(self) -> Path | None:
        if self.disturbances is None:
            return None
        path = Path(self.disturbances)
        return path if path.is_absolute() else self.configs / path

    @classmethod
    def resolve(
        cls, config: EnvConfig | Mapping[str, Any] | str | Path | None, overrides: dict[str, Any]
    ) -> EnvConfig:
        """``config`` (a model, a mapping, a YAML path; None: the ``env.yaml`` of the
        ``config_dir`` the overrides name, else of ``configs/``, if it exists, else the
        defaults) with the ``overrides`` fields on top, validated."""
        source = "BipedWalkEnv arguments"
        if isinstance(config, EnvConfig):
            base = config.to_dict()
        elif config is None:
            directory = overrides.get("config_dir")
            env_file = Path(directory) / "env.yaml" if directory else ENV_FILE
            base = read_yaml_mapping(env_file) if env_file.is_file() else {}
            source = f"{env_file} + arguments"
        elif isinstance(config, str | Path):
            base = read_yaml_mapping(config)
            source = f"{config} + arguments"
        else:
            base = dict(config)
        return cls.from_mapping({**base, **overrides}, source=source)
