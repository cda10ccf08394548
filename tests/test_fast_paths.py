"""The control loop's float arithmetic against the SPEC formulas as they read.

The loop's ticks compute on Python floats, in the operation order of their compiled copies
(``envs/kernels/``, bound to them bit for bit by ``tests/test_kernels.py``): the correctors'
ticks (``update``, with ``checked=False`` in the loop), the sensing stage's frame changes.
Each is bound here to the readable form of the same SPEC item (``lmn_frame``,
``compensated_wrenches``, ``foot_displacement``, ``tilt_error``, ``wrench_about_sole``, the
leg FK), evaluated independently on random inputs. The graders' forms (the double-support
figures the quality meter and the env's reward share, the reward's float sums) must give
the per-vector numpy forms' floats exactly: episode records do not change with them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from correction.attitude import AttitudeStabiliser, AttitudeStabiliserConfig, tilt_error
from correction.lmn import (
    CorrectorConfig,
    FootStiffnessConfig,
    LmnCorrector,
    compensated_wrenches,
    foot_displacement,
    lmn_frame,
    loading_coefficients,
    to_lmn,
)
from envs.correction_stage import planned_loading
from envs.gait import PlanSample
from envs.grading import sole_wrenches_world
from envs.metrics import LOADED_FORCE_N, DoubleSupportTick, double_support_tick
from envs.rewards import reward_terms
from envs.sides import side_index
from envs.task import TaskTick
from envs.truth import ContactWrenches, TruthRecord
from estimation.fts import wrench_about_sole

STIFFNESS = FootStiffnessConfig().stiffness()
DT = 0.01


def _random_rotation(rng: np.random.Generator, angle: float = 0.2) -> np.ndarray:
    return Rotation.from_rotvec(rng.uniform(-angle, angle, 3)).as_matrix()


@pytest.mark.parametrize("seed", range(5))
def test_lmn_tick_target_is_d1_to_d9(seed: int) -> None:
    """One double-support tick's static target = D9(D4-D8(D3(w))) on D1's frame, D2's k."""
    rng = np.random.default_rng(seed)
    p_old = rng.uniform(-0.1, 0.1, 3)
    p_new = p_old + np.array([0.15, 0.18, 0.0]) + rng.uniform(-0.02, 0.02, 3)
    w_old, w_new = rng.normal(0.0, [30, 30, 200, 5, 5, 2], (2, 6))
    r_old, r_new = _random_rotation(rng), _random_rotation(rng)
    f_old, f_new = rng.uniform(50.0, 350.0, 2)
    cfg = CorrectorConfig()
    checked = LmnCorrector(cfg, STIFFNESS).update(
        "right", p_old, p_new, w_old, w_new, r_old, r_new, float(f_old), float(f_new), DT
    )
    result = LmnCorrector(cfg, STIFFNESS).update(
        "right", p_old, p_new, w_old, w_new, r_old, r_new, float(f_old), float(f_new), DT,
        checked=False,
    )  # fmt: skip
    assert repr(result) == repr(checked)  # the checks change nothing but what raises
    target_left, target_right = result.target_left, result.target_right
    k_old, k_new = result.k_old, result.k_new
    r_lmn = lmn_frame(p_old, p_new)
    k = loading_coefficients(f_old, f_new)
    dw_old, dw_new = compensated_wrenches(
        to_lmn(w_old, r_lmn), to_lmn(w_new, r_lmn), *k, cfg.k_old_max, cfg.k_new_max
    )
    # old foot = right: the right foot's target is the old foot's D9 displacement
    np.testing.assert_allclose(
        target_right, foot_displacement(dw_old, r_lmn, r_old, STIFFNESS), rtol=1e-9, atol=1e-15
    )
    np.testing.assert_allclose(
        target_left, foot_displacement(dw_new, r_lmn, r_new, STIFFNESS), rtol=1e-9, atol=1e-15
    )
    assert (k_old, k_new) == pytest.approx(k)


