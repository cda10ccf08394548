"""SPEC (I5): the debugging stand's true platform orientation from its joint angles."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from estimation.checks import finite_array


def stand_orientation(q: ArrayLike) -> NDArray[np.float64]:
    """SPEC (I5) R_dat, exactly the printed matrix (world <- platform).

    With ``C_i = cos q_i``, ``S_i = sin q_i``::

        [[C1C2C3 - S1S3, C1S2, -C1C2S3 - S1C3],
         [S1C2C3 + C1S3, S1S2, -S1C2S3 + C1C3],
         [S2C3,          -C2,  -S2S3        ]]

    It equals ``Rz(q1) Ry(-q2) Rz(q3) Rx(-pi/2)``: a Z-Y-Z gimbal whose second axis points
    along -y, the platform mounted turned -90 degrees about x.

    Parameters
    ----------
    q
        The stand's three joint angles (rad), shape ``(3,)``.
    """
    angles = finite_array(q, "q", (3,))
    c1, c2, c3 = np.cos(angles)
    s1, s2, s3 = np.sin(angles)
    return np.array(
        [
            [c1 * c2 * c3 - s1 * s3, c1 * s2, -c1 * c2 * s3 - s1 * c3],
            [s1 * c2 * c3 + c1 * s3, s1 * s2, -s1 * c2 * s3 + c1 * c3],
            [s2 * c3, -c2, -s2 * s3],
        ]
    )
