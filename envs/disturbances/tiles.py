"""Tilted and stepped box tiles along the walking path, the ``tiles`` terrain family
(``envs/disturbances/terrain.py`` describes the layout and the ground truth)."""

from __future__ import annotations

import math
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field

from envs.disturbances.base import FloatArray
from envs.disturbances.family import Family
from envs.disturbances.terrain import (
    FLOOR_CLEARANCE_M,
    TERRAIN_GEOM_PREFIX,
    RegionConfig,
    Terrain,
)
from estimation.rotations import exp_so3

TILE_EMBED_M = 0.01  # tiles reach this far below the lowered floor (no floating tiles)
_INSIDE_TOL_M = 1e-9


class TilesConfig(RegionConfig):
    """Tilted and/or stepped tiles (module docstring); at least one magnitude should be > 0."""

    family: Literal["tiles"] = "tiles"
    max_tilt_deg: float = Field(default=0.0, ge=0.0, le=20.0, description="deg; largest tile tilt")
    max_step_m: float = Field(default=0.0, ge=0.0, le=0.1, description="m; largest |height offset|")
    tile_length_m: float = Field(default=0.25, gt=0.02, le=5.0, description="m; along x")
    tile_width_m: float = Field(default=0.2, gt=0.02, le=5.0, description="m; across y")


