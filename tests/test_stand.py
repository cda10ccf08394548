"""SPEC (I5): the test stand's printed R_dat matrix."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from estimation.stand import stand_orientation


def test_zero_angles_is_platform_mount() -> None:
    # C = 1, S = 0 in the printed matrix: [[1, 0, 0], [0, 0, 1], [0, -1, 0]] = Rx(-pi/2).
    expected = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    np.testing.assert_allclose(stand_orientation([0.0, 0.0, 0.0]), expected, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(q=arrays(np.float64, 3, elements=st.floats(-np.pi, np.pi)))
def test_equals_gimbal_composition_and_is_proper(q: np.ndarray) -> None:
    # Intrinsic composition Rz(q1) Ry(-q2) Rz(q3) Rx(-pi/2), built with scipy (independent).
    truth = (
        Rotation.from_rotvec([0, 0, q[0]])
        * Rotation.from_rotvec([0, -q[1], 0])
        * Rotation.from_rotvec([0, 0, q[2]])
        * Rotation.from_rotvec([-np.pi / 2, 0, 0])
    ).as_matrix()
    r = stand_orientation(q)
    np.testing.assert_allclose(r, truth, atol=1e-12)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="q must have shape"):
        stand_orientation([0.0, 0.0])
    with pytest.raises(ValueError, match="q contains NaN"):
        stand_orientation([0.0, np.nan, 0.0])
