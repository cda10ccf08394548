"""Landing errors (SPEC D: "landing is never exact"): the new foot does not land where the
plan says, the ``landing_errors`` family."""

from __future__ import annotations

import math
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field, model_validator

from envs.disturbances.base import Disturbance, FloatArray, smoothstep
from envs.disturbances.family import Family, FamilyConfig
from envs.gait import PlanSample
from envs.sides import SIDES

MAX_FOOTSTEPS = 4096  # landing errors are drawn for this many footsteps
_ZERO_OFFSET = np.zeros((2, 6))
_ZERO_OFFSET.setflags(write=False)


class LandingErrorsConfig(FamilyConfig):
    """Per-footstep pose errors of the landing foot, uniform in ± the given magnitudes.

    Δx, Δy in ``±position_m``, Δz in ``±height_m`` (negative: the foot is commanded into the
    ground), roll Δα and pitch Δβ in ``±tilt_deg``, yaw Δγ in ``±yaw_deg``. The offset ramps
    in (smoothstep) between swing phases ``ramp_start`` and ``ramp_end`` and stays until the
    foot next lifts off, where it ramps out the same way during the next swing.
    """

    family: Literal["landing_errors"] = "landing_errors"
    position_m: float = Field(default=0.0, ge=0.0, le=0.1, description="m; Δx, Δy magnitude")
    height_m: float = Field(default=0.0, ge=0.0, le=0.05, description="m; Δz magnitude")
    tilt_deg: float = Field(default=0.0, ge=0.0, le=15.0, description="deg; Δα, Δβ magnitude")
    yaw_deg: float = Field(default=0.0, ge=0.0, le=30.0, description="deg; Δγ magnitude")
    ramp_start: float = Field(
        default=0.5, ge=0.0, lt=1.0, description="swing phase where ramp begins"
    )
    ramp_end: float = Field(default=0.95, gt=0.0, le=1.0, description="swing phase where ramp ends")

    @model_validator(mode="after")
    def _check(self) -> LandingErrorsConfig:
        if self.ramp_end <= self.ramp_start:
            raise ValueError(f"ramp_end={self.ramp_end} must exceed ramp_start={self.ramp_start}")
        return self


class LandingErrors(Disturbance):
    """Landing errors (SPEC D: "landing is never exact"), an offset the plan does not know.

    Footstep k (``plan.footsteps[k]``, the landing that ends step k) gets the offset
    ``offsets[k]`` (drawn at :meth:`reset`). The offset of a foot is a function of the plan
    sample alone: in contact, that of its last landing (zero before its first); in swing
    during step k, a smoothstep blend from its previous landing's offset to ``offsets[k]``.
    The gait alternates feet, so footstep k is the swing foot of step k and, in the double
    support of step k, the new foot landed footstep k − 1 and the old foot footstep k − 2.
    Which foot swings first is learned from the first swing or double-support sample seen.
    """

    family = "landing_errors"

    def __init__(self, config: LandingErrorsConfig) -> None:
        self.config = config
        self.offsets: FloatArray = np.zeros((MAX_FOOTSTEPS, 6))
        self._first_swing: int | None = None  # SIDES index of footstep 0's foot

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        cfg = self.config
        scale = np.array(
            [cfg.position_m, cfg.position_m, cfg.height_m]
            + [math.radians(cfg.tilt_deg)] * 2
            + [math.radians(cfg.yaw_deg)]
        )
        self.offsets = rng.uniform(-1.0, 1.0, size=(MAX_FOOTSTEPS, 6)) * scale
        self._first_swing = None

    def _learn_sides(self, sample: PlanSample) -> None:
        k = int(sample.step_index)
        side: int | None = None
        if sample.support in SIDES:
            side = 1 - SIDES.index(sample.support)  # the swing foot of step k
        elif sample.old_foot is not None and k >= 1:
            side = SIDES.index(sample.old_foot)  # old foot = the foot that swings in step k
        if side is not None and k >= 0:
            self._first_swing = (side - k) % 2

    def _landing_offset(self, k: int) -> FloatArray:
        if k < 0:
            return _ZERO_OFFSET[0]
        if k >= MAX_FOOTSTEPS:
            raise ValueError(f"sample.step_index: more than {MAX_FOOTSTEPS} footsteps")
        return self.offsets[k]

    def foot_offset(self, sample: PlanSample) -> FloatArray:
        k = int(sample.step_index)
        if k <= 0 and sample.support == "double":
            return np.zeros((2, 6))  # standing or first weight shift: nothing has landed yet
        if self._first_swing is None:
            self._learn_sides(sample)
        if self._first_swing is None:
            raise ValueError(
                "sample: cannot tell which foot landed last (no swing or double-support sample "
                "with an old foot seen yet)"
            )
        out = np.zeros((2, 6))
        swinging = sample.support in SIDES
        for side in range(2):
            # Latest footstep index ≤ k that belongs to this foot (footstep j is foot
            # (first + j) % 2). In step k's double support, footstep k has not landed yet.
            landed_by = k if swinging else k - 1
            last = landed_by if (self._first_swing + landed_by) % 2 == side else landed_by - 1
            if swinging and side != (self._first_swing + k) % 2:
                out[side] = self._landing_offset(last)
            elif swinging:
                cfg = self.config
                phase = float(sample.swing_phase)
                blend = smoothstep((phase - cfg.ramp_start) / (cfg.ramp_end - cfg.ramp_start))
                before = self._landing_offset(k - 2)
                out[side] = before + blend * (self._landing_offset(k) - before)
            else:
                out[side] = self._landing_offset(last)
        return out

    def describe(self) -> str:
        cfg = self.config
        return (
            f"landing errors: ±{cfg.position_m * 1e3:g} mm xy, ±{cfg.height_m * 1e3:g} mm z, "
            f"±{cfg.tilt_deg:g}° tilt, ±{cfg.yaw_deg:g}° yaw"
        )


FAMILY = Family(
    name="landing_errors",
    config=LandingErrorsConfig,
    build=lambda config, rng: LandingErrors(config),
    magnitudes=("position_m", "height_m", "tilt_deg", "yaw_deg"),
    kind="repeatable",  # the offsets of two entries add
)
