"""The compiled kernels (``envs/kernels/``) against the readable forms they stand in for.

Every kernel must give the readable form's bits (``tobytes`` equality, signed zeros included):
the episode records do not change with the accelerator. Random inputs for each building
block, the walk's own recorded inputs for the stages, and whole episodes ticked in lockstep
with the kernels on and off.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from envs import kernels, robot
from envs.episode import RunConfig, build_controller
from envs.kernels import kinematics as compiled_kinematics
from envs.kernels import native, scalars
from envs.kernels import truth as compiled_truth
from envs.kernels.attitude import attitude_step
from envs.kernels.fts import fts_step
from envs.kernels.layouts import FOOT_SENSOR, leg_constants
from envs.kinematics import DEFAULT_GEOMETRY, _solve, leg_fk
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, load_suite
from envs.truth import compiled_contact_wrenches, solve_contact_wrenches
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
        assert math.hypot(x, y) == scalars.py_hypot(x, y), (x, y)


def test_products_are_numpys_to_the_bit() -> None:
    rng = np.random.default_rng(1)
    out33, out3 = np.empty((3, 3)), np.empty(3)
    for _ in range(500):
        a, b = rng.normal(size=(2, 3, 3))
        v = rng.normal(size=3)
        native.matmul33(a, b, out33)
        assert _same(out33, a @ b)
        native.matmul33_at(a, b, out33)
        assert _same(out33, a.T @ b)
        native.matvec(a, v, out3)
        assert _same(out3, a @ v)
        native.matvec_t(a, v, out3)
        assert _same(out3, a.T @ v)
        tall, weights = rng.normal(size=(17, 3)), rng.uniform(size=17)
        native.matvec_t(tall, weights, out3)
        assert _same(out3, weights @ tall)
        wide, long_v, out6 = rng.normal(size=(6, 8)), rng.normal(size=8), np.empty(6)
        native.matvec(wide, long_v, out6)
        assert _same(out6, wide @ long_v)


def test_exp_so3_is_the_readable_map_to_the_bit() -> None:
    rng = np.random.default_rng(2)
    out = np.empty((3, 3))
    for scale in (1e-12, 1e-9, 1e-7, 1e-3, 0.3, 3.0):
        for v in (rng.normal(size=(200, 3)) * scale).tolist():
            scalars.exp_so3_into(v[0], v[1], v[2], out)
            assert _same(out, exp_so3(v))


@pytest.mark.parametrize("side", [0, 1])
def test_leg_ik_is_the_readable_solve_to_the_bit(side: int) -> None:
    """Reachable, out-of-reach and out-of-limit targets (both clip flags)."""
    rng = np.random.default_rng(3 + side)
    g = leg_constants(DEFAULT_GEOMETRY)
    hip = np.array(DEFAULT_GEOMETRY.hip_position(("left", "right")[side]))
    q = np.empty(6)
    flags_seen = set()
    for _ in range(2000):
        p = hip + np.array([0.0, 0.0, -0.62]) + rng.normal(scale=[0.1, 0.08, 0.12])
        rot = Rotation.from_rotvec(rng.normal(scale=0.4, size=3)).as_matrix()
        readable = _solve(("left", "right")[side], p.tolist(), rot.ravel().tolist(),
                          DEFAULT_GEOMETRY, clip=True)  # fmt: skip
        flags = compiled_kinematics.solve_clipped(side, p, np.ascontiguousarray(rot), g, q)
        assert _same(q, readable.q)
        assert flags == int(readable.reach_clipped) + 2 * int(readable.limits_clipped)
        flags_seen.add(flags)
    assert flags_seen >= {0, 1, 2}


def test_leg_fk_is_the_readable_fk_to_the_bit() -> None:
    rng = np.random.default_rng(6)
    g = leg_constants(DEFAULT_GEOMETRY)
    pos, rot = np.empty(3), np.empty(9)
    for q in rng.uniform(-2.0, 2.0, (2000, 6)):
        for side, name in enumerate(("left", "right")):
            compiled_kinematics.leg_fk(side, q, g, pos, rot)
            readable_pos, readable_rot = leg_fk(name, q, DEFAULT_GEOMETRY)
            assert _same(pos, readable_pos) and _same(rot, readable_rot)


def _tick_recording(
    controller: Any, owner: Any, method: str, capture: Callable[..., Any], ticks: int
) -> list[Any]:
    """``capture(*arguments)`` of every call of ``owner.<method>`` over ``ticks`` ticks (the
    method itself still runs; the instance's own attribute is removed afterwards)."""
    recorded: list[Any] = []
    original = getattr(owner, method)

    def record(*arguments: Any) -> Any:
        recorded.append(capture(*arguments))
        return original(*arguments)

    setattr(owner, method, record)
    try:
        for _ in range(ticks):
            controller.tick()
    finally:
        delattr(owner, method)
    return recorded


def _recorded(mode: str, ticks: int) -> list[dict[str, Any]]:
    """The whole-body mapping's inputs of ``ticks`` ticks of a walk (from the first lift-off)."""
    controller, _, _ = build_controller(RunConfig.load(), mode, 0)

    def capture(sample: Any, torso_rot: Any, foot_pos: Any, foot_rot: Any, guess: Any) -> Any:
        return {"sample": sample, "torso_rot": torso_rot, "foot_pos": foot_pos.copy(),
                "foot_rot": foot_rot.copy(), "guess": guess.copy(),
                "correction": controller.correction.last_analytic.copy()}  # fmt: skip

    return _tick_recording(controller, controller.mapping, "torso_target", capture, ticks)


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


def _with_online_bias(run: RunConfig, gain: float) -> RunConfig:
    attitude = run.sensing.attitude.model_copy(update={"online_bias_gain": gain})
    return dataclasses.replace(run, sensing=run.sensing.model_copy(update={"attitude": attitude}))


def _scenario(name: str | None) -> Scenario | None:
    """The suite's scenario of that name (``None``: the nominal walk)."""
    if name is None:
        return None
    suite = load_suite(CONFIG_DIR / "scenarios" / "suite.yaml")
    return next(s for s in suite.scenarios if s.name == name)


def _lockstep(mode: str, scenario: str | None, ticks: int, run: RunConfig | None = None) -> None:
    """Two controllers from one seed, one on the kernels, one on the readable paths: every
    estimate, correction, target and the simulator state, tick for tick."""
    run = RunConfig.load() if run is None else run
    chosen = _scenario(scenario)
    fast, fast_data, _ = build_controller(run, mode, 7, chosen)
    with kernels.disabled():
        slow, slow_data, _ = build_controller(run, mode, 7, chosen)
    for _ in range(ticks):
        a = fast.tick()
        with kernels.disabled():
            b = slow.tick()
        for name in (
            "analytic_correction", "applied_correction", "foot_target_pos", "torso_target_pos",
            "joint_targets",
        ):  # fmt: skip
            assert _same(getattr(a, name), getattr(b, name)), (a.index, name)
        _same_estimates(a.estimates, b.estimates, a.index)
        assert _same(fast_data.qpos, slow_data.qpos) and _same(fast_data.ctrl, slow_data.ctrl)
        for name in (
            "torso_pos", "torso_rot", "torso_vel", "com", "foot_pos", "foot_rot", "fts_wrench",
        ):  # fmt: skip
            fast_truth, slow_truth = getattr(a.truth, name), getattr(b.truth, name)
            assert fast_truth.shape == slow_truth.shape, (a.index, name)
            assert _same(fast_truth, slow_truth), (a.index, name)
        with kernels.disabled():  # solved lazily: the readable one must be solved in here
            slow_wrench = b.truth.contact_wrench
        assert _same(a.truth.contact_wrench, slow_wrench), a.index
        assert (a.fell, a.steps_taken, a.steps_on_plan) == (b.fell, b.steps_taken, b.steps_on_plan)
    _same_states(fast, slow)


def _same_estimates(a: Any, b: Any, where: Any) -> None:
    for name in ("wrench_world", "sole_pos", "sole_rot"):
        assert _same(getattr(a, name), getattr(b, name)), (where, name)
    for name in ("rotation", "omega", "specific_force", "rate_saturated", "bias"):
        fast, slow = getattr(a.attitude, name), getattr(b.attitude, name)
        assert fast.dtype == slow.dtype and fast.shape == slow.shape, (where, name)
        assert _same(fast, slow), (where, name)
    for j in range(2):
        for name in ("wrench", "beam_forces", "saturated", "stuck"):
            fast, slow = getattr(a.feet[j], name), getattr(b.feet[j], name)
            assert fast.dtype == slow.dtype and fast.shape == slow.shape, (where, j, name)
            assert _same(fast, slow), (where, j, name)


def _same_states(fast: Any, slow: Any) -> None:
    """The estimators' and correctors' public states of two controllers, to the bit."""
    pairs = [(fast.sensing.attitude.state, slow.sensing.attitude.state)]
    pairs += [
        (a.state, b.state) for a, b in zip(fast.sensing._feet, slow.sensing._feet, strict=True)
    ]
    pairs.append((fast.correction._lmn.state, slow.correction._lmn.state))
    pairs.append((fast.correction._attitude.state, slow.correction._attitude.state))
    for a, b in pairs:
        for name, value in vars(a).items():
            other = getattr(b, name)
            if dataclasses.is_dataclass(value):
                assert all(
                    _same(x, y)
                    for x, y in zip(vars(value).values(), vars(other).values(), strict=True)
                )
            else:
                assert _same(value, other), name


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


@pytest.mark.parametrize("online_bias_gain", [0.0, 0.3])
@pytest.mark.parametrize("scenario", [None, "tilted_tiles_hard"])
def test_paper_episodes_tick_in_lockstep_with_and_without_the_online_bias(
    online_bias_gain: float, scenario: str | None
) -> None:
    _lockstep("paper", scenario, 250, _with_online_bias(RunConfig.load(), online_bias_gain))


@pytest.mark.parametrize("ideal", [False, True])
@pytest.mark.parametrize("online_bias_gain", [0.0, 0.3])
def test_attitude_tick_is_the_readable_estimator_to_the_bit(
    ideal: bool, online_bias_gain: float
) -> None:
    """Random codes (some at the ADC rails, rates past the measuring range, which drive the
    online bias onto its clamp): R_n, ω, q, the flags, the bias and the estimator's public
    state stay the readable estimator's."""
    run = _with_online_bias(RunConfig.load(ideal_sensors=ideal), online_bias_gain)
    controller, _, _ = build_controller(run, "paper", 13)
    sensing = controller.sensing
    fast = sensing.attitude
    slow = copy.deepcopy(fast)
    parameters = sensing._estimation_parameters
    assert parameters is not None
    p, sections = parameters[0], parameters[1]
    rng = np.random.default_rng(14)
    zero = np.asarray(sensing.cfg.imu.gyro_zero_codes)
    clamped = False
    for k in range(500):
        gyro = np.rint(zero + rng.normal(scale=[80.0, 80.0, 300.0]))
        if k % 50 == 0:
            gyro[rng.integers(3)] = rng.choice([0.0, 4095.0])
        accel = np.rint(np.asarray(sensing.cfg.imu.accel_zero_codes) + rng.normal(scale=60, size=3))
        state = fast.state
        rotation, omega, q, bias = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
        saturated = np.empty(3, dtype=bool)
        status = attitude_step(
            gyro, accel, sensing._dt, p, sections, state.rotation,
            state.averaged_specific_force, state.online_bias, state.static_bias,
            state.accel_filter.z1, state.accel_filter.z2, rotation, omega, q, bias, saturated,
        )  # fmt: skip
        assert status == 0
        expected = slow.update(gyro, accel, sensing._dt)
        for name, value in (
            ("rotation", rotation), ("omega", omega), ("specific_force", q), ("bias", bias),
            ("rate_saturated", saturated),
        ):  # fmt: skip
            assert _same(value, getattr(expected, name)), (k, name)
        clamped |= bool(np.any(np.abs(state.online_bias) == run.sensing.attitude.online_bias_limit))
    for name in ("rotation", "averaged_specific_force", "online_bias", "static_bias"):
        assert _same(getattr(fast.state, name), getattr(slow.state, name)), name
    assert _same(fast.state.accel_filter.z1, slow.state.accel_filter.z1)
    assert _same(fast.state.accel_filter.z2, slow.state.accel_filter.z2)
    assert clamped == (online_bias_gain > 0.0)


def test_attitude_kernel_refuses_what_the_readable_estimator_raises_on() -> None:
    controller, _, _ = build_controller(RunConfig.load(), "paper", 13)
    sensing = controller.sensing
    before = sensing.attitude.state.copy()
    codes = sensing.sample_codes(controller.physics.sensor_mean)
    bad = dataclasses.replace(codes, gyro=np.array([2048.0, math.nan, 2048.0]))
    with pytest.raises(ValueError, match="gyro_codes"):
        sensing.estimate(bad, controller._joint_targets)
    # the readable estimator raised before any change: the state is the one before
    after = sensing.attitude.state
    assert _same(after.rotation, before.rotation) and _same(after.online_bias, before.online_bias)


@pytest.mark.parametrize("stuck_ticks", [0, 3])
def test_foot_sensor_tick_is_the_readable_processor_to_the_bit(stuck_ticks: int) -> None:
    """Random codes, some at the rails (F5) and some repeated (stuck detection)."""
    from envs.sensing import foot_sensor_parameters
    from estimation.fts import FootSensorProcessor, FtsCalibration

    rng = np.random.default_rng(21)
    zero = tuple(2048.0 + rng.normal(scale=20.0, size=8))
    cal = FtsCalibration(zero_codes=zero, stuck_ticks=stuck_ticks)  # type: ignore[arg-type]
    fast, slow = FootSensorProcessor(cal), FootSensorProcessor(cal)
    start = np.rint(np.asarray(zero) + rng.normal(scale=200.0, size=8))
    fast.reset(start)
    slow.reset(start)
    p = foot_sensor_parameters(cal)
    assert p.size == FOOT_SENSOR.size
    codes = start.copy()
    flagged = {"saturated": False, "stuck": False}
    for k in range(600):
        moving = rng.random(8) < 0.6
        codes = np.where(moving, np.rint(np.asarray(zero) + rng.normal(scale=400.0, size=8)), codes)
        if k % 40 == 0:
            codes[rng.integers(8)] = rng.choice([0.0, 4095.0])
        codes = np.clip(codes, 0.0, 4095.0)
        state = fast.state
        wrench, beams = np.empty(6), np.empty(8)
        saturated, stuck = np.empty(8, dtype=bool), np.empty(8, dtype=bool)
        fts_step(
            codes, p, fast.filter.sections, state.filter.z1, state.filter.z2,
            state.last_codes, state.unchanged_ticks, wrench, beams, saturated, stuck,
        )  # fmt: skip
        expected = slow.update(codes)
        assert _same(wrench, expected.wrench) and _same(beams, expected.beam_forces), k
        assert _same(saturated, expected.saturated) and _same(stuck, expected.stuck), k
        flagged["saturated"] |= bool(saturated.any())
        flagged["stuck"] |= bool(stuck.any())
        assert _same(state.filter.z1, slow.state.filter.z1), k
        assert _same(state.last_codes, slow.state.last_codes), k
        assert _same(state.unchanged_ticks, slow.state.unchanged_ticks), k
    assert flagged == {"saturated": True, "stuck": stuck_ticks > 0}


def _recorded_observations(run: RunConfig, scenario: str | None, ticks: int) -> list[Any]:
    """(codes, joint targets, plan sample) of each tick of a paper-mode walk."""
    controller, _, _ = build_controller(run, "paper", 3, _scenario(scenario))

    def capture(codes: Any, joint_targets: Any) -> Any:
        return codes, joint_targets.copy(), controller.plan_stage()

    return _tick_recording(controller, controller.sensing, "estimate", capture, ticks)


@pytest.mark.parametrize("scenario", [None, "push_hard"])
def test_estimation_and_correction_stages_are_the_readable_ones_on_a_recorded_walk(
    scenario: str | None,
) -> None:
    """The walk's own codes and joint targets, replayed through a compiled and a readable
    sensing and correction stage (and, every few ticks, with the wrenches perturbed so that
    the correctors' limits and the D7/D8 cases all occur)."""
    run = RunConfig.load()
    recorded = _recorded_observations(run, scenario, 300)
    controller, _, _ = build_controller(run, "paper", 3)
    fast_sensing, fast_stage = controller.sensing, controller.correction
    slow_sensing, slow_stage = copy.deepcopy(fast_sensing), copy.deepcopy(fast_stage)
    rng = np.random.default_rng(8)
    dt = controller.plan.dt
    in_double_support = 0
    for k, (codes, joint_targets, sample) in enumerate(recorded):
        a = fast_sensing.estimate(codes, joint_targets)
        with kernels.disabled():
            b = slow_sensing.estimate(codes, joint_targets)
        _same_estimates(a, b, k)
        if k % 3 == 0:  # the same perturbed estimates into both correction stages
            wrench = a.wrench_world + rng.normal(scale=[30, 30, 80, 8, 8, 3], size=(2, 6))
            a = dataclasses.replace(a, wrench_world=wrench)
            b = dataclasses.replace(b, wrench_world=wrench.copy())
        fast = fast_stage.analytic(sample, a, dt)
        with kernels.disabled():
            slow = slow_stage.analytic(sample, b, dt)
        assert _same(fast, slow), k
        in_double_support += sample.old_foot is not None
    assert in_double_support > 20
    _same_states(controller, _Pair(slow_sensing, slow_stage))


@dataclasses.dataclass
class _Pair:
    sensing: Any
    correction: Any


def _random_rotation(rng: np.random.Generator, scale: float) -> np.ndarray:
    return np.ascontiguousarray(Rotation.from_rotvec(rng.normal(scale=scale, size=3)).as_matrix())


@pytest.mark.parametrize(
    "variant", ["shipped", "full stiffness", "reset law", "no stabiliser", "no omega"]
)
def test_paper_correction_is_the_readable_correctors_to_the_bit(variant: str) -> None:
    """Random double-support geometry, wrenches, attitudes and plans (both old feet, flagged
    channels, flights), for the shipped correctors and their other settings."""
    from correction.lmn import FootStiffnessConfig
    from envs.correction_stage import CorrectionConfig, CorrectionStage
    from envs.sensing import Estimates
    from estimation.attitude import AttitudeEstimate
    from estimation.fts import FootWrench

    cfg = CorrectionConfig()
    if variant == "full stiffness":
        matrix = np.diag([1.33e5, 1.33e5, 4.0e5, 1.0e3, 4.0e3, 1.67e3])
        matrix[0, 4] = matrix[4, 0] = 900.0
        matrix[2, 3] = matrix[3, 2] = -300.0
        cfg = cfg.model_copy(
            update={"foot_stiffness": FootStiffnessConfig(matrix=tuple(map(tuple, matrix)))}
        )
    elif variant == "reset law":
        law = cfg.lmn.time_law.model_copy(update={"inactive": "reset"})
        cfg = cfg.model_copy(update={"lmn": cfg.lmn.model_copy(update={"time_law": law})})
    elif variant == "no stabiliser":
        cfg = cfg.model_copy(
            update={"attitude": cfg.attitude.model_copy(update={"enabled": False})}
        )
    fast_stage, slow_stage = CorrectionStage("paper", cfg), CorrectionStage("paper", cfg)
    plan_controller, _, _ = build_controller(RunConfig.load(), "paper", 0)
    plan = plan_controller.plan
    rng = np.random.default_rng(31)
    moments_limited = raised = 0
    for k in range(1500):
        sample = plan.sample(int(rng.integers(len(plan))))
        forces = np.asarray(sample.normal_force_pred) * rng.uniform(0.5, 1.5, 2)
        if k % 17 == 0:
            forces = np.zeros(2)  # a flight: no planned load
        sample = dataclasses.replace(
            sample,
            old_foot=rng.choice(["left", "right", None]),  # type: ignore[arg-type]
            normal_force_pred=forces,
            torso_rot=_random_rotation(rng, 0.05),
        )
        sole_pos = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]]) + rng.normal(
            scale=0.1, size=(2, 3)
        )
        flagged = np.zeros((4, 8), dtype=bool)
        if k % 11 == 0:
            flagged[rng.integers(4), rng.integers(8)] = True
        omega = rng.normal(scale=0.3, size=3)
        est = Estimates(
            attitude=AttitudeEstimate(
                rotation=_random_rotation(rng, rng.choice([0.02, 0.3])), omega=omega,
                specific_force=np.zeros(3), rate_saturated=np.zeros(3, dtype=bool),
                bias=np.zeros(3),
            ),
            feet=(
                FootWrench(np.zeros(6), np.zeros(8), flagged[0], flagged[1]),
                FootWrench(np.zeros(6), np.zeros(8), flagged[2], flagged[3]),
            ),
            sole_pos=sole_pos,
            sole_rot=np.stack([_random_rotation(rng, 0.1) for _ in range(2)]),
            wrench_world=rng.normal(scale=[40, 40, 300, 10, 10, 4], size=(2, 6)),
        )  # fmt: skip
        if variant == "no omega":
            est = dataclasses.replace(
                est,
                attitude=dataclasses.replace(est.attitude, omega=None),  # type: ignore[arg-type]
            )
        fast, slow = _outcome(fast_stage, sample, est), _outcome(slow_stage, sample, est, True)
        assert type(fast) is type(slow), k
        if isinstance(slow, ValueError):  # D1/D2 raise (no planned load): the same error
            raised += 1
            assert str(fast) == str(slow), k
            continue
        assert _same(fast, slow), k
        moments_limited += bool(np.linalg.norm(slow_stage._attitude.last_moment) >= 39.999)
    assert _same(fast_stage._lmn.state.left, slow_stage._lmn.state.left)
    assert _same(fast_stage._lmn.state.right, slow_stage._lmn.state.right)
    for name in ("previous_error", "previous", "last_moment"):
        assert _same(
            getattr(fast_stage._attitude.state, name), getattr(slow_stage._attitude.state, name)
        )
    assert variant == "no stabiliser" or moments_limited > 10
    assert raised > 10


