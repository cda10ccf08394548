"""SPEC (F1): the linear second-order digital filter applied channel by channel.

The paper fixes only the order ("linear second-order digital filter") and not the type; the
natural reading is a low-pass biquad, here a second-order Butterworth designed by
``scipy.signal.butter(2, cutoff_hz, fs=sample_hz, output="sos")``. The same filter serves
the accelerometers (I1, "after first filtering").

The per-sample step is hand-written in direct form II transposed, on Python floats channel
by channel, because it runs at 100 Hz for several filters per tick and calling ``sosfilt``
(or even a few ufuncs) on one sample costs far more than the arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from estimation.checks import finite_array, positive

#: Order of the F1 filter (SPEC F1: "second-order").
FILTER_ORDER = 2


def butterworth_sos(cutoff_hz: float, sample_hz: float) -> NDArray[np.float64]:
    """Second-order sections of the F1 low-pass (shape ``(1, 6)`` for order 2).

    Raises
    ------
    ValueError
        If ``cutoff_hz`` or ``sample_hz`` is not positive or the cut-off is not below the
        Nyquist frequency ``sample_hz / 2``.
    """
    cutoff = positive(cutoff_hz, "cutoff_hz")
    rate = positive(sample_hz, "sample_hz")
    if cutoff >= rate / 2.0:
        raise ValueError(
            f"cutoff_hz must be below the Nyquist frequency {rate / 2.0} Hz, got {cutoff_hz}"
        )
    return _design(cutoff, rate)[0].copy()


@lru_cache(maxsize=64)
def _design(cutoff_hz: float, sample_hz: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The F1 sections and their unit-step steady state, designed once per (cut-off, rate):
    every episode's reset builds a dozen filters on the same few, and scipy's design costs a
    reset more than its sensors' set-up (read-only arrays: callers take copies)."""
    sos = np.asarray(
        signal.butter(FILTER_ORDER, cutoff_hz, btype="low", fs=sample_hz, output="sos"),
        dtype=np.float64,
    )
    zi_unit = np.asarray(signal.sosfilt_zi(sos), dtype=np.float64)
    sos.flags.writeable = False
    zi_unit.flags.writeable = False
    return sos, zi_unit


@dataclass(eq=False)
class BiquadState:
    """The delays of a :class:`LowPassBiquad`: ``z1``, ``z2``, each ``(n_sections, n_channels)``.

    A filter's :attr:`LowPassBiquad.state` is its live state, not a copy: C-contiguous float64
    arrays of fixed shape that every step writes in place (and that a compiled copy of the
    step, ``envs/kernels/``, may advance instead). :meth:`copy` is a snapshot of it, and
    :meth:`LowPassBiquad.restore` puts one back.
    """

    z1: NDArray[np.float64]
    z2: NDArray[np.float64]

    def copy(self) -> BiquadState:
        """A snapshot (new arrays)."""
        return BiquadState(self.z1.copy(), self.z2.copy())


class LowPassBiquad:
    """SPEC (F1): second-order Butterworth low-pass, one independent state per channel.

    Parameters
    ----------
    n_channels
        Number of channels filtered together (8 for a foot sensor, 3 for the accelerometers).
    cutoff_hz
        -3 dB frequency (Hz); must be positive and below ``sample_hz / 2``.
    sample_hz
        Sampling rate (Hz), 100 in the paper.

    Notes
    -----
    Direct form II transposed, per section ``s`` and channel::

        y    = b0 x + z1
        z1' = b1 x - a1 y + z2
        z2' = b2 x - a2 y

    The filter starts at rest (zero state); :meth:`reset` sets the steady state of a
    constant input so that there is no start-up transient. :attr:`sections` holds each
    section's ``(b0, b1, b2, a1, a2)`` and :attr:`state` the delays (:class:`BiquadState`).
    """

    def __init__(self, n_channels: int, cutoff_hz: float, sample_hz: float) -> None:
        if int(n_channels) != n_channels or n_channels < 1:
            raise ValueError(f"n_channels must be a positive integer, got {n_channels!r}")
        self.n_channels = int(n_channels)
        self.cutoff_hz = float(cutoff_hz)
        self.sample_hz = float(sample_hz)
        self.sos = butterworth_sos(cutoff_hz, sample_hz)
        #: Per section (b0, b1, b2, a1, a2), ``(n_sections, 5)`` (``sos`` without its a0 = 1).
        self.sections: NDArray[np.float64] = np.ascontiguousarray(self.sos[:, [0, 1, 2, 4, 5]])
        # the same as Python floats: the per-sample step runs on floats (see :meth:`_update`)
        self._sections: list[tuple[float, float, float, float, float]] = [
            (b0, b1, b2, a1, a2) for b0, b1, b2, a1, a2 in self.sections.tolist()
        ]
        # Unit-step steady state of each section's two delays (n_sections, 2).
        self._zi_unit = _design(self.cutoff_hz, self.sample_hz)[1].copy()
        shape = (self.sos.shape[0], self.n_channels)
        self._state = BiquadState(np.zeros(shape), np.zeros(shape))

    @property
    def state(self) -> BiquadState:
        """The live delays (:class:`BiquadState`: written in place by every step)."""
        return self._state

    def restore(self, state: BiquadState) -> None:
        """Set the delays to a snapshot (``state.copy()`` of this filter, or the same shapes).

        Raises
        ------
        ValueError
            If a delay array has another shape or a non-finite value.
        """
        shape = self._state.z1.shape
        self._state.z1[...] = finite_array(state.z1, "z1", shape)
        self._state.z2[...] = finite_array(state.z2, "z2", shape)

    def reset(self, steady: ArrayLike) -> None:
        """Set the state so that a constant input ``steady`` gives output ``steady`` at once.

        ``steady`` is a scalar or one value per channel (the ``sosfilt_zi`` idea: the unit
        step's steady delays scaled by the level; the filter's DC gain is 1).
        """
        level = np.asarray(steady, dtype=np.float64)
        if level.ndim == 0:
            level = np.full(self.n_channels, float(level))
        level = finite_array(level, "steady", (self.n_channels,))
        self._state.z1[...] = self._zi_unit[:, 0:1] * level[np.newaxis, :]
        self._state.z2[...] = self._zi_unit[:, 1:2] * level[np.newaxis, :]

    def update(self, x: ArrayLike) -> NDArray[np.float64]:
        """Filter one sample of every channel; return the outputs, shape ``(n_channels,)``."""
        value = finite_array(x, "x", (self.n_channels,))
        return np.array(self._update(value.tolist()))

    def _update(self, values: list[float]) -> list[float]:
        """:meth:`update` on ``n_channels`` finite floats, unvalidated (the 100 Hz path).

        Per channel the same float operations, in the same order, as numpy's elementwise
        form of the step, so the same bits; on a handful of channels Python floats cost a
        fraction of the ufunc calls. The delays are read from and written back to
        :attr:`state`.
        """
        state = self._state
        delays_1, delays_2 = state.z1.tolist(), state.z2.tolist()
        for (b0, b1, b2, a1, a2), z1, z2 in zip(self._sections, delays_1, delays_2, strict=True):
            out = []
            for i, x in enumerate(values):
                y = b0 * x + z1[i]
                z1[i] = b1 * x - a1 * y + z2[i]
                z2[i] = b2 * x - a2 * y
                out.append(y)
            values = out
        state.z1[...] = delays_1
        state.z2[...] = delays_2
        return values
