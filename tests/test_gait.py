"""Tests of the programmed walk (envs/gait.py) against independent truth.

The ZMP is recomputed here from the planned CoM by the cart-table equation with finite
differences; support polygons, footstep arithmetic, force balance and Riccati residuals are
worked independently of the module's own helpers.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.spatial import ConvexHull

from envs.gait import (
    GaitConfig,
    PlanSample,
    WalkingPlan,
    normal_force_split,
    plan_walk,
    preview_gains,
    run_preview,
)
from estimation.config import ConfigError

MASS = 40.0
FOOT_LENGTH, FOOT_WIDTH = 0.22, 0.12  # sole of the robot configs
MARGIN = 0.02  # m, required distance of the ZMP from the support-polygon edge
CONFIG_FILE = Path(__file__).resolve().parents[1] / "configs" / "gait.yaml"

VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "right_first": {"first_swing": "right"},
    "linear_zmp": {"zmp_transition": "linear"},
    "slow_long": {"step_time": 0.8, "step_length": 0.2, "double_support_ratio": 0.3},
    "backwards": {"step_length": -0.1, "n_steps": 6},
}


@pytest.fixture(scope="module")
def plan() -> WalkingPlan:
    return plan_walk(GaitConfig(), MASS)


def cart_table_zmp(plan: WalkingPlan) -> np.ndarray:
    """ZMP p = c − z_c/g c̈ with c̈ by central differences (ticks 1..N−2)."""
    c = plan.com[:, :2]
    acc = (c[2:] - 2.0 * c[1:-1] + c[:-2]) / plan.dt**2
    return c[1:-1] - plan.config.com_height / plan.config.gravity * acc


def hull_margin(point: np.ndarray, foot_pos: np.ndarray, contact: np.ndarray) -> float:
    """Signed distance (inside > 0) from point to the hull of the contact soles (yaw 0)."""
    corners = [
        foot_pos[side, :2] + np.array([sx * FOOT_LENGTH / 2, sy * FOOT_WIDTH / 2])
        for side in (0, 1)
        if contact[side]
        for sx in (-1, 1)
        for sy in (-1, 1)
    ]
    hull = ConvexHull(np.array(corners))
    # hull.equations: unit outward normal · x + offset ≤ 0 inside
    return float(-np.max(hull.equations[:, :2] @ point + hull.equations[:, 2]))


# --- ZMP ------------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_zmp_of_planned_com_inside_support_polygon(variant: str) -> None:
    plan = plan_walk(GaitConfig(**VARIANTS[variant]), MASS)
    zmp = cart_table_zmp(plan)
    margins = [
        hull_margin(zmp[i - 1], plan.foot_pos[i], plan.contact[i]) for i in range(1, len(plan) - 1)
    ]
    assert min(margins) >= MARGIN
    assert np.allclose(plan.foot_yaw, 0.0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_zmp_of_planned_com_tracks_reference(variant: str) -> None:
    plan = plan_walk(GaitConfig(**VARIANTS[variant]), MASS)
    error = np.linalg.norm(cart_table_zmp(plan) - plan.zmp[1:-1], axis=1)
    assert error.max() < 0.01  # m; the lateral swing is ±0.09 m
    # the module's own cart-table ZMP agrees with the finite-difference one
    assert np.max(np.abs(plan.zmp_cart[1:-1] - cart_table_zmp(plan))) < 2e-3


def test_reference_zmp_at_support_foot_and_midway_when_standing(plan: WalkingPlan) -> None:
    cfg = plan.config
    for i in range(len(plan)):
        contact = plan.contact[i]
        if contact.sum() == 1:
            assert np.allclose(plan.zmp[i], plan.foot_pos[i, np.argmax(contact), :2])
    standing = (plan.t < cfg.settle_time) | (
        plan.t >= plan.footsteps[-1].t_land + cfg.double_support_time + 1e-9
    )
    midway = plan.foot_pos[standing, :, :2].mean(axis=1)
    assert np.allclose(plan.zmp[standing], midway)


def test_com_starts_at_rest_over_the_feet_and_ends_nearly_at_rest(plan: WalkingPlan) -> None:
    assert np.allclose(plan.com[0], [0.0, 0.0, plan.config.com_height])
    assert np.allclose(plan.com_vel[0], 0.0)
    assert np.allclose(plan.com[:, 2], plan.config.com_height)
    final_middle = plan.foot_pos[-1, :, :2].mean(axis=0)
    assert np.linalg.norm(plan.com[-1, :2] - final_middle) < 0.005
    assert np.linalg.norm(plan.com_vel[-1]) < 0.01
    # com_vel is the derivative of com
    fd_vel = (plan.com[2:] - plan.com[:-2]) / (2 * plan.dt)
    assert np.max(np.abs(fd_vel - plan.com_vel[1:-1])) < 0.01


# --- footsteps ------------------------------------------------------------------------------


@pytest.mark.parametrize("variant", ["default", "right_first", "backwards"])
def test_footsteps(variant: str) -> None:
    cfg = GaitConfig(**VARIANTS[variant])
    plan = plan_walk(cfg, MASS)
    steps = plan.footsteps
    assert len(steps) == cfg.n_steps
    other = "right" if cfg.first_swing == "left" else "left"
    assert [s.side for s in steps] == [
        cfg.first_swing if k % 2 == 0 else other for k in range(cfg.n_steps)
    ]
    for side, position, yaw, _ in steps:
        assert position[1] == pytest.approx(cfg.step_width / 2 * (1 if side == "left" else -1))
        assert position[2] == 0.0
        assert yaw == 0.0
    x = np.array([s.position[0] for s in steps])
    advance = np.diff(np.concatenate(([0.0], x)))  # vs the other foot's previous foothold
    length = cfg.step_length
    expected = [length / 2] + [length] * (cfg.n_steps - 3) + [length / 2, 0.0]
    assert np.allclose(advance, expected)
    assert x[-1] == pytest.approx((cfg.n_steps - 2) * length)
    landing = np.array([s.t_land for s in steps])
    assert np.allclose(landing, cfg.settle_time + cfg.step_time * np.arange(1, cfg.n_steps + 1))
    # start and stop side by side, step_width apart
    for i in (0, -1):
        left, right = plan.foot_pos[i]
        assert left[0] == pytest.approx(right[0])
        assert left[1] - right[1] == pytest.approx(cfg.step_width)
        assert left[2] == right[2] == 0.0
    assert plan.duration == pytest.approx(
        cfg.settle_time + cfg.n_steps * cfg.step_time + cfg.stop_time
    )


# --- swing foot -----------------------------------------------------------------------------


def contact_runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges where flags is False (swing runs)."""
    padded = np.concatenate(([True], flags, [True])).astype(int)
    starts = np.flatnonzero(np.diff(padded) == -1)
    stops = np.flatnonzero(np.diff(padded) == 1)
    return list(zip(starts, stops, strict=True))


