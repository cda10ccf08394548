"""SPEC (I6-I9): the strapdown attitude estimator R_n (world <- body) of the torso.

One tick (:meth:`AttitudeEstimator.update`, 100 Hz)::

    accel codes -> I1 q -> F1-type low-pass (I1 "after first filtering")
    gyro codes  -> I2 (C - C0) K± -> minus I3 bias -> range check -> I4 cross-axis correction
    -> I7  R_n <- R_n exp(Ω(ω dt)), re-orthonormalised
    -> I8  vertical correction from the long-time average q̄ of q
    -> I9  heading correction, only when a trusted heading is passed

Sign convention: q is the specific force ``R_nᵀ (a - g)``, ``g = (0, 0, -9.81)`` in the world,
so a body at rest has ``R_n q = (0, 0, +9.81)``: the vertical R_n implies is ``R_n q̄``, and
I8 pulls it onto world +z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from estimation.checks import finite_array, positive
from estimation.config import Config
from estimation.filters import BiquadState, LowPassBiquad
from estimation.ins import (
    STANDARD_GRAVITY,
    GyroBiasEstimator,
    ImuCalibration,
    _correct_cross_axis,
    _gyro_rates,
    _specific_force,
    gyro_rates,
    rates_out_of_range,
)
from estimation.rotations import exp_so3, heading_of, orthonormalize, rot_x, rot_z

WORLD_UP = np.array([0.0, 0.0, 1.0])
_EYE3 = np.eye(3)
#: Tolerance on ``RᵀR = I`` and ``det R = 1`` for a rotation handed to :meth:`reset`.
ROTATION_TOLERANCE = 1e-6


class AttitudeConfig(Config):
    """Which parts of I3-I9 run, and the gains of the corrections.

    Attributes
    ----------
    bias_compensation
        Subtract the I3 at-rest gyro bias (:meth:`AttitudeEstimator.calibrate_bias`).
    cross_axis_correction
        Apply the I4 correction of the DUS cross-axis error.
    vertical_correction
        Apply the I8 vertical correction.
    vertical_window_s
        Time constant τ (s) of the first-order low-pass that forms q̄ from q (I8's
        "long-time average"). q̄ is kept in the body frame and carried along with the
        integrated body rotation each tick, so it averages the *world-frame* vertical even
        while the torso sways.
    vertical_gain
        k_v (1/s): rate at which the vertical R_n implies is pulled onto world up (I8).
    online_bias_gain
        k_b (1/s^2), beyond the paper: integral of the I8 residual into a gyro-bias estimate
        (Mahony-style, world-horizontal error axes). 0 is the paper as printed.

    The defaults (k_v 1 /s, τ 1 s, k_b 0.3 /s²: I8 plus the online bias, the INS bench's
    variant 6) are the robot's shipped chain, chosen by one rule over the bench's drift
    sweep, the robot's own walk included (lowest worst-case tilt RMS up to 10x the gyro
    drift; configs/ins_bench.yaml): I8 as printed stands at ``|b| (1/k_v + τ)`` under a
    residual gyro bias b, so the proportional chain that wins at one drift level loses at
    another. The paper's chain is ``online_bias_gain=0`` (variants 4 and 4' of the bench).
    online_bias_limit
        Clamp (rad/s) of each component of the online bias estimate.
    heading_gain
        k_h (1/s) of I9, applied only when a trusted heading is passed to ``update``.
    """

    bias_compensation: bool = True
    cross_axis_correction: bool = True
    vertical_correction: bool = True
    vertical_window_s: float = Field(default=1.0, gt=0.0, allow_inf_nan=False)
    vertical_gain: float = Field(default=1.0, ge=0.0, allow_inf_nan=False)
    online_bias_gain: float = Field(default=0.3, ge=0.0, allow_inf_nan=False)
    online_bias_limit: float = Field(default=0.05, gt=0.0, allow_inf_nan=False)
    heading_gain: float = Field(default=0.5, ge=0.0, allow_inf_nan=False)


@dataclass(frozen=True)
class AttitudeEstimate:
    """Output of one attitude tick.

    Attributes
    ----------
    rotation
        R_n (3x3), world <- body.
    omega
        Body rate (rad/s) after I2-I4 as configured (and minus the online bias, if any).
    specific_force
        q (m/s^2, body frame), I1-filtered when it came from codes.
    rate_saturated
        Axes whose rate was out of the measuring range ω_max or whose gyro code was at 0 or
        full scale.
    bias
        Total gyro bias subtracted (rad/s): I3 at-rest bias plus the online estimate.
    """

    rotation: NDArray[np.float64]
    omega: NDArray[np.float64]
    specific_force: NDArray[np.float64]
    rate_saturated: NDArray[np.bool_]
    bias: NDArray[np.float64]


@dataclass(eq=False)
class AttitudeState:
    """Everything :meth:`AttitudeEstimator.update` reads or changes besides its settings.

    An estimator's :attr:`AttitudeEstimator.state` is its live state, not a copy: C-contiguous
    float64 arrays of fixed shape that every tick writes in place (and that a compiled copy
    of the tick, ``envs/kernels/``, may advance instead). :meth:`copy` is a snapshot, and
    :meth:`AttitudeEstimator.restore` puts one back.

    Attributes
    ----------
    rotation
        R_n (3, 3), world <- body (I7, I8).
    averaged_specific_force
        q̄ (3,), body frame, m/s^2 (I8's long-time average).
    online_bias
        b̂ (3,), rad/s: the online gyro-bias estimate (``online_bias_gain``; zero without).
    static_bias
        The I3 at-rest bias (3,), rad/s (:meth:`AttitudeEstimator.calibrate_bias`; read by
        a tick, never changed by one).
    accel_filter
        The I1 low-pass's delays (:class:`~estimation.filters.BiquadState`, 3 channels).
    """

    rotation: NDArray[np.float64]
    averaged_specific_force: NDArray[np.float64]
    online_bias: NDArray[np.float64]
    static_bias: NDArray[np.float64]
    accel_filter: BiquadState

    def copy(self) -> AttitudeState:
        """A snapshot (new arrays)."""
        return AttitudeState(
            self.rotation.copy(),
            self.averaged_specific_force.copy(),
            self.online_bias.copy(),
            self.static_bias.copy(),
            self.accel_filter.copy(),
        )


def _renormalise(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """One Newton step of the polar decomposition, ``R (3 I − RᵀR) / 2``.

    For a product of exact rotations (``RᵀR − I`` of order 1e-15 per tick) this is the SVD's
    nearest rotation (:func:`~estimation.rotations.orthonormalize`) to rounding: the step
    squares the orthogonality error, at a fifth of the SVD's cost.
    """
    return 0.5 * rotation @ (3.0 * _EYE3 - rotation.T @ rotation)


def _wrap_angle(angle: float) -> float:
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


def level_rotation(specific_force: ArrayLike, heading: float = 0.0) -> NDArray[np.float64]:
    """SPEC (I6) on the robot: the rotation whose vertical is the measured specific force.

    Returns R (world <- body) with ``R q / |q| = e_z`` (the smallest tilt that does it) and
    ``heading_of(R) = heading``.

    Raises
    ------
    ValueError
        If ``specific_force`` has a bad shape, NaN, or (nearly) zero length.
    """
    q = finite_array(specific_force, "specific_force", (3,))
    norm = float(np.linalg.norm(q))
    if norm < 1e-3:
        raise ValueError(f"specific_force is (nearly) zero, no vertical to level on: {q}")
    up_body = q / norm
    axis = np.cross(up_body, WORLD_UP)
    sin_angle = float(np.linalg.norm(axis))
    cos_angle = float(up_body @ WORLD_UP)
    if sin_angle < 1e-12:
        tilt = np.eye(3) if cos_angle > 0.0 else rot_x(math.pi)
    else:
        tilt = exp_so3(axis / sin_angle * math.atan2(sin_angle, cos_angle))
    yaw = float(heading) - heading_of(tilt)
    return orthonormalize(rot_z(yaw) @ tilt)


def _proper_rotation(rotation: ArrayLike) -> NDArray[np.float64]:
    r = finite_array(rotation, "rotation", (3, 3))
    if (
        np.max(np.abs(r.T @ r - np.eye(3))) > ROTATION_TOLERANCE
        or abs(np.linalg.det(r) - 1.0) > ROTATION_TOLERANCE
    ):
        raise ValueError(f"rotation must be a proper orthonormal matrix, got {r!r}")
    return r


class AttitudeEstimator:
    """SPEC (I1-I9): strapdown attitude R_n of the torso from gyro and accelerometer codes.

    I7 integration: ``R_n <- R_n exp(Ω(ω dt))`` (exact exponential map for a rate held over
    the tick), then re-orthonormalised (one Newton step of the polar decomposition: the
    SVD's nearest rotation to rounding for a matrix this close to orthonormal).

    I8 vertical correction, each tick with q̄ the low-passed specific force (body frame)::

        u = R_n q̄ / |q̄|                       (the vertical R_n implies, world frame)
        e = u × e_z                             (axis turning u onto e_z; |e| = sin(tilt))
        R_n <- exp(Ω(k_v dt e)) R_n             (a small world-frame rotation)
        b̂  <- b̂ - k_b dt R_nᵀ e                (optional online bias, ``online_bias_gain``)

    With a constant tilt-axis gyro bias b and ``k_b = 0`` the tilt error settles near
    ``|b| (1/k_v + τ)``; with ``k_b > 0`` it goes to zero. Heading is unobservable to I8.

    I9 heading correction when ``heading`` (rad, as :func:`~estimation.rotations.heading_of`)
    is passed: ``R_n <- Rz(min(k_h dt, 1) wrap(heading - heading_of(R_n))) R_n``.

    The whole tick state is :attr:`state` (:class:`AttitudeState`, written in place); the
    I1 filter, with its coefficients, is :attr:`accel_filter`.
    """

    def __init__(self, cal: ImuCalibration, cfg: AttitudeConfig) -> None:
        self.cal = cal
        self.cfg = cfg
        self._accel_filter = LowPassBiquad(3, cal.accel_cutoff_hz, cal.sample_hz)
        self._bias_estimator = GyroBiasEstimator(cal.bias_window)
        self._state = AttitudeState(
            rotation=np.eye(3),
            averaged_specific_force=WORLD_UP * STANDARD_GRAVITY,
            online_bias=np.zeros(3),
            static_bias=np.zeros(3),
            accel_filter=self._accel_filter.state,
        )
        self._omega_max = cal.omega_max
        self._omega_max_list: list[float] = self._omega_max.tolist()
        self._k_alpha = np.asarray(cal.k_alpha, dtype=np.float64)
        self._k_alpha_list: list[float] = self._k_alpha.tolist()
        self._full_scale = float(cal.full_scale_code)
        self.reset(np.eye(3))

    # ----------------------------------------------------------------- state access
    @property
    def state(self) -> AttitudeState:
        """The live tick state (:class:`AttitudeState`: written in place by every tick)."""
        return self._state

    @property
    def accel_filter(self) -> LowPassBiquad:
        """The I1 low-pass of the specific force (its ``sections``; its ``state`` is
        ``state.accel_filter``)."""
        return self._accel_filter

    def restore(self, state: AttitudeState) -> None:
        """Set the tick state to a snapshot (``state.copy()`` of an estimator like this one).

        Raises
        ------
        ValueError
            If an array has another shape or a non-finite value, or ``rotation`` is not a
            proper rotation.
        """
        own = self._state
        own.rotation[...] = _proper_rotation(state.rotation)
        own.averaged_specific_force[...] = finite_array(
            state.averaged_specific_force, "averaged_specific_force", (3,)
        )
        own.online_bias[...] = finite_array(state.online_bias, "online_bias", (3,))
        own.static_bias[...] = finite_array(state.static_bias, "static_bias", (3,))
        self._accel_filter.restore(state.accel_filter)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """Current R_n (a copy)."""
        return self._state.rotation.copy()

    @property
    def bias(self) -> NDArray[np.float64]:
        """Total gyro bias currently subtracted (I3 + online), rad/s."""
        return self._state.static_bias + self._state.online_bias

    @property
    def averaged_specific_force(self) -> NDArray[np.float64]:
        """q̄ of I8 (body frame, m/s^2)."""
        return self._state.averaged_specific_force.copy()

    # ----------------------------------------------------------------- I3, I6
    def reset(self, rotation: ArrayLike) -> None:
        """SPEC (I6) on the stand: ``R_n = R_dat``; the body is assumed at rest.

        q̄ and the accelerometer filter start at the resting specific force
        ``R_nᵀ (0, 0, 9.81)``; the online bias restarts at zero; the I3 bias is kept.
        """
        r = _proper_rotation(rotation)
        self._start(orthonormalize(r), r.T @ WORLD_UP * STANDARD_GRAVITY)

    def reset_level(self, specific_force: ArrayLike, heading: float = 0.0) -> None:
        """SPEC (I6) on the robot: vertical from a static accelerometer reading, given heading.

        ``specific_force`` is q (m/s^2, body frame, e.g. an average over the rest period).
        """
        q = finite_array(specific_force, "specific_force", (3,))
        self._start(level_rotation(q, heading), q)

    def calibrate_bias(self, gyro_codes_at_rest: ArrayLike) -> None:
        """SPEC (I3): bias = mean I2 rate over the last ``bias_window`` rows (codes, ``(n, 3)``)."""
        codes = finite_array(gyro_codes_at_rest, "gyro_codes_at_rest", (-1, 3))
        if codes.shape[0] == 0:
            raise ValueError("gyro_codes_at_rest must hold at least one sample")
        self._bias_estimator.reset()
        for row in codes[-self._bias_estimator.window :]:
            self._bias_estimator.add(gyro_rates(row, self.cal))
        self._state.static_bias[...] = self._bias_estimator.bias

    def _start(self, rotation: NDArray[np.float64], q_rest: NDArray[np.float64]) -> None:
        state = self._state
        state.rotation[...] = rotation
        state.averaged_specific_force[...] = q_rest
        self._accel_filter.reset(q_rest)
        state.online_bias[...] = 0.0

    # ----------------------------------------------------------------- ticks
    def update(
        self,
        gyro_codes: ArrayLike,
        accel_codes: ArrayLike,
        dt: float,
        heading: float | None = None,
    ) -> AttitudeEstimate:
        """One tick from raw codes: I1-I4, then :meth:`update_rates` (I7-I9).

        The 3-vector steps run on Python floats (validated once here): per component the
        same operations as numpy's elementwise form, so the same bits, at a fraction of the
        cost of a ufunc call on three numbers. The matrix products stay numpy's (its BLAS
        kernels fuse multiply-adds, which float arithmetic cannot reproduce).
        """
        gyro = finite_array(gyro_codes, "gyro_codes", (3,)).tolist()
        accel = finite_array(accel_codes, "accel_codes", (3,)).tolist()
        step = positive(dt, "dt")
        cal = self.cal
        q = self._accel_filter._update(
            _specific_force(accel, cal.accel_zero_codes, cal.accel_gains)
        )
        rate = _gyro_rates(gyro, cal.gyro_zero_codes, cal.gyro_gain_pos, cal.gyro_gain_neg)
        if self.cfg.bias_compensation:
            rate = [r - b for r, b in zip(rate, self._state.static_bias.tolist(), strict=True)]
        full_scale = self._full_scale
        saturated = np.array(
            [
                c <= 0.0 or c >= full_scale or abs(r) > limit
                for c, r, limit in zip(gyro, rate, self._omega_max_list, strict=True)
            ]
        )
        if self.cfg.cross_axis_correction:
            rate = list(_correct_cross_axis(rate, self._k_alpha_list))
        return self._step(rate, q, step, heading, saturated)

    def update_rates(
        self,
        omega: ArrayLike,
        specific_force: ArrayLike,
        dt: float,
        heading: float | None = None,
    ) -> AttitudeEstimate:
        """One tick from processed body rate ω (rad/s) and specific force q (m/s^2): I7-I9.

        No I1 filter, bias or cross-axis correction is applied here; ``rate_saturated``
        flags ``|ω| > ω_max``.
        """
        rate = finite_array(omega, "omega", (3,))
        q = finite_array(specific_force, "specific_force", (3,))
        step = positive(dt, "dt")
        saturated = rates_out_of_range(rate, self._omega_max)
        return self._step(rate.tolist(), q.tolist(), step, heading, saturated)

    def _step(
        self,
        omega: list[float],
        q: list[float],
        dt: float,
        heading: float | None,
        saturated: NDArray[np.bool_],
    ) -> AttitudeEstimate:
        state = self._state
        bias_x, bias_y, bias_z = state.online_bias.tolist()
        rate = (omega[0] - bias_x, omega[1] - bias_y, omega[2] - bias_z)
        # I7: exact rotation for the rate held over the tick.
        increment = exp_so3((rate[0] * dt, rate[1] * dt, rate[2] * dt))
        rotation = state.rotation @ increment
        # I8 average: carry q̄ with the body (so R_n q̄ stays a world-frame average), then
        # first-order low-pass with time constant vertical_window_s.
        carried = (increment.T @ state.averaged_specific_force).tolist()
        blend = 1.0 - math.exp(-dt / self.cfg.vertical_window_s)
        state.averaged_specific_force[...] = [
            b + blend * (a - b) for a, b in zip(q, carried, strict=True)
        ]
        if self.cfg.vertical_correction:
            rotation = self._correct_vertical(rotation, dt)
        if heading is not None:
            rotation = self._correct_heading(rotation, float(heading), dt)
        state.rotation[...] = _renormalise(rotation)
        return AttitudeEstimate(
            rotation=state.rotation.copy(),
            omega=np.array(rate),
            specific_force=np.array(q),
            rate_saturated=np.asarray(saturated, dtype=bool),
            bias=self.bias,
        )

    def _correct_vertical(self, rotation: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        q_bar = self._state.averaged_specific_force
        # = np.linalg.norm(q_bar), which for a float vector is sqrt(q_bar.dot(q_bar))
        norm = math.sqrt(q_bar.dot(q_bar))
        if norm < 1e-6:  # free fall: no vertical to correct on
            return rotation
        up_x, up_y, _ = (rotation @ q_bar).tolist()
        implied_x, implied_y = up_x / norm, up_y / norm  # the vertical R_n implies, u
        # e = u × e_z = (u_y, −u_x, 0)
        gain = min(self.cfg.vertical_gain * dt, 1.0)
        turn = exp_so3((gain * implied_y, gain * -implied_x, gain * 0.0))
        rotation = turn @ rotation
        if self.cfg.online_bias_gain > 0.0:
            error_world = np.array([implied_y, -implied_x, 0.0])
            error_body = rotation.T @ error_world
            limit = self.cfg.online_bias_limit
            bias = self._state.online_bias
            bias[...] = np.clip(bias - self.cfg.online_bias_gain * dt * error_body, -limit, limit)
        return rotation

    def _correct_heading(
        self, rotation: NDArray[np.float64], heading: float, dt: float
    ) -> NDArray[np.float64]:
        if not math.isfinite(heading):
            raise ValueError(f"heading must be finite, got {heading!r}")
        error = _wrap_angle(heading - heading_of(rotation))
        return rot_z(min(self.cfg.heading_gain * dt, 1.0) * error) @ rotation