def _outcome(stage: Any, sample: Any, est: Any, readable: bool = False) -> Any:
    try:
        with kernels.disabled() if readable else contextlib.nullcontext():
            return stage.analytic(sample, est, 0.01)
    except ValueError as error:
        return error


def test_the_moment_norm_is_cpythons_pow_not_a_product() -> None:
    """``m ** 2`` in CPython is C's ``pow``, which rounds unlike ``m * m`` now and then: the
    kernel's norm must be the former (the stabiliser's norm limit divides by it)."""
    rng = np.random.default_rng(4)
    differs = 0
    for m in rng.normal(size=(20000, 3)) * rng.choice([1e-3, 1.0, 40.0, 1e3], (20000, 1)):
        a, b, c = m.tolist()
        assert scalars.moment_norm(m, 2.0) == math.sqrt(a**2 + b**2 + c**2)
        differs += math.sqrt(a**2 + b**2 + c**2) != math.sqrt(a * a + b * b + c * c)
    assert differs > 0  # the case the pow call is for does occur


_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


def _same_contact_wrenches(
    model: Any, data: Any, ids: Any, where: Any, cones: tuple[str, ...]
) -> np.ndarray:
    """The kernel's contact wrenches against the readable form's, to the bit, decoded as
    each of ``cones``."""
    saved = model.opt.cone
    try:
        for cone in (_CONES[name] for name in cones):
            model.opt.cone = cone
            fast = compiled_contact_wrenches(model, data, ids)
            assert fast is not None, where
            assert _same(fast, robot.contact_wrenches(model, data, ids)), (where, cone)
    finally:
        model.opt.cone = saved
    return fast


