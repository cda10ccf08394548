"""Simplified planning model (SPEC intro): torso mass, CoM and inertia errors, the
``mass_errors`` family."""

from __future__ import annotations

import math
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field

from envs.disturbances.base import Disturbance, body_id, unit_azimuth
from envs.disturbances.family import Family, FamilyConfig
from envs.robot import TORSO_BODY


class MassErrorsConfig(FamilyConfig):
    """The real torso differs from the model the plan and the IK were made for.

    ``added_mass_kg`` is added to (sign ``+``) or removed from (``-``) the torso mass;
    ``com_offset_m`` shifts its centre of mass horizontally in the torso frame, toward
    ``com_azimuth_deg`` (0 = torso +x, forward) or a random direction; ``inertia_fraction``
    scales its principal moments by ``1 ± inertia_fraction``. ``sign`` = ``random`` draws the
    signs of the mass and inertia errors independently per episode.
    """

    family: Literal["mass_errors"] = "mass_errors"
    added_mass_kg: float = Field(default=0.0, ge=0.0, description="kg; magnitude of the mass error")
    com_offset_m: float = Field(default=0.0, ge=0.0, le=0.2, description="m; horizontal CoM shift")
    com_azimuth_deg: float | None = Field(
        default=None, description="deg in the torso frame; None=random"
    )
    inertia_fraction: float = Field(
        default=0.0, ge=0.0, lt=1.0, description="relative inertia error"
    )
    sign: Literal["random", "plus", "minus"] = "random"
    body: str = Field(default=TORSO_BODY, min_length=1, description="body edited")


class MassErrors(Disturbance):
    """Simplified planning model (SPEC intro): edit the torso's inertial in the spec.

    The nominal inertial is read from a compile of the unedited spec (it may come from the
    geoms); the body then gets an explicit inertial with the drawn errors. Everything that
    plans (gait, IK) must keep using the nominal robot.
    """

    family = "mass_errors"

    def __init__(self, config: MassErrorsConfig) -> None:
        self.config = config
        self.mass_delta_kg = 0.0
        self.com_delta_m = np.zeros(3)
        self.inertia_scale = 1.0
        self.nominal_mass_kg = math.nan

    def _sign(self, rng: np.random.Generator) -> float:
        if self.config.sign == "plus":
            return 1.0
        if self.config.sign == "minus":
            return -1.0
        return 1.0 if rng.random() < 0.5 else -1.0

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        cfg = self.config
        body = spec.body(cfg.body)
        if body is None:
            raise ValueError(f"mass_errors.body: the spec has no body named {cfg.body!r}")
        if spec.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
            raise ValueError("mass_errors: compiler inertiafromgeom='true' ignores body inertials")
        nominal = spec.compile()
        index = body_id(nominal, cfg.body, "mass_errors.body")
        mass = float(nominal.body_mass[index])
        self.nominal_mass_kg = mass
        self.mass_delta_kg = self._sign(rng) * cfg.added_mass_kg
        if mass + self.mass_delta_kg <= 0.0:
            raise ValueError(
                f"mass_errors.added_mass_kg={cfg.added_mass_kg} would leave {cfg.body} with "
                f"mass {mass + self.mass_delta_kg:.3g} kg"
            )
        self.inertia_scale = 1.0 + self._sign(rng) * cfg.inertia_fraction
        azimuth = (
            math.radians(cfg.com_azimuth_deg)
            if cfg.com_azimuth_deg is not None
            else float(rng.uniform(0.0, 2.0 * math.pi))
        )
        self.com_delta_m = cfg.com_offset_m * unit_azimuth(azimuth)
        body.explicitinertial = True
        body.mass = mass + self.mass_delta_kg
        body.ipos = nominal.body_ipos[index] + self.com_delta_m
        body.iquat = nominal.body_iquat[index].copy()
        body.fullinertia = [math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]
        body.inertia = nominal.body_inertia[index] * self.inertia_scale

    def describe(self) -> str:
        cfg = self.config
        return (
            f"mass errors on {cfg.body}: Δm {self.mass_delta_kg:+.2f} kg, "
            f"ΔCoM ({self.com_delta_m[0]:+.3f}, {self.com_delta_m[1]:+.3f}) m, "
            f"inertia ×{self.inertia_scale:.2f}"
        )


FAMILY = Family(
    name="mass_errors",
    config=MassErrorsConfig,
    build=lambda config, rng: MassErrors(config),
    magnitudes=("added_mass_kg", "com_offset_m", "inertia_fraction"),
    kind="single",  # one torso inertial: two edits of it would not compose
)
