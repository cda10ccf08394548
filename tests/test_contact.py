"""Geoms built from another geom keep its contact (``envs/contact.py``): terrain tiles take
the floor's, the foot rig's floor and sole the robot's. Checked on the compiled MjModel's
per-geom fields, so not through the spec attribute names that the copy reads."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs import robot
from envs.contact import contact_attributes, copy_contact
from envs.disturbances.heightfield import HeightfieldConfig, HeightfieldTerrain
from envs.disturbances.terrain import FLOOR_GEOM, is_ground_geom
from envs.disturbances.tiles import TilesConfig, TileTerrain
from envs.foot_calibration import build_foot_rig

# how a geom takes part in a contact, as MjModel holds it (a field this MuJoCo lacks is skipped)
CONTACT_FIELDS = (
    "geom_contype", "geom_conaffinity", "geom_condim", "geom_priority", "geom_friction",
    "geom_solref", "geom_solimp", "geom_margin", "geom_gap", "geom_solmix", "geom_adhesion",
)  # fmt: skip
UNUSUAL_FLOOR_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" friction="0.7 0.01 0.001" priority="2"
          contype="5" conaffinity="3" condim="4" solref="0.03 0.8" solimp="0.5 0.8 0.003 0.4 3"
          margin="0.002" gap="0.001"/>
  </worldbody>
</mujoco>
"""


def assert_same_contact(
    model: mujoco.MjModel, geoms: list[int], source_model: mujoco.MjModel, source: int
) -> None:
    for field in (f for f in CONTACT_FIELDS if hasattr(model, f)):
        for gid in geoms:
            np.testing.assert_array_equal(
                getattr(model, field)[gid],
                getattr(source_model, field)[source],
                err_msg=f"{field} of {model.geom(gid).name}",
            )


def default_geom_model() -> mujoco.MjModel:
    return mujoco.MjSpec.from_string(
        '<mujoco><worldbody><geom type="plane" size="1 1 1"/></worldbody></mujoco>'
    ).compile()


@pytest.mark.parametrize(
    "terrain",
    [
        TileTerrain(TilesConfig(max_tilt_deg=5.0, max_step_m=0.02, length_m=2.0)),
        HeightfieldTerrain(HeightfieldConfig(amplitude_m=0.02, length_m=2.0, resolution_m=0.025)),
    ],
)
def test_terrain_is_the_floors_ground(terrain: TileTerrain | HeightfieldTerrain) -> None:
    """Every terrain geom has the floor's contact, in each field where it is not MuJoCo's
    default."""
    spec = mujoco.MjSpec.from_string(UNUSUAL_FLOOR_XML)
    terrain.apply_to_spec(spec, np.random.default_rng(0))
    model = spec.compile()
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    names = [model.geom(i).name for i in range(model.ngeom)]
    tiles = [i for i, n in enumerate(names) if n.startswith("terrain_")]
    assert tiles and all(is_ground_geom(names[i]) for i in tiles)
    default = default_geom_model()
    unusual = [
        f
        for f in CONTACT_FIELDS
        if hasattr(model, f)
        and not np.array_equal(getattr(default, f)[0], getattr(model, f)[floor])
    ]
    assert len(unusual) >= 9, unusual  # the floor above differs from the default in each
    assert_same_contact(model, tiles, model, floor)
    assert not is_ground_geom("left_cube_0")


def test_the_foot_rig_has_the_robots_floor_and_sole_contact() -> None:
    rig = build_foot_rig(side="left")
    model = robot.load_model()

    def gid(m: mujoco.MjModel, name: str) -> int:
        return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name))

    assert_same_contact(rig.model, [gid(rig.model, FLOOR_GEOM)], model, gid(model, FLOOR_GEOM))
    sole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.sole_body("left"))
    sole_geoms = [i for i in range(model.ngeom) if model.geom_bodyid[i] == sole]
    assert len(sole_geoms) >= 4  # the plate's four rubber cubes at least
    for source in sole_geoms:
        assert_same_contact(rig.model, [gid(rig.model, model.geom(source).name)], model, source)


def test_the_copy_skips_shape_placement_and_looks() -> None:
    spec = mujoco.MjSpec.from_string(UNUSUAL_FLOOR_XML)
    floor = spec.geom(FLOOR_GEOM)
    box = spec.worldbody.add_geom(
        name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.2, 0.3], pos=[1, 2, 3],
        rgba=[1, 0, 0, 1],
    )  # fmt: skip
    copy_contact(source=floor, target=box)
    model = spec.compile()
    box_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "box")
    assert model.geom_type[box_id] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_array_equal(model.geom_size[box_id], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(model.geom_rgba[box_id], [1, 0, 0, 1])
    assert {"friction", "solref", "contype"} <= set(contact_attributes(floor))
