"""The field's analytic alternative: Kajita et al. 2010 foot damping + force difference control.

As implemented in hrpsys-base ``rtc/Stabilizer`` (github.com/fkanehiro/hrpsys-base), restated
here:

* **Foot damping control** (Kajita 2010, eq. 14), per foot, about the foot x and y axes:
  ``θ̇ = (τ_d − τ)/D − θ/T``, ``|θ| ≤ θ_max``; τ is the measured ground-on-foot moment
  about the sole centre in the foot frame, τ_d the wanted one. hrpsys turns the foot by
  **−θ** ("desire torque and delta rpy is in inverse direction" in its source), so in this
  project's convention (ΔS added to the planned pose, foot yields along the excess; see
  :mod:`correction.lmn`) the output rotation is ``Δθ_foot = (−θ_x, −θ_y, 0)``, expressed in
  the world frame as ``R_foot Δθ_foot``. Check: an excess +M_x (+y edge pressed harder)
  makes θ_x fall, Δα = −θ_x rise, which lifts the +y edge.
* **Foot force difference control** (eq. 18), in double support only:
  ``ż = (ΔF_d − ΔF)/D_z − z/T_z``, ``|z| ≤ z_max``, with ``ΔF = F_z,left − F_z,right`` the
  measured normal forces (world vertical, so a tilted sole does not mix frames, the known
  pitfall of lipm_walking_controller) and ``ΔF_d`` the same difference of the planned forces.
  Applied as in hrpsys: the left foot moves by ``−z/2`` and the right by ``+z/2`` (world z).
  Check: left overloaded ⇒ ΔF > ΔF_d ⇒ z falls ⇒ the left foot rises, the right sinks.
* Outside contact (damping) or double support (force difference) only the leak acts, so
  the correction returns to zero with T. Explicit Euler, as hrpsys: the steady state is
  exactly ``θ = T (τ_d − τ)/D``.

The wanted moments τ_d default to zero (the "plain" version: the CoP wanted at the sole
centre, i.e. the ankle); :func:`wanted_moment_from_cop` gives τ_d from a planned centre of
pressure in the foot, as Kajita's distributed ZMP does.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, PositiveFloat

from correction.lmn import _rotation
from estimation.checks import finite_array, positive
from estimation.config import Config

_IDENTITY = np.eye(3)


class KajitaConfig(Config):
    """Gains of :class:`KajitaStabiliser`: hrpsys' structure, gains tuned for this robot by
    the comparison's fair-baseline rule (``configs/corrector.yaml``; hrpsys: D 100, T 1.5 s,
    D_z 3500-35000, T_z 1.5 s)."""

    rot_damping: tuple[PositiveFloat, PositiveFloat] = Field(
        default=(146.0, 146.0), description="D about foot x, y (N·m·s/rad)"
    )
    rot_time_constant: float = Field(default=0.79, gt=0.0, description="T (s)")
    rot_limit: float = Field(default=np.deg2rad(10.0), gt=0.0, description="|θ| max (rad)")
    pos_damping: float = Field(default=9800.0, gt=0.0, description="D_z (N·s/m)")
    pos_time_constant: float = Field(default=0.39, gt=0.0, description="T_z (s)")
    pos_limit: float = Field(default=0.025, gt=0.0, description="|z| max (m)")


def wanted_moment_from_cop(cop_in_foot: ArrayLike, normal_force: float) -> NDArray[np.float64]:
    """τ_d (2,) about the sole centre for a planned CoP ``(x, y)`` in the foot frame.

    A vertical force F at (x, y, 0) has moment ``r × F = (y F, −x F, 0)``.
    """
    cop = finite_array(cop_in_foot, "cop_in_foot", (2,))
    force = float(normal_force)
    if not np.isfinite(force):
        raise ValueError(f"normal_force must be finite, got {normal_force!r}")
    return np.array([cop[1] * force, -cop[0] * force])


class KajitaStabiliser:
    """Foot damping (per foot) and foot force difference control; see module docstring."""

    def __init__(self, cfg: KajitaConfig) -> None:
        self.cfg = cfg
        self._damping = np.array(cfg.rot_damping, dtype=np.float64)
        self.reset()

    def reset(self) -> None:
        """θ = 0 for both feet, z = 0."""
        self.theta = {"left": np.zeros(2), "right": np.zeros(2)}
        self.z = 0.0

    def update(
        self,
        w_left: ArrayLike,
        w_right: ArrayLike,
        fz_left_planned: float,
        fz_right_planned: float,
        contact_left: bool,
        contact_right: bool,
        dt: float,
        *,
        R_left: ArrayLike | None = None,
        R_right: ArrayLike | None = None,
        tau_d_left: ArrayLike | None = None,
        tau_d_right: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One tick: (dS_left, dS_right), world-frame (Δx, Δy, Δz, Δα, Δβ, Δγ) as in D9.

        Parameters
        ----------
        w_left, w_right
            (6,) measured ground-on-foot wrenches about each sole centre, foot frame.
        fz_left_planned, fz_right_planned
            Planned normal forces (N), for ΔF_d.
        contact_left, contact_right
            Each foot in contact; both ⇒ double support (force difference control).
        dt
            Tick length (s).
        R_left, R_right
            (3, 3) foot orientations (world <- foot); identity if omitted.
        tau_d_left, tau_d_right
            (2,) wanted moments about foot x, y (N·m); zero if omitted.
        """
        dt = positive(dt, "dt")
        cfg = self.cfg
        wrenches = {
            "left": finite_array(w_left, "w_left", (6,)),
            "right": finite_array(w_right, "w_right", (6,)),
        }
        feet = {
            "left": _IDENTITY if R_left is None else _rotation(R_left, "R_left"),
            "right": _IDENTITY if R_right is None else _rotation(R_right, "R_right"),
        }
        wanted = {
            "left": np.zeros(2)
            if tau_d_left is None
            else finite_array(tau_d_left, "tau_d_left", (2,)),
            "right": np.zeros(2)
            if tau_d_right is None
            else finite_array(tau_d_right, "tau_d_right", (2,)),
        }
        contact = {"left": bool(contact_left), "right": bool(contact_right)}
        planned = {}
        for side, value in (("left", fz_left_planned), ("right", fz_right_planned)):
            planned[side] = float(value)
            if not np.isfinite(planned[side]):
                raise ValueError(f"fz_{side}_planned must be finite, got {value!r}")

        out = {}
        for side in ("left", "right"):
            theta = self.theta[side]
            drive = (wanted[side] - wrenches[side][3:5]) / self._damping if contact[side] else 0.0
            theta = theta + dt * (drive - theta / cfg.rot_time_constant)
            theta = np.clip(theta, -cfg.rot_limit, cfg.rot_limit)
            self.theta[side] = theta
            ds = np.zeros(6)
            ds[3:] = feet[side] @ np.array([-theta[0], -theta[1], 0.0])  # hrpsys turns by −θ
            out[side] = ds

        if contact["left"] and contact["right"]:
            fz = {side: float((feet[side] @ wrenches[side][:3])[2]) for side in feet}
            measured = fz["left"] - fz["right"]
            reference = planned["left"] - planned["right"]
            z_drive = (reference - measured) / cfg.pos_damping
        else:
            z_drive = 0.0
        self.z = float(
            np.clip(
                self.z + dt * (z_drive - self.z / cfg.pos_time_constant),
                -cfg.pos_limit,
                cfg.pos_limit,
            )
        )
        out["left"][2] = -0.5 * self.z
        out["right"][2] = 0.5 * self.z
        return out["left"], out["right"]
