"""The stand run's configuration as the command line sets it over the config file."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from envs.sensors import GyroErrors, SensorErrors
from training.tools.ins_stand.config import BenchConfig, load_config

SENSOR_ERROR_MODES = ("config", "ideal", "cross_axis_only")


def _errors(mode: str, config: BenchConfig) -> SensorErrors:
    if mode == "ideal":
        return SensorErrors.ideal()
    if mode == "cross_axis_only":
        ideal = SensorErrors.ideal()
        return ideal.model_copy(
            update={"gyro": GyroErrors.ideal().model_copy(update={"cross_axis": True})}
        )
    return config.errors()


def configure(
    *,
    config_file: str | None,
    sensor_errors: str,
    seed: int | None = None,
    seconds: float | None = None,
    profiles: Sequence[str] | None = None,
) -> BenchConfig:
    """The run's config: ``configs/ins_bench.yaml`` with ``config_file`` merged over it, then
    the command line's overrides (the sensor errors, the seed, the motion's length)."""
    config = load_config(config_file)
    update: dict[str, Any] = {"sensor_errors": _errors(sensor_errors, config)}
    if seed is not None:
        update["seed"] = seed
    if seconds is not None:
        if seconds <= 0.0:
            raise ValueError(f"--seconds must be positive, got {seconds}")
        update["motion_seconds"] = seconds
        update["profiles"] = {
            name: p.model_copy(update={"seconds": None}) for name, p in config.profiles.items()
        }
        update["drift_sweep"] = config.drift_sweep.model_copy(update={"motion_seconds": None})
    if profiles:
        unknown = [name for name in profiles if name not in config.profiles]
        if unknown:
            raise ValueError(f"unknown profile(s) {unknown}; known: {list(config.profiles)}")
    return BenchConfig.from_mapping({**config.to_dict(), **_plain(update)})


def _plain(update: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in update.items():
        if isinstance(value, dict):
            out[key] = {k: v.to_dict() if hasattr(v, "to_dict") else v for k, v in value.items()}
        elif hasattr(value, "to_dict"):
            out[key] = value.to_dict()
        else:
            out[key] = value
    return out
