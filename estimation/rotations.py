"""Small rotation helpers shared by the estimators and the corrector (world <- frame)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

Matrix3 = NDArray[np.float64]


def skew(v: NDArray[np.float64]) -> Matrix3:
    """Ω(v) of SPEC: the matrix with ``skew(v) @ f == cross(v, f)``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp_so3(rotation_vector: NDArray[np.float64] | Sequence[float]) -> Matrix3:
    """Rotation matrix of a rotation vector (axis × angle): the exact exponential map.

    Rodrigues' formula on scalars: this runs several times per 100 Hz tick, where scipy's
    ``Rotation`` object costs about ten times as much. A sequence of three floats is taken
    as it is (the hot path's float math), an array component by component.
    """
    x, y, z = float(rotation_vector[0]), float(rotation_vector[1]), float(rotation_vector[2])
    angle_sq = x * x + y * y + z * z
    if angle_sq < 1e-16:
        # second-order series: exact to float precision at this size
        return np.array(
            [
                [1.0 - 0.5 * (y * y + z * z), -z + 0.5 * x * y, y + 0.5 * x * z],
                [z + 0.5 * x * y, 1.0 - 0.5 * (x * x + z * z), -x + 0.5 * y * z],
                [-y + 0.5 * x * z, x + 0.5 * y * z, 1.0 - 0.5 * (x * x + y * y)],
            ]
        )
    angle = math.sqrt(angle_sq)
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / angle_sq
    return np.array(
        [
            [1.0 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z],
            [a * z + b * x * y, 1.0 - b * (x * x + z * z), -a * x + b * y * z],
            [-a * y + b * x * z, a * x + b * y * z, 1.0 - b * (x * x + y * y)],
        ]
    )


def log_so3(rotation: Matrix3) -> NDArray[np.float64]:
    """Rotation vector of a rotation matrix (inverse of :func:`exp_so3`)."""
    return Rotation.from_matrix(rotation).as_rotvec()


def orthonormalize(rotation: Matrix3) -> Matrix3:
    """Nearest proper rotation to ``rotation`` (polar decomposition by SVD)."""
    u, _, vt = np.linalg.svd(rotation)
    nearest = u @ vt
    if np.linalg.det(nearest) < 0.0:
        u[:, -1] = -u[:, -1]
        nearest = u @ vt
    return nearest


def tilt_between(r_a: Matrix3, r_b: Matrix3) -> float:
    """Angle (rad) between the vertical axes two orientations imply: the tilt error.

    Heading differences do not count: this compares ``r_aᵀ e_z`` with ``r_bᵀ e_z``, the world
    vertical seen in each body frame.
    """
    up_a = r_a[2, :]
    up_b = r_b[2, :]
    return float(np.arctan2(np.linalg.norm(np.cross(up_a, up_b)), float(up_a @ up_b)))


def tilts_between(r_a: NDArray[np.float64], r_b: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`tilt_between` of stacks of rotations ``(..., 3, 3)`` (broadcast), pair by pair.

    The same operations on each pair, hence the same bits (``tests/test_rotations.py``): the
    cross product elementwise, its squared norm and the dot product by the BLAS dot that
    ``np.linalg.norm`` and ``@`` call for one pair (``np.vecdot`` calls it per pair; an
    einsum would sum differently), then sqrt and arctan2. For float64 rotations.
    """
    up_a = r_a[..., 2, :]
    up_b = r_b[..., 2, :]
    cross = np.cross(up_a, up_b)
    return np.arctan2(np.sqrt(np.vecdot(cross, cross)), np.vecdot(up_a, up_b))


def heading_of(rotation: Matrix3) -> float:
    """Heading (yaw, rad) of the body x axis projected on the horizontal plane."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def rot_z(angle: float) -> Matrix3:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(angle: float) -> Matrix3:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(angle: float) -> Matrix3:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
