"""Disturbance families against simulator truth and hand-worked expectations."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from envs.disturbances import (
    KP_SCALE_FIELD,
    SERVO_LAG_FIELD,
    CompositeDisturbance,
    apply_robot_overrides,
)
from envs.disturbances.drive_errors import DriveErrors, DriveErrorsConfig
from envs.disturbances.landing_errors import LandingErrors, LandingErrorsConfig
from envs.disturbances.mass_errors import MassErrors, MassErrorsConfig
from envs.disturbances.push import PushConfig, Pushes
from envs.gait import GaitConfig, plan_walk
from estimation.config import ConfigError

BOX_MASS = 12.0
# A free-floating box named like the robot's torso, no gravity: its momentum changes only
# through the push.
BOX_XML = f"""
<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.15 0.2" mass="{BOX_MASS}"/>
    </body>
  </worldbody>
</mujoco>
"""
TICK_S = 0.01
SUBSTEPS = 10


def box() -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    model = mujoco.MjModel.from_xml_string(BOX_XML)
    data = mujoco.MjData(model)
    return model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")


def run_ticks(
    disturbance: Pushes | CompositeDisturbance,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int,
    ticks: int,
) -> np.ndarray:
    """Tick loop like the controller's; returns the applied force per tick (ticks, 3)."""
    applied = np.zeros((ticks, 3))
    for i in range(ticks):
        disturbance.before_substeps(data, i * TICK_S)
        applied[i] = data.xfrc_applied[body, :3]
        for _ in range(SUBSTEPS):
            mujoco.mj_step(model, data)
    return applied


def test_push_acts_for_exactly_the_configured_ticks_and_impulse() -> None:
    cfg = PushConfig(force_n=80.0, duration_s=0.1, azimuth_deg=30.0, start_s=0.25)
    push = Pushes(cfg)
    model, data, body = box()
    push.reset(model, data, np.random.default_rng(0))
    applied = run_ticks(push, model, data, body, ticks=60)
    active = np.flatnonzero(np.linalg.norm(applied, axis=1) > 0.0)
    np.testing.assert_array_equal(active, np.arange(25, 35))  # t = 0.25 ... 0.34 s
    direction = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 0.0])
    np.testing.assert_allclose(applied[active], np.tile(80.0 * direction, (10, 1)), atol=1e-12)
    np.testing.assert_array_equal(data.xfrc_applied[body], np.zeros(6))  # cleared after
    momentum = BOX_MASS * data.qvel[:3]
    np.testing.assert_allclose(momentum, 80.0 * 0.1 * direction, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(data.qvel[3:], 0.0, atol=1e-9)  # at the CoM: no spin


def test_push_repeats_with_its_period() -> None:
    cfg = PushConfig(
        force_n=10.0, duration_s=0.05, azimuth_deg=90.0, start_s=0.1, repeat_period_s=0.3
    )
    push = Pushes(cfg)
    model, data, body = box()
    push.reset(model, data, np.random.default_rng(0))
    applied = run_ticks(push, model, data, body, ticks=100)
    active = np.flatnonzero(np.linalg.norm(applied, axis=1) > 0.0)
    expected = np.concatenate([np.arange(s, s + 5) for s in (10, 40, 70)])
    np.testing.assert_array_equal(active, expected)


def test_push_random_start_and_direction_are_seeded() -> None:
    cfg = PushConfig(force_n=50.0, duration_s=0.1, start_window_s=(0.1, 0.4))

    def schedule(seed: int) -> np.ndarray:
        push = Pushes(cfg)
        model, data, body = box()
        push.reset(model, data, np.random.default_rng(seed))
        return run_ticks(push, model, data, body, ticks=60)

    first = schedule(4)
    np.testing.assert_array_equal(first, schedule(4))
    assert not np.array_equal(first, schedule(5))
    active = np.flatnonzero(np.linalg.norm(first, axis=1) > 0.0)
    assert active.size == 10 and 10 <= active[0] <= 40
    np.testing.assert_allclose(np.linalg.norm(first[active], axis=1), 50.0)


def test_two_pushes_add_up() -> None:
    east = Pushes(PushConfig(force_n=10.0, duration_s=0.1, azimuth_deg=0.0, start_s=0.0))
    north = Pushes(PushConfig(force_n=20.0, duration_s=0.05, azimuth_deg=90.0, start_s=0.0))
    both = CompositeDisturbance([east, north])
    model, data, body = box()
    both.reset(model, data, np.random.default_rng(0))
    applied = run_ticks(both, model, data, body, ticks=12)
    np.testing.assert_allclose(applied[:5], np.tile([10.0, 20.0, 0.0], (5, 1)), atol=1e-12)
    np.testing.assert_allclose(applied[5:10], np.tile([10.0, 0.0, 0.0], (5, 1)), atol=1e-12)
    np.testing.assert_allclose(applied[10:], 0.0)


def test_push_on_unknown_body_names_it() -> None:
    push = Pushes(PushConfig(force_n=1.0, duration_s=0.1, body="pelvis"))
    model, data, _ = box()
    with pytest.raises(ValueError, match="pelvis"):
        push.reset(model, data, np.random.default_rng(0))


def compiled_torso(
    cfg: MassErrorsConfig, seed: int, xml: str = BOX_XML
) -> tuple[mujoco.MjModel, MassErrors]:
    spec = mujoco.MjSpec.from_string(xml)
    errors = MassErrors(cfg)
    errors.apply_to_spec(spec, np.random.default_rng(seed))
    return spec.compile(), errors


def test_mass_error_changes_compiled_torso_by_configured_amount() -> None:
    nominal = mujoco.MjModel.from_xml_string(BOX_XML)
    cfg = MassErrorsConfig(
        added_mass_kg=2.5,
        com_offset_m=0.03,
        com_azimuth_deg=90.0,
        inertia_fraction=0.2,
        sign="plus",
    )
    model, _ = compiled_torso(cfg, seed=0)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    assert model.body_mass[body] == pytest.approx(BOX_MASS + 2.5)
    np.testing.assert_allclose(
        model.body_ipos[body], nominal.body_ipos[body] + [0.0, 0.03, 0.0], atol=1e-12
    )
    np.testing.assert_allclose(
        model.body_inertia[body], 1.2 * nominal.body_inertia[body], rtol=1e-9
    )
    minus, _ = compiled_torso(cfg.model_copy(update={"sign": "minus"}), seed=0)
    assert minus.body_mass[body] == pytest.approx(BOX_MASS - 2.5)


def test_mass_error_on_the_robot_torso() -> None:
    robot = pytest.importorskip("envs.robot")
    cfg = robot.RobotConfig()
    nominal = robot.load_model(cfg)
    spec = robot.build_spec(cfg)
    MassErrors(MassErrorsConfig(added_mass_kg=4.0, sign="minus")).apply_to_spec(
        spec, np.random.default_rng(0)
    )
    model = spec.compile()
    assert mujoco.mj_getTotalmass(model) == pytest.approx(mujoco.mj_getTotalmass(nominal) - 4.0)
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.TORSO_BODY)
    assert model.body_mass[torso] == pytest.approx(nominal.body_mass[torso] - 4.0)


