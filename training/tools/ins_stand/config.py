"""Configuration of the INS bench: motion profiles, sensors, and the variants' gains.

A profile is either a stand profile (``kind: stand``, the default: joint trajectories of the
I5 stand) or a recording of the robot's own walk (``kind: robot_walk``,
:mod:`training.tools.ins_stand.robot_walk`).

Everything has an embedded default; ``configs/ins_bench.yaml`` restates and documents it, and
``--config FILE`` merges a YAML file over it (mappings merge key by key, other values
replace), so a file may change one gain or add one profile.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, model_validator

from envs.resources import CONFIG_DIR
from envs.sensors import GyroErrors, SensorErrors
from estimation.config import Config, ConfigError, read_yaml_mapping
from estimation.ins import ImuCalibration

DEFAULT_CONFIG_PATH = CONFIG_DIR / "ins_bench.yaml"
DEFAULT_SENSORS_PATH = CONFIG_DIR / "sensors.yaml"


class SineTerm(Config):
    """One sinusoid ``amplitude sin(2 pi f tau + phase)`` of the motion time tau."""

    amplitude: float = Field(default=0.0, allow_inf_nan=False)  # deg, or m/s^2 for translation
    frequency_hz: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)
    phase_deg: float = Field(default=0.0, allow_inf_nan=False)


class BumpTerm(Config):
    """A raised-cosine swing there and back: ``A (1 - cos(2 pi s / T)) / 2`` over ``T``.

    Peak rate ``pi A / T``; it starts at ``at_fraction`` of the motion time, so it stays
    inside shortened runs (``--seconds``).
    """

    amplitude_deg: float = Field(default=20.0, allow_inf_nan=False)
    duration_s: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)
    at_fraction: float = Field(default=0.5, ge=0.0, le=1.0)


class JointMotion(Config):
    """One stand joint: ``q = offset + rate S(tau) + E(tau) sum(sines) + sum(bumps)``.

    ``E`` is the smooth start envelope of the profile and ``S`` its integral, so a turn
    (``rate_deg_s``) starts without a jump in rate.
    """

    offset_deg: float = Field(default=0.0, allow_inf_nan=False)
    rate_deg_s: float = Field(default=0.0, allow_inf_nan=False)
    sines: list[SineTerm] = Field(default_factory=list)
    bumps: list[BumpTerm] = Field(default_factory=list)


class TranslationMotion(Config):
    """World-frame acceleration of the platform (m/s^2) per axis: ``E(tau) sum(sines)``."""

    x: list[SineTerm] = Field(default_factory=list)
    y: list[SineTerm] = Field(default_factory=list)
    z: list[SineTerm] = Field(default_factory=list)


def _level(offset: float) -> JointMotion:
    return JointMotion(offset_deg=offset)


class ProfileConfig(Config):
    """One stand motion profile (SPEC I5): three joint motions and a translation.

    The nominal level pose of the I5 stand is ``q = (0, 90, -90)`` deg (platform z up); q1 is
    yaw about world z, q2 and q3 tilt the platform about two horizontal axes.
    """

    kind: Literal["stand"] = "stand"
    description: str = ""
    seconds: float | None = Field(default=None, gt=0.0)  # None: the bench's motion_seconds
    ramp_s: float = Field(default=2.0, ge=0.0, allow_inf_nan=False)
    q1: JointMotion = Field(default_factory=lambda: _level(0.0))
    q2: JointMotion = Field(default_factory=lambda: _level(90.0))
    q3: JointMotion = Field(default_factory=lambda: _level(-90.0))
    translation: TranslationMotion = Field(default_factory=TranslationMotion)


class RobotWalkProfile(Config):
    """The robot's own simulated walk, replayed through the bench's sensor models.

    ``scenarios`` (names in ``suite``, a file under configs/) walk back to back in order,
    cycling, until the profile's motion seconds are filled (``seconds``; None: the bench's
    ``motion_seconds``); each episode is the whole plan, or its first ``episode_seconds``.
    Between episodes a standing bridge of ``bridge_s`` closes the tilt difference of the two
    standing poses. How the recording is made: :mod:`training.tools.ins_stand.robot_walk`.
    """

    kind: Literal["robot_walk"]
    description: str = ""
    seconds: float | None = Field(default=None, gt=0.0)  # None: the bench's motion_seconds
    mode: Literal["open-loop", "paper", "kajita"] = "paper"
    suite: str = Field(default="scenarios/suite.yaml", min_length=1)  # relative to configs/
    scenarios: list[str] = Field(default_factory=lambda: ["flat"], min_length=1)
    episode_seconds: float | None = Field(default=None, gt=0.0)  # None: the whole plan
    bridge_s: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)


def _profile_kind(value: Any) -> str:
    if isinstance(value, dict):
        return str(value.get("kind", "stand"))
    return str(getattr(value, "kind", "stand"))


AnyProfile = Annotated[
    Annotated[ProfileConfig, Tag("stand")] | Annotated[RobotWalkProfile, Tag("robot_walk")],
    Discriminator(_profile_kind),
]
"""A stand profile (no ``kind``, or ``kind: stand``) or a robot walk (``kind: robot_walk``)."""


class PaperGains(Config):
    """Gains of the paper's I8 vertical correction as printed (proportional only)."""

    vertical_gain: float = Field(default=0.5, ge=0.0, allow_inf_nan=False)
    vertical_window_s: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)


