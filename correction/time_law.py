"""How a static correction ΔS (SPEC D9, S2) is applied over time: a leaky, limited integrator.

The paper gives only the static relation ΔS = C⁻¹ ΔF (D9). This module is the project's
time law (D9 says it "must be stated and measured"):

``dS/dt = gain · ΔS_target − S / T_leak``   while the foot is in double support,
``dS/dt = − S / T_release``                  otherwise ("decay"; or S = 0 at once, "reset"),

each step limited per component in rate (m/s, rad/s) and then in magnitude (m, rad).

Why an integrator and not a low-pass towards the target: the target is computed from the
wrench measured *with the correction already applied*. Once S has removed the excess, the
measured excess and hence the target drop to zero; a low-pass towards the target would then
undo the correction and the foot would oscillate about half-way. Integrating makes S the
accumulated correction and the target its error signal. In the static loop where the
target is ``ΔS₀ − S`` (a foot on its own spring), the closed loop is first order with time
constant ``1/(gain + 1/T_leak)`` and settles at ``S = ΔS₀ · gain·T_leak/(1 + gain·T_leak)``:
the leak costs a residual fraction ``1/(1 + gain·T_leak)`` of the excess (6 % with the
defaults) and buys a bounded correction that drifts back to the planned pose, so estimator
bias or a lasting disturbance cannot wind the feet up (hrpsys uses the same leak, T = 1.5 s).

When the foot lifts off, the double-support wrench relations stop holding (the target is
undefined), so the input is cut and the correction decays with ``T_release`` under the rate
limit: the swing foot returns to its planned trajectory without a jump of the foot pose,
and the new support foot is not shoved. ``reset`` mode zeroes at once instead.

Discretisation: exact zero-order hold of the linear part over one tick (the target is held
constant during the tick), so the step response equals the continuous one; the limits are
applied after it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from estimation.checks import finite_array, positive
from estimation.config import Config


class TimeLawConfig(Config):
    """Gains and limits of :class:`CorrectionIntegrator` (project's choices, see YAML)."""

    gain: float = Field(
        default=13.8, gt=0.0, description="integrator gain (1/s); tuned (corrector.yaml)"
    )
    leak_time: float = Field(
        default=1.09, gt=0.0, description="T_leak in double support (s); tuned"
    )
    release_time: float = Field(
        default=0.2, gt=0.0, description="decay time constant outside double support (s)"
    )
    inactive: Literal["decay", "reset"] = Field(
        default="decay", description="what happens outside double support"
    )
    max_displacement: float = Field(default=0.01, gt=0.0, description="per component (m)")
    max_rotation: float = Field(default=0.1, gt=0.0, description="per component (rad)")
    max_rate: float = Field(default=0.05, gt=0.0, description="per component (m/s)")
    max_angular_rate: float = Field(default=0.5, gt=0.0, description="per component (rad/s)")


class CorrectionIntegrator:
    """One foot's correction S (6,) under the time law of the module docstring.

    Parameters
    ----------
    cfg
        The time law.
    out
        The (6,) float64 array S lives in, written in place by every step (e.g. an array of
        a corrector's public state, ``LmnCorrector.state``); a new one if omitted. It must
        own its data (not be a view: a copy of the integrator, ``copy.deepcopy`` or a pickle,
        would no longer share it with the array it views).
    """

    def __init__(self, cfg: TimeLawConfig, out: NDArray[np.float64] | None = None) -> None:
        self.cfg = cfg
        self._limit = (cfg.max_displacement,) * 3 + (cfg.max_rotation,) * 3
        self._rate = (cfg.max_rate,) * 3 + (cfg.max_angular_rate,) * 3
        if out is None:
            out = np.zeros(6)
        if out.shape != (6,) or out.dtype != np.float64 or out.base is not None:
            raise ValueError(
                f"out must be a (6,) float64 array owning its data, got {out.shape} {out.dtype}"
            )
        self._state = out
        self._state[:] = 0.0
        # (dt, exp(-dt/T_leak), gain T_leak (1 - exp(-dt/T_leak)), exp(-dt/T_release))
        self._factors = (math.nan, 0.0, 0.0, 0.0)

    @property
    def state(self) -> NDArray[np.float64]:
        """Current correction S (a copy)."""
        return self._state.copy()

    def reset(self) -> None:
        """S = 0."""
        self._state[:] = 0.0

    def update(self, target: ArrayLike, dt: float, active: bool) -> NDArray[np.float64]:
        """Advance one tick and return the new S (6,), the ΔS to add to the planned pose.

        Parameters
        ----------
        target
            (6,) static correction of this tick (D9 or S2), world frame; ignored when
            ``active`` is false.
        dt
            Tick length (s), > 0.
        active
            The foot is in double support (the target is valid).
        """
        dt = positive(dt, "dt")
        goal = finite_array(target, "target", (6,)).tolist() if active else None
        return np.array(self._advance(goal, dt))

    def _advance(self, goal: Sequence[float] | None, dt: float) -> list[float]:
        """:meth:`update` on Python floats (``goal`` None: inactive), without validating."""
        cfg = self.cfg
        if goal is None and cfg.inactive == "reset":
            self._state[:] = 0.0
            return [0.0] * 6
        factors = self._factors
        if factors[0] != dt:
            decay = math.exp(-dt / cfg.leak_time)
            factors = (
                dt,
                decay,
                cfg.gain * cfg.leak_time * (1.0 - decay),
                math.exp(-dt / cfg.release_time),
            )
            self._factors = factors
        state = self._state.tolist()
        if goal is not None:
            decay, drive = factors[1], factors[2]
            unlimited = [decay * x + drive * g for x, g in zip(state, goal, strict=True)]
        else:
            release = factors[3]
            unlimited = [release * x for x in state]
        new = []
        for x, u, rate, limit in zip(state, unlimited, self._rate, self._limit, strict=True):
            max_step = rate * dt
            step = min(max(u - x, -max_step), max_step)
            new.append(min(max(x + step, -limit), limit))
        self._state[:] = new
        return new