def test_mass_errors_are_seeded() -> None:
    cfg = MassErrorsConfig(added_mass_kg=1.0, com_offset_m=0.02, inertia_fraction=0.1)
    draws = []
    for seed in range(8):
        model, _ = compiled_torso(cfg, seed)
        draws.append(
            np.concatenate([model.body_mass[1:2], model.body_ipos[1], model.body_inertia[1]])
        )
    again, _ = compiled_torso(cfg, 3)
    np.testing.assert_array_equal(
        draws[3], np.concatenate([again.body_mass[1:2], again.body_ipos[1], again.body_inertia[1]])
    )
    assert len({tuple(d) for d in draws}) == 8
    offsets = np.array([np.linalg.norm(d[1:3]) for d in draws])
    np.testing.assert_allclose(offsets, 0.02, atol=1e-12)  # box CoM at the origin


def test_drive_errors_reach_the_compiled_actuators() -> None:
    robot = pytest.importorskip("envs.robot")
    cfg = robot.RobotConfig()
    drives = DriveErrors(
        DriveErrorsConfig(servo_lag_s=0.02, kp_scale=0.6), np.random.default_rng(0)
    )
    assert drives.robot_overrides() == {SERVO_LAG_FIELD: 0.02, KP_SCALE_FIELD: 0.6}
    nominal = robot.load_model(cfg)
    model = robot.load_model(apply_robot_overrides(cfg, drives.robot_overrides()))
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 0.6 * nominal.actuator_gainprm[:, 0])
    assert np.all(model.actuator_dyntype == mujoco.mjtDyn.mjDYN_FILTEREXACT)
    np.testing.assert_allclose(model.actuator_dynprm[:, 0], 0.02)


def test_drive_errors_spread_is_seeded_and_bounded() -> None:
    cfg = DriveErrorsConfig(servo_lag_s=0.02, kp_scale=0.8, spread_fraction=0.25)
    values = [DriveErrors(cfg, np.random.default_rng(s)).robot_overrides() for s in range(20)]
    assert values[3] == DriveErrors(cfg, np.random.default_rng(3)).robot_overrides()
    lags = np.array([v[SERVO_LAG_FIELD] for v in values])
    kps = np.array([v[KP_SCALE_FIELD] for v in values])
    assert len(set(lags)) == 20 and len(set(kps)) == 20
    assert np.all((0.015 <= lags) & (lags <= 0.025)) and np.all((0.6 <= kps) & (kps <= 1.0))


