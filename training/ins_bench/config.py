"""Configuration of the INS bench: stand motion profiles, sensors, and the variants' gains.

Everything has an embedded default; ``configs/ins_bench.yaml`` restates and documents it, and
``--config FILE`` merges a YAML file over it (mappings merge key by key, other values
replace), so a file may change one gain or add one profile.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field

from envs.sensors import SensorErrors
from estimation.config import Config, ConfigError, read_yaml_mapping
from estimation.ins import ImuCalibration

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG_PATH = REPO_ROOT / "configs" / "ins_bench.yaml"
DEFAULT_SENSORS_PATH = REPO_ROOT / "configs" / "sensors.yaml"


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

    description: str = ""
    seconds: float | None = Field(default=None, gt=0.0)  # None: the bench's motion_seconds
    ramp_s: float = Field(default=2.0, ge=0.0, allow_inf_nan=False)
    q1: JointMotion = Field(default_factory=lambda: _level(0.0))
    q2: JointMotion = Field(default_factory=lambda: _level(90.0))
    q3: JointMotion = Field(default_factory=lambda: _level(-90.0))
    translation: TranslationMotion = Field(default_factory=TranslationMotion)


class PaperGains(Config):
    """Gains of the paper's I8 vertical correction (and the online-bias extension)."""

    vertical_gain: float = Field(default=0.5, ge=0.0, allow_inf_nan=False)
    vertical_window_s: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)
    online_bias_gain: float = Field(default=0.1, gt=0.0, allow_inf_nan=False)


class MahonyGains(Config):
    """ahrs Mahony gains (k_I = 0 is set after construction: ahrs rejects it in __init__)."""

    k_p: float = Field(default=0.1, gt=0.0, allow_inf_nan=False)
    k_i: float = Field(default=0.1, ge=0.0, allow_inf_nan=False)


class MadgwickGains(Config):
    """ahrs Madgwick gain (beta) for the IMU-only update."""

    gain: float = Field(default=0.01, gt=0.0, allow_inf_nan=False)


class TuningGrid(Config):
    """The small grids ``--tune`` searches on the tuning profile (seeds ``tune_seeds``)."""

    profile: str = "walking"
    vertical_gain: list[float] = Field(default_factory=lambda: [0.05, 0.1, 0.2, 0.5, 1.0])
    vertical_window_s: list[float] = Field(default_factory=lambda: [0.5, 1.0, 2.0, 4.0])
    online_bias_gain: list[float] = Field(
        default_factory=lambda: [0.001, 0.003, 0.01, 0.03, 0.1, 0.3]
    )
    mahony_k_p: list[float] = Field(default_factory=lambda: [0.01, 0.03, 0.1, 0.3, 1.0])
    mahony_k_i: list[float] = Field(default_factory=lambda: [0.0, 0.001, 0.01, 0.03, 0.1])
    madgwick_gain: list[float] = Field(default_factory=lambda: [0.001, 0.003, 0.01, 0.03, 0.1])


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
    mahony: MahonyGains = Field(default_factory=MahonyGains)
    madgwick: MadgwickGains = Field(default_factory=MadgwickGains)
    tuning: TuningGrid = Field(default_factory=TuningGrid)
    profiles: dict[str, ProfileConfig] = Field(default_factory=dict)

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
