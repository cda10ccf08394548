"""The control loop's float fast paths against the readable SPEC-cited forms beside them.

The loop calls unvalidated float paths (``update_unchecked``, ``leg_fk_unchecked``, the
sensing stage's inline frame changes) for speed; each is bound here to the readable form of
the same SPEC item, evaluated independently on random inputs.
"""

from __future__ import annotations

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
from estimation.fts import wrench_about_sole

STIFFNESS = FootStiffnessConfig().stiffness()
DT = 0.01


def _random_rotation(rng: np.random.Generator, angle: float = 0.2) -> np.ndarray:
    return Rotation.from_rotvec(rng.uniform(-angle, angle, 3)).as_matrix()


@pytest.mark.parametrize("seed", range(5))
def test_lmn_fast_path_target_is_d1_to_d9(seed: int) -> None:
    """One double-support tick's static target = D9(D4-D8(D3(w))) on D1's frame, D2's k."""
    rng = np.random.default_rng(seed)
    p_old = rng.uniform(-0.1, 0.1, 3)
    p_new = p_old + np.array([0.15, 0.18, 0.0]) + rng.uniform(-0.02, 0.02, 3)
    w_old, w_new = rng.normal(0.0, [30, 30, 200, 5, 5, 2], (2, 6))
    r_old, r_new = _random_rotation(rng), _random_rotation(rng)
    f_old, f_new = rng.uniform(50.0, 350.0, 2)
    cfg = CorrectorConfig()
    result = LmnCorrector(cfg, STIFFNESS).update_unchecked(
        old_side="right",
        p_old=p_old.tolist(),
        p_new=p_new.tolist(),
        w_old=w_old.tolist(),
        w_new=w_new.tolist(),
        r_old=r_old.ravel().tolist(),
        r_new=r_new.ravel().tolist(),
        f_old_pred=float(f_old),
        f_new_pred=float(f_new),
        dt=DT,
    )
    target_left, target_right, k_old, k_new = result[2], result[3], result[4], result[5]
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
def test_attitude_fast_path_is_s1_s2(seed: int) -> None:
    """The stabiliser's first tick (no rate, unlimited) = S2's yield of the S1 PD moment."""
    rng = np.random.default_rng(seed)
    cfg = AttitudeStabiliserConfig(max_moment=1e9, max_rate=1e9, max_rotation=1e9)
    r_n, r_planned = _random_rotation(rng, 0.05), _random_rotation(rng, 0.02)
    r_left, r_right = _random_rotation(rng, 0.05), _random_rotation(rng, 0.05)
    k_left = float(rng.uniform(0.0, 1.0))
    left, right = AttitudeStabiliser(cfg, STIFFNESS).update_unchecked(
        r_n=r_n.ravel().tolist(),
        r_p=r_planned.ravel().tolist(),
        omega=[0.0, 0.0, 0.0],
        k_left=k_left,
        k_right=1.0 - k_left,
        dt=DT,
        r_left=r_left.ravel().tolist(),
        r_right=r_right.ravel().tolist(),
    )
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
