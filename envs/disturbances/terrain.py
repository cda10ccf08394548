"""Support surface unlike the model (SPEC intro): tilted and stepped tiles, a heightfield.

The plan assumes a flat floor at z = 0; the terrain families make the real ground differ
from it, by editing the ``MjSpec`` before compile. This module is what they share (the
region they cover, the floor they lower, ground truth); each family is a module of its own:

- ``tiles`` (``envs/disturbances/tiles.py``): a grid of box tiles along the walking path
  (+x), each with its top face centred at z = offset (uniform in ``±max_step_m``) and tilted
  by an angle uniform in ``[0, max_tilt_deg]`` about a horizontal axis of uniform direction.
  The tilt turns about the top-face centre, so the top stays at z ≈ offset. Flat pads (top
  at z = 0) lie before and after the tiles; the robot starts on the first.
- ``heightfield`` (``envs/disturbances/heightfield.py``): a MuJoCo hfield of smooth random
  bumps (Gaussian-filtered white noise, feature size ``wavelength_m``), scaled so its
  largest |height| is ``amplitude_m``, faded to z = 0 before ``start_x_m``, after the path
  and at its sides.

The original floor stays, lowered ``FLOOR_CLEARANCE_M`` below the lowest terrain point (it
catches a robot that walks off the terrain). Terrain geoms copy the floor's contact
parameters (friction, solref, solimp, condim, ...), so only the shape differs; their names
start with :data:`TERRAIN_GEOM_PREFIX` (:func:`is_ground_geom` tells ground geoms apart).

:meth:`Terrain.ground_height` and :meth:`Terrain.ground_normal` give the true surface for
grading (foot rocking against the ground, penetration); they are computed from the same
numbers handed to MuJoCo: box top faces exactly, the hfield by MuJoCo's own triangulation
(each grid cell split along its (+x, +y) diagonal). The controller is not told (that is the
disturbance); a gait that wants to be told may read them.
"""

from __future__ import annotations

import mujoco
from pydantic import Field

from envs.contact import copy_contact
from envs.disturbances.base import Disturbance, FloatArray
from envs.disturbances.family import FamilyConfig
from envs.robot import FLOOR_GEOM

TERRAIN_GEOM_PREFIX = "terrain_"
"""Every geom (and the hfield asset) a terrain family adds has a name starting with this."""
FLOOR_CLEARANCE_M = 0.02  # floor sits this far below the lowest terrain point


def is_ground_geom(name: str | None) -> bool:
    """True for the floor and every terrain geom: contacts with these are foot-ground."""
    return name is not None and (name == FLOOR_GEOM or name.startswith(TERRAIN_GEOM_PREFIX))


class RegionConfig(FamilyConfig):
    """Where the terrain lies: x from ``start_x_m`` for ``length_m``, ``width_m`` across."""

    start_x_m: float = Field(default=0.3, description="m; terrain starts here (flat before)")
    length_m: float = Field(
        default=4.0, gt=0.0, le=50.0, description="m; along the walking path (+x)"
    )
    width_m: float = Field(default=0.8, gt=0.0, le=10.0, description="m; across the path")
    y_centre_m: float = Field(default=0.0, description="m; lateral centre of the terrain")
    pad_m: float = Field(default=1.5, ge=0.0, le=10.0, description="m; flat z = 0 before and after")


class Terrain(Disturbance):
    """Base of the terrain families: owns ground truth once :meth:`apply_to_spec` has run."""

    shapes_ground = True

    def __init__(self) -> None:
        self.floor_z = 0.0
        self.geom_names: tuple[str, ...] = ()
        self._built = False

    def _require_built(self) -> None:
        if not self._built:
            raise RuntimeError(f"{type(self).__name__}: call apply_to_spec before ground queries")

    @staticmethod
    def _floor(spec: mujoco.MjSpec) -> mujoco.MjsGeom:
        floor = spec.geom(FLOOR_GEOM)
        if floor is None:
            raise ValueError(f"spec: the model has no geom named {FLOOR_GEOM!r} to lower")
        return floor

    @staticmethod
    def _add_geom(
        spec: mujoco.MjSpec, floor: mujoco.MjsGeom, name: str, rgba: FloatArray
    ) -> mujoco.MjsGeom:
        geom = spec.worldbody.add_geom()
        geom.name = name
        copy_contact(source=floor, target=geom)  # the same ground as the floor
        geom.rgba = rgba
        return geom
