"""A PPO training run's configuration (``configs/train/<name>.yaml``), validated on load.

Every field is typed; an unknown key, a wrong type, a missing file or an impossible
combination (a mode with nothing to learn, a batch that does not divide the rollout) is a
:class:`estimation.config.ConfigError` naming the field and the file. The resolved config is
saved in every run's run card.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from envs.resources import CONFIG_DIR
from estimation.config import Config, ConfigError, read_yaml_mapping

PolicyMode = Literal["learned", "hybrid"]


class PpoConfig(Config):
    """stable-baselines3 PPO's hyperparameters (their SB3 names); ``n_steps`` is per env."""

    n_steps: int = Field(default=512, ge=8)
    batch_size: int = Field(default=256, ge=8)
    n_epochs: int = Field(default=5, ge=1)
    learning_rate: float = Field(default=3e-4, gt=0.0, le=1.0)
    gamma: float = Field(default=0.99, gt=0.0, le=1.0)
    gae_lambda: float = Field(default=0.95, gt=0.0, le=1.0)
    clip_range: float = Field(default=0.2, gt=0.0, le=1.0)
    ent_coef: float = Field(default=0.0, ge=0.0)
    vf_coef: float = Field(default=0.5, gt=0.0)
    max_grad_norm: float = Field(default=0.5, gt=0.0)
    target_kl: float | None = Field(default=None, gt=0.0)
    use_sde: bool = Field(default=False, description="state-dependent exploration (gSDE)")
    sde_sample_freq: int = Field(default=-1, ge=-1, description="gSDE: steps per noise draw")
    lr_schedule: Literal["constant", "linear"] = Field(
        default="constant", description="linear: learning_rate falling to 0 at the budget's end"
    )


class RecurrentConfig(Config):
    """The actor's and the critic's LSTMs (sb3-contrib ``RecurrentPPO``,
    ``training/rl/recurrent.py``), before their ``pi`` and ``vf`` MLPs."""

    hidden_size: int = Field(default=64, ge=1, le=1024)
    layers: int = Field(default=1, ge=1, le=4)


class PolicyConfig(Config):
    """The actor-critic MLP; the residual starts at zero (``zero_init_action``); with
    ``recurrent``, an LSTM before each MLP (null: none, today's runs)."""

    pi: tuple[int, ...] = (128, 128)
    vf: tuple[int, ...] = (128, 128)
    activation: Literal["tanh", "relu"] = "tanh"
    log_std_init: float = Field(
        default=-2.0, ge=-10.0, le=2.0, description="initial exploration std = exp(this)"
    )
    log_std_init_by_group: dict[str, float] = Field(
        default_factory=dict,
        description="action group -> its own log_std_init (the others keep log_std_init); "
        "white noise on the CoM reference is a disturbance of its own. With gSDE it scales "
        "the group's columns of the exploration matrix (the action's std is that times the "
        "latent's norm): only the ratios between groups are the stds'",
    )
    zero_init_action: bool = Field(
        default=True, description="the action net's last layer starts at exactly 0"
    )
    ortho_init: bool = True
    recurrent: RecurrentConfig | None = None

    @field_validator("log_std_init_by_group")
    @classmethod
    def _in_range(cls, value: dict[str, float]) -> dict[str, float]:
        bad = {group: v for group, v in value.items() if not -10.0 <= v <= 2.0}
        if bad:
            raise ValueError(f"log_std_init_by_group must be in [-10, 2], got {bad}")
        return value


class NormalizeConfig(Config):
    """``VecNormalize`` (saved beside the model; frozen and synced for evaluation)."""

    obs: bool = True
    reward: bool = True
    clip_obs: float = Field(default=10.0, gt=0.0)


class ValidationConfig(Config):
    """Periodic evaluation on the validation suite (fixed per-episode seeds) for the best
    model; its seeds must be disjoint from the evaluation suites'."""

    suite: str = "scenarios/validation.yaml"
    only: tuple[str, ...] | None = None
    episodes: int | None = Field(default=1, ge=1, description="per scenario; null = file")
    every_steps: int = Field(default=100_000, ge=1)


class CurriculumConfig(Config):
    """Disturbance magnitudes grown over training: the env's distribution is drawn with its
    magnitudes times ``start`` at step 0, rising linearly to 1 at ``full_at`` of the budget
    (then 1). Set on every rollout, from the step count, so a resumed run continues it."""

    start: float = Field(default=0.25, ge=0.0, le=1.0)
    full_at: float = Field(default=0.5, gt=0.0, le=1.0, description="fraction of timesteps")

    def magnitude(self, timesteps: int, total: int) -> float:
        progress = min(1.0, timesteps / (self.full_at * total))
        return self.start + (1.0 - self.start) * progress