def _redrawn_contacts(data: Any, ids: Any, rng: np.random.Generator, case: int) -> Any:
    """A copy of ``data`` with its contacts redrawn: case 0 pairs of either foot, of both feet
    or of neither in either order, mixed dimensions, excluded contacts (``efc_address`` -1)
    and solver forces with zeros of both signs; 1 the same with one foot contact only; 2 no
    foot contact; 3 the contacts kept, their forces, frames and positions redrawn; 4 as 0,
    every force -0.0 (the signs of the sums' zeros)."""
    out = copy.copy(data)
    contact, n, width = out.contact, out.ncon, out.efc_force.size
    pools = [np.flatnonzero(ids.foot_of_geom == j) for j in range(2)]
    pools.append(np.flatnonzero(ids.foot_of_geom < 0))
    if case != 3:
        for c in range(n):
            pair = [rng.choice(pools[int(rng.integers(3))]) for _ in range(2)]
            if case == 2 or (case == 1 and c > 0):
                pair = [rng.choice(pools[2]) for _ in range(2)]
            elif case == 1:
                pair[int(rng.integers(2))] = rng.choice(pools[int(rng.integers(2))])
            contact.geom[c] = pair
        contact.dim[:] = rng.choice([1, 3, 4, 6], n)  # pyramidal: up to 10 edges
        address = rng.integers(0, width - 9, n)
        contact.efc_address[:] = np.where(rng.random(n) < 0.2, -1, address)
    forces = rng.normal(scale=rng.choice([1e-3, 1.0, 300.0], width))
    forces[rng.random(width) < 0.1] = 0.0
    forces[rng.random(width) < 0.1] = -0.0
    out.efc_force[:] = -0.0 if case == 4 else forces
    contact.frame[:] = rng.normal(size=(n, 9))
    contact.pos[:] = contact.pos + rng.normal(scale=0.01, size=(n, 3))
    contact.friction[:] = rng.uniform(0.0, 1.5, (n, 5))
    return out