class OnlineBiasGains(PaperGains):
    """Variant 6 (beyond the paper): I8 plus the integral of its residual into a gyro bias."""

    online_bias_gain: float = Field(default=0.1, gt=0.0, allow_inf_nan=False)


class MahonyGains(Config):
    """ahrs Mahony gains (k_I = 0 is set after construction: ahrs rejects it in __init__)."""

    k_p: float = Field(default=0.1, gt=0.0, allow_inf_nan=False)
    k_i: float = Field(default=0.1, ge=0.0, allow_inf_nan=False)


class MadgwickGains(Config):
    """ahrs Madgwick gain (beta) for the IMU-only update."""

    gain: float = Field(default=0.01, gt=0.0, allow_inf_nan=False)


def _grid(*values: float) -> Any:
    return Field(default_factory=lambda: list(values), min_length=1)


class TuningGrid(Config):
    """The grids ``--tune`` searches over the drift sweep (seeds ``tune_seeds``).

    ``paper_*`` span variant 4 (I8 as printed), ``online_*`` variant 6 (all three gains
    jointly), ``mahony_*`` and ``madgwick_gain`` the ahrs filters.
    """

    paper_vertical_gain: list[float] = _grid(0.2, 0.5, 1.0, 2.0, 4.0)
    paper_vertical_window_s: list[float] = _grid(0.1, 0.25, 0.5, 1.0, 2.0)
    online_vertical_gain: list[float] = _grid(0.5, 1.0, 2.0)
    online_vertical_window_s: list[float] = _grid(0.5, 1.0, 2.0)
    online_bias_gain: list[float] = _grid(0.03, 0.1, 0.3, 1.0, 3.0)
    mahony_k_p: list[float] = _grid(0.03, 0.1, 0.3, 1.0)
    mahony_k_i: list[float] = _grid(0.0, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0)
    madgwick_gain: list[float] = _grid(0.001, 0.003, 0.01, 0.03, 0.1)


DriftModel = Literal["gauss_markov", "random_walk"]


class DriftLevel(Config):
    """One gyro drift of the sweep: the process and its drive (``envs.sensors.GyroErrors``).

    Gauss-Markov: ``d' = -d/tau + rw w(t)``, stationary sigma ``rw sqrt(tau/2)``; random walk:
    ``d' = rw w(t)``, sigma ``rw sqrt(t)``; both start at zero at the start of the rest.
    """

    description: str = ""
    model: DriftModel = "gauss_markov"
    drift_rate_rw: float = Field(default=1.2e-4, gt=0.0, allow_inf_nan=False)  # rad/s/sqrt(s)
    drift_tau_s: float | None = Field(default=None, gt=0.0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _tau_matches_model(self) -> DriftLevel:
        if self.model == "gauss_markov" and self.drift_tau_s is None:
            raise ValueError("drift_tau_s is required for a gauss_markov drift")
        if self.model == "random_walk" and self.drift_tau_s is not None:
            raise ValueError("drift_tau_s must be left out for a random_walk drift")
        return self

    def sigma_at(self, t_s: float) -> float:
        """1-sigma drift (rad/s) per axis ``t_s`` seconds after the start (from zero)."""
        if self.model == "random_walk":
            return self.drift_rate_rw * math.sqrt(t_s)
        tau = self.drift_tau_s
        assert tau is not None  # validated: a gauss_markov level has one
        return self.drift_rate_rw * math.sqrt(0.5 * tau * (1.0 - math.exp(-2.0 * t_s / tau)))

    def gyro_errors(self, base: GyroErrors) -> GyroErrors:
        """``base`` with this drift in place of its own (every other error kept)."""
        update: dict[str, Any] = {"drift_model": self.model, "drift_rate_rw": self.drift_rate_rw}
        if self.drift_tau_s is not None:
            update["drift_tau_s"] = self.drift_tau_s
        return GyroErrors.from_mapping({**base.to_dict(), **update})


def _default_levels() -> dict[str, DriftLevel]:
    rw = 1.2e-4  # configs/sensors.yaml's drive
    levels = {}
    for factor in (1, 3, 10):
        levels[f"gm_{factor}x"] = DriftLevel(
            model="gauss_markov", drift_rate_rw=factor * rw, drift_tau_s=100.0
        )
        levels[f"rw_{factor}x"] = DriftLevel(model="random_walk", drift_rate_rw=factor * rw)
    return levels


class DriftSweep(Config):
    """``--sweep``: profiles at several gyro drift levels, every variant, several seeds.

    Every profile runs at every level. Each level replaces only the gyro drift of the run's
    sensor errors. The data of one (profile, seed) use the same generator at every level
    (common random numbers), so levels differ by the drift alone. Reported figures are means
    over ``seeds``; ``--tune`` uses ``tune_seeds``.
    """

    profiles: list[str] = Field(default_factory=lambda: ["walking"], min_length=1)
    motion_seconds: float | None = Field(default=None, gt=0.0)  # None: the profile's
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2, 3, 4], min_length=1)
    levels: dict[str, DriftLevel] = Field(default_factory=_default_levels, min_length=1)


