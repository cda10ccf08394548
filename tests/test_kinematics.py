"""Leg IK/FK: round trips, agreement with MuJoCo's own kinematics, clear errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from envs import robot
from envs.kinematics import (
    DEFAULT_GEOMETRY,
    geometry_from_model,
    leg_fk,
    leg_ik,
    leg_ik_clipped,
)
from estimation.rotations import exp_so3, rot_z


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return robot.load_model(robot.RobotConfig())


def _random_q(rng: np.random.Generator) -> np.ndarray:
    limits = DEFAULT_GEOMETRY.limits
    q = rng.uniform(limits[:, 0], limits[:, 1])
    q[3] = rng.uniform(0.08, limits[3, 1])  # away from the straight-knee singularity
    return q


@pytest.mark.parametrize("side", robot.SIDES)
def test_fk_ik_round_trip_on_random_reachable_poses(side: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(500):
        q = _random_q(rng)
        pos, rot = leg_fk(side, q)
        q_back = leg_ik(side, pos, rot)
        np.testing.assert_allclose(q_back, q, atol=1e-9)
        pos_back, rot_back = leg_fk(side, q_back)
        np.testing.assert_allclose(pos_back, pos, atol=1e-9)
        np.testing.assert_allclose(rot_back, rot, atol=1e-9)


def test_straight_leg_hangs_below_the_hip() -> None:
    # worked by hand: hip at (0, ±0.09, -0.08), 0.32 + 0.32 + 0.09 below it
    pos, rot = leg_fk("right", np.zeros(6))
    np.testing.assert_allclose(pos, [0.0, -0.09, -0.08 - 0.73], atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)
    # knee bent 90° with the thigh horizontal forward: hip pitch −90°, ankle brings foot flat
    pos, rot = leg_fk("left", np.array([0.0, 0.0, -np.pi / 2, np.pi / 2, 0.0, 0.0]))
    np.testing.assert_allclose(pos, [0.32, 0.09, -0.08 - 0.32 - 0.09], atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)


def test_geometry_read_from_model_matches_defaults(model: mujoco.MjModel) -> None:
    geometry = geometry_from_model(model)
    assert geometry.hip_offset == pytest.approx(DEFAULT_GEOMETRY.hip_offset)
    assert geometry.thigh == pytest.approx(DEFAULT_GEOMETRY.thigh)
    assert geometry.shank == pytest.approx(DEFAULT_GEOMETRY.shank)
    assert geometry.ankle_height == pytest.approx(DEFAULT_GEOMETRY.ankle_height)
    np.testing.assert_allclose(geometry.limits, DEFAULT_GEOMETRY.limits)


def test_fk_matches_mujoco_site_poses(model: mujoco.MjModel) -> None:
    ids = robot.RobotIds.from_model(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(50):
        torso_pos = rng.uniform(-1.0, 1.0, 3)
        torso_rot = exp_so3(rng.uniform(-0.5, 0.5, 3))
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, torso_rot.ravel())
        data.qpos[ids.root_qpos : ids.root_qpos + 3] = torso_pos
        data.qpos[ids.root_qpos + 3 : ids.root_qpos + 7] = quat
        qs = [_random_q(rng) for _ in robot.SIDES]
        for j, q in enumerate(qs):
            data.qpos[ids.joint_qpos[j]] = q
        mujoco.mj_kinematics(model, data)
        for j, side in enumerate(robot.SIDES):
            site = ids.sole_centre_sites[j]
            pos_torso = torso_rot.T @ (data.site_xpos[site] - torso_pos)
            rot_torso = torso_rot.T @ data.site_xmat[site].reshape(3, 3)
            pos, rot = leg_fk(side, qs[j])
            np.testing.assert_allclose(pos, pos_torso, atol=1e-9)
            np.testing.assert_allclose(rot, rot_torso, atol=1e-9)


def test_unreachable_pose_names_side_and_distance() -> None:
    with pytest.raises(ValueError, match=r"left leg cannot reach.*distance 1\.0"):
        leg_ik("left", np.array([0.0, 0.09, -0.08 - 0.09 - 1.0]), np.eye(3))
    result = leg_ik_clipped("left", np.array([0.0, 0.09, -1.5]), np.eye(3))
    assert result.reach_clipped
    assert result.q[3] > 0.0  # clipped onto the reach sphere keeps the knee bent


def test_joint_limit_violation_names_joint_and_clipped_variant_flags_it() -> None:
    pos, _ = leg_fk("right", np.array([0.0, 0.0, -0.3, 0.6, -0.3, 0.0]))
    rot = rot_z(1.0)  # hip yaw 1 rad is beyond its ±0.6 limit
    with pytest.raises(ValueError, match="right leg IK violates joint limits: hip_yaw"):
        leg_ik("right", pos, rot)
    result = leg_ik_clipped("right", pos, rot)
    assert result.limits_clipped and not result.reach_clipped
    assert result.q[0] == pytest.approx(0.6)


def test_bad_inputs_are_named() -> None:
    with pytest.raises(ValueError, match="side"):
        leg_ik("middle", np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="foot_pos_torso"):
        leg_ik("left", np.zeros(2), np.eye(3))
    with pytest.raises(ValueError, match="foot_rot_torso"):
        leg_ik("left", np.zeros(3), np.full((3, 3), np.nan))