class TileTerrain(Terrain):
    """Tilted / stepped box tiles (``tiles`` family)."""

    family = "tiles"

    def __init__(self, config: TilesConfig) -> None:
        super().__init__()
        self.config = config
        self.top_centres: FloatArray = np.zeros((0, 3))  # (N, 3) top-face centres
        self.rotations: FloatArray = np.zeros((0, 3, 3))  # (N, 3, 3) world <- tile
        self.half_xy: FloatArray = np.zeros((0, 2))  # (N, 2) top-face half sizes
        self.box_centres: FloatArray = np.zeros((0, 3))  # (N, 3) as compiled
        self.box_half: FloatArray = np.zeros((0, 3))  # (N, 3) half sizes as compiled
        self.tilts_rad: FloatArray = np.zeros(0)
        self.offsets_m: FloatArray = np.zeros(0)

    def _layout(self, rng: np.random.Generator) -> int:
        """Draw the tiles (and pads, the last two boxes, untilted at z = 0); return #tiles."""
        cfg = self.config
        rows = max(1, round(cfg.length_m / cfg.tile_length_m))
        cols = max(1, round(cfg.width_m / cfg.tile_width_m))
        length, width = rows * cfg.tile_length_m, cols * cfg.tile_width_m
        x_edges = cfg.start_x_m + cfg.tile_length_m * np.arange(rows)
        y_edges = cfg.y_centre_m - width / 2.0 + cfg.tile_width_m * np.arange(cols)
        count = rows * cols
        tilts = rng.uniform(0.0, math.radians(cfg.max_tilt_deg), size=count)
        azimuths = rng.uniform(0.0, 2.0 * math.pi, size=count)
        offsets = rng.uniform(-cfg.max_step_m, cfg.max_step_m, size=count)
        centres: list[tuple[float, float, float]] = []
        rotations: list[FloatArray] = []
        halves: list[tuple[float, float]] = []
        for index, (i, j) in enumerate(np.ndindex(rows, cols)):
            centres.append(
                (
                    float(x_edges[i]) + cfg.tile_length_m / 2.0,
                    float(y_edges[j]) + cfg.tile_width_m / 2.0,
                    float(offsets[index]),
                )
            )
            axis = np.array([math.cos(azimuths[index]), math.sin(azimuths[index]), 0.0])
            rotations.append(exp_so3(tilts[index] * axis))
            halves.append((cfg.tile_length_m / 2.0, cfg.tile_width_m / 2.0))
        if cfg.pad_m > 0.0:
            for x_centre in (
                cfg.start_x_m - cfg.pad_m / 2.0,
                cfg.start_x_m + length + cfg.pad_m / 2,
            ):
                centres.append((x_centre, cfg.y_centre_m, 0.0))
                rotations.append(np.eye(3))
                halves.append((cfg.pad_m / 2.0, width / 2.0))
        self.top_centres = np.array(centres, dtype=np.float64)
        self.rotations = np.array(rotations)
        self.half_xy = np.array(halves, dtype=np.float64)
        self.tilts_rad, self.offsets_m = tilts, offsets
        return count

    def _corner_depths(self) -> FloatArray:
        """Lowest z of each box's top face (its corners)."""
        signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=np.float64)
        corners = np.einsum(
            "nij,nkj->nki", self.rotations[:, :, :2], signs[None] * self.half_xy[:, None]
        )
        return (self.top_centres[:, None, 2] + corners[:, :, 2]).min(axis=1)

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        floor = self._floor(spec)
        tiles = self._layout(rng)
        lowest = self._corner_depths()
        self.floor_z = min(0.0, float(lowest.min())) - FLOOR_CLEARANCE_M
        floor.pos = np.array([floor.pos[0], floor.pos[1], self.floor_z])
        names, box_centres, box_half = [], [], []
        shade = np.random.default_rng(0)  # fixed colours: the seed only changes geometry
        for index in range(self.top_centres.shape[0]):
            rotation = self.rotations[index]
            a, b = self.half_xy[index]
            reach = float(np.hypot(a, b))
            half_thickness = (
                0.5 * (self.top_centres[index, 2] - self.floor_z + reach) + TILE_EMBED_M
            )
            is_tile = index < tiles
            if is_tile:
                name = f"{TERRAIN_GEOM_PREFIX}tile_{index}"
            else:
                name = f"{TERRAIN_GEOM_PREFIX}pad_{'start' if index == tiles else 'end'}"
            grey = 0.45 + 0.25 * shade.random() if is_tile else 0.6
            geom = self._add_geom(spec, floor, name, np.array([grey, grey, 0.9 * grey + 0.05, 1.0]))
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = np.array([a, b, half_thickness])
            geom.pos = self.top_centres[index] - half_thickness * rotation[:, 2]
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, rotation.ravel())
            geom.quat = quat
            names.append(name)
            box_centres.append(np.array(geom.pos, dtype=np.float64))
            box_half.append(np.array(geom.size, dtype=np.float64))
        self.box_centres, self.box_half = np.array(box_centres), np.array(box_half)
        self.geom_names = tuple(names)
        self._built = True

    def _upper_surface(self, x: float, y: float) -> tuple[float, FloatArray]:
        """Highest point of any box over (x, y) and the outward normal of the face there.

        Slab method on the vertical line through (x, y) in each box's frame: the line is
        inside box n for z in the intersection of ``|a_k + z d_k| <= h_k`` (k = 0, 1, 2), with
        ``a = Rᵀ((x, y, 0) − c)`` and ``d = Rᵀ e_z``; the top of that interval is where a ray
        cast downward first hits the box (side faces included, as MuJoCo's ray sees them).
        """
        up = np.array([0.0, 0.0, 1.0])
        if self.box_centres.shape[0] == 0:
            return self.floor_z, up
        offset = np.array([x, y, 0.0]) - self.box_centres
        along = np.einsum("nji,nj->ni", self.rotations, offset)  # a (N, 3)
        slope = self.rotations[:, 2, :]  # d = Rᵀ e_z (N, 3)
        with np.errstate(divide="ignore", invalid="ignore"):
            bound_a = (-self.box_half - along) / slope
            bound_b = (self.box_half - along) / slope
        flat = np.abs(slope) < 1e-12  # line parallel to that slab: inside or never
        outside = flat & (np.abs(along) > self.box_half)
        low = np.where(flat, -np.inf, np.minimum(bound_a, bound_b))
        high = np.where(flat, np.inf, np.maximum(bound_a, bound_b))
        top = high.min(axis=1)
        hit = (low.max(axis=1) <= top + _INSIDE_TOL_M) & ~outside.any(axis=1)
        top = np.where(hit, top, -np.inf)
        best = int(np.argmax(top))
        if not np.isfinite(top[best]) or top[best] < self.floor_z:
            return self.floor_z, up
        face = int(np.argmin(high[best]))  # the slab whose upper bound is the exit point
        sign = 1.0 if slope[best, face] > 0.0 else -1.0  # moving up leaves through +face
        return float(top[best]), sign * self.rotations[best, :, face]

    def ground_height(self, x: float, y: float) -> float:
        self._require_built()
        return self._upper_surface(float(x), float(y))[0]

    def ground_normal(self, x: float, y: float) -> FloatArray:
        self._require_built()
        return self._upper_surface(float(x), float(y))[1].copy()

    def describe(self) -> str:
        cfg = self.config
        drawn = ""
        if self.tilts_rad.size:
            drawn = (
                f" (drawn: max tilt {math.degrees(float(self.tilts_rad.max())):.2f}°, "
                f"max |step| {1e3 * float(np.abs(self.offsets_m).max()):.1f} mm)"
            )
        return (
            f"tiles {cfg.tile_length_m:g}×{cfg.tile_width_m:g} m, tilt ≤ {cfg.max_tilt_deg:g}°, "
            f"step ≤ {1e3 * cfg.max_step_m:g} mm{drawn}"
        )


FAMILY = Family(
    name="tiles",
    config=TilesConfig,
    build=lambda config, rng: TileTerrain(config),
    magnitudes=("max_tilt_deg", "max_step_m"),
    kind="terrain",
)
