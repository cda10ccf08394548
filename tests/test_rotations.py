"""Shared rotation helpers against scipy's Rotation (independent implementation)."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from estimation.rotations import (
    exp_so3,
    heading_of,
    log_so3,
    orthonormalize,
    rot_z,
    tilt_between,
    tilts_between,
)

vectors = st.tuples(*[st.floats(-3.0, 3.0)] * 3).map(np.array)


@given(vectors, st.sampled_from([1.0, 1e-3, 1e-6, 1e-9]))
def test_exp_so3_matches_scipy_at_all_scales(direction: np.ndarray, scale: float) -> None:
    v = direction * scale
    np.testing.assert_allclose(exp_so3(v), Rotation.from_rotvec(v).as_matrix(), atol=1e-14)


@given(vectors)
def test_log_inverts_exp(v: np.ndarray) -> None:
    if np.linalg.norm(v) < np.pi - 1e-6:
        np.testing.assert_allclose(log_so3(exp_so3(v)), v, atol=1e-9)


def test_orthonormalize_returns_nearest_proper_rotation() -> None:
    rng = np.random.default_rng(1)
    r = Rotation.random(random_state=2).as_matrix()
    noisy = r + 1e-3 * rng.normal(size=(3, 3))
    fixed = orthonormalize(noisy)
    np.testing.assert_allclose(fixed @ fixed.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(fixed) > 0
    assert np.abs(fixed - r).max() < 5e-3


def test_tilt_ignores_heading_and_sees_roll() -> None:
    r = Rotation.from_euler("xyz", [0.1, 0.0, 0.0]).as_matrix()
    assert abs(tilt_between(rot_z(1.0), np.eye(3))) < 1e-12
    assert abs(tilt_between(rot_z(0.7) @ r, np.eye(3)) - 0.1) < 1e-12
    assert abs(heading_of(rot_z(0.7)) - 0.7) < 1e-12


def test_tilts_between_is_tilt_between_pair_by_pair_bit_for_bit() -> None:
    """The stacked form (the episode grader's) gives exactly the scalar form's floats."""
    rng = np.random.default_rng(3)
    n = 2000
    # small tilts (walking), large ones (falls) and exact zeros (identical orientations)
    r_a = Rotation.from_rotvec(rng.normal(scale=0.05, size=(n, 3))).as_matrix()
    r_a[: n // 4] = Rotation.from_rotvec(rng.normal(scale=1.5, size=(n // 4, 3))).as_matrix()
    r_b = Rotation.from_rotvec(rng.normal(scale=0.05, size=(n, 3))).as_matrix()
    r_b[-10:] = r_a[-10:]
    pairs = tilts_between(r_a, r_b)
    expected = [tilt_between(a, b) for a, b in zip(r_a, r_b, strict=True)]
    assert pairs.tobytes() == np.array(expected).tobytes()
    upright = tilts_between(r_a, np.eye(3))  # broadcast against one rotation
    assert upright.tobytes() == np.array([tilt_between(a, np.eye(3)) for a in r_a]).tobytes()