def test_swing_foot_lifts_clears_and_lands_softly(plan: WalkingPlan) -> None:
    cfg = plan.config
    swings = 0
    for side in (0, 1):
        for start, stop in contact_runs(plan.contact[:, side]):
            swings += 1
            # ticks start-1 .. stop: on the ground before lift-off and at touchdown
            path = plan.foot_pos[start - 1 : stop + 1, side]
            assert path[0, 2] == 0.0 and path[-1, 2] == 0.0
            assert path[1, 2] < 1e-3 and path[-2, 2] < 1e-3
            speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / plan.dt
            assert speed[0] < 0.01 and speed[-1] < 0.01  # m/s at lift-off and touchdown
            assert speed.max() > 0.3  # it does travel (≥ L/2 in T_ss)
            assert path[:, 2].max() == pytest.approx(cfg.swing_height, abs=1e-3)
            assert np.all(path[:, 2] >= 0.0)
            assert plan.contact[start:stop, 1 - side].all()  # never both in the air
    assert swings == cfg.n_steps


def test_stance_foot_does_not_move_in_contact(plan: WalkingPlan) -> None:
    for side in (0, 1):
        on_ground = plan.contact[:, side]
        assert np.all(plan.foot_pos[on_ground, side, 2] == 0.0)
        moved = np.diff(plan.foot_pos[:, side], axis=0)
        both_ticks_on_ground = on_ground[1:] & on_ground[:-1]
        assert np.all(moved[both_ticks_on_ground] == 0.0)


def test_touchdown_without_zero_speed_option_hits_the_ground() -> None:
    plan = plan_walk(GaitConfig(touchdown_speed_zero=False), MASS)
    _, stop = contact_runs(plan.contact[:, 0])[0]
    vertical = np.diff(plan.foot_pos[stop - 2 : stop + 1, 0, 2]) / plan.dt
    assert vertical[-1] < -0.1  # m/s downward at the last swing tick: the contrast case


# --- planned normal forces ------------------------------------------------------------------