@pytest.mark.parametrize("seed", range(5))
def test_attitude_tick_is_s1_s2(seed: int) -> None:
    """The stabiliser's first tick (no rate, unlimited) = S2's yield of the S1 PD moment."""
    rng = np.random.default_rng(seed)
    cfg = AttitudeStabiliserConfig(max_moment=1e9, max_rate=1e9, max_rotation=1e9)
    r_n, r_planned = _random_rotation(rng, 0.05), _random_rotation(rng, 0.02)
    r_left, r_right = _random_rotation(rng, 0.05), _random_rotation(rng, 0.05)
    k_left = float(rng.uniform(0.0, 1.0))
    arguments = (r_n, r_planned, np.zeros(3), k_left, 1.0 - k_left, DT)
    feet = {"R_left": r_left, "R_right": r_right}
    left, right = AttitudeStabiliser(cfg, STIFFNESS).update(*arguments, **feet, checked=False)
    checked = AttitudeStabiliser(cfg, STIFFNESS).update(*arguments, **feet)
    assert left.tobytes() == checked[0].tobytes() and right.tobytes() == checked[1].tobytes()
    moment = -cfg.kp * tilt_error(r_n, r_planned)  # S1 with zero rate
    for share, rotation, got in ((k_left, r_left, left), (1.0 - k_left, r_right, right)):
        excess = np.concatenate([np.zeros(3), -share * moment])
        expected = foot_displacement(excess, np.eye(3), rotation, STIFFNESS)
        expected[:3] = 0.0  # S2: only the rotation part, its world z zeroed
        expected[5] = 0.0
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-14)


def test_wrench_about_sole_by_hand() -> None:
    """F4 about the sole centre, hand-worked: a 100 N shear 6 cm above the sole centre."""
    offset = np.array([0.0, 0.0, 0.06])  # sensor centre 6 cm above the sole centre
    shear = np.array([100.0, 0.0, 400.0, 0.0, 0.0, 0.0])
    # identity foot: M_sole = (0, 0, 0.06) x (100, 0, 400) = (0, 6, 0)
    np.testing.assert_allclose(
        wrench_about_sole(np.eye(3), shear, offset), [100, 0, 400, 0, 6, 0], atol=1e-12
    )
    # the foot yawed 90°: sensor-frame x is world y; the lever is still vertical
    yawed = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    np.testing.assert_allclose(
        wrench_about_sole(yawed, shear, offset), [0, 100, 400, -6, 0, 0], atol=1e-12
    )


@pytest.mark.parametrize("seed", range(3))
def test_wrench_about_sole_is_a_change_of_point(seed: int) -> None:
    """Invariance: the moment about any world point is the same whichever pole it came from."""
    rng = np.random.default_rng(seed)
    rot = _random_rotation(rng, 1.0)
    wrench = rng.normal(size=6)
    offset = rng.normal(scale=0.1, size=3)
    sole_centre = rng.normal(size=3)
    sensor_centre = sole_centre + rot @ offset
    about_sole = wrench_about_sole(rot, wrench, offset)
    point = rng.normal(size=3)
    force = rot @ wrench[:3]
    via_sensor = rot @ wrench[3:] + np.cross(sensor_centre - point, force)
    via_sole = about_sole[3:] + np.cross(sole_centre - point, about_sole[:3])
    np.testing.assert_allclose(via_sole, via_sensor, atol=1e-12)


# ------------------------------------------------------------------ the graders' paths


def _truth(rng: np.random.Generator, contact_wrench: np.ndarray) -> TruthRecord:
    """A truth record of random sole poses and given (already solved) contact wrenches."""
    feet = np.array([[0.0, 0.09, 0.0], [0.15, -0.09, 0.0]]) + rng.uniform(-0.02, 0.02, (2, 3))
    return TruthRecord(
        time=0.0,
        torso_pos=np.array([0.0, 0.0, 0.8]),
        torso_rot=_random_rotation(rng, 0.05),
        torso_vel=np.zeros(3),
        com=np.array([0.0, 0.0, 0.75]),
        foot_pos=feet,
        foot_rot=np.stack([_random_rotation(rng, 0.1) for _ in range(2)]),
        fts_wrench=np.zeros((2, 6)),
        _contact=ContactWrenches(None, contact_wrench),
    )


