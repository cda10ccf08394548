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

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from correction.lmn import _cross3, _displacement, _rotation, compliance_of
from estimation.checks import finite_array, positive
from estimation.config import Config

_IDENTITY = np.eye(3)
_COEFFICIENT_SLACK = 1e-6


class AttitudeStabiliserConfig(Config):
    """Gains and limits of :class:`AttitudeStabiliser` (project's choices, see YAML)."""

    enabled: bool = Field(default=True, description="S1-S2 act in paper/hybrid mode")
    kp: float = Field(default=100.0, ge=0.0, description="moment per tilt error (N·m/rad)")
    kd: float = Field(default=10.0, ge=0.0, description="moment per tilt rate (N·m·s/rad)")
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
    return _tilt(r_n[:, 2], r_p[:, 2])


def _tilt(up_estimated: NDArray[np.float64], up_planned: NDArray[np.float64]) -> NDArray:
    axis = _cross3(up_planned, up_estimated)
    sine = float(np.linalg.norm(axis))
    angle = float(np.arctan2(sine, float(up_planned @ up_estimated)))
    error = axis * (angle / sine) if sine > 1e-12 else np.zeros(3)
    error[2] = 0.0
    return error


class AttitudeStabiliser:
    """PD on the torso tilt → support-foot rotations (S1–S2); see the module docstring."""

    def __init__(self, cfg: AttitudeStabiliserConfig, stiffness: ArrayLike) -> None:
        self.cfg = cfg
        self._compliance = compliance_of(stiffness, "stiffness")
        self.reset()

    def reset(self) -> None:
        """Forget the previous error (finite-difference rate) and outputs (rate limit)."""
        self._previous_error: NDArray[np.float64] | None = None
        self._previous = {"left": np.zeros(6), "right": np.zeros(6)}
        self.last_moment = np.zeros(3)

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
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One tick: (dS_left, dS_right), world-frame 6-vectors, rotation part only.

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
        """
        dt = positive(dt, "dt")
        r_n = _rotation(R_n, "R_n")
        r_p = _rotation(R_planned, "R_planned")
        shares = {"left": float(k_left), "right": float(k_right)}
        for side, share in shares.items():
            if not np.isfinite(share) or not 0.0 <= share <= 1.0:
                raise ValueError(f"k_{side} must lie in [0, 1], got {share!r}")
        if shares["left"] + shares["right"] > 1.0 + _COEFFICIENT_SLACK:
            raise ValueError("k_left + k_right must not exceed 1")
        feet = {
            "left": _IDENTITY if R_left is None else _rotation(R_left, "R_left"),
            "right": _IDENTITY if R_right is None else _rotation(R_right, "R_right"),
        }

        error = _tilt(r_n[:, 2], r_p[:, 2])
        if omega is not None:
            rate = r_n @ finite_array(omega, "omega", (3,))
            rate[2] = 0.0
        elif self._previous_error is not None:
            rate = (error - self._previous_error) / dt
        else:
            rate = np.zeros(3)
        self._previous_error = error

        cfg = self.cfg
        moment = -(cfg.kp * error + cfg.kd * rate)
        norm = float(np.linalg.norm(moment))
        if norm > cfg.max_moment:
            moment *= cfg.max_moment / norm
        self.last_moment = moment

        out = {}
        max_step = cfg.max_rate * dt
        for side, share in shares.items():
            excess = np.concatenate([np.zeros(3), -share * moment])  # S2: wanted +τ = excess −τ
            target = _displacement(excess, _IDENTITY, feet[side], self._compliance)
            target[:3] = 0.0
            target[5] = 0.0
            target = np.clip(target, -cfg.max_rotation, cfg.max_rotation)
            previous = self._previous[side]
            limited = previous + np.clip(target - previous, -max_step, max_step)
            self._previous[side] = limited
            out[side] = limited.copy()
        return out["left"], out["right"]
