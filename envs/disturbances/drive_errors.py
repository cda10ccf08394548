"""Drives of limited dynamic accuracy (SPEC intro): servo lag and gain error, the
``drive_errors`` family."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from envs.disturbances.base import KP_SCALE_FIELD, SERVO_LAG_FIELD, Disturbance
from envs.disturbances.family import Family, FamilyConfig


class DriveErrorsConfig(FamilyConfig):
    """Drives of limited dynamic accuracy: first-order lag and a kp gain error.

    The episode's values are ``servo_lag_s · (1 + u₁)`` and ``kp_scale · (1 + u₂)`` with
    ``u₁, u₂`` uniform in ``±spread_fraction`` (0: exactly the configured values).
    """

    family: Literal["drive_errors"] = "drive_errors"
    servo_lag_s: float = Field(
        default=0.0, ge=0.0, le=0.5, description="s; servo lag time constant"
    )
    kp_scale: float = Field(default=1.0, gt=0.0, le=10.0, description="multiplier on actuator kp")
    spread_fraction: float = Field(default=0.0, ge=0.0, lt=1.0, description="per-episode spread")


class DriveErrors(Disturbance):
    """Drives of limited accuracy (SPEC intro), as ``RobotConfig`` overrides.

    The values are drawn when the object is built (they are needed before the spec is built,
    which is before any other hook).
    """

    family = "drive_errors"

    def __init__(self, config: DriveErrorsConfig, rng: np.random.Generator) -> None:
        self.config = config
        spread = config.spread_fraction
        lag_factor, kp_factor = 1.0 + rng.uniform(-spread, spread, size=2)
        self.servo_lag_s = config.servo_lag_s * float(lag_factor)
        self.kp_scale = config.kp_scale * float(kp_factor)

    def robot_overrides(self) -> dict[str, float]:
        return {SERVO_LAG_FIELD: self.servo_lag_s, KP_SCALE_FIELD: self.kp_scale}

    def describe(self) -> str:
        return f"drive errors: servo lag {self.servo_lag_s * 1e3:.1f} ms, kp ×{self.kp_scale:.3f}"


FAMILY = Family(
    name="drive_errors",
    config=DriveErrorsConfig,
    build=DriveErrors,  # draws its values when built: they are needed before the spec is
    magnitudes=("servo_lag_s", "spread_fraction"),
    gains=("kp_scale",),
    kind="single",  # each RobotConfig field is overridden once
)