def _wrenches(rng: np.random.Generator) -> np.ndarray:
    """(2, 6) ground-on-foot wrenches; a foot unloaded, lightly or fully loaded at random."""
    wrench = rng.normal(0.0, [30, 30, 1, 5, 5, 2], (2, 6))
    wrench[:, 2] = rng.choice([0.0, 10.0, 19.999, 20.0, 20.001, 200.0, 380.0], 2)
    return wrench


def test_lmn_frame_is_d1_to_the_bit() -> None:
    """D1's columns l, m, n by numpy's own column_stack: the same values and layout."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        p_old, p_new = rng.uniform(-0.3, 0.3, (2, 3))
        frame = lmn_frame(p_old, p_new)
        d = p_new - p_old
        l_axis = d / math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        horizontal = math.hypot(l_axis[0], l_axis[1])
        m_axis = np.array([-l_axis[1] / horizontal + 0.0, l_axis[0] / horizontal + 0.0, 0.0])
        n_axis = np.array(
            [
                l_axis[1] * 0.0 - l_axis[2] * m_axis[1],
                l_axis[2] * m_axis[0] - l_axis[0] * 0.0,
                l_axis[0] * m_axis[1] - l_axis[1] * m_axis[0],
            ]
        )
        readable = np.column_stack([l_axis, m_axis, n_axis])
        assert frame.tobytes() == readable.tobytes()  # bit for bit, signed zeros too
        assert frame.strides == readable.strides  # the BLAS products see the same layout


@pytest.mark.parametrize("seed", range(3))
def test_grader_sole_wrenches_are_f4_to_the_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    offsets = rng.normal(scale=0.05, size=(2, 3))
    for _ in range(100):
        truth = _truth(rng, _wrenches(rng))
        per_foot = np.stack(
            [
                wrench_about_sole(truth.foot_rot[j], truth.contact_wrench[j], offsets[j])
                for j in range(2)
            ]
        )
        assert sole_wrenches_world(truth, offsets).tobytes() == per_foot.tobytes()


def _figures_per_vector(
    old_foot: str,
    planned_normal_forces: np.ndarray,
    wrenches: np.ndarray,
    sole_positions: np.ndarray,
    sole_rotations: np.ndarray,
    ground_normals: np.ndarray,
    previous_sole_positions: np.ndarray | None,
) -> DoubleSupportTick:
    """The double-support figures as their definitions read (module docstring of
    ``envs/metrics.py``), one numpy product per vector: D1's frame, D3, D2, D4, D6, D8."""
    o = side_index(old_foot)
    n = 1 - o
    r_lmn = lmn_frame(sole_positions[o], sole_positions[n])
    force_o, moment_o = r_lmn.T @ wrenches[o, :3], r_lmn.T @ wrenches[o, 3:]
    force_n, moment_n = r_lmn.T @ wrenches[n, :3], r_lmn.T @ wrenches[n, 3:]
    k_old, _ = loading_coefficients(planned_normal_forces[o], planned_normal_forces[n])
    rocking = []
    slip = []
    loaded = wrenches[:, :3] @ np.array([0.0, 0.0, 1.0]) > LOADED_FORCE_N
    for j in np.flatnonzero(loaded):
        cos_tilt = np.clip(sole_rotations[j][:, 2] @ ground_normals[j], -1.0, 1.0)
        rocking.append(float(np.arccos(cos_tilt)))
        if previous_sole_positions is not None:
            step = sole_positions[j, :2] - previous_sole_positions[j, :2]
            slip.append(float(np.linalg.norm(step)))
    return DoubleSupportTick(
        mutual_force_l=abs(float(force_n[0] - force_o[0])),
        twist_l=float((moment_o[0] + moment_n[0]) * k_old - moment_o[0]),
        moment_n=float(np.hypot(moment_o[2], moment_n[2])),
        rocking=tuple(rocking),
        slip=tuple(slip),
    )