def test_normal_forces_balance_weight_and_share_by_support(plan: WalkingPlan) -> None:
    weight = MASS * plan.config.gravity  # z̈_com = 0 at constant height
    forces = plan.normal_force_pred
    assert np.allclose(forces.sum(axis=1), MASS * (plan.config.gravity + plan.com_acc[:, 2]))
    assert np.allclose(forces.sum(axis=1), weight)
    assert np.all(forces >= 0.0)
    single = plan.contact.sum(axis=1) == 1
    support_side = np.argmax(plan.contact, axis=1)
    assert np.allclose(forces[single, support_side[single]], weight)
    assert np.all(forces[~plan.contact] == 0.0)
    # the centre of pressure of the two forces is the reference ZMP
    cop = np.einsum("ij,ijk->ik", forces, plan.foot_pos[:, :, :2]) / weight
    assert np.allclose(cop, plan.zmp, atol=1e-9)
    # continuous: smoothstep moves the share at most 1.5·dt/T_ds per tick
    jump = np.abs(np.diff(forces, axis=0)).max()
    assert jump <= 1.5 * plan.dt / plan.config.double_support_time * weight + 1e-9
    assert np.allclose(forces[0], weight / 2) and np.allclose(forces[-1], weight / 2)


def test_old_new_labels_over_the_walk(plan: WalkingPlan) -> None:
    cfg = plan.config
    labels = ("left", "right")
    last_support: str | None = None
    count = 0
    for i in range(len(plan)):
        sample = plan.sample(i)
        feet_down = [labels[s] for s in (0, 1) if sample.contact[s]]
        if len(feet_down) == 1:
            assert (sample.support, sample.old_foot, sample.new_foot) == (feet_down[0], None, None)
            assert 0.0 <= sample.swing_phase <= 1.0
            last_support = feet_down[0]
            continue
        assert sample.support == "double" and np.isnan(sample.swing_phase)
        since_landing = sample.t - max(
            (s.t_land for s in plan.footsteps if s.t_land <= sample.t + 1e-9), default=-np.inf
        )
        if last_support is not None and since_landing < cfg.double_support_time - 1e-9:
            count += 1
            assert sample.old_foot == last_support
            assert sample.new_foot == ("left" if last_support == "right" else "right")
        else:
            assert sample.old_foot is None  # initial shift and standing
    ticks_per_ds = round(cfg.double_support_time / cfg.dt)
    assert count == cfg.n_steps * ticks_per_ds  # every landing, the last one included


def test_double_support_share_on_hand_worked_plan() -> None:
    # T_ds = 0.2 s, linear transfer: a quarter of the way through, the old foot carries 3/4.
    cfg = GaitConfig(step_time=0.8, double_support_ratio=0.25, zmp_transition="linear")
    plan = plan_walk(cfg, MASS)
    weight = MASS * cfg.gravity
    landing = plan.footsteps[2].t_land  # third landing (left, first_swing = left)
    for fraction, old_share in ((0.0, 1.0), (0.25, 0.75), (0.5, 0.5), (0.75, 0.25)):
        sample = plan.sample_at(landing + fraction * cfg.double_support_time)
        assert sample.old_foot == "right" and sample.new_foot == "left"
        assert sample.normal_force_pred[1] == pytest.approx(old_share * weight)
        assert sample.normal_force_pred[0] == pytest.approx((1 - old_share) * weight)


def test_normal_force_split_lever_rule_by_hand() -> None:
    left, right = np.array([[0.15, 0.09]]), np.array([[0.0, -0.09]])
    weight = np.array([400.0])
    # a quarter of the way from right to left: left takes 1/4
    quarter = right + 0.25 * (left - right)
    assert np.allclose(normal_force_split(quarter, left, right, weight), [[100.0, 300.0]])
    # off the line by a perpendicular offset: same projection
    d = (left - right)[0]
    off = quarter + 0.03 * np.array([[-d[1], d[0]]]) / np.linalg.norm(d)
    assert np.allclose(normal_force_split(off, left, right, weight), [[100.0, 300.0]])
    # beyond the left foot: clipped, all on the left
    assert np.allclose(normal_force_split(left + (left - right), left, right, weight), [[400, 0]])
    with pytest.raises(ValueError, match="coincide"):
        normal_force_split(quarter, left, left, weight)


# --- preview gains --------------------------------------------------------------------------


