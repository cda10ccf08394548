"""Smooth random bumps as a MuJoCo hfield, the ``heightfield`` terrain family
(``envs/disturbances/terrain.py`` describes the field and the ground truth)."""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np
from pydantic import Field
from scipy.ndimage import gaussian_filter

from envs.disturbances.base import FloatArray, smoothstep
from envs.disturbances.family import Family
from envs.disturbances.terrain import (
    FLOOR_CLEARANCE_M,
    TERRAIN_GEOM_PREFIX,
    RegionConfig,
    Terrain,
)

HFIELD_BASE_M = 0.05  # depth of the hfield's solid base below its lowest point


class HeightfieldConfig(RegionConfig):
    """Smooth random bumps (module docstring)."""

    family: Literal["heightfield"] = "heightfield"
    amplitude_m: float = Field(ge=0.0, le=0.2, description="m; largest |height|")
    wavelength_m: float = Field(default=0.4, gt=0.0, le=10.0, description="m; bump feature size")
    resolution_m: float = Field(default=0.02, gt=0.002, le=0.5, description="m; grid spacing")
    ramp_m: float = Field(default=0.3, ge=0.0, le=5.0, description="m; fade from flat at the edges")


class HeightfieldTerrain(Terrain):
    """Smooth random bumps as a MuJoCo hfield (``heightfield`` family)."""

    family = "heightfield"

    def __init__(self, config: HeightfieldConfig) -> None:
        super().__init__()
        self.config = config
        self.heights: FloatArray = np.zeros((0, 0))  # (nrow, ncol) absolute z, row = y
        self.x0 = self.y0 = 0.0  # grid origin (corner at row 0, col 0)
        self.dx = self.dy = 1.0

    def _fade(self, coords: FloatArray, low: float, high: float) -> FloatArray:
        ramp = self.config.ramp_m
        if ramp <= 0.0:
            return ((coords >= low) & (coords <= high)).astype(np.float64)
        rise = np.vectorize(smoothstep)((coords - low) / ramp)
        fall = np.vectorize(smoothstep)((high - coords) / ramp)
        return np.asarray(rise * fall, dtype=np.float64)

    def _draw(self, rng: np.random.Generator) -> None:
        cfg = self.config
        x_low, x_high = cfg.start_x_m - cfg.pad_m, cfg.start_x_m + cfg.length_m + cfg.pad_m
        y_low, y_high = cfg.y_centre_m - cfg.width_m / 2.0, cfg.y_centre_m + cfg.width_m / 2.0
        ncol = max(2, round((x_high - x_low) / cfg.resolution_m) + 1)
        nrow = max(2, round((y_high - y_low) / cfg.resolution_m) + 1)
        xs, ys = np.linspace(x_low, x_high, ncol), np.linspace(y_low, y_high, nrow)
        noise = rng.standard_normal((nrow, ncol))
        sigma_cells = cfg.wavelength_m / 4.0 / cfg.resolution_m
        bumps = gaussian_filter(noise, sigma=sigma_cells, mode="reflect")
        window = np.outer(
            self._fade(ys, y_low, y_high),
            self._fade(xs, cfg.start_x_m, cfg.start_x_m + cfg.length_m),
        )
        shaped = bumps * window
        peak = float(np.abs(shaped).max())
        self.heights = cfg.amplitude_m * shaped / peak if peak > 0.0 else np.zeros_like(shaped)
        self.x0, self.y0 = x_low, y_low
        self.dx, self.dy = xs[1] - xs[0], ys[1] - ys[0]

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        floor = self._floor(spec)
        self._draw(rng)
        nrow, ncol = self.heights.shape
        low, high = float(self.heights.min()), float(self.heights.max())
        span = max(high - low, 1e-9)  # a flat field still compiles
        # MuJoCo stores elevation as float32 and rescales it to [0, 1]: keep ground truth on
        # exactly the numbers it will use.
        normalised = ((self.heights - low) / span).astype(np.float32)
        self.heights = low + normalised.astype(np.float64) * span
        self.floor_z = low - FLOOR_CLEARANCE_M
        floor.pos = np.array([floor.pos[0], floor.pos[1], self.floor_z])
        name = f"{TERRAIN_GEOM_PREFIX}hfield"
        hfield = spec.add_hfield()
        hfield.name = name
        hfield.nrow, hfield.ncol = nrow, ncol
        half_x, half_y = 0.5 * self.dx * (ncol - 1), 0.5 * self.dy * (nrow - 1)
        hfield.size = np.array([half_x, half_y, span, FLOOR_CLEARANCE_M + HFIELD_BASE_M])
        hfield.userdata = normalised.ravel().tolist()
        geom = self._add_geom(spec, floor, name, np.array([0.55, 0.6, 0.5, 1.0]))
        geom.type = mujoco.mjtGeom.mjGEOM_HFIELD
        geom.hfieldname = name
        geom.pos = np.array([self.x0 + half_x, self.y0 + half_y, low])
        self.geom_names = (name,)
        self._built = True

    def _cell(self, x: float, y: float) -> tuple[int, int, float, float] | None:
        """(row, col, u, v) of the grid cell holding (x, y), None outside the grid."""
        nrow, ncol = self.heights.shape
        gx, gy = (x - self.x0) / self.dx, (y - self.y0) / self.dy
        if not (0.0 <= gx <= ncol - 1 and 0.0 <= gy <= nrow - 1):
            return None
        col, row = min(int(gx), ncol - 2), min(int(gy), nrow - 2)
        return row, col, gx - col, gy - row

    def _slopes(self, row: int, col: int, u: float, v: float) -> tuple[float, float, float]:
        """(z, ∂z/∂x, ∂z/∂y) on MuJoCo's triangle of the cell (diagonal (0,0)–(1,1))."""
        h = self.heights
        z00, z10, z01, z11 = h[row, col], h[row, col + 1], h[row + 1, col], h[row + 1, col + 1]
        if u >= v:  # triangle (0,0), (1,0), (1,1)
            z = z00 + u * (z10 - z00) + v * (z11 - z10)
            return z, (z10 - z00) / self.dx, (z11 - z10) / self.dy
        z = z00 + v * (z01 - z00) + u * (z11 - z01)  # triangle (0,0), (0,1), (1,1)
        return z, (z11 - z01) / self.dx, (z01 - z00) / self.dy

    def ground_height(self, x: float, y: float) -> float:
        self._require_built()
        cell = self._cell(float(x), float(y))
        return self.floor_z if cell is None else float(self._slopes(*cell)[0])

    def ground_normal(self, x: float, y: float) -> FloatArray:
        self._require_built()
        cell = self._cell(float(x), float(y))
        if cell is None:
            return np.array([0.0, 0.0, 1.0])
        _, slope_x, slope_y = self._slopes(*cell)
        normal = np.array([-slope_x, -slope_y, 1.0])
        return normal / np.linalg.norm(normal)

    def describe(self) -> str:
        cfg = self.config
        return (
            f"heightfield ±{1e3 * cfg.amplitude_m:g} mm, bumps ~{cfg.wavelength_m:g} m, "
            f"grid {cfg.resolution_m:g} m"
        )


FAMILY = Family(
    name="heightfield",
    config=HeightfieldConfig,
    build=lambda config, rng: HeightfieldTerrain(config),
    magnitudes=("amplitude_m",),
    kind="terrain",
)
