"""Input validation shared by every package: a bad input raises ``ValueError`` naming it.

The estimators run on the 100 Hz hot path (``finite_array`` is called some thirty times a
tick), so the common case - a float64 ndarray of the right shape - takes a fast path of
three attribute checks and one C-level sum; everything else goes through the general path.
Both turn a wrong shape, a NaN or a non-positive time step into a message that names the
argument instead of a traceback from deep inside the maths.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

_FLOAT64 = np.dtype(np.float64)
_sum = np.add.reduce


def finite_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a float array of exactly ``shape``; raise ``ValueError`` otherwise.

    A dimension given as ``-1`` in ``shape`` matches any length. A float64 ndarray is
    returned as it is (no copy), like ``np.asarray`` would.
    """
    # fast path: the sum of the elements is finite only if every element is (a NaN or an
    # inf propagates); a sum of finite values that overflows (magnitudes near 1e308; numpy
    # warns about the overflow) takes the general path, which accepts it
    if (
        type(value) is np.ndarray
        and value.dtype is _FLOAT64
        and value.shape == shape
        and math.isfinite(_sum(value, None))
    ):
        return value
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != len(shape) or any(
        want not in (-1, got) for want, got in zip(shape, array.shape, strict=True)
    ):
        expected = "(" + ", ".join("N" if s == -1 else str(s) for s in shape) + ")"
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or inf: {array!r}")
    return array


def positive(value: float, name: str) -> float:
    """Return ``value`` as a float if it is finite and > 0; raise ``ValueError`` otherwise."""
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return number


def codes_in_range(codes: tuple[float, ...], adc_bits: int, name: str) -> None:
    """Every ADC code finite and in ``[0, 2**adc_bits - 1]``; ``ValueError`` naming ``name``."""
    full_scale = 2**adc_bits - 1
    if not all(math.isfinite(c) and 0.0 <= c <= full_scale for c in codes):
        raise ValueError(
            f"{name} must lie in [0, {full_scale}] for adc_bits={adc_bits}, got {codes}"
        )


def below_nyquist(cutoff_hz: float, sample_hz: float, name: str) -> None:
    """A filter cutoff below ``sample_hz / 2``; ``ValueError`` naming ``name`` otherwise."""
    if cutoff_hz >= sample_hz / 2.0:
        raise ValueError(
            f"{name}={cutoff_hz} must be below the Nyquist frequency sample_hz/2={sample_hz / 2.0}"
        )
