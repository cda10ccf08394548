"""Torso attitude stabiliser through the support-foot moment, SPEC S1–S2.

S1: the main loop is closed on the attitude system's R_n, and the torso attitude is best
steered by the moment on the support foot(s). S2: with position servos and a compliant
foot, a wanted foot moment becomes an extra support-foot rotation through the foot
stiffness, the same law as D9. The paper gives no law for the wanted moment; this module's
law (project's design) is a PD on the tilt error:

1. Tilt error ``e`` (rad, world frame, horizontal): the rotation vector turning the planned
   torso up-axis ``R_planned e_z`` onto the estimated one ``R_n e_z``, with its vertical
   component dropped. Heading differences leave both up-axes unchanged, so heading is
   untouched. A torso pitched forward (its top towards +x) gives ``e_y > 0``.
2. Tilt rate ``ė``: the horizontal part of the world body rate ``R_n ω`` (ω is the body-frame
   rate of I7; the planned torso rate is taken as zero), or, without ω, the finite
   difference of e.
3. Wanted extra ground moment on the robot's feet ``τ = −(k_p e + k_d ė)``, saturated in norm
   at ``max_moment``. Forward pitch ⇒ ``τ_y < 0`` ⇒ the centre of pressure moves forward
   (a vertical force F at x gives M_y = −x F), which pushes the torso back.
4. Shared by the loading coefficients (D2): foot j gets ``τ_j = k_j τ``.
5. S2 through the stiffness, D9's law and sign: the wanted change ``+τ_j`` is an excess
   ``−τ_j`` to remove, so ``ΔS_j = R_j C⁻¹ R_jᵀ (0; −τ_j)``; only the rotation part is kept,
   its world-vertical component zeroed (heading untouched). Forward pitch ⇒ ``Δβ > 0``:
   the foot turns toe-down, pressing the toe, which moves the CoP forward (consistent).
6. Each component limited to ``max_rotation``; the change per tick to ``max_rate · dt``.

Units: k_p N·m/rad, k_d N·m·s/rad, max_moment N·m, max_rotation rad, max_rate rad/s.
The output is a foot rotation to add to the planned foot pose, like D9's ΔS; it is static
(position servo + compliance turns it directly into the moment), so it is *not* passed
through the integrator of :mod:`correction.time_law`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from correction.lmn import _Compliance, _rotation, _yield, compliance_of
from estimation.checks import finite_array, positive
from estimation.config import Config

_IDENTITY = np.eye(3)
_COEFFICIENT_SLACK = 1e-6


class AttitudeStabiliserConfig(Config):
    """Gains and limits of :class:`AttitudeStabiliser` (project's choices, see YAML)."""

    enabled: bool = Field(default=True, description="S1-S2 act in paper/hybrid mode")
    kp: float = Field(default=397.0, ge=0.0, description="moment per tilt error (N·m/rad); tuned")
    kd: float = Field(default=37.9, ge=0.0, description="moment per tilt rate (N·m·s/rad); tuned")
    max_moment: float = Field(default=40.0, gt=0.0, description="norm limit on τ (N·m)")
    max_rotation: float = Field(default=0.1, gt=0.0, description="per component (rad)")
    max_rate: float = Field(default=1.0, gt=0.0, description="per component (rad/s)")


def tilt_error(R_n: ArrayLike, R_planned: ArrayLike) -> NDArray[np.float64]:
    """Horizontal world-frame rotation vector turning the planned torso up-axis onto R_n's.

    It depends only on the two up-axes ``R[:, 2]``, so a turn of the torso about its own
    up-axis (a heading difference of an upright torso) gives no error; the vertical
    component of the vector is dropped as well.
    """
    r_n = _rotation(R_n, "R_n")
    r_p = _rotation(R_planned, "R_planned")
    return np.array(_tilt(r_n[:, 2].tolist(), r_p[:, 2].tolist()))


def _tilt(up_estimated: Sequence[float], up_planned: Sequence[float]) -> list[float]:
    """:func:`tilt_error` from the two up-axes, on Python floats."""
    ex, ey, ez = up_estimated
    px, py, pz = up_planned
    ax, ay, az = py * ez - pz * ey, pz * ex - px * ez, px * ey - py * ex  # planned x estimated
    sine = math.sqrt(ax * ax + ay * ay + az * az)
    if not sine > 1e-12:
        return [0.0, 0.0, 0.0]
    scale = math.atan2(sine, px * ex + py * ey + pz * ez) / sine
    return [ax * scale, ay * scale, 0.0]


@dataclass(eq=False)
class StabiliserState:
    """Everything :meth:`AttitudeStabiliser.update` reads or changes besides its settings.

    A stabiliser's :attr:`AttitudeStabiliser.state` is its live state, not a copy: the same
    C-contiguous float64 arrays for the stabiliser's lifetime, written in place by every tick
    (and by a compiled copy of the tick, ``envs/kernels/``, which may advance them
    instead). :meth:`copy` is a snapshot, and :meth:`AttitudeStabiliser.restore` puts one
    back.

    Attributes
    ----------
    previous_error
        (3,) last tick's tilt error (the finite-difference rate without ω); NaN before the
        first tick.
    previous
        (2, 6) last tick's output per foot [left, right] (the rate limit's start).
    last_moment
        (3,) the last wanted moment τ (N·m), after its norm limit.
    """

    previous_error: NDArray[np.float64]
    previous: NDArray[np.float64]
    last_moment: NDArray[np.float64]

    def copy(self) -> StabiliserState:
        """A snapshot (new arrays)."""
        return StabiliserState(
            self.previous_error.copy(), self.previous.copy(), self.last_moment.copy()
        )


class AttitudeStabiliser:
    """PD on the torso tilt → support-foot rotations (S1–S2); see the module docstring.

    The tick state is :attr:`state` (:class:`StabiliserState`); the inverse stiffness S2
    uses is :attr:`compliance`.
    """

    def __init__(self, cfg: AttitudeStabiliserConfig, stiffness: ArrayLike) -> None:
        self.cfg = cfg
        self._compliance = compliance_of(stiffness, "stiffness")
        self._c = _Compliance(self._compliance)
        self._state = StabiliserState(np.full(3, np.nan), np.zeros((2, 6)), np.zeros(3))
        self.reset()

    @property
    def state(self) -> StabiliserState:
        """The live tick state (:class:`StabiliserState`: written in place by every tick)."""
        return self._state

    @property
    def compliance(self) -> NDArray[np.float64]:
        """C⁻¹ (6, 6) of the foot stiffness, foot frame (a copy)."""
        return self._compliance.copy()

    @property
    def last_moment(self) -> NDArray[np.float64]:
        """The last wanted moment τ (N·m), after its norm limit (a copy)."""
        return self._state.last_moment.copy()

    def restore(self, state: StabiliserState) -> None:
        """Set the tick state to a snapshot (``state.copy()``).

        Raises
        ------
        ValueError
            If an array has another shape, or ``previous`` or ``last_moment`` a non-finite
            value (``previous_error`` may be all NaN: no previous tick).
        """
        error = np.asarray(state.previous_error, dtype=np.float64)
        if error.shape != (3,):
            raise ValueError(f"previous_error must have shape (3,), got {error.shape}")
        own = self._state
        own.previous[...] = finite_array(state.previous, "previous", (2, 6))
        own.last_moment[...] = finite_array(state.last_moment, "last_moment", (3,))
        own.previous_error[...] = error

    def reset(self) -> None:
        """Forget the previous error (finite-difference rate) and outputs (rate limit)."""
        self._state.previous_error[:] = np.nan
        self._state.previous[:] = 0.0
        self._state.last_moment[:] = 0.0

    def update(
        self,
        R_n: ArrayLike,
        R_planned: ArrayLike,
        omega: ArrayLike | None,
        k_left: float,
        k_right: float,
        dt: float,
        *,
        R_left: ArrayLike | None = None,
        R_right: ArrayLike | None = None,
        checked: bool = True,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One tick: (dS_left, dS_right), world-frame 6-vectors, rotation part only.

        S1 as :func:`tilt_error` states it, S2 by D9's yield, on Python floats
        (``tests/test_attitude_stabiliser.py`` and ``tests/test_fast_paths.py`` bind them).

        Parameters
        ----------
        R_n
            (3, 3) estimated torso orientation (world <- torso), I7–I8.
        R_planned
            (3, 3) planned torso orientation.
        omega
            (3,) estimated body-frame rate (rad/s), or ``None`` to difference the error.
        k_left, k_right
            Share of the moment per foot in [0, 1], sum ≤ 1: D2's k_o/k_n mapped to the
            sides in double support, (1, 0) or (0, 1) in single support, (0, 0) in flight.
        dt
            Tick length (s).
        R_left, R_right
            (3, 3) foot orientations (world <- foot), the stiffness frames; identity if
            omitted (flat feet aligned with the world).
        checked
            ``False`` skips the validation of the arguments: for the control loop's own
            arrays (``envs/correction_stage.py``: proper rotations, a finite ω, D2's shares),
            where the checks cost a tenth of the readable tick.
        """
        if checked:
            dt = positive(dt, "dt")
            rotations = [_rotation(R_n, "R_n"), _rotation(R_planned, "R_planned")]
            shares = {"left": float(k_left), "right": float(k_right)}
            for side, share in shares.items():
                if not np.isfinite(share) or not 0.0 <= share <= 1.0:
                    raise ValueError(f"k_{side} must lie in [0, 1], got {share!r}")
            if shares["left"] + shares["right"] > 1.0 + _COEFFICIENT_SLACK:
                raise ValueError("k_left + k_right must not exceed 1")
            k_left, k_right = shares["left"], shares["right"]
            rotations += [
                _IDENTITY if rotation is None else _rotation(rotation, name)
                for rotation, name in ((R_left, "R_left"), (R_right, "R_right"))
            ]
            body_rate = None if omega is None else finite_array(omega, "omega", (3,)).tolist()
        else:
            rotations = [
                np.asarray(rotation, dtype=np.float64)
                for rotation in (
                    R_n,
                    R_planned,
                    _IDENTITY if R_left is None else R_left,
                    _IDENTITY if R_right is None else R_right,
                )
            ]
            body_rate = None if omega is None else np.asarray(omega, dtype=np.float64).tolist()
        r_n, r_p, r_left, r_right = (rotation.ravel().tolist() for rotation in rotations)
        state = self._state
        error = _tilt((r_n[2], r_n[5], r_n[8]), (r_p[2], r_p[5], r_p[8]))
        if body_rate is not None:
            wx, wy, wz = body_rate
            rate = [
                r_n[0] * wx + r_n[1] * wy + r_n[2] * wz,
                r_n[3] * wx + r_n[4] * wy + r_n[5] * wz,
                0.0,
            ]
        else:
            previous_error = state.previous_error.tolist()
            if math.isnan(previous_error[0]):  # no previous tick
                rate = [0.0, 0.0, 0.0]
            else:
                rate = [(e - p) / dt for e, p in zip(error, previous_error, strict=True)]
        state.previous_error[:] = error

        cfg = self.cfg
        kp, kd = cfg.kp, cfg.kd
        moment = [-(kp * e + kd * r) for e, r in zip(error, rate, strict=True)]
        norm = math.sqrt(moment[0] ** 2 + moment[1] ** 2 + moment[2] ** 2)
        if norm > cfg.max_moment:
            scale = cfg.max_moment / norm
            moment = [m * scale for m in moment]
        state.last_moment[:] = moment

        out = []
        max_step, max_rotation = cfg.max_rate * dt, cfg.max_rotation
        previous_outputs = state.previous.tolist()
        for j, (share, rotation) in enumerate(((k_left, r_left), (k_right, r_right))):
            # S2: wanted +τ = excess −τ; only the rotation part is kept, its world z zeroed
            excess = (0.0, 0.0, 0.0, -share * moment[0], -share * moment[1], -share * moment[2])
            target = _yield(excess, rotation, self._c)
            previous = previous_outputs[j]
            limited = [0.0] * 6
            for i in (3, 4):
                goal = min(max(target[i], -max_rotation), max_rotation)
                limited[i] = previous[i] + min(max(goal - previous[i], -max_step), max_step)
            state.previous[j] = limited
            out.append(limited)
        return np.array(out[0]), np.array(out[1])
