"""The compiled kernels (``envs/kernels.py``) against the readable forms they stand in for.

Every kernel must give the readable form's bits (``tobytes`` equality, signed zeros included):
the episode records do not change with the accelerator. Random inputs for each building
block, the walk's own recorded inputs for the stages, and whole episodes ticked in lockstep
with the kernels on and off.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from envs import kernels
from envs.episode import CONFIG_DIR, RunConfig, build_controller
from envs.kinematics import DEFAULT_GEOMETRY, _solve, leg_fk_unchecked
from envs.scenarios import load_suite
from envs.whole_body import foot_targets
from estimation.rotations import exp_so3

pytestmark = pytest.mark.skipif(not kernels.enabled(), reason="compiled kernels not enabled")


def _same(a: Any, b: Any) -> bool:
    return bool(np.asarray(a).tobytes() == np.asarray(b).tobytes())


def test_hypot_is_cpythons_to_the_bit() -> None:
    rng = np.random.default_rng(0)
    scales = rng.choice([1e-310, 1e-300, 1e-12, 1e-3, 1.0, 1e3, 1e300], (20000, 2))
    values = rng.normal(size=(20000, 2)) * scales
    values[:20] = [[0.0, 0.0], [-0.0, 0.0], [3.0, 4.0], [1e-320, 0.0]] * 5
    for x, y in values.tolist():
        assert math.hypot(x, y) == kernels.py_hypot(x, y), (x, y)


def test_products_are_numpys_to_the_bit() -> None:
    rng = np.random.default_rng(1)
    out33, out3 = np.empty((3, 3)), np.empty(3)
    for _ in range(500):
        a, b = rng.normal(size=(2, 3, 3))
        v = rng.normal(size=3)
        kernels.matmul33(a, b, out33)
        assert _same(out33, a @ b)
        kernels.matmul33_at(a, b, out33)
        assert _same(out33, a.T @ b)
        kernels.matvec(a, v, out3)
        assert _same(out3, a @ v)
        kernels.matvec_t(a, v, out3)
        assert _same(out3, a.T @ v)
        tall, weights = rng.normal(size=(17, 3)), rng.uniform(size=17)
        kernels.matvec_t(tall, weights, out3)
        assert _same(out3, weights @ tall)
        wide, long_v, out6 = rng.normal(size=(6, 8)), rng.normal(size=8), np.empty(6)
        kernels.matvec(wide, long_v, out6)
        assert _same(out6, wide @ long_v)


def test_exp_so3_is_the_readable_map_to_the_bit() -> None:
    rng = np.random.default_rng(2)
    out = np.empty((3, 3))
    for scale in (1e-12, 1e-9, 1e-7, 1e-3, 0.3, 3.0):
        for v in (rng.normal(size=(200, 3)) * scale).tolist():
            kernels.exp_so3_into(v[0], v[1], v[2], out)
            assert _same(out, exp_so3(v))


@pytest.mark.parametrize("side", [0, 1])
def test_leg_ik_is_the_readable_solve_to_the_bit(side: int) -> None:
    """Reachable, out-of-reach and out-of-limit targets (both clip flags)."""
    rng = np.random.default_rng(3 + side)
    g = kernels.leg_constants(DEFAULT_GEOMETRY)
    hip = np.array(DEFAULT_GEOMETRY.hip_position(("left", "right")[side]))
    q = np.empty(6)
    flags_seen = set()
    for _ in range(2000):
        p = hip + np.array([0.0, 0.0, -0.62]) + rng.normal(scale=[0.1, 0.08, 0.12])
        rot = Rotation.from_rotvec(rng.normal(scale=0.4, size=3)).as_matrix()
        readable = _solve(("left", "right")[side], p.tolist(), rot.ravel().tolist(),
                          DEFAULT_GEOMETRY, clip=True)  # fmt: skip
        flags = kernels._solve_clipped(side, p, np.ascontiguousarray(rot), g, q)
        assert _same(q, readable.q)
        assert flags == int(readable.reach_clipped) + 2 * int(readable.limits_clipped)
        flags_seen.add(flags)
    assert flags_seen >= {0, 1, 2}


def test_leg_fk_is_the_readable_fk_to_the_bit() -> None:
    rng = np.random.default_rng(6)
    g = kernels.leg_constants(DEFAULT_GEOMETRY)
    pos, rot = np.empty(3), np.empty(9)
    for q in rng.uniform(-2.0, 2.0, (2000, 6)):
        for side, name in enumerate(("left", "right")):
            kernels.leg_fk(side, q, g, pos, rot)
            readable_pos, readable_rot = leg_fk_unchecked(name, q.tolist(), DEFAULT_GEOMETRY)
            assert _same(pos, readable_pos) and _same(rot, readable_rot)


def _recorded(mode: str, ticks: int) -> list[dict[str, Any]]:
    """The whole-body mapping's inputs of ``ticks`` ticks of a walk (from the first lift-off)."""
    controller, _, _ = build_controller(RunConfig.load(), mode, 0)
    mapping = controller.mapping
    recorded: list[dict[str, Any]] = []
    original = mapping.torso_target

    def record(sample: Any, torso_rot: Any, foot_pos: Any, foot_rot: Any, guess: Any) -> Any:
        recorded.append(
            {"sample": sample, "torso_rot": torso_rot, "foot_pos": foot_pos.copy(),
             "foot_rot": foot_rot.copy(), "guess": guess.copy(),
             "correction": controller.correction.last_analytic.copy()}
        )  # fmt: skip
        return original(sample, torso_rot, foot_pos, foot_rot, guess)

    mapping.torso_target = record  # type: ignore[method-assign]
    try:
        for _ in range(ticks):
            controller.tick()
    finally:
        del mapping.torso_target
    return recorded


