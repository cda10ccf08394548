"""The open-loop programmed walk: standing, the controller's stages, determinism, the walk."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from envs import robot
from envs.controller import Controller, WalkProgram
from envs.episode import RunConfig, run_episode
from envs.gait import GaitConfig
from envs.kinematics import leg_fk
from envs.sensing import SensingConfig
from estimation.rotations import tilt_between

# A plan that stands for its first 2 s: the preview (1.6 s) only starts the weight shift
# 1.6 s before the first step at 4 s.
STANDING_GAIT = {"settle_time": 4.0, "n_steps": 2}


@pytest.fixture(scope="module")
def robot_cfg() -> robot.RobotConfig:
    return robot.RobotConfig()


@pytest.fixture(scope="module")
def model(robot_cfg: robot.RobotConfig) -> mujoco.MjModel:
    return robot.load_model(robot_cfg)


@pytest.fixture(scope="module")
def standing(model: mujoco.MjModel, robot_cfg: robot.RobotConfig) -> Controller:
    return Controller(model, WalkProgram.build(robot_cfg, GaitConfig.from_mapping(STANDING_GAIT)))


@pytest.mark.parametrize("noise", [False, True])
def test_reset_matches_the_first_plan_sample(
    model: mujoco.MjModel, standing: Controller, noise: bool
) -> None:
    if noise:
        controller = standing
    else:
        cfg = robot.RobotConfig.from_mapping(
            {"controller": {"joint_noise_rad": 0.0, "torso_vel_noise": 0.0}}
        )
        controller = Controller(
            model, WalkProgram.build(cfg, GaitConfig.from_mapping(STANDING_GAIT))
        )
    data = mujoco.MjData(model)
    truth = controller.reset(data, np.random.default_rng(0))
    sample = controller.plan.sample(0)
    # ±0.5° on 12 joints moves a foot by up to a centimetre before it is set down
    tolerance = 1e-2 if noise else 5e-4
    np.testing.assert_allclose(truth.foot_pos[:, :2], sample.foot_pos[:, :2], atol=tolerance)
    assert np.all(np.abs(truth.foot_pos[:, 2]) < 2e-3)  # on the floor, sunk < 2 mm
    np.testing.assert_allclose(truth.com, sample.com, atol=max(tolerance, 1e-3))  # z: sinking
    if not noise:  # (the torso velocity noise loads the contacts' damping)
        weight = mujoco.mj_getTotalmass(model) * 9.81
        assert truth.contact_wrench[:, 2].sum() == pytest.approx(weight, rel=0.02)


def test_stands_still_for_two_seconds(standing: Controller) -> None:
    data = mujoco.MjData(standing.model)
    start = standing.reset(data, np.random.default_rng(1))
    results = [standing.tick() for _ in range(200)]
    end = results[-1].truth
    assert not any(r.fell for r in results)
    assert np.linalg.norm(end.torso_pos - start.torso_pos) < 5e-3
    assert max(tilt_between(r.truth.torso_rot, np.eye(3)) for r in results) < np.radians(1.0)
    # no sinking; the noisy settle leaves the legs squeezing the feet, which creep < 2 mm
    np.testing.assert_allclose(end.foot_pos, start.foot_pos, atol=2e-3)
    assert np.all(end.contact_wrench[:, 2] > 150.0)  # both feet carry about half the weight


def test_joint_targets_put_the_soles_on_the_corrected_targets(standing: Controller) -> None:
    data = mujoco.MjData(standing.model)
    standing.reset(data, np.random.default_rng(2))
    correction = np.zeros((2, 6))
    correction[0] = [0.004, -0.003, 0.002, 0.01, -0.02, 0.03]
    result = standing.tick(correction)
    planned = result.sample.foot_pos
    np.testing.assert_allclose(result.foot_target_pos[0], planned[0] + correction[0, :3])
    np.testing.assert_allclose(result.foot_target_pos[1], planned[1])
    torso_rot = np.asarray(result.sample.torso_rot)
    for j, side in enumerate(robot.SIDES):
        pos, _ = leg_fk(side, result.joint_targets[j], standing.mapping.geometry)
        world = result.torso_target_pos + torso_rot @ pos
        np.testing.assert_allclose(world, result.foot_target_pos[j], atol=1e-9)


def test_truth_contact_wrenches_are_those_of_their_tick(standing: Controller) -> None:
    """Solved on first read within the tick: the solver's wrenches at that instant; a copy
    keeps them; a first read after the simulation moved on is refused, naming the rule."""
    data = mujoco.MjData(standing.model)
    standing.reset(data, np.random.default_rng(3))
    record = standing.tick().truth
    at_tick = robot.contact_wrenches(standing.model, data, standing.ids)
    np.testing.assert_array_equal(record.contact_wrench, at_tick)
    kept = copy.deepcopy(record)
    standing.tick()
    np.testing.assert_array_equal(kept.contact_wrench, at_tick)
    np.testing.assert_array_equal(record.contact_wrench, at_tick)  # read in its tick: kept
    late = standing.tick().truth
    standing.tick()
    with pytest.raises(RuntimeError, match=r"contact_wrench.*not read before the simulation"):
        _ = late.contact_wrench


def test_bad_correction_is_named(standing: Controller) -> None:
    data = mujoco.MjData(standing.model)
    standing.reset(data, np.random.default_rng(0))
    with pytest.raises(ValueError, match="foot_correction"):
        standing.tick(np.zeros(6))


def test_same_seed_same_episode(standing: Controller) -> None:
    records = []
    for _ in range(2):
        data = mujoco.MjData(standing.model)
        standing.reset(data, np.random.default_rng(5))
        for _ in range(30):
            standing.tick()
        records.append(np.concatenate([data.qpos, data.qvel]))
    np.testing.assert_array_equal(records[0], records[1])


def test_a_limp_robot_is_detected_as_fallen() -> None:
    cfg = robot.RobotConfig.from_mapping({"servo": {"kp_scale": 0.02}})
    controller = Controller(
        robot.load_model(cfg), WalkProgram.build(cfg, GaitConfig.from_mapping(STANDING_GAIT))
    )
    controller.reset(mujoco.MjData(controller.model), np.random.default_rng(0))
    fell = False
    for _ in range(300):
        fell = controller.tick().fell
        if fell:
            break
    assert fell


def test_sensor_and_contact_wrenches_agree_while_walking(
    robot_cfg: robot.RobotConfig, model: mujoco.MjModel
) -> None:
    """Ideal FTS (sole -> ankle) vs contact solver (ground -> sole): they differ by the sole's
    weight and inertia only (0.5 kg below the sensor), on a loaded foot, over four steps."""
    gait = GaitConfig.from_mapping({"n_steps": 4, "settle_time": 1.0, "stop_time": 0.5})
    controller = Controller(model, WalkProgram.build(robot_cfg, gait))
    controller.reset(mujoco.MjData(model), np.random.default_rng(0))
    sole_weight = float(model.body_mass[controller.ids.sole_bodies[0]]) * 9.81
    worst = np.zeros(6)
    loaded_ticks = 0
    for _ in range(len(controller.plan)):
        truth = controller.tick().truth
        for j, side in enumerate(robot.SIDES):
            if truth.contact_wrench[j, 2] > 50.0:
                loaded_ticks += 1
                # both at the last substep's instant (truth.fts_wrench is the tick mean)
                fts_now = robot.fts_true_wrench(controller.data.sensordata, controller.ids, side)
                gap = truth.contact_wrench[j] - fts_now
                gap[2] -= sole_weight
                worst = np.maximum(worst, np.abs(gap))
    assert loaded_ticks > len(controller.plan)  # both feet loaded most of the time
    # 0.5 kg at up to ~2 g of foot acceleration, with its CoM 3 cm under the sensor centre
    assert np.all(worst[:3] < 10.0)
    assert np.all(worst[3:] < 0.5)
    assert controller.steps_on_plan == 4


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_open_loop_walk_completes_twenty_steps(seed: int) -> None:
    """Issue must-show: nominal model, ideal sensors, flat ground, seeds 0-4."""
    result = run_episode(RunConfig(sensing=SensingConfig(ideal=True)), "open-loop", seed)
    assert not result.fell
    assert result.steps_on_plan >= 20
    assert result.mean_speed >= 0.2
    assert result.distance > 3.0  # (24 − 2) × 0.15 m planned


@pytest.mark.slow
def test_realistic_sensors_estimate_within_the_bounds() -> None:
    """Issue must-show: with realistic sensors the same walk gives R_n tilt error RMS < 1°
    and foot force error RMS < 5 % of body weight (both against simulator truth)."""
    result = run_episode(RunConfig(), "open-loop", 0)
    assert not result.fell
    assert result.attitude_error_rms_deg < 1.0
    assert result.foot_force_error_rms_pct < 5.0


def test_steps_taken_and_steps_on_plan() -> None:
    """Issue "first-time user": a walk whose feet land off the plan (here: off by more than a
    1 mm tolerance, the same physical walk) reports every step taken and fewer on plan; the
    tolerance only grades, so the default one sees the same walk with every step on plan."""
    gait = GaitConfig.from_mapping({"n_steps": 4, "settle_time": 1.0, "stop_time": 0.6})
    counts = {}
    for tolerance in (0.05, 0.001):
        cfg = robot.RobotConfig.from_mapping({"controller": {"touchdown_tolerance": tolerance}})
        run = RunConfig(robot=cfg, gait=gait, sensing=SensingConfig(ideal=True))
        report = run_episode(run, "open-loop", 0)
        assert not report.fell
        counts[tolerance] = (report.steps_taken, report.steps_on_plan, report.distance)
    assert counts[0.05][:2] == (4, 4)
    assert counts[0.001][0] == 4  # every step taken ...
    assert counts[0.001][1] < 4  # ... but not every one within 1 mm of the plan
    assert counts[0.001][2] == counts[0.05][2]  # the same walk