class TrainConfig(Config):
    """One PPO run: the env, the algorithm, the budget, checkpoints and validation."""

    mode: PolicyMode = "hybrid"
    env: dict[str, Any] = Field(
        default_factory=dict, description="BipedWalkEnv fields (envs/env_config.py)"
    )
    timesteps: int = Field(default=1_000_000, ge=1)
    n_envs: int = Field(default=2, ge=1, le=64)
    workers: int | None = Field(
        default=None,
        ge=0,
        le=64,
        description="processes the n_envs are spread over (null: one SubprocVecEnv process per "
        "env, in-process for one env; 0: every env in the main process)",
    )
    start_method: Literal["forkserver", "spawn", "fork"] = "forkserver"
    torch_threads: int = Field(default=1, ge=1)
    ppo: PpoConfig = Field(default_factory=PpoConfig)
    policy: PolicyConfig = Field(default_factory=PolicyConfig)
    normalize: NormalizeConfig = Field(default_factory=NormalizeConfig)
    validation: ValidationConfig | None = Field(default_factory=ValidationConfig)
    checkpoint_every_steps: int = Field(default=50_000, ge=1)
    curriculum: CurriculumConfig | None = None
    critic_warmup_steps: int = Field(
        default=0,
        ge=0,
        description="the updates of the first this many steps train the critic alone "
        "(training/rl/critic_warmup.py); 0: off",
    )
    truncate_after_push_s: float | None = Field(
        default=None,
        gt=0.0,
        description="training envs: end a pushed episode this long "
        "after its last push (training/rl/push_horizon.py); null: whole episodes",
    )

    @model_validator(mode="after")
    def _consistent(self) -> TrainConfig:
        env_mode = self.env.get("mode")
        if env_mode is not None and env_mode != self.mode:
            raise ValueError(f"env.mode {env_mode!r} contradicts mode {self.mode!r}")
        if self.curriculum is not None and self.env.get("disturbances", "") is None:
            raise ValueError("curriculum needs env.disturbances (a distribution to grow)")
        if self.workers is not None and self.workers > self.n_envs:
            raise ValueError(
                f"workers {self.workers} must be at most n_envs {self.n_envs} (each worker "
                "process holds at least one env)"
            )
        if self.critic_warmup_steps >= self.timesteps:
            raise ValueError(
                f"critic_warmup_steps {self.critic_warmup_steps} must be below timesteps "
                f"{self.timesteps} (the actor would never learn)"
            )
        rollout = self.ppo.n_steps * self.n_envs
        if rollout % self.ppo.batch_size:
            raise ValueError(
                f"ppo.batch_size {self.ppo.batch_size} must divide ppo.n_steps x n_envs = {rollout}"
            )
        return self

    @property
    def processes(self) -> int:
        """How many processes step the envs (each wants a core of its own)."""
        if self.workers is None:
            return self.n_envs
        return max(1, self.workers)

    def env_fields(self) -> dict[str, Any]:
        """The env's fields, the mode included."""
        return {**self.env, "mode": self.mode}

    def initial_log_std(self, groups: tuple[str, ...]) -> list[float]:
        """The exploration's initial log std per action entry of an env with the action
        ``groups``: ``policy.log_std_init``, or its group's ``log_std_init_by_group``."""
        from envs.actions import ActionLayout

        layout = ActionLayout(groups)
        unknown = sorted(set(self.policy.log_std_init_by_group) - set(layout.structure))
        if unknown:
            raise ValueError(f"{unknown} not among the env's action groups {list(groups)}")
        values = [self.policy.log_std_init] * max(s.stop for s in layout.structure.values())
        for group, value in self.policy.log_std_init_by_group.items():
            part = layout.structure[group]
            values[part] = [value] * (part.stop - part.start)
        return values

    def validation_file(self, base: Path) -> Path | None:
        if self.validation is None:
            return None
        path = Path(self.validation.suite)
        return path if path.is_absolute() else base / path

    @classmethod
    def load(cls, path: str | Path, overrides: dict[str, Any] | None = None) -> TrainConfig:
        """Read ``path``, apply ``overrides`` (top-level fields), validate; check the files
        it names exist (the env's config dir and disturbances, the validation suite)."""
        file = Path(path)
        data = {**read_yaml_mapping(file), **(overrides or {})}
        cfg = cls.from_mapping(data, source=str(file))
        cfg.check_files(source=str(file))
        return cfg

    def check_files(self, source: str = "") -> None:
        """A missing file a field names is an error naming the field."""
        from envs.env_config import EnvConfig

        where = f" in {source}" if source else ""
        env = EnvConfig.from_mapping(self.env_fields(), source=f"{source} [env]")
        if env.config_dir is not None and not env.configs.is_dir():
            raise ConfigError(f"env.config_dir{where}: no such directory {env.configs}")
        disturbances = env.disturbance_file
        if disturbances is not None and not disturbances.is_file():
            raise ConfigError(f"env.disturbances{where}: no such file {disturbances}")
        try:
            self.initial_log_std(EnvConfig.resolve(None, self.env_fields()).action.groups)
        except ValueError as error:
            raise ConfigError(f"policy.log_std_init_by_group{where}: {error}") from None
        suite = self.validation_file(env.configs if env.config_dir else CONFIG_DIR)
        if suite is not None and not suite.is_file():
            raise ConfigError(f"validation.suite{where}: no such file {suite}")
        if suite is not None and self.validation is not None and self.validation.only:
            from envs.scenarios import load_suite

            known = {s.name for s in load_suite(suite).scenarios}
            unknown = sorted(set(self.validation.only) - known)
            if unknown:
                raise ConfigError(
                    f"validation.only{where}: {unknown} not in {suite} (known: {sorted(known)})"
                )