def test_whole_body_stages_are_the_readable_ones_on_a_recorded_walk() -> None:
    rng = np.random.default_rng(5)
    controller, _, _ = build_controller(RunConfig.load(), "paper", 0)
    mapping = controller.mapping
    for k, tick in enumerate(_recorded("paper", 160)):
        sample = tick["sample"]
        correction = tick["correction"] + rng.normal(scale=[2e-3] * 3 + [1e-2] * 3, size=(2, 6))
        if k % 7 == 0:
            correction[:, 3:] *= 1e-9  # the exponential map's small-angle branch
        with kernels.disabled():
            pos, rot = mapping.foot_targets(sample, correction)
        fast_pos, fast_rot = mapping.foot_targets(sample, correction)
        assert _same(fast_pos, pos) and _same(fast_rot, rot)
        assert _same(foot_targets(sample, correction)[1], rot)
        guess = tick["guess"] + rng.normal(scale=1e-3, size=3)
        args = (sample, tick["torso_rot"], pos, rot, guess)
        with kernels.disabled():
            readable = mapping.torso_target(*args)
            readable_ff = mapping.servo_feedforward(
                sample, readable.torso_pos, tick["torso_rot"], readable.q
            )
        fast = mapping.torso_target(*args)
        assert _same(fast.torso_pos, readable.torso_pos) and _same(fast.q, readable.q)
        assert fast.clipped == readable.clipped
        fast_ff = mapping.servo_feedforward(
            sample, readable.torso_pos, tick["torso_rot"], readable.q
        )
        assert _same(fast_ff, readable_ff)


def test_a_non_finite_target_raises_the_readable_error() -> None:
    controller, _, _ = build_controller(RunConfig.load(), "open-loop", 0)
    mapping = controller.mapping
    sample = controller.plan.sample(0)
    foot_pos, foot_rot = foot_targets(sample, None)
    foot_pos[1, 2] = math.nan
    with pytest.raises(ValueError, match="foot_pos_torso"):
        mapping.torso_target(sample, np.asarray(sample.torso_rot), foot_pos, foot_rot, np.zeros(3))


