"""The closed loop's stages against simulator truth, and the correction modes' contract."""

from __future__ import annotations

import numpy as np
import pytest

from envs.controller import Controller
from envs.correction_stage import CorrectionConfig, CorrectionStage
from envs.episode import RunConfig, build_controller
from envs.gait import GaitConfig
from envs.sensing import SensingConfig
from estimation.rotations import tilt_between

STANDING = GaitConfig.from_mapping({"settle_time": 4.0, "n_steps": 2})


def _standing(ideal: bool, mode: str = "open-loop") -> Controller:
    run = RunConfig(gait=STANDING, sensing=SensingConfig(ideal=ideal))
    controller, _, _ = build_controller(run, mode, seed=3)  # type: ignore[arg-type]
    return controller


@pytest.fixture(scope="module")
def ideal() -> Controller:
    return _standing(ideal=True)


def test_ideal_sensors_give_truth_while_standing(ideal: Controller) -> None:
    """Ideal codes through the paper's processing reproduce the simulator's truth: R_n's
    vertical, and each foot's force, within quantisation and the F1 filter's lag (checked
    once the reset's velocity kick has rung out: it moves the foot forces by ~70 N)."""
    for _ in range(20):
        previous = ideal.tick().truth
    weight = ideal.mass * 9.81
    for _ in range(100):
        result = ideal.tick()
        est = result.estimates
        assert tilt_between(est.attitude.rotation, previous.torso_rot) < np.radians(0.1)
        for j in range(2):
            error = est.feet[j].wrench[:3] - previous.fts_wrench[j, :3]
            assert np.linalg.norm(error) < 0.01 * weight
        previous = result.truth


def test_sole_frames_come_from_the_estimates_not_the_simulator(ideal: Controller) -> None:
    """The sensing stage's sole poses are R_n times the leg FK of the commanded angles; they
    match the true sole poses (relative to the IMU) to within servo tracking error."""
    result = ideal.tick()
    truth = ideal.truth()
    imu = ideal.data.site_xpos[ideal.ids.imu_site]
    relative = truth.foot_pos - imu
    np.testing.assert_allclose(result.estimates.sole_pos, relative, atol=5e-3)


def test_realistic_sensors_standing_errors_are_small() -> None:
    controller = _standing(ideal=False)
    previous = controller.truth()
    weight = controller.mass * 9.81
    tilt, force = [], []
    for _ in range(150):
        result = controller.tick()
        tilt.append(tilt_between(result.estimates.attitude.rotation, previous.torso_rot))
        force += [
            np.linalg.norm(result.estimates.feet[j].wrench[:3] - previous.fts_wrench[j, :3])
            for j in range(2)
        ]
        previous = result.truth
    assert np.degrees(np.sqrt(np.mean(np.square(tilt)))) < 0.5
    assert np.sqrt(np.mean(np.square(force))) < 0.05 * weight


def test_modes_fill_the_correction_as_documented(ideal: Controller) -> None:
    sample, estimates, _ = ideal.observe()
    cfg = CorrectionConfig()
    action = np.linspace(-1.0, 1.0, 12).reshape(2, 6)
    scale = cfg.residual.scale
    paper = CorrectionStage("paper", cfg)
    hybrid = CorrectionStage("hybrid", cfg)
    learned = CorrectionStage("learned", cfg)
    open_loop = CorrectionStage("open-loop", cfg)
    analytic_paper = paper.analytic(sample, estimates, 0.01)
    analytic_hybrid = hybrid.analytic(sample, estimates, 0.01)
    np.testing.assert_array_equal(analytic_paper, analytic_hybrid)
    np.testing.assert_allclose(
        hybrid.combine(analytic_hybrid, action), analytic_paper + action * scale
    )
    np.testing.assert_allclose(
        learned.combine(learned.analytic(sample, estimates, 0.01), action), action * scale
    )
    assert not np.any(open_loop.analytic(sample, estimates, 0.01))
    with pytest.raises(ValueError, match="needs a policy action"):
        learned.combine(np.zeros((2, 6)), None)
    with pytest.raises(ValueError, match="takes no policy action"):
        paper.combine(np.zeros((2, 6)), action)
    with pytest.raises(ValueError, match="action"):
        hybrid.combine(np.zeros((2, 6)), np.zeros(6))
    with pytest.raises(ValueError, match="mode"):
        CorrectionStage("bogus", cfg)  # type: ignore[arg-type]


def test_observe_is_computed_once_per_tick(ideal: Controller) -> None:
    first = ideal.observe()
    again = ideal.observe()
    assert first[1] is again[1]
    ideal.tick()
    assert ideal.observe()[1] is not first[1]


def test_observation_carries_no_simulator_truth() -> None:
    """Scrambling every piece of simulator state the sensors do not measure (positions,
    velocities, contacts, body poses) right before observe() changes nothing the controller
    or a policy sees: the estimates and the analytic ΔS come from the raw codes alone."""
    import mujoco

    outputs = []
    for scramble in (False, True):
        controller = _standing(ideal=False, mode="paper")
        for _ in range(30):
            controller.tick()
        data = controller.data
        if scramble:
            rng = np.random.default_rng(7)
            data.qpos[:] += rng.normal(size=data.qpos.shape)
            data.qvel[:] += rng.normal(size=data.qvel.shape)
            mujoco.mj_forward(controller.model, data)  # new poses, contacts, sensordata
        _, estimates, analytic = controller.observe()
        outputs.append((estimates, analytic))
    (a, da), (b, db) = outputs
    np.testing.assert_array_equal(a.attitude.rotation, b.attitude.rotation)
    np.testing.assert_array_equal(a.wrench_world, b.wrench_world)
    np.testing.assert_array_equal(a.sole_pos, b.sole_pos)
    np.testing.assert_array_equal(da, db)


def test_a_flagged_foot_sensor_suspends_the_lmn_correction() -> None:
    """F5: a saturated channel's wrench is not acted on. In double support, the same tick with
    one foot's channel flagged gives no new lmn target: the correction only decays."""
    import dataclasses

    controller = _standing(ideal=False, mode="paper")
    stage = CorrectionStage("paper", CorrectionConfig(attitude={"enabled": False}))
    plan = controller.plan
    tick = next(i for i in range(len(plan)) if plan.sample(i).old_foot is not None)
    for _ in range(tick):
        controller.tick()
    sample, estimates, _ = controller.observe()
    assert sample.old_foot is not None
    healthy = stage.analytic(sample, estimates, 0.01)
    stage.reset()
    flagged_foot = dataclasses.replace(estimates.feet[0], saturated=np.array([True] + [False] * 7))
    flagged = dataclasses.replace(estimates, feet=(flagged_foot, estimates.feet[1]))
    assert not flagged.feet[0].healthy
    np.testing.assert_array_equal(stage.analytic(sample, flagged, 0.01), np.zeros((2, 6)))
    assert np.any(healthy)  # the same tick, healthy, does correct