def test_preview_gains_solve_riccati_and_stabilise() -> None:
    dt, zc, g, r = 0.01, 0.70, 9.81, 1e-6
    gains = preview_gains(dt, zc, g, 160, 1.0, r)
    # rebuild the augmented model by hand and check the Riccati residual
    a = np.array([[1, dt, dt**2 / 2], [0, 1, dt], [0, 0, 1]])
    b = np.array([[dt**3 / 6], [dt**2 / 2], [dt]])
    c = np.array([[1, 0, -zc / g]])
    a_aug = np.block([[np.eye(1), c @ a], [np.zeros((3, 1)), a]])
    b_aug = np.vstack((c @ b, b))
    q_aug = np.diag([1.0, 0, 0, 0])
    p = gains.riccati
    gain = np.linalg.solve(r + b_aug.T @ p @ b_aug, b_aug.T @ p @ a_aug)
    residual = a_aug.T @ p @ a_aug - a_aug.T @ p @ b_aug @ gain + q_aug - p
    assert np.max(np.abs(residual)) < 1e-6 * np.max(np.abs(p))
    assert np.allclose(gain[0], np.concatenate(([gains.integral], gains.state)))
    closed = a_aug - b_aug @ gain
    assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0
    # preview gains decay with the preview time; the first equals the integral gain
    f = gains.preview
    assert f[0] == pytest.approx(gains.integral)
    assert np.all(np.diff(np.abs(f[20:])) < 0)
    assert abs(f[-1]) < 0.01 * abs(f[0])


def test_preview_servo_reaches_a_step_without_steady_error() -> None:
    gains = preview_gains(0.01, 0.70, 9.81, 160)
    ref = np.zeros((600 + 160, 1))
    ref[200:] = 0.1
    states = run_preview(gains, ref, 600)
    zmp = states[:, 0, 0] - 0.70 / 9.81 * states[:, 2, 0]
    assert abs(zmp[-1] - 0.1) < 1e-4 and abs(states[-1, 0, 0] - 0.1) < 1e-3
    assert states[150, 0, 0] > 1e-3  # preview: the CoM moves before the step arrives
    with pytest.raises(ValueError, match="zmp_ref"):
        run_preview(gains, ref[:100], 600)
    with pytest.raises(ValueError, match="com_height"):
        preview_gains(0.01, -0.7, 9.81, 160)


# --- config and API -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("step_time", -0.6),
        ("double_support_ratio", 0.0),
        ("double_support_ratio", 1.0),
        ("double_support_ratio", 1.3),
        ("n_steps", 0),
        ("zmp_transition", "cubic"),
        ("com_height", float("nan")),
    ],
)
def test_bad_config_names_the_field(field: str, value: Any) -> None:
    with pytest.raises(ConfigError, match=field):
        GaitConfig.from_mapping({field: value})
    with pytest.raises(ValidationError, match=field):
        GaitConfig(**{field: value})


def test_cross_field_checks_name_the_fields() -> None:
    with pytest.raises(ConfigError, match="stop_time"):
        GaitConfig.from_mapping({"stop_time": 0.1})
    with pytest.raises(ConfigError, match="double_support_ratio"):
        GaitConfig.from_mapping({"step_time": 0.02, "double_support_ratio": 0.25})
    with pytest.raises(ConfigError, match="unknown_key"):
        GaitConfig.from_mapping({"unknown_key": 1})


def test_yaml_holds_the_defaults() -> None:
    assert GaitConfig.from_yaml(CONFIG_FILE) == GaitConfig()


def test_sample_api(plan: WalkingPlan) -> None:
    cfg = plan.config
    assert len(plan) == round(plan.duration / cfg.dt) + 1 and plan.dt == cfg.dt
    sample = plan.sample(len(plan) // 2)
    assert isinstance(sample, PlanSample)
    assert sample.com.shape == (3,) and sample.foot_pos.shape == (2, 3)
    assert sample.zmp.shape == (2,) and sample.contact.dtype == bool
    assert np.allclose(sample.torso_rot, np.eye(3))
    assert sample.t == pytest.approx(plan.t[len(plan) // 2])
    with pytest.raises(ValueError):  # the plan is read-only
        sample.com[0] = 1.0
    with pytest.raises(IndexError):
        plan.sample(len(plan))
    assert plan.sample_at(plan.duration + 5.0).t == plan.t[-1]
    assert plan.sample(0).step_index == -1 and plan.sample(len(plan) - 1).step_index == cfg.n_steps
    with pytest.raises(ValueError, match="mass"):
        plan_walk(cfg, 0.0)
