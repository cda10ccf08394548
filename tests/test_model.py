"""The MJCF and its configuration: names, masses, radians, collisions, sensor sign convention."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs import robot
from envs.kinematics import leg_ik

GRAVITY = 9.81


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot.load_model(robot.RobotConfig())


@pytest.fixture(scope="module")
def ids(model: mujoco.MjModel) -> robot.RobotIds:
    return robot.RobotIds.from_model(model)


def _standing_data(
    model: mujoco.MjModel, ids: robot.RobotIds, torso_height: float, seconds: float
) -> mujoco.MjData:
    """Knees bent, feet flat at y = ±0.09 under the hips, servos holding, for ``seconds``."""
    data = mujoco.MjData(model)
    hip_below_torso = 0.08
    for j, side in enumerate(robot.SIDES):
        foot = np.array([0.0, 0.09 if side == "left" else -0.09, -torso_height])
        q = leg_ik(side, foot, np.eye(3))
        data.qpos[ids.joint_qpos[j]] = q
        data.ctrl[ids.actuator_ids[j]] = q
    assert hip_below_torso < torso_height
    data.qpos[ids.root_qpos + 2] = torso_height + 1e-4
    mujoco.mj_forward(model, data)
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return data


def test_named_parts_exist(model: mujoco.MjModel, ids: robot.RobotIds) -> None:
    assert ids.joint_ids.shape == (2, 6) and len(set(ids.actuator_ids.ravel())) == 12
    for side in robot.SIDES:
        for name, obj in [
            (robot.sole_body(side), mujoco.mjtObj.mjOBJ_BODY),
            (robot.fts_site(side), mujoco.mjtObj.mjOBJ_SITE),
            (robot.sole_centre_site(side), mujoco.mjtObj.mjOBJ_SITE),
            (robot.fts_force_sensor(side), mujoco.mjtObj.mjOBJ_SENSOR),
            (robot.fts_torque_sensor(side), mujoco.mjtObj.mjOBJ_SENSOR),
        ]:
            assert mujoco.mj_name2id(model, obj, name) >= 0, name
        for j in robot.LEG_JOINTS:
            act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, robot.joint_name(side, j))
            jnt = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, robot.joint_name(side, j))
            assert model.actuator_trnid[act, 0] == jnt
    # the FTS sites are on the sole bodies (child side of the sensor), so the reading is the
    # sole-to-ankle interaction
    assert list(model.site_bodyid[ids.fts_sites]) == list(ids.sole_bodies)
    assert model.body_parentid[ids.sole_bodies[0]] == ids.fts_bodies[0]
    assert model.nq == 7 + 12 and model.nu == 12


def test_total_and_link_masses(model: mujoco.MjModel, ids: robot.RobotIds) -> None:
    assert mujoco.mj_getTotalmass(model) == pytest.approx(40.0, abs=1e-6)
    assert model.body_mass[ids.torso_body] == pytest.approx(24.0)
    hip_yaw_body = model.jnt_bodyid[ids.joint_ids[1, 0]]
    assert model.body_subtreemass[hip_yaw_body] == pytest.approx(8.0)


def test_config_is_applied_to_the_spec() -> None:
    cfg = robot.RobotConfig.from_mapping(
        {
            "torso_mass": 26.0,
            "servo": {"kp_scale": 0.5, "lag_s": 0.02},
            "contact": {"friction": 0.4},
        }
    )
    model = robot.load_model(cfg)
    ids = robot.RobotIds.from_model(model)
    knee = ids.actuator_ids[0, 3]
    assert model.actuator_gainprm[knee, 0] == pytest.approx(1500.0)
    assert model.actuator_biasprm[knee, 1] == pytest.approx(-1500.0)
    assert model.actuator_dyntype[knee] == mujoco.mjtDyn.mjDYN_FILTEREXACT
    assert model.actuator_dynprm[knee, 0] == pytest.approx(0.02)
    assert model.geom_friction[ids.cube_geoms[1, 2], 0] == pytest.approx(0.4)
    assert mujoco.mj_getTotalmass(model) == pytest.approx(42.0)
    # inertia scales with mass
    nominal = robot.load_model(robot.RobotConfig())
    ratio = model.body_inertia[ids.torso_body] / nominal.body_inertia[ids.torso_body]
    np.testing.assert_allclose(ratio, 26.0 / 24.0)


def test_yaml_defaults_equal_embedded_defaults() -> None:
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "configs" / "robot.yaml"
    assert robot.RobotConfig.from_yaml(path) == robot.RobotConfig()


def test_joint_ranges_are_radians(model: mujoco.MjModel, ids: robot.RobotIds) -> None:
    ranges = model.jnt_range[ids.joint_ids.ravel()]
    # the degree trap would turn a 2.3 rad knee range into 0.04 rad
    assert np.all(np.abs(ranges) < np.pi)
    knee = model.jnt_range[ids.joint_ids[0, 3]]
    assert knee[1] > 2.0
    ctrl = model.actuator_ctrlrange[ids.actuator_ids.ravel()]
    np.testing.assert_allclose(ctrl, ranges)


def test_no_self_collision_even_when_the_legs_cross(
    model: mujoco.MjModel, ids: robot.RobotIds
) -> None:
    data = mujoco.MjData(model)
    data.qpos[ids.root_qpos + 2] = 3.0  # far off the ground
    for q in (
        np.array([0.0, 0.0, -0.4, 0.8, -0.4, 0.0]),
        np.array([0.0, -0.45, -0.4, 0.8, -0.4, 0.45]),  # left leg swung under the right
    ):
        data.qpos[ids.joint_qpos[0]] = q
        data.qpos[ids.joint_qpos[1]] = [0.0, 0.45, 0.3, 0.2, 0.0, 0.0]
        mujoco.mj_forward(model, data)
        assert data.ncon == 0


def test_only_the_cubes_touch_the_floor_standing(
    model: mujoco.MjModel, ids: robot.RobotIds
) -> None:
    data = _standing_data(model, ids, torso_height=0.77, seconds=0.5)
    cubes = set(ids.cube_geoms.ravel())
    touching = {int(c.geom1) for c in data.contact[: data.ncon]} | {
        int(c.geom2) for c in data.contact[: data.ncon]
    }
    assert touching == cubes | {ids.floor_geom}


def test_standing_weight_on_the_feet_and_sensor_sign(
    model: mujoco.MjModel, ids: robot.RobotIds
) -> None:
    data = _standing_data(model, ids, torso_height=0.77, seconds=1.0)
    weight = mujoco.mj_getTotalmass(model) * GRAVITY
    sole_weight = float(model.body_mass[ids.sole_bodies].sum()) * GRAVITY
    fts = [robot.fts_true_wrench(data.sensordata, ids, s) for s in robot.SIDES]
    contact = [robot.contact_wrench(model, data, ids, s) for s in robot.SIDES]
    # the sensors carry everything above the soles, pushing up on the ankle (ground on foot)
    assert fts[0][2] + fts[1][2] == pytest.approx(weight - sole_weight, rel=2e-3)
    assert contact[0][2] + contact[1][2] == pytest.approx(weight, rel=2e-3)
    for j, side in enumerate(robot.SIDES):
        # contact minus sensor = the sole's weight, acting straight below the sensor centre
        sole = float(model.body_mass[ids.sole_bodies[j]]) * GRAVITY
        np.testing.assert_allclose(contact[j] - fts[j], [0, 0, sole, 0, 0, 0], atol=0.05)
        # about the sole centre the moments are the contact's own: small when standing flat
        at_pole = robot.contact_wrench(model, data, ids, side, about="sole_centre")
        np.testing.assert_allclose(at_pole[:3], contact[j][:3], atol=1e-9)
        assert np.all(np.abs(at_pole[3:5]) < 5.0)


def test_contact_wrench_moment_about_a_shifted_point(
    model: mujoco.MjModel, ids: robot.RobotIds
) -> None:
    data = _standing_data(model, ids, torso_height=0.77, seconds=0.3)
    for side in robot.SIDES:
        at_fts = robot.contact_wrench(model, data, ids, side, about="fts", frame="world")
        at_pole = robot.contact_wrench(model, data, ids, side, about="sole_centre", frame="world")
        j = robot.SIDES.index(side)
        lever = data.site_xpos[ids.sole_centre_sites[j]] - data.site_xpos[ids.fts_sites[j]]
        # M_fts = M_pole + (pole - fts) x F
        np.testing.assert_allclose(
            at_fts[3:], at_pole[3:] + np.cross(lever, at_pole[:3]), atol=1e-9
        )


def test_rubber_cube_feet_have_the_stated_vertical_stiffness(
    model: mujoco.MjModel, ids: robot.RobotIds
) -> None:
    # envs/robot.py states ≈5.6e5 N/m per foot (≈0.35 mm sink under half the weight)
    data = _standing_data(model, ids, torso_height=0.77, seconds=1.0)
    for j, side in enumerate(robot.SIDES):
        sink = -float(data.site_xpos[ids.sole_centre_sites[j], 2])
        force = float(robot.contact_wrench(model, data, ids, side)[2])
        assert 4e5 < force / sink < 8e5
