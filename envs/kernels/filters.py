"""The F1/I1 low-pass step (``estimation.filters.LowPassBiquad._update``), compiled."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.kernels.runtime import jit

FloatArray = NDArray[np.float64]


@jit
def biquad_step(sections: FloatArray, z1: FloatArray, z2: FloatArray, x: FloatArray) -> None:
    """One step of every channel of ``x`` in place; ``sections`` (n, 5) of (b0, b1, b2, a1,
    a2), delays ``z1``, ``z2`` (n, channels) advanced in place (direct form II transposed)."""
    for k in range(sections.shape[0]):
        b0, b1, b2 = sections[k, 0], sections[k, 1], sections[k, 2]
        a1, a2 = sections[k, 3], sections[k, 4]
        for i in range(x.size):
            value = x[i]
            y = b0 * value + z1[k, i]
            z1[k, i] = b1 * value - a1 * y + z2[k, i]
            z2[k, i] = b2 * value - a2 * y
            x[i] = y
