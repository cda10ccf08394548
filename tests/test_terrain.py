"""Terrain families against MuJoCo's own geometry (mj_ray, compiled geom frames)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from envs.disturbances.heightfield import HeightfieldConfig, HeightfieldTerrain
from envs.disturbances.terrain import FLOOR_GEOM, Terrain
from envs.disturbances.tiles import TilesConfig, TileTerrain

FLOOR_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" friction="0.7 0.01 0.001" priority="1"/>
  </worldbody>
</mujoco>
"""

TILES = TilesConfig(max_tilt_deg=5.0, max_step_m=0.02, length_m=2.0)
HFIELD = HeightfieldConfig(amplitude_m=0.02, length_m=2.0, resolution_m=0.025)


def build(terrain: Terrain, seed: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec.from_string(FLOOR_XML)
    terrain.apply_to_spec(spec, np.random.default_rng(seed))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def ray_down(model: mujoco.MjModel, data: mujoco.MjData, x: float, y: float) -> tuple[float, int]:
    """Height of the first surface a ray cast straight down from z = 1 m meets, and its geom."""
    geom = np.zeros(1, dtype=np.int32)
    start = np.array([x, y, 1.0])
    distance = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
    assert distance >= 0.0, f"ray at ({x}, {y}) hit nothing"
    return 1.0 - distance, int(geom[0])


def sample_points(terrain_cfg: TilesConfig | HeightfieldConfig, count: int) -> np.ndarray:
    rng = np.random.default_rng(123)
    x = rng.uniform(
        terrain_cfg.start_x_m - 0.5, terrain_cfg.start_x_m + terrain_cfg.length_m + 0.5, count
    )
    half = terrain_cfg.width_m / 2.0
    y = rng.uniform(terrain_cfg.y_centre_m - half, terrain_cfg.y_centre_m + half, count)
    return np.column_stack([x, y])


@pytest.mark.parametrize(
    "terrain_cls, cfg",
    [(TileTerrain, TILES), (HeightfieldTerrain, HFIELD)],
    ids=["tiles", "heightfield"],
)
def test_ground_height_matches_ray_cast(
    terrain_cls: type, cfg: TilesConfig | HeightfieldConfig
) -> None:
    terrain = terrain_cls(cfg)
    model, data = build(terrain, seed=3)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    for x, y in sample_points(cfg, 400):
        truth, geom = ray_down(model, data, x, y)
        assert geom != floor, "the lowered floor must not show through the terrain"
        assert terrain.ground_height(x, y) == pytest.approx(truth, abs=1e-9)


def test_tile_top_and_normal_match_compiled_tile() -> None:
    terrain = TileTerrain(TILES)
    model, data = build(terrain, seed=5)
    tile_ids = [
        i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("terrain_tile_")
    ]
    assert len(tile_ids) == 8 * 4  # 2 m / 0.25 m rows × 0.8 m / 0.2 m columns
    tilts = []
    for gid in tile_ids:
        rotation = data.geom_xmat[gid].reshape(3, 3)
        half = model.geom_size[gid]
        top_centre = data.geom_xpos[gid] + half[2] * rotation[:, 2]
        x, y = top_centre[:2]
        truth, hit = ray_down(model, data, x, y)
        assert hit == gid
        assert truth == pytest.approx(top_centre[2], abs=1e-9)
        assert terrain.ground_height(x, y) == pytest.approx(top_centre[2], abs=1e-9)
        np.testing.assert_allclose(terrain.ground_normal(x, y), rotation[:, 2], atol=1e-9)
        tilts.append(math.degrees(math.acos(rotation[2, 2])))
        assert abs(top_centre[2]) <= TILES.max_step_m + 1e-9
    assert max(tilts) <= TILES.max_tilt_deg + 1e-9
    assert max(tilts) > 0.5 * TILES.max_tilt_deg  # 32 uniform draws: some tile is well tilted


def test_heightfield_normal_matches_ray_cast_slopes() -> None:
    terrain = HeightfieldTerrain(HFIELD)
    model, data = build(terrain, seed=7)
    step = 1e-4  # far below the 25 mm grid: both probes stay on the same triangle
    checked = 0
    for x, y in sample_points(HFIELD, 200):
        # keep the probes inside one triangle of the grid cell (away from cell edges/diagonal)
        u = ((x - terrain.x0) / terrain.dx) % 1.0
        v = ((y - terrain.y0) / terrain.dy) % 1.0
        if min(u, v, 1 - u, 1 - v, abs(u - v)) < 0.05:
            continue
        z0, _ = ray_down(model, data, x, y)
        zx, _ = ray_down(model, data, x + step, y)
        zy, _ = ray_down(model, data, x, y + step)
        expected = np.array([-(zx - z0) / step, -(zy - z0) / step, 1.0])
        expected /= np.linalg.norm(expected)
        np.testing.assert_allclose(terrain.ground_normal(x, y), expected, atol=1e-6)
        checked += 1
    assert checked > 50


def test_heightfield_amplitude_and_flat_start() -> None:
    terrain = HeightfieldTerrain(HFIELD)
    build(terrain, seed=1)
    assert np.abs(terrain.heights).max() == pytest.approx(HFIELD.amplitude_m, rel=1e-6)
    for x in np.linspace(
        HFIELD.start_x_m - HFIELD.pad_m + 0.01, HFIELD.start_x_m - HFIELD.resolution_m, 20
    ):
        assert terrain.ground_height(x, 0.05) == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(terrain.ground_normal(x, 0.05), [0.0, 0.0, 1.0], atol=1e-9)


def test_start_pad_is_flat_at_zero() -> None:
    terrain = TileTerrain(TILES)
    model, data = build(terrain, seed=2)
    for x in (-1.0, -0.2, 0.0, 0.2):
        for y in (-0.1, 0.1):
            truth, geom = ray_down(model, data, x, y)
            assert model.geom(geom).name == "terrain_pad_start"
            assert truth == pytest.approx(0.0, abs=1e-12)
            assert terrain.ground_height(x, y) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("terrain_cls, cfg", [(TileTerrain, TILES), (HeightfieldTerrain, HFIELD)])
def test_terrain_is_seeded(terrain_cls: type, cfg: TilesConfig | HeightfieldConfig) -> None:
    def geometry(seed: int) -> np.ndarray:
        model, _ = build(terrain_cls(cfg), seed)
        return np.concatenate([model.geom_pos.ravel(), model.geom_quat.ravel(), model.hfield_data])

    np.testing.assert_array_equal(geometry(11), geometry(11))
    assert not np.array_equal(geometry(11), geometry(12))


def test_missing_floor_and_early_queries_are_errors() -> None:
    terrain = TileTerrain(TILES)
    with pytest.raises(RuntimeError, match="apply_to_spec"):
        terrain.ground_height(0.0, 0.0)
    spec = mujoco.MjSpec.from_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(ValueError, match="floor"):
        terrain.apply_to_spec(spec, np.random.default_rng(0))


def test_terrain_on_the_robot_model() -> None:
    robot = pytest.importorskip("envs.robot")
    spec = robot.build_spec(robot.RobotConfig())
    terrain = TileTerrain(TilesConfig(max_tilt_deg=3.0, max_step_m=0.01))
    terrain.apply_to_spec(spec, np.random.default_rng(0))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for x, y in [(0.5, 0.09), (1.3, -0.09), (2.2, 0.0)]:  # ahead of the standing robot
        truth, _ = ray_down(model, data, x, y)
        assert terrain.ground_height(x, y) == pytest.approx(truth, abs=1e-9)