@pytest.mark.parametrize(
    ("scenario", "cone", "condim"),
    [(None, "pyramidal", 3), ("heightfield_hard", "pyramidal", 3),
     ("tilted_tiles_hard", "pyramidal", 3), ("heightfield_hard", "elliptic", 3),
     (None, "pyramidal", 6), (None, "elliptic", 4)],
)  # fmt: skip
def test_contact_wrenches_are_the_readable_ones_on_recorded_and_redrawn_contacts(
    scenario: str | None, cone: str, condim: int
) -> None:
    """A walk's own contacts tick by tick (the cone and the soles' condim set on its model),
    each decoded by both cones, and every few ticks redrawn (:func:`_redrawn_contacts`)."""
    controller, data, _ = build_controller(RunConfig.load(), "paper", 7, _scenario(scenario))
    model, ids = controller.model, controller.ids
    model.opt.cone = _CONES[cone]
    model.geom_condim[ids.foot_of_geom >= 0] = condim
    rng = np.random.default_rng(17)
    seen = {"both feet": 0, "redrawn": 0, "no contact": 0}
    blank = mujoco.MjData(model)  # nothing computed yet: no contacts
    wrench = _same_contact_wrenches(model, blank, ids, -1, tuple(_CONES))
    assert blank.ncon == 0 and _same(wrench, np.zeros((2, 6)))
    for k in range(300):
        controller.tick()
        wrench = _same_contact_wrenches(model, data, ids, k, (cone,))
        seen["both feet"] += bool(wrench[0, 2] > 0.0 and wrench[1, 2] > 0.0)
        if k % 3 == 0 and data.ncon > 0 and data.efc_force.size >= 10:
            case = k // 3 % 5
            redrawn = _redrawn_contacts(data, ids, rng, case)
            cones = (cone,) if case == 3 else tuple(_CONES)  # case 3 keeps the solver's rows
            wrench = _same_contact_wrenches(model, redrawn, ids, (k, case), cones)
            seen["redrawn"] += 1
            seen["no contact"] += case == 2 and _same(wrench, np.zeros((2, 6)))
    assert seen["both feet"] > 30 and seen["redrawn"] > 60 and seen["no contact"] > 10
    # a foot contact's rows past the solver's: the kernel declines, the readable form raises
    past = _redrawn_contacts(data, ids, rng, 1)
    past.contact.efc_address[:] = past.efc_force.size - 1
    past.contact.dim[:] = 3
    model.opt.cone = _CONES["pyramidal"]
    assert compiled_contact_wrenches(model, past, ids) is None
    with pytest.raises(IndexError):
        solve_contact_wrenches(model, past, ids)


