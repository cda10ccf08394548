"""SPEC D1–D9: the lmn corrector against hand-worked frames, spring models and identities."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from correction.lmn import (
    CorrectorConfig,
    FootStiffnessConfig,
    LmnCorrector,
    compensated_wrenches,
    foot_displacement,
    from_lmn,
    lmn_frame,
    loading_coefficients,
    to_lmn,
)
from correction.time_law import TimeLawConfig
from estimation.config import ConfigError

YAML = Path(__file__).resolve().parents[1] / "configs" / "corrector.yaml"
coordinate = st.floats(-2.0, 2.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, coordinate).map(np.array)
moment = st.floats(-200.0, 200.0, allow_nan=False)
planned_force = st.floats(1.0, 1000.0, allow_nan=False)


def block(rotation: np.ndarray) -> np.ndarray:
    """blockdiag(R, R) on 6-vectors, written out for the tests."""
    out = np.zeros((6, 6))
    out[:3, :3] = rotation
    out[3:, 3:] = rotation
    return out


# ----------------------------------------------------------------------------- D1


@pytest.mark.parametrize(
    ("p_new", "l_axis", "m_axis", "n_axis"),
    [
        # feet along x: l = x, m = y, n = z
        ((0.3, 0.0, 0.0), (1, 0, 0), (0, 1, 0), (0, 0, 1)),
        # feet along y: l = y, m = (-l2, l1, 0) = -x, n = y × (-x) = +z
        ((0.0, 0.2, 0.0), (0, 1, 0), (-1, 0, 0), (0, 0, 1)),
        # diagonal: l = (1, 1, 0)/√2, m = (-1, 1, 0)/√2, n = z
        ((1.0, 1.0, 0.0), (0.5**0.5, 0.5**0.5, 0), (-(0.5**0.5), 0.5**0.5, 0), (0, 0, 1)),
        # new foot higher (3-4-5): l = (0.6, 0, 0.8), m = y, n = l × y = (-0.8, 0, 0.6)
        ((3.0, 0.0, 4.0), (0.6, 0, 0.8), (0, 1, 0), (-0.8, 0, 0.6)),
    ],
)
def test_lmn_frame_hand_worked(p_new, l_axis, m_axis, n_axis) -> None:
    frame = lmn_frame(np.zeros(3), np.array(p_new))
    np.testing.assert_allclose(frame[:, 0], l_axis, atol=1e-12)
    np.testing.assert_allclose(frame[:, 1], m_axis, atol=1e-12)
    np.testing.assert_allclose(frame[:, 2], n_axis, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(point, point)
def test_lmn_frame_is_right_handed_with_n_up(p_old: np.ndarray, p_new: np.ndarray) -> None:
    d = p_new - p_old
    if np.linalg.norm(d) < 1e-3 or np.hypot(d[0], d[1]) < 1e-3 * np.linalg.norm(d):
        return  # degenerate inputs have their own test
    frame = lmn_frame(p_old, p_new)
    np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
    assert np.linalg.det(frame) == pytest.approx(1.0)
    np.testing.assert_allclose(frame[:, 0], d / np.linalg.norm(d), atol=1e-12)
    assert frame[2, 1] == 0.0  # m horizontal
    assert frame[2, 2] >= 0.0  # n up


@settings(max_examples=200, deadline=None)
@given(point, point)
def test_lmn_frame_equals_printed_form_up_to_sign(p_old: np.ndarray, p_new: np.ndarray) -> None:
    d = p_new - p_old
    if np.linalg.norm(d) < 1e-3:
        return
    l1, l2, _ = d / np.linalg.norm(d)
    if abs(l2) < 1e-3:
        return  # the printed form divides by l2
    # Printed D1 with the denominator corrected to l1² + l2² (erratum D1).
    m1 = np.sqrt(l2**2 / (l2**2 + l1**2))
    printed_m = np.array([m1, -l1 * m1 / l2, 0.0])
    m_axis = lmn_frame(p_old, p_new)[:, 1]
    sign = 1.0 if l2 < 0 else -1.0  # SPEC: the printed n points up only when l2 < 0
    np.testing.assert_allclose(m_axis, sign * printed_m, atol=1e-9)


def test_lmn_frame_rejects_coincident_and_vertical() -> None:
    with pytest.raises(ValueError, match="p_old and p_new"):
        lmn_frame([0.1, 0.2, 0.0], [0.1, 0.2, 0.0])
    with pytest.raises(ValueError, match="vertical"):
        lmn_frame([0.1, 0.2, 0.0], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="p_new"):
        lmn_frame([0.0, 0.0, 0.0], [np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="p_old"):
        lmn_frame([0.0, 0.0], [1.0, 0.0, 0.0])


# ----------------------------------------------------------------------------- D2


@pytest.mark.parametrize(
    ("f_old", "f_new", "k_old", "k_new"),
    [(300.0, 100.0, 0.75, 0.25), (0.0, 50.0, 0.0, 1.0), (200.0, 200.0, 0.5, 0.5)],
)
def test_loading_coefficients_hand_values(f_old, f_new, k_old, k_new) -> None:
    assert loading_coefficients(f_old, f_new) == pytest.approx((k_old, k_new))


@given(st.floats(0.0, 1e4), planned_force)
def test_loading_coefficients_sum_to_one(f_old: float, f_new: float) -> None:
    k_old, k_new = loading_coefficients(f_old, f_new)
    assert k_old + k_new == pytest.approx(1.0)
    assert 0.0 <= k_old <= 1.0


def test_loading_coefficients_reject_bad_input() -> None:
    with pytest.raises(ValueError, match="f_old_pred"):
        loading_coefficients(-1.0, 10.0)
    with pytest.raises(ValueError, match="f_new_pred"):
        loading_coefficients(10.0, np.nan)
    with pytest.raises(ValueError, match="positive"):
        loading_coefficients(0.0, 0.0)


# ----------------------------------------------------------------------------- D3


def test_to_lmn_hand_value_and_round_trip() -> None:
    frame = lmn_frame([0.0, 0.0, 0.0], [0.0, 0.2, 0.0])  # l = y, m = -x, n = z
    wrench = np.array([3.0, 10.0, 400.0, 1.0, 2.0, 5.0])
    # F_l = F_y, F_m = -F_x, F_n = F_z; same for the moments
    np.testing.assert_allclose(to_lmn(wrench, frame), [10.0, -3.0, 400.0, 2.0, -1.0, 5.0])
    np.testing.assert_allclose(from_lmn(to_lmn(wrench, frame), frame), wrench)
    with pytest.raises(ValueError, match="wrench_world"):
        to_lmn(np.zeros(5), frame)


# ----------------------------------------------------------------------------- D4, D5


def _random_case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float, float]:
    w_old = rng.normal(scale=50.0, size=6)
    w_new = rng.normal(scale=50.0, size=6)
    k_old, k_new = loading_coefficients(rng.uniform(1, 500), rng.uniform(1, 500))
    return w_old, w_new, k_old, k_new


@pytest.mark.parametrize("seed", range(5))
def test_d4_equalises_l_forces_in_two_spring_model_with_body_held(seed: int) -> None:
    """Two feet on shear springs along l (stiffness c_o, c_n), the body held in place.

    Moving a sole by Δx along l (relative to its ground anchor) changes the ground's force on
    it by −c Δx. Applying D9's ΔS must leave the two l-forces equal, whatever the springs.
    """
    rng = np.random.default_rng(seed)
    internal, external = rng.normal(scale=100.0), rng.normal(scale=50.0)
    f_lo = internal + 0.5 * external  # legs push the feet against each other + shared load
    f_ln = -internal + 0.5 * external
    k_old, k_new = loading_coefficients(rng.uniform(50, 500), rng.uniform(50, 500))
    c_o, c_n = rng.uniform(5e4, 3e5, size=2)
    frame = lmn_frame([0.0, 0.0, 0.0], [0.25, 0.0, 0.0])  # l = world x
    w_old = np.array([f_lo, 0, 300, 0, 0, 0.0])
    w_new = np.array([f_ln, 0, 300, 0, 0, 0.0])
    dw_old, dw_new = compensated_wrenches(w_old, w_new, k_old, k_new, 0.8, 0.8)
    stiff_o = np.diag([c_o, 1e5, 4e5, 1e3, 4e3, 2e3])
    stiff_n = np.diag([c_n, 1e5, 4e5, 1e3, 4e3, 2e3])
    dx_o = foot_displacement(dw_old, frame, np.eye(3), stiff_o)[0]
    dx_n = foot_displacement(dw_new, frame, np.eye(3), stiff_n)[0]
    assert f_lo - c_o * dx_o == pytest.approx(f_ln - c_n * dx_n, abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_d4_equalises_l_forces_in_two_spring_model_with_free_body(seed: int) -> None:
    """Same model, equal springs, the body free along l: it shifts by δ so that the total
    l-force (what the body's motion needs) is unchanged; both feet end at half the total."""
    rng = np.random.default_rng(100 + seed)
    f_lo, f_ln = rng.normal(scale=100.0, size=2)
    k_old, k_new = loading_coefficients(rng.uniform(50, 500), rng.uniform(50, 500))
    c = 1.3e5
    frame = lmn_frame([0.0, 0.0, 0.0], [0.0, -0.2, 0.0])  # l = -y
    dw_old, dw_new = compensated_wrenches(
        np.array([f_lo, 0, 0, 0, 0, 0.0]), np.array([f_ln, 0, 0, 0, 0, 0.0]), k_old, k_new, 1, 1
    )
    stiffness = np.diag([c, c, 4e5, 1e3, 4e3, 2e3])
    ds_o = foot_displacement(dw_old, frame, np.eye(3), stiffness)
    ds_n = foot_displacement(dw_new, frame, np.eye(3), stiffness)
    along_o, along_n = ds_o[:3] @ frame[:, 0], ds_n[:3] @ frame[:, 0]
    shift = -(along_o + along_n) / 2.0  # c(Δx_o + δ) + c(Δx_n + δ) = 0
    final_o = f_lo - c * (along_o + shift)
    final_n = f_ln - c * (along_n + shift)
    assert final_o == pytest.approx(final_n, abs=1e-9)
    assert final_o == pytest.approx((f_lo + f_ln) / 2.0, abs=1e-9)


def test_d4_moves_feet_pushed_apart_towards_each_other() -> None:
    # Legs spread: the ground pushes o towards +l (towards n) and n towards -l.
    dw_old, dw_new = compensated_wrenches(
        np.array([50.0, 0, 0, 0, 0, 0]), np.array([-50.0, 0, 0, 0, 0, 0]), 0.6, 0.4, 0.8, 0.8
    )
    # ΔF_l = -100: ΔF_lo = -k_n ΔF_l = +40, ΔF_ln = k_o ΔF_l = -60 (the loaded foot o moves less)
    assert dw_old[0] == pytest.approx(40.0)
    assert dw_new[0] == pytest.approx(-60.0)


@settings(max_examples=50)
@given(st.integers(0, 10_000))
def test_d5_forces_along_m_and_n_are_not_compensated(seed: int) -> None:
    w_old, w_new, k_old, k_new = _random_case(np.random.default_rng(seed))
    dw_old, dw_new = compensated_wrenches(w_old, w_new, k_old, k_new, 0.8, 0.8)
    assert dw_old[1:3].tolist() == [0.0, 0.0]
    assert dw_new[1:3].tolist() == [0.0, 0.0]


def test_switched_off_components_are_zero() -> None:
    w = np.full(6, 7.0)
    dw_old, dw_new = compensated_wrenches(
        w, -w, 0.5, 0.5, 0.8, 0.8, force_l=False, moment_l=False, moment_m=False, moment_n=False
    )
    assert not dw_old.any() and not dw_new.any()


# ----------------------------------------------------------------------------- D6


@settings(max_examples=200)
@given(moment, moment, planned_force, planned_force)
def test_d6_printed_identity(m_lo: float, m_ln: float, f_no: float, f_nn: float) -> None:
    k_old, k_new = loading_coefficients(f_no, f_nn)
    dw_old, dw_new = compensated_wrenches(
        np.array([0, 0, 0, m_lo, 0, 0.0]), np.array([0, 0, 0, m_ln, 0, 0.0]), k_old, k_new, 1, 1
    )
    printed = (m_ln * f_no - m_lo * f_nn) / (f_no + f_nn)  # second form of D6
    assert dw_old[3] == pytest.approx(-k_new * printed, abs=1e-9)
    assert dw_new[3] == pytest.approx(k_old * printed, abs=1e-9)


# ----------------------------------------------------------------------------- D7, D8

K_MAX = 0.7


@pytest.mark.parametrize(
    ("m_mo", "k_old", "expected"),
    [
        (5.0, 0.8, 0.0),  # CoP at o's outer edge and o carries the robot: keep
        (5.0, 0.7, 5.0),  # equality compensates
        (5.0, 0.3, 5.0),
        (-5.0, 0.8, -5.0),  # CoP towards n: harmful, compensate
        (0.0, 0.8, 0.0),
    ],
)
def test_d7_old_foot_branches(m_mo: float, k_old: float, expected: float) -> None:
    w_old = np.array([0, 0, 0, 0, m_mo, 0.0])
    dw_old, _ = compensated_wrenches(w_old, np.zeros(6), k_old, 1.0 - k_old, K_MAX, K_MAX)
    assert dw_old[4] == expected


@pytest.mark.parametrize(
    ("m_mn", "k_new", "expected"),
    [
        (-5.0, 0.8, 0.0),  # CoP at n's outer edge and n carries the robot: keep
        (-5.0, 0.7, -5.0),  # equality compensates
        (-5.0, 0.3, -5.0),
        (5.0, 0.8, 5.0),
        (0.0, 0.8, 0.0),
    ],
)
def test_d7_new_foot_branches(m_mn: float, k_new: float, expected: float) -> None:
    w_new = np.array([0, 0, 0, 0, m_mn, 0.0])
    _, dw_new = compensated_wrenches(np.zeros(6), w_new, 1.0 - k_new, k_new, K_MAX, K_MAX)
    assert dw_new[4] == expected


@pytest.mark.parametrize(
    ("k_old", "expect_old", "expect_new"),
    [(0.8, 0.0, -3.0), (0.7, 3.0, -3.0), (0.3, 3.0, -3.0), (0.2, 3.0, 0.0)],
)
def test_d8_branches(k_old: float, expect_old: float, expect_new: float) -> None:
    w_old = np.array([0, 0, 0, 0, 0, 3.0])
    w_new = np.array([0, 0, 0, 0, 0, -3.0])
    # k_old = 0.3 gives k_new = 0.7 = k_max: equality compensates on the new foot too
    dw_old, dw_new = compensated_wrenches(w_old, w_new, k_old, 1.0 - k_old, K_MAX, K_MAX)
    assert (dw_old[5], dw_new[5]) == (expect_old, expect_new)


def test_d7_sign_check_of_spec() -> None:
    """A CoP at o's outer edge (towards −l) gives M_mo > 0, and D7 keeps it when k_o > max."""
    p_old, p_new = np.array([0.0, 0.1, 0.0]), np.array([0.2, -0.1, 0.0])
    frame = lmn_frame(p_old, p_new)
    force = np.array([0.0, 0.0, 400.0])
    lever = -0.05 * frame[:, 0]  # CoP 5 cm behind o's pole along l
    wrench_world = np.concatenate([force, np.cross(lever, force)])
    w_old = to_lmn(wrench_world, frame)
    assert w_old[4] > 0.0
    dw_old, _ = compensated_wrenches(w_old, np.zeros(6), 0.9, 0.1, 0.8, 0.8)
    assert dw_old[4] == 0.0
    # mirrored on n: CoP beyond n along +l gives M_mn < 0
    w_new = to_lmn(np.concatenate([force, np.cross(-lever, force)]), frame)
    assert w_new[4] < 0.0


def test_compensated_wrenches_validation_names_argument() -> None:
    with pytest.raises(ValueError, match="w_new"):
        compensated_wrenches(np.zeros(6), np.zeros(3), 0.5, 0.5, 0.8, 0.8)
    with pytest.raises(ValueError, match="k_old"):
        compensated_wrenches(np.zeros(6), np.zeros(6), 1.5, -0.5, 0.8, 0.8)
    with pytest.raises(ValueError, match="k_old \\+ k_new"):
        compensated_wrenches(np.zeros(6), np.zeros(6), 0.5, 0.6, 0.8, 0.8)
    with pytest.raises(ValueError, match="k_new_max"):
        compensated_wrenches(np.zeros(6), np.zeros(6), 0.5, 0.5, 0.8, np.nan)


# ----------------------------------------------------------------------------- D9

STIFFNESS = FootStiffnessConfig().stiffness()


@pytest.mark.parametrize("seed", range(10))
def test_d9_frame_invariance_and_stiffness_round_trip(seed: int) -> None:
    rng = np.random.default_rng(seed)
    dw = rng.normal(scale=50.0, size=6)
    r_lmn = lmn_frame(rng.normal(size=3), rng.normal(size=3))
    r_foot = Rotation.random(random_state=seed).as_matrix()
    a = rng.normal(size=(6, 6))
    stiffness = a @ a.T + 6 * np.eye(6)  # a full symmetric positive definite C
    ds = foot_displacement(dw, r_lmn, r_foot, stiffness)
    # rotating the whole scene by Q rotates ΔS by Q
    q = Rotation.random(random_state=seed + 1000).as_matrix()
    np.testing.assert_allclose(
        foot_displacement(dw, q @ r_lmn, q @ r_foot, stiffness), block(q) @ ds, atol=1e-9
    )
    # the displacement through the stiffness (in the foot frame) gives back ΔF in the world
    wrench_back = block(r_foot) @ stiffness @ block(r_foot.T) @ ds
    np.testing.assert_allclose(wrench_back, block(r_lmn) @ dw, atol=1e-9)


CORNERS = [(x, y) for x in (-0.1, 0.1) for y in (-0.05, 0.05)]


def _corner_spring_wrench(pose: np.ndarray, k: float, preload: np.ndarray) -> np.ndarray:
    """Ground wrench on a flat sole on four vertical springs at (±0.1, ±0.05), about the
    sole centre, for a small sole pose (Δz, Δα, Δβ). Corner i is pressed in by its preload
    (the misfit of sole and ground) minus its lift Δz + Δα y − Δβ x."""
    wrench = np.zeros(6)
    for (x, y), pressed in zip(CORNERS, preload, strict=True):
        force = k * (pressed - (pose[2] + pose[3] * y - pose[4] * x))
        wrench[2] += force
        wrench[3:] += np.cross([x, y, 0.0], [0.0, 0.0, force])
    return wrench


def test_d9_sign_removes_the_excess_on_a_spring_sole() -> None:
    """Adding ΔS = D9(excess) to the planned pose removes the excess: the foot yields along it.

    The spring model is independent of the code; its stiffness is summed by hand.
    """
    k = 1e5
    stiffness = np.diag([1e5, 1e5, 4 * k, k * 4 * 0.05**2, k * 4 * 0.1**2, 1e3])
    misfit = np.array([1.2e-3, 0.4e-3, 1.5e-3, 0.9e-3])  # uneven landing
    measured = _corner_spring_wrench(np.zeros(6), k, misfit)
    wanted = np.array([0.0, 0.0, 300.0, 2.0, -4.0, 0.0])
    excess = measured - wanted
    ds = foot_displacement(excess, np.eye(3), np.eye(3), stiffness)  # lmn = world here
    after = _corner_spring_wrench(ds, k, misfit)
    np.testing.assert_allclose(after[2:5], wanted[2:5], atol=1e-9)
    assert measured[2] > wanted[2] and ds[2] > 0.0  # too much normal force: lift the foot


def test_d9_validation_names_argument() -> None:
    with pytest.raises(ValueError, match="symmetric"):
        foot_displacement(np.zeros(6), np.eye(3), np.eye(3), np.triu(np.ones((6, 6))) + np.eye(6))
    with pytest.raises(ValueError, match="positive definite"):
        foot_displacement(np.zeros(6), np.eye(3), np.eye(3), -np.eye(6))
    with pytest.raises(ValueError, match="dw_lmn"):
        foot_displacement(np.zeros(5), np.eye(3), np.eye(3), STIFFNESS)
    with pytest.raises(ValueError, match="R_foot"):
        foot_displacement(np.zeros(6), np.eye(3), 2 * np.eye(3), STIFFNESS)


# ----------------------------------------------------------------------------- configs


def test_yaml_writes_out_the_embedded_defaults() -> None:
    # the file's `matrix:` is the identified C (biped calibrate foot); the rest is the default
    from_file = FootStiffnessConfig.from_yaml(YAML, "foot_stiffness")
    assert from_file.model_copy(update={"matrix": None}) == FootStiffnessConfig()
    assert from_file.matrix is not None
    assert CorrectorConfig.from_yaml(YAML, "lmn") == CorrectorConfig()


def test_bad_config_names_the_field() -> None:
    with pytest.raises(ConfigError, match="positive definite"):
        FootStiffnessConfig.from_mapping({"diagonal": [1, 1, 1, 1, 1, -1]})
    with pytest.raises(ConfigError, match="k_old_max"):
        CorrectorConfig.from_mapping({"k_old_max": 1.5})
    with pytest.raises(ConfigError, match="gain"):
        CorrectorConfig.from_mapping({"time_law": {"gain": 0}})


# ----------------------------------------------------------------------------- corrector loop


def test_corrector_closed_loop_on_two_spring_model_settles_to_leak_residual() -> None:
    """Right foot old at x = 0.3, left foot new at x = 0 (l = −x), body held, shear springs.

    With the time law, the difference of l-forces must settle at ΔF₀/(1 + gain·T_leak)
    (time_law module docstring), and the corrections must stay with the physical feet.
    """
    time_law = TimeLawConfig(gain=10.0, leak_time=1.5)
    corrector = LmnCorrector(CorrectorConfig(time_law=time_law), STIFFNESS)
    p_right, p_left = np.array([0.3, -0.1, 0.0]), np.array([0.0, 0.1, 0.0])
    base_right = np.array([-80.0, 0, 300, 0, 0, 0])  # world-frame x forces
    base_left = np.array([60.0, 0, 300, 0, 0, 0])
    frame = lmn_frame(p_right, p_left)
    initial_difference = to_lmn(base_left, frame)[0] - to_lmn(base_right, frame)[0]
    ds_left = ds_right = np.zeros(6)
    for _ in range(300):
        w_right = base_right - np.concatenate([STIFFNESS[:3, :3] @ ds_right[:3], np.zeros(3)])
        w_left = base_left - np.concatenate([STIFFNESS[:3, :3] @ ds_left[:3], np.zeros(3)])
        out = corrector.update(
            "right", p_right, p_left, w_right, w_left, np.eye(3), np.eye(3), 300.0, 300.0, 0.01
        )
        ds_left, ds_right = out.dS_left, out.dS_right
    final_left = to_lmn(
        base_left - np.concatenate([STIFFNESS[:3, :3] @ out.dS_left[:3], np.zeros(3)]), frame
    )
    final_right = to_lmn(
        base_right - np.concatenate([STIFFNESS[:3, :3] @ out.dS_right[:3], np.zeros(3)]), frame
    )
    assert out.k_old == pytest.approx(0.5)
    assert final_left[0] - final_right[0] == pytest.approx(initial_difference / 16.0, rel=1e-3)
    assert ds_right[0] < 0.0 < ds_left[0]  # feet pushed apart along x move towards each other
    # single support: both decay
    for _ in range(200):
        out = corrector.update(
            None, p_right, p_left, w_right, w_left, np.eye(3), np.eye(3), 0, 0, 0.01
        )
    assert np.abs(out.dS_left).max() < 1e-6 and np.abs(out.dS_right).max() < 1e-6


def test_corrector_rejects_bad_side() -> None:
    corrector = LmnCorrector(CorrectorConfig(), STIFFNESS)
    with pytest.raises(ValueError, match="old_side"):
        corrector.update(
            "middle",  # type: ignore[arg-type]
            [0, 0, 0],
            [1, 0, 0],
            np.zeros(6),
            np.zeros(6),
            np.eye(3),
            np.eye(3),
            1,
            1,
            0.01,
        )