@pytest.mark.parametrize("old_foot", ["left", "right"])
def test_double_support_figures_are_their_per_vector_definitions_to_the_bit(old_foot: str) -> None:
    """Every figure of every tick: loaded and unloaded soles, tilted ground, with and
    without a previous tick, a sole at exactly the loaded threshold."""
    rng = np.random.default_rng(1 if old_foot == "left" else 2)
    for k in range(300):
        wrenches = _wrenches(rng)
        truth = _truth(rng, wrenches)
        normals = np.stack([_random_rotation(rng, 0.05)[:, 2] for _ in range(2)])
        previous = None if k % 10 == 0 else truth.foot_pos + rng.normal(0, 1e-3, (2, 3))
        forces = rng.uniform(0.0, 400.0, 2)
        args = (old_foot, forces, wrenches, truth.foot_pos, truth.foot_rot, normals, previous)
        figures = double_support_tick(*args)
        assert isinstance(figures, DoubleSupportTick)
        assert repr(figures) == repr(_figures_per_vector(*args))  # every float's repr: its bits
        assert repr(double_support_tick(*args, checked=False)) == repr(figures)


def _plan_sample(forces: tuple[float, float]) -> PlanSample:
    zero2, zero3 = np.zeros(2), np.zeros(3)
    return PlanSample(
        t=0.0, com=zero3, com_vel=zero3, zmp=zero2, foot_pos=np.zeros((2, 3)), foot_yaw=zero2,
        contact=np.ones(2, dtype=bool), support="double", old_foot="left",
        normal_force_pred=np.array(forces), step_index=0, swing_phase=float("nan"),
    )  # fmt: skip


def test_planned_loading_and_reward_sums_are_numpys_to_the_bit() -> None:
    """The float forms of D2's shares and of the reward's means are numpy's own floats."""
    rng = np.random.default_rng(4)
    for _ in range(500):
        forces = rng.uniform(0.0, 400.0, 2)
        forces[rng.integers(2)] *= rng.integers(2)  # single support: one planned force is 0
        total = forces.sum()
        assert planned_loading(_plan_sample(tuple(forces))) == (
            float(forces[0] / total),
            float(forces[1] / total),
        )
        action, previous = rng.uniform(-1.0, 1.0, (2, 12))
        rocking = tuple(rng.uniform(0.0, 0.05, rng.integers(1, 3)).tolist())
        ds = DoubleSupportTick(1.0, 0.1, 0.2, rocking, (1e-4,))
        terms = reward_terms(
            TaskTick(
                fell=False,
                fell_now=False,
                steps_gained=0,
                torso_tilt=0.01,
                double_support=ds,
                action=action,
                previous_action=previous,
            ),
            body_weight=392.4,
        )
        assert terms["action"] == -float(np.mean(np.square(action)))
        assert terms["smoothness"] == -float(np.mean(np.square(action - previous))) / 4.0
        ratio = float(np.mean(rocking)) / np.radians(1.0)
        assert terms["rocking"] == -(1.0 - math.exp(-ratio * ratio))


def test_the_sensing_frame_changes_are_the_leg_fk_and_f4() -> None:
    """The readable sensing stage's inline frame changes (kernels off): the sole poses are
    R_n times the leg FK of the commanded angles, each wrench F4 about its sole centre."""
    from envs import kernels
    from envs.episode import RunConfig, build_controller
    from envs.kinematics import leg_fk

    rng = np.random.default_rng(5)
    with kernels.disabled():
        controller, _, _ = build_controller(RunConfig.load(), "paper", 3)
        sensing = controller.sensing
        for _ in range(20):
            codes = sensing.sample_codes(controller.physics.sensor_mean)
            targets = controller._joint_targets + rng.normal(scale=0.1, size=(2, 6))
            est = sensing.estimate(codes, targets)
            r_n = est.attitude.rotation
            for j, side in enumerate(("left", "right")):
                pos, rot = leg_fk(side, targets[j], sensing._geometry)
                np.testing.assert_allclose(
                    est.sole_pos[j], r_n @ (pos - sensing._imu_in_torso), rtol=0, atol=1e-12
                )
                np.testing.assert_allclose(est.sole_rot[j], r_n @ rot, rtol=0, atol=1e-12)
                expected = wrench_about_sole(
                    est.sole_rot[j], est.feet[j].wrench, sensing._sensor_offset[j]
                )
                np.testing.assert_allclose(est.wrench_world[j], expected, rtol=1e-12, atol=1e-9)
