"""One foot sensor's processing (``estimation.fts.FootSensorProcessor.update``), compiled:
SPEC F1-F3 and the F5 and stuck flags; settings in a
:data:`envs.kernels.layouts.FOOT_SENSOR` vector.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.kernels.filters import biquad_step
from envs.kernels.layouts import F_FULL_SCALE, F_GAIN, F_MATRIX, F_STUCK, F_ZERO
from envs.kernels.native import matvec
from envs.kernels.runtime import jit

FloatArray = NDArray[np.float64]


@jit
def fts_step(
    raw: FloatArray,
    p: FloatArray,
    sections: FloatArray,
    z1: FloatArray,
    z2: FloatArray,
    last_codes: FloatArray,
    unchanged: NDArray[np.int64],
    wrench: FloatArray,
    beam_forces: FloatArray,
    saturated: NDArray[np.bool_],
    stuck: NDArray[np.bool_],
) -> None:
    """One ``FootSensorProcessor.update`` of 8 finite codes on the processor's
    public state (``FootSensorProcessor.state``: the F1 delays, the stuck detection's last
    codes and counts), advanced in place; writes the F3 wrench, the F2 beam forces and the
    F5 and stuck flags."""
    full_scale = p[F_FULL_SCALE]
    offsets = np.empty(8)
    for i in range(8):
        c = raw[i]
        saturated[i] = c <= 0.0 or c >= full_scale
        offsets[i] = c - p[F_ZERO + i]
    stuck_ticks = p[F_STUCK]
    for i in range(8):
        if stuck_ticks == 0.0:
            stuck[i] = False
            continue
        # NaN (no last tick) never equals a code: the count restarts, as the readable one
        unchanged[i] = unchanged[i] + 1 if raw[i] == last_codes[i] else 0
        last_codes[i] = raw[i]
        stuck[i] = unchanged[i] >= stuck_ticks
    biquad_step(sections, z1, z2, offsets)
    matvec(p[F_MATRIX : F_MATRIX + 48].reshape(6, 8), offsets, wrench)
    for i in range(8):
        beam_forces[i] = p[F_GAIN + i] * offsets[i]
