"""Vectorised contact wrenches against MuJoCo's own per-contact ``mj_contactForce``.

The reference is the textbook loop: every contact of a sole geom, ``mj_contactForce`` in the
contact frame, rotated to the world, signed as ground on foot, summed with its moment about
the chosen point - for every cone and contact dimension the robot's config allows, on a
robot standing with one foot lifted and rocking so that the tangential forces and the
torsion are not zero.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs import robot
from envs.kinematics import leg_ik


def _reference(
    model: mujoco.MjModel, data: mujoco.MjData, ids: robot.RobotIds, j: int, about: str
) -> np.ndarray:
    site = ids.fts_sites[j] if about == "fts" else ids.sole_centre_sites[j]
    force, moment, local = np.zeros(3), np.zeros(3), np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if con.geom1 in ids.foot_geoms[j]:
            sign = -1.0
        elif con.geom2 in ids.foot_geoms[j]:
            sign = 1.0
        else:
            continue
        mujoco.mj_contactForce(model, data, i, local)
        axes = con.frame.reshape(3, 3)
        f = sign * (local[:3] @ axes)
        force += f
        moment += sign * (local[3:] @ axes) + np.cross(con.pos - data.site_xpos[site], f)
    return np.concatenate([force, moment])


def _rocking_data(model: mujoco.MjModel, ids: robot.RobotIds) -> mujoco.MjData:
    """Standing on bent knees, then the ankles rolled and pitched so the soles rock."""
    data = mujoco.MjData(model)
    for j, side in enumerate(robot.SIDES):
        q = leg_ik(side, np.array([0.0, 0.09 if j == 0 else -0.09, -0.72]), np.eye(3))
        data.qpos[ids.joint_qpos[j]] = q
        data.ctrl[ids.actuator_ids[j]] = q
    data.qpos[ids.root_qpos + 2] = 0.72 + 1e-4
    mujoco.mj_forward(model, data)
    for k in range(400):
        if k == 300:
            data.ctrl[ids.actuator_ids[0, 4]] += 0.05  # left ankle pitch
            data.ctrl[ids.actuator_ids[1, 5]] -= 0.04  # right ankle roll
            data.ctrl[ids.actuator_ids[0, 0]] += 0.05  # left hip yaw: torsion
        mujoco.mj_step(model, data)
    return data


@pytest.mark.parametrize(
    ("cone", "condim"),
    [("pyramidal", 3), ("pyramidal", 1), ("pyramidal", 4), ("pyramidal", 6), ("elliptic", 3),
     ("elliptic", 6)],
)  # fmt: skip
def test_contact_wrenches_match_mj_contact_force(cone: str, condim: int) -> None:
    base = robot.RobotConfig()
    cfg = base.model_copy(
        update={"contact": base.contact.model_copy(update={"cone": cone, "condim": condim})}
    )
    model = robot.load_model(cfg)
    ids = robot.RobotIds.from_model(model)
    data = _rocking_data(model, ids)
    assert data.ncon > 4
    for about in ("fts", "sole_centre"):
        world = robot.contact_wrenches(model, data, ids, about=about, frame="world")
        sensor = robot.contact_wrenches(model, data, ids, about=about)
        for j, side in enumerate(robot.SIDES):
            expected = _reference(model, data, ids, j, about)
            assert abs(expected[2]) > 50.0  # the foot is loaded
            np.testing.assert_allclose(world[j], expected, rtol=1e-12, atol=1e-9)
            rot = data.site_xmat[ids.fts_sites[j]].reshape(3, 3)
            np.testing.assert_allclose(sensor[j, :3], rot.T @ expected[:3], atol=1e-9)
            np.testing.assert_allclose(sensor[j, 3:], rot.T @ expected[3:], atol=1e-9)
            one = robot.contact_wrench(model, data, ids, side, about=about)
            np.testing.assert_array_equal(one, sensor[j])


def test_no_contact_gives_zero_wrenches() -> None:
    model = robot.load_model(robot.RobotConfig())
    ids = robot.RobotIds.from_model(model)
    data = mujoco.MjData(model)
    data.qpos[ids.root_qpos + 2] = 2.0  # high in the air
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    np.testing.assert_array_equal(robot.contact_wrenches(model, data, ids), np.zeros((2, 6)))


def test_bad_point_or_frame_is_refused() -> None:
    model = robot.load_model(robot.RobotConfig())
    ids = robot.RobotIds.from_model(model)
    data = mujoco.MjData(model)
    with pytest.raises(ValueError, match="about/frame"):
        robot.contact_wrenches(model, data, ids, about="ankle")  # type: ignore[arg-type]