class BenchConfig(Config):
    """The whole INS bench run."""

    sample_hz: float = Field(default=100.0, gt=0.0, allow_inf_nan=False)
    motion_seconds: float = Field(default=60.0, gt=0.0, allow_inf_nan=False)
    rest_s: float = Field(default=4.0, gt=0.0, allow_inf_nan=False)
    seed: int = 0
    tune_seeds: list[int] = Field(default_factory=lambda: [1000, 1001, 1002, 1003, 1004])
    imu_calibration: ImuCalibration = Field(default_factory=ImuCalibration)
    # None: read configs/sensors.yaml (section ``errors``), else these values
    sensor_errors: SensorErrors | None = None
    paper: PaperGains = Field(default_factory=PaperGains)
    online_bias: OnlineBiasGains = Field(default_factory=OnlineBiasGains)
    # the paper-side variant whose gains configs/estimation.yaml ships (chosen by --tune)
    shipped: Literal["paper", "paper_online_bias"] = "paper_online_bias"
    mahony: MahonyGains = Field(default_factory=MahonyGains)
    madgwick: MadgwickGains = Field(default_factory=MadgwickGains)
    tuning: TuningGrid = Field(default_factory=TuningGrid)
    drift_sweep: DriftSweep = Field(default_factory=DriftSweep)
    profiles: dict[str, AnyProfile] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _sweep_profiles_are_configured(self) -> BenchConfig:
        names = self.drift_sweep.profiles
        unknown = [name for name in names if name not in self.profiles]
        if self.profiles and unknown:
            raise ValueError(
                f"drift_sweep.profiles {unknown} are not configured profiles "
                f"{sorted(self.profiles)}"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"drift_sweep.profiles {names} names a profile twice")
        if len(set(self.tune_seeds) & set(self.drift_sweep.seeds)) > 0:
            raise ValueError(
                f"tune_seeds {self.tune_seeds} and drift_sweep.seeds "
                f"{self.drift_sweep.seeds} must be disjoint (tune on other seeds than reported)"
            )
        return self

    def errors(self) -> SensorErrors:
        """The sensor errors of this run (configs/sensors.yaml unless given inline)."""
        if self.sensor_errors is not None:
            return self.sensor_errors
        if DEFAULT_SENSORS_PATH.exists():
            return SensorErrors.from_yaml(DEFAULT_SENSORS_PATH, section="errors")
        return SensorErrors()


def merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Deep merge: mappings merge key by key, any other value in ``override`` replaces."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_config(path: str | Path | None = None) -> BenchConfig:
    """configs/ins_bench.yaml (if present) with ``path`` merged over it, validated."""
    data: dict[str, Any] = (
        read_yaml_mapping(DEFAULT_CONFIG_PATH) if DEFAULT_CONFIG_PATH.exists() else {}
    )
    source = str(DEFAULT_CONFIG_PATH)
    if path is not None:
        data = merge(data, read_yaml_mapping(path))
        source = f"{source} + {path}"
    config = BenchConfig.from_mapping(data, source=source)
    if not config.profiles:
        raise ConfigError(f"no motion profiles configured ({source})")
    return config