def test_an_env_episode_steps_in_lockstep_with_the_readable_contact_wrenches(
    short_configs: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two envs on a heightfield from one seed, one stepping on the readable paths: the
    observations, rewards, ends and infos (the episode figures too) are the same bits, and
    the grader and reward read the kernel's contact wrenches in the other."""
    from envs.walk_env import BipedWalkEnv

    solved = 0
    compiled = compiled_truth.contact_wrenches

    def counted(*args: Any) -> int:
        nonlocal solved
        solved += 1
        return int(compiled(*args))

    monkeypatch.setattr(compiled_truth, "contact_wrenches", counted)
    fast = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
    slow = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
    options = {"scenario": _scenario("heightfield_hard"), "seed": 5}
    first = fast.reset(options=options)
    with kernels.disabled():
        assert repr(slow.reset(options=options)) == repr(first)
    actions = np.random.default_rng(9).uniform(-0.3, 0.3, (fast.max_episode_steps, 12))
    for k, action in enumerate(actions.astype(np.float32)):
        a = fast.step(action)
        with kernels.disabled():
            b = slow.step(action)
        assert _same(a[0], b[0]) and _same(a[1], b[1]), k
        assert a[2:4] == b[2:4] and repr(a[4]) == repr(b[4]), k
        if a[2] or a[3]:
            break
    assert "episode_figures" in a[4] and solved > 50
    fast.close()
    slow.close()
