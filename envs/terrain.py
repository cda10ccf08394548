"""Support surface unlike the model (SPEC intro): tilted and stepped tiles, a heightfield.

The plan assumes a flat floor at z = 0; these families make the real ground differ from it,
by editing the ``MjSpec`` before compile:

- ``tiles``: a grid of box tiles along the walking path (+x), each with its top face centred
  at z = offset (uniform in ``±max_step_m``) and tilted by an angle uniform in
  ``[0, max_tilt_deg]`` about a horizontal axis of uniform direction. The tilt turns about the
  top-face centre, so the top stays at z ≈ offset. Flat pads (top at z = 0) lie before and
  after the tiles; the robot starts on the first.
- ``heightfield``: a MuJoCo hfield of smooth random bumps (Gaussian-filtered white noise,
  feature size ``wavelength_m``), scaled so its largest |height| is ``amplitude_m``, faded to
  z = 0 before ``start_x_m``, after the path and at its sides.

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

import math
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray
from pydantic import Field
from scipy.ndimage import gaussian_filter

from envs.contact import copy_contact
from envs.disturbances import Disturbance, smoothstep
from estimation.config import Config
from estimation.rotations import exp_so3

FloatArray = NDArray[np.float64]

FLOOR_GEOM = "floor"
"""The robot model's floor geom (envs.robot)."""
TERRAIN_GEOM_PREFIX = "terrain_"
"""Every geom (and the hfield asset) this module adds has a name starting with this."""
FLOOR_CLEARANCE_M = 0.02  # floor sits this far below the lowest terrain point
TILE_EMBED_M = 0.01  # tiles reach this far below the lowered floor (no floating tiles)
HFIELD_BASE_M = 0.05  # depth of the hfield's solid base below its lowest point
_INSIDE_TOL_M = 1e-9


def is_ground_geom(name: str | None) -> bool:
    """True for the floor and every terrain geom: contacts with these are foot-ground."""
    return name is not None and (name == FLOOR_GEOM or name.startswith(TERRAIN_GEOM_PREFIX))


class _RegionConfig(Config):
    """Where the terrain lies: x from ``start_x_m`` for ``length_m``, ``width_m`` across."""

    start_x_m: float = Field(default=0.3, description="m; terrain starts here (flat before)")
    length_m: float = Field(
        default=4.0, gt=0.0, le=50.0, description="m; along the walking path (+x)"
    )
    width_m: float = Field(default=0.8, gt=0.0, le=10.0, description="m; across the path")
    y_centre_m: float = Field(default=0.0, description="m; lateral centre of the terrain")
    pad_m: float = Field(default=1.5, ge=0.0, le=10.0, description="m; flat z = 0 before and after")


class TilesConfig(_RegionConfig):
    """Tilted and/or stepped tiles (module docstring); at least one magnitude should be > 0."""

    family: Literal["tiles"] = "tiles"
    max_tilt_deg: float = Field(default=0.0, ge=0.0, le=20.0, description="deg; largest tile tilt")
    max_step_m: float = Field(default=0.0, ge=0.0, le=0.1, description="m; largest |height offset|")
    tile_length_m: float = Field(default=0.25, gt=0.02, le=5.0, description="m; along x")
    tile_width_m: float = Field(default=0.2, gt=0.02, le=5.0, description="m; across y")


class HeightfieldConfig(_RegionConfig):
    """Smooth random bumps (module docstring)."""

    family: Literal["heightfield"] = "heightfield"
    amplitude_m: float = Field(ge=0.0, le=0.2, description="m; largest |height|")
    wavelength_m: float = Field(default=0.4, gt=0.0, le=10.0, description="m; bump feature size")
    resolution_m: float = Field(default=0.02, gt=0.002, le=0.5, description="m; grid spacing")
    ramp_m: float = Field(default=0.3, ge=0.0, le=5.0, description="m; fade from flat at the edges")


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