def test_robot_overrides_name_a_missing_field() -> None:
    robot = pytest.importorskip("envs.robot")
    with pytest.raises(ValueError, match=r"servo\.lag"):
        apply_robot_overrides(robot.RobotConfig(), {"servo.lag": 0.1})
    with pytest.raises(ConfigError, match="kp_scale"):
        apply_robot_overrides(robot.RobotConfig(), {KP_SCALE_FIELD: -1.0})


LANDING = LandingErrorsConfig(position_m=0.01, height_m=0.004, tilt_deg=2.0, yaw_deg=3.0)
GAIT = GaitConfig(n_steps=6)


def landing_offsets(seed: int) -> tuple[np.ndarray, LandingErrors]:
    plan = plan_walk(GAIT, 40.0)
    errors = LandingErrors(LANDING)
    model, data, _ = box()
    errors.reset(model, data, np.random.default_rng(seed))
    return np.stack([errors.foot_offset(plan.sample(i)) for i in range(len(plan))]), errors


def test_landing_offsets_ramp_in_without_a_jump_and_hold_until_liftoff() -> None:
    plan = plan_walk(GAIT, 40.0)
    offsets, errors = landing_offsets(seed=0)
    bound = np.array([0.01, 0.01, 0.004] + [math.radians(2.0)] * 2 + [math.radians(3.0)])
    assert np.all(np.abs(offsets) <= bound + 1e-15)
    # No jump: the largest tick-to-tick change is a small fraction of the largest offset.
    # (smoothstep over 45 % of a 0.45 s swing: peak slope 1.5 / 20 ticks of the full change)
    steps = np.abs(np.diff(offsets, axis=0))
    assert np.all(steps <= 2 * bound * 1.5 / 20 + 1e-15)
    contact = plan.contact
    first_landing = min(fs.t_land for fs in plan.footsteps)
    before = plan.t < first_landing - 1e-9
    assert np.all(offsets[before & contact.all(axis=1)] == 0.0)
    for k, step in enumerate(plan.footsteps):
        side = 0 if step.side == "left" else 1
        lands = plan.index_at(step.t_land)
        later_swings = [f.t_land for f in plan.footsteps[k + 1 :] if f.side == step.side]
        # held from touchdown until this foot next lifts off (or the end)
        until = len(plan) if not later_swings else plan.index_at(later_swings[0]) - 1
        held = np.arange(lands, until)
        held = held[contact[held, side]]
        np.testing.assert_array_equal(
            offsets[held, side], np.tile(errors.offsets[k], (held.size, 1))
        )
    assert np.abs(offsets).max(axis=(0, 1)).min() > 0.0


def test_landing_offsets_are_seeded() -> None:
    first, _ = landing_offsets(1)
    np.testing.assert_array_equal(first, landing_offsets(1)[0])
    assert not np.array_equal(first, landing_offsets(2)[0])


def test_push_events_report_when_and_where_the_applied_force_acted() -> None:
    """The report's push list (time, azimuth) against the force actually put on the body."""
    random_repeats = PushConfig(force_n=50.0, duration_s=0.05, start_s=0.1, repeat_period_s=0.2)
    fixed = PushConfig(force_n=30.0, duration_s=0.03, azimuth_deg=270.0, start_s=0.52)
    both = CompositeDisturbance([Pushes(random_repeats), Pushes(fixed)])
    model, data, body = box()
    both.reset(model, data, np.random.default_rng(4))
    applied = run_ticks(both, model, data, body, ticks=80)
    events = both.push_events(until_s=0.8)
    assert [round(e.start_s, 6) for e in events] == [0.1, 0.3, 0.5, 0.52, 0.7]
    acting: dict[int, list] = {}  # tick -> the events the report says act on it
    for event in events:
        for tick in range(round(event.start_s / TICK_S), round(event.end_s / TICK_S)):
            acting.setdefault(tick, []).append(event)
    # (two parts adding and removing their own forces leave a float residue ~1e-14 N)
    assert set(np.flatnonzero(np.linalg.norm(applied, axis=1) > 1e-9)) == set(acting)
    for tick, (event, *others) in acting.items():
        if others:
            continue  # two pushes overlap (0.52-0.55 s): their sum acts
        force = applied[tick]
        assert np.linalg.norm(force) == pytest.approx(event.force_n)
        azimuth = math.degrees(math.atan2(force[1], force[0])) % 360.0
        assert azimuth == pytest.approx(event.azimuth_deg)
    assert events[3].azimuth_deg == pytest.approx(270.0) and events[3].force_n == 30.0
    assert [e.start_s for e in both.push_events(until_s=0.3)] == [0.1]
    assert CompositeDisturbance([]).push_events() == []