def _lockstep(mode: str, scenario: str | None, ticks: int) -> None:
    """Two controllers from one seed, one on the kernels, one on the readable paths."""
    run = RunConfig.load()
    chosen = None
    if scenario is not None:
        suite = load_suite(CONFIG_DIR / "scenarios" / "suite.yaml")
        chosen = next(s for s in suite.scenarios if s.name == scenario)
    fast, fast_data, _ = build_controller(run, mode, 7, chosen)
    with kernels.disabled():
        slow, slow_data, _ = build_controller(run, mode, 7, chosen)
    for _ in range(ticks):
        a = fast.tick()
        with kernels.disabled():
            b = slow.tick()
        for name in ("applied_correction", "foot_target_pos", "torso_target_pos", "joint_targets"):
            assert _same(getattr(a, name), getattr(b, name)), (a.index, name)
        for name in ("wrench_world", "sole_pos", "sole_rot"):
            assert _same(getattr(a.estimates, name), getattr(b.estimates, name)), (a.index, name)
        assert _same(a.estimates.attitude.rotation, b.estimates.attitude.rotation), a.index
        assert _same(fast_data.qpos, slow_data.qpos) and _same(fast_data.ctrl, slow_data.ctrl)


@pytest.mark.parametrize(
    ("mode", "scenario"), [("paper", None), ("open-loop", None), ("paper", "push_hard")]
)
def test_episodes_tick_in_lockstep_with_the_readable_paths(mode: str, scenario: str | None) -> None:
    _lockstep(mode, scenario, 250)


@pytest.mark.parametrize("ideal", [False, True])
def test_sensor_models_are_the_readable_ones_with_the_same_draws(ideal: bool) -> None:
    """Random signals (some past the F5 stop, the gimbal stop and the accelerometer range);
    the two generators must stay in step (the kernel takes the same draws)."""
    run = RunConfig.load(ideal_sensors=ideal)
    fast, _, fast_rng = build_controller(run, "paper", 11)
    with kernels.disabled():
        slow, _, slow_rng = build_controller(run, "paper", 11)
    ids = fast.ids
    rng = np.random.default_rng(12)
    base = fast.physics.sensor_mean.copy()
    for k in range(400):
        data = base + rng.normal(scale=0.5, size=base.size)
        data[ids.gyro_adr : ids.gyro_adr + 3] = rng.normal(scale=[0.3, 0.3, 0.9])
        data[ids.accel_adr : ids.accel_adr + 3] = rng.normal(scale=12.0, size=3)
        load = rng.choice([100.0, 400.0, 2500.0])  # 2500 N closes the F5 stop
        data[ids.fts_index[:, 2]] = -load + rng.normal(scale=20.0, size=2)
        data[ids.fts_index[:, 3:]] = rng.normal(scale=15.0, size=(2, 3))
        a = fast.sensing.sample_codes(data)
        with kernels.disabled():
            b = slow.sensing.sample_codes(data)
        for name in ("gyro", "accel", "fts"):
            assert _same(getattr(a, name), getattr(b, name)), (k, name)
        assert fast_rng.bit_generator.state == slow_rng.bit_generator.state
    assert fast.sensing._gyro is not None and slow.sensing._gyro is not None
    assert _same(fast.sensing._gyro.drift, slow.sensing._gyro.drift)


@pytest.mark.parametrize("ideal", [False, True])
def test_attitude_tick_is_the_readable_estimator_to_the_bit(ideal: bool) -> None:
    """Random codes (some at the ADC rails, rates past the measuring range): R_n, ω, q,
    the flags and the estimator's state stay the readable estimator's."""
    import copy

    from envs.sensing import RawCodes

    controller, _, _ = build_controller(RunConfig.load(ideal_sensors=ideal), "paper", 13)
    sensing = controller.sensing
    readable = copy.deepcopy(sensing.attitude)
    rng = np.random.default_rng(14)
    zero = np.asarray(sensing.cfg.imu.gyro_zero_codes)
    for k in range(500):
        gyro = np.rint(zero + rng.normal(scale=[80.0, 80.0, 300.0]))
        if k % 50 == 0:
            gyro[rng.integers(3)] = rng.choice([0.0, 4095.0])
        accel = np.rint(np.asarray(sensing.cfg.imu.accel_zero_codes) + rng.normal(scale=60, size=3))
        fast = sensing._attitude_update(RawCodes(gyro=gyro, accel=accel, fts=np.zeros((2, 8))))
        slow = readable.update(gyro, accel, sensing._dt)
        for name in ("rotation", "omega", "specific_force", "rate_saturated", "bias"):
            assert _same(getattr(fast, name), getattr(slow, name)), (k, name)
    assert _same(sensing.attitude._q_bar, readable._q_bar)
    assert sensing.attitude._accel_filter._z1 == readable._accel_filter._z1
