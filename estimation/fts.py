"""SPEC (F1-F5): from a foot force-torque sensor's 8 ADC codes to the ground wrench.

Pipeline of one foot, per tick (``FootSensorProcessor.update``)::

    raw codes C_i  ->  c_i = C_i - C_i0  ->  F1 low-pass  ->  P_i = k_i c_i (F2)
                   ->  ᴰF = K c  (F3, corrected Mz row)  ->  FootWrench
    raw codes at 0 or full scale  ->  saturated flag (F5 overload stop)
    raw code frozen for ``stuck_ticks`` ticks  ->  stuck flag

Sensor geometry (F3): a cross with arms at +x, +y, -x, -y at distance ``l`` from the
centre. Arm +x carries channel 1 (force along +y) and channel 5 (vertical); arm +y channel 2
(along +x) and 6; arm -x channel 3 (along +y) and 7; arm -y channel 4 (along +x) and 8.
Every beam force P_i is the force of the ground on the foot at that arm, positive along the
named axis, so ``K c`` is the wrench of the ground on the foot about the sensor origin, in
the sensor frame.

F4 sums the foot wrenches in the world frame about a pole (:func:`total_wrench`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, field_validator, model_validator

from estimation.checks import below_nyquist, codes_in_range, finite_array
from estimation.config import Config
from estimation.filters import BiquadState, LowPassBiquad
from estimation.rotations import skew

N_CHANNELS = 8
#: Default channel gain (N per code): 12-bit codes, +-2047 codes ~ +-512 N per beam.
DEFAULT_FTS_GAIN = 0.25
#: Default zero code: mid-scale of a 12-bit ADC.
DEFAULT_ZERO_CODE = 2048.0
#: Default arm length l (m), the sensor's design constant (F3).
DEFAULT_ARM_LENGTH = 0.04

Vector8 = tuple[float, float, float, float, float, float, float, float]


def _gains_and_arm(gains: ArrayLike, arm_length: float) -> tuple[NDArray[np.float64], float]:
    k = finite_array(gains, "gains", (N_CHANNELS,))
    arm = float(arm_length)
    if not np.isfinite(arm) or arm <= 0.0:
        raise ValueError(f"arm_length must be a positive finite number, got {arm_length!r}")
    return k, arm


def sensor_matrix(gains: ArrayLike, arm_length: float) -> NDArray[np.float64]:
    """SPEC (F3) K_j with the corrected Mz row (erratum F3): ᴰF = K c, shape ``(6, 8)``.

    Rows (channels 1..8 are columns 0..7, ``l = arm_length``)::

        Fx = k2 c2 + k4 c4
        Fy = k1 c1 + k3 c3
        Fz = k5 c5 + k6 c6 + k7 c7 + k8 c8
        Mx = l (k6 c6 - k8 c8)
        My = l (-k5 c5 + k7 c7)
        Mz = l (k1 c1 - k2 c2 - k3 c3 + k4 c4)     # Mz = x Fy - y Fx at each arm

    Parameters
    ----------
    gains
        Channel gains k_i (N per code), shape ``(8,)``.
    arm_length
        Distance l (m) of every arm's beam from the sensor centre.
    """
    k, arm = _gains_and_arm(gains, arm_length)
    k1, k2, k3, k4, k5, k6, k7, k8 = k
    return np.array(
        [
            [0.0, k2, 0.0, k4, 0.0, 0.0, 0.0, 0.0],
            [k1, 0.0, k3, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, k5, k6, k7, k8],
            [0.0, 0.0, 0.0, 0.0, 0.0, arm * k6, 0.0, -arm * k8],
            [0.0, 0.0, 0.0, 0.0, -arm * k5, 0.0, arm * k7, 0.0],
            [arm * k1, -arm * k2, -arm * k3, arm * k4, 0.0, 0.0, 0.0, 0.0],
        ]
    )


def printed_sensor_matrix(gains: ArrayLike, arm_length: float) -> NDArray[np.float64]:
    """K_j exactly as printed in the paper: Mz row ``l (k1, -k2, k3, -k4, 0, 0, 0, 0)``.

    That row is ``l (Fy row - Fx row)``, so this matrix has rank 5 (erratum F3). Kept only
    so that the erratum can be tested; never use it to process data.
    """
    matrix = sensor_matrix(gains, arm_length)
    k, arm = _gains_and_arm(gains, arm_length)
    matrix[5, :4] = arm * np.array([k[0], -k[1], k[2], -k[3]])
    return matrix


class FtsCalibration(Config):
    """Calibration and processing settings of one foot sensor (F1-F3, F5).

    Attributes
    ----------
    gains
        k_i (N per code) of the 8 channels (F2); non-zero (a negative gain is a reversed
        bridge).
    zero_codes
        C_i0, the code of each channel at zero load (F1).
    arm_length
        l (m), the sensor's design constant (F3).
    adc_bits
        ADC resolution; raw codes lie in ``[0, 2**adc_bits - 1]``.
    cutoff_hz, sample_hz
        F1 filter cut-off and the processing rate (100 Hz in the paper).
    stuck_ticks
        0 turns stuck detection off; ``n > 0`` flags a channel whose raw code has not changed
        over the last ``n`` ticks.
    """

    gains: Vector8 = (DEFAULT_FTS_GAIN,) * 8
    zero_codes: Vector8 = (DEFAULT_ZERO_CODE,) * 8
    arm_length: float = Field(default=DEFAULT_ARM_LENGTH, gt=0.0, allow_inf_nan=False)
    adc_bits: int = Field(default=12, ge=2, le=32)
    cutoff_hz: float = Field(default=20.0, gt=0.0, allow_inf_nan=False)
    sample_hz: float = Field(default=100.0, gt=0.0, allow_inf_nan=False)
    stuck_ticks: int = Field(default=0, ge=0)

    @field_validator("gains")
    @classmethod
    def _gains_nonzero_finite(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not all(np.isfinite(v) and v != 0.0 for v in value):
            raise ValueError(f"gains must be finite and non-zero, got {value}")
        return value

    @model_validator(mode="after")
    def _consistent(self) -> FtsCalibration:
        codes_in_range(self.zero_codes, self.adc_bits, "zero_codes")
        below_nyquist(self.cutoff_hz, self.sample_hz, "cutoff_hz")
        return self

    @property
    def full_scale_code(self) -> int:
        """Largest raw code, ``2**adc_bits - 1``."""
        return int(2**self.adc_bits - 1)

    def matrix(self) -> NDArray[np.float64]:
        """F3 matrix K (corrected) for these gains and arm length."""
        return sensor_matrix(self.gains, self.arm_length)


@dataclass(frozen=True)
class FootWrench:
    """One foot's processed sensor reading (F2, F3, F5).

    Attributes
    ----------
    wrench
        ᴰF = (Fx, Fy, Fz, Mx, My, Mz) (N, N m): ground on foot, sensor frame, about the
        sensor origin.
    beam_forces
        P_i = k_i c_i (N) of the 8 beams, filtered (F2).
    saturated
        Channels whose raw code is at 0 or full scale (F5 overload stop closed).
    stuck
        Channels whose raw code has been frozen for ``stuck_ticks`` ticks.
    """

    wrench: NDArray[np.float64]
    beam_forces: NDArray[np.float64]
    saturated: NDArray[np.bool_]
    stuck: NDArray[np.bool_]

    @property
    def healthy(self) -> bool:
        """True when no channel is saturated or stuck."""
        return not (bool(np.any(self.saturated)) or bool(np.any(self.stuck)))


@dataclass(eq=False)
class FtsState:
    """Everything :meth:`FootSensorProcessor.update` reads or changes besides its calibration.

    A processor's :attr:`FootSensorProcessor.state` is its live state, not a copy: arrays of
    fixed shape that every tick writes in place (and that a compiled copy of the tick,
    ``envs/kernels/``, may advance instead). :meth:`copy` is a snapshot, and
    :meth:`FootSensorProcessor.restore` puts one back.

    Attributes
    ----------
    filter
        The F1 low-pass's delays of the 8 code offsets (:class:`~estimation.filters.BiquadState`).
    last_codes
        (8,) raw codes of the last tick, NaN before the first (stuck detection only: with
        ``stuck_ticks = 0`` they stay NaN).
    unchanged_ticks
        (8,) int64: ticks each raw code has not changed for (stuck detection only).
    """

    filter: BiquadState
    last_codes: NDArray[np.float64]
    unchanged_ticks: NDArray[np.int64]

    def copy(self) -> FtsState:
        """A snapshot (new arrays)."""
        return FtsState(self.filter.copy(), self.last_codes.copy(), self.unchanged_ticks.copy())


class FootSensorProcessor:
    """SPEC (F1-F3, F5) for one foot: raw codes in, :class:`FootWrench` out.

    The filter works on ``c = C - C0`` (code offsets), so the filtered offsets times the
    gains are the beam forces and ``K c`` the wrench. Construction leaves the filter steady
    at the zero codes (no load), as :meth:`reset` with no argument. The tick state is
    :attr:`state` (:class:`FtsState`, written in place); the F1 filter, with its
    coefficients, is :attr:`filter`.
    """

    def __init__(self, cal: FtsCalibration) -> None:
        self.cal = cal
        self._gains = np.asarray(cal.gains, dtype=np.float64)
        self._zero = np.asarray(cal.zero_codes, dtype=np.float64)
        self._zero_list: list[float] = self._zero.tolist()
        self._matrix = cal.matrix()
        self._filter = LowPassBiquad(N_CHANNELS, cal.cutoff_hz, cal.sample_hz)
        self._full_scale = float(cal.full_scale_code)
        self._state = FtsState(
            filter=self._filter.state,
            last_codes=np.full(N_CHANNELS, np.nan),
            unchanged_ticks=np.zeros(N_CHANNELS, dtype=np.int64),
        )
        self.reset()

    @property
    def state(self) -> FtsState:
        """The live tick state (:class:`FtsState`: written in place by every tick)."""
        return self._state

    @property
    def filter(self) -> LowPassBiquad:
        """The F1 low-pass of the code offsets (its ``sections``; its ``state`` is
        ``state.filter``)."""
        return self._filter

    def restore(self, state: FtsState) -> None:
        """Set the tick state to a snapshot (``state.copy()`` of a processor like this one).

        Raises
        ------
        ValueError
            If an array has another shape, or a delay a non-finite value.
        """
        self._filter.restore(state.filter)
        last = np.asarray(state.last_codes, dtype=np.float64)
        unchanged = np.asarray(state.unchanged_ticks)
        if last.shape != (N_CHANNELS,) or unchanged.shape != (N_CHANNELS,):
            raise ValueError(f"last_codes and unchanged_ticks must have shape ({N_CHANNELS},)")
        self._state.last_codes[...] = last
        self._state.unchanged_ticks[...] = unchanged

    def reset(self, codes: ArrayLike | None = None) -> None:
        """Steady filter at ``codes`` (8 raw codes) or, if ``None``, at the zero codes.

        Also forgets the stuck-detection history.
        """
        if codes is None:
            self._filter.reset(np.zeros(N_CHANNELS))
        else:
            raw = finite_array(codes, "codes", (N_CHANNELS,))
            self._filter.reset(raw - self._zero)
        self._state.last_codes[:] = np.nan
        self._state.unchanged_ticks[:] = 0

    def update(self, codes: ArrayLike) -> FootWrench:
        """Process one tick of 8 raw codes (F1 -> F2 -> F3, F5 flags).

        The flags and the offsets ``C - C0`` on Python floats (the same operations as
        numpy's elementwise form, so the same bits) and the F1 filter's float step; the
        F3 product stays numpy's.
        """
        raw = finite_array(codes, "codes", (N_CHANNELS,))
        values = raw.tolist()
        full_scale = self._full_scale
        saturated = np.array([c <= 0.0 or c >= full_scale for c in values])
        stuck = self._update_stuck(raw)
        offsets = np.array(
            self._filter._update([c - c0 for c, c0 in zip(values, self._zero_list, strict=True)])
        )
        return FootWrench(
            wrench=self._matrix @ offsets,
            beam_forces=self._gains * offsets,
            saturated=saturated,
            stuck=stuck,
        )

    def _update_stuck(self, raw: NDArray[np.float64]) -> NDArray[np.bool_]:
        if self.cal.stuck_ticks == 0:
            return np.zeros(N_CHANNELS, dtype=bool)
        state = self._state
        # a code equal to the last tick's counts on; NaN (no last tick) never equals
        same = raw == state.last_codes
        state.unchanged_ticks[...] = np.where(same, state.unchanged_ticks + 1, 0)
        state.last_codes[...] = raw
        return state.unchanged_ticks >= self.cal.stuck_ticks


def shift_wrench(
    wrench: ArrayLike, from_point: ArrayLike, to_point: ArrayLike
) -> NDArray[np.float64]:
    """The same load with its moment taken about ``to_point`` instead of ``from_point``.

    ``M_to = M_from + (from_point - to_point) x F``; all vectors in one frame (world).
    """
    w = finite_array(wrench, "wrench", (6,))
    p_from = finite_array(from_point, "from_point", (3,))
    p_to = finite_array(to_point, "to_point", (3,))
    force = w[:3]
    # (p_from - p_to) x F by hand, in np.cross's own operation order (same bits, ~10x cheaper
    # than np.cross on one 3-vector: this runs twice per 100 Hz tick)
    lx, ly, lz = p_from - p_to
    fx, fy, fz = force
    lever_moment = np.array([ly * fz - lz * fy, lz * fx - lx * fz, lx * fy - ly * fx])
    return np.concatenate([force, w[3:] + lever_moment])


def wrench_about_sole(
    rotation: ArrayLike, wrench: ArrayLike, sensor_offset: ArrayLike
) -> NDArray[np.float64]:
    """SPEC F4 for one foot with the pole at its own sole centre (the pole of SPEC D).

    ``F = R ᴰF``, ``M = R ᴰM + (R o) × F``: ``rotation`` R (world <- sensor frame), ``wrench``
    ᴰF (6,) in the sensor frame about the sensor centre, ``sensor_offset`` o (3,) the sensor
    centre relative to the sole centre in the sensor frame. Returns (6,) in world axes,
    about the sole centre. (The sensing stage's float path and the graders use this
    transfer; tests bind them to it.)
    """
    r = finite_array(rotation, "rotation", (3, 3))
    w = finite_array(wrench, "wrench", (6,))
    lever = r @ finite_array(sensor_offset, "sensor_offset", (3,))
    force = r @ w[:3]
    moment = r @ w[3:]
    return np.concatenate([force, moment + np.cross(lever, force)])


def total_wrench(
    wrenches: ArrayLike, rotations: ArrayLike, positions: ArrayLike, pole: ArrayLike
) -> NDArray[np.float64]:
    """SPEC (F4): total support wrench in the world frame about ``pole``.

    ``F_on = Σ_j X_j ᴰF_j`` with ``X_j = [[R, 0], [Ω(p_j - p0) R, R]]``, ``R = R_j R_Dj``.

    Parameters
    ----------
    wrenches
        ᴰF_j, shape ``(J, 6)``: ground on foot j, sensor frame, about the sensor origin.
    rotations
        ``R_j R_Dj``, shape ``(J, 3, 3)``: each sensor frame in the world (world <- sensor).
    positions
        p_j, shape ``(J, 3)``: each sensor origin in the world.
    pole
        p0, shape ``(3,)``.
    """
    w = finite_array(wrenches, "wrenches", (-1, 6))
    count = w.shape[0]
    r = finite_array(rotations, "rotations", (count, 3, 3))
    p = finite_array(positions, "positions", (count, 3))
    p0 = finite_array(pole, "pole", (3,))
    forces = np.einsum("jab,jb->ja", r, w[:, :3])
    moments = np.einsum("jab,jb->ja", r, w[:, 3:]) + np.cross(p - p0, forces)
    return np.concatenate([forces.sum(axis=0), moments.sum(axis=0)])


def wrench_transform(rotation: ArrayLike, position: ArrayLike, pole: ArrayLike) -> NDArray:
    """X_j of F4 as a 6x6 matrix (``Ω(p_j - p0) R`` in the lower-left block)."""
    r = finite_array(rotation, "rotation", (3, 3))
    lever = finite_array(position, "position", (3,)) - finite_array(pole, "pole", (3,))
    x = np.zeros((6, 6))
    x[:3, :3] = r
    x[3:, 3:] = r
    x[3:, :3] = skew(lever) @ r
    return x
