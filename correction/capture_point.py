"""An analytic stepper: the next touchdown moved by the divergent component of motion.

Not in the paper (whose controller walks a fixed plan): the baseline a step channel is
measured against (README, "The step channel"). On the linear inverted pendulum of height
``z_c`` (the plan's own model, ``envs/gait.py``), the divergent component of motion (DCM,
the instantaneous capture point; Pratt et al. 2006, Englsberger et al. 2015) is

    ξ = c + ċ / ω,   ω = √(g / z_c),

and with the centre of pressure held at the stance foot ``p`` it diverges as
``ξ̇ = ω (ξ − p)``. A deviation ``e = ξ − ξ_plan`` of the robot's DCM from the plan's, both
relative to the stance sole, therefore grows to ``e · exp(ω T)`` by the touchdown ``T``
from now; landing the swing foot that much further along puts the next stance where the
plan's DCM would have it relative to its foot, so the walk continues from there (Khadiv et
al. 2016/2020 solve this with timing as a QP; here the placement alone, in closed form):

    Δp = gain · dead(e) · exp(ω T),

``dead`` a deadband per axis on the DCM error (the estimate's error on an undisturbed walk
must not step: about a centimetre sideways, and up to 3-4 cm forward in mid-swing, where
the torso's pitch sway, seen through R_n as if the whole robot turned with it, is not the
CoM's),
clipped by the step channel's bounds (``envs/stepping.py``). Only in single support: in
double support the DCM has no single stance to diverge about, and the shift is zero (the
coming step as it stands: an adjustment already moved every later step with it).

Inputs are the estimators' outputs (``envs/com_state.py``: the CoM relative to the stance
sole from R_n and the leg kinematics at the commanded joints) and the plan, never simulator
truth. The velocity error is the backward difference of the position error (robot minus plan),
low-passed by a first-order filter of ``velocity_time_constant``: filtering the error, not
the velocity, leaves the plan's own motion without the filter's lag. A support change
re-bases the difference, so the jump of the stance foot is not a velocity.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from estimation.config import Config

FloatArray = NDArray[np.float64]


class StepperConfig(Config):
    """The capture-point stepper's settings (``configs/corrector.yaml``, section ``stepper``)."""

    gain: float = Field(default=1.0, ge=0.0, le=5.0, description="of the predicted DCM error")
    deadband_x: float = Field(default=0.04, ge=0.0, description="m, of the DCM error forward")
    deadband_y: float = Field(default=0.015, ge=0.0, description="m, of the DCM error sideways")
    velocity_time_constant: float = Field(
        default=0.03, gt=0.0, description="s, low-pass of the CoM velocity estimate"
    )
    lateral_only: bool = Field(
        default=False, description="move the touchdown sideways only (forward as planned)"
    )


class CapturePointStepper:
    """The step shift ``(Δx, Δy)`` of the next touchdown from the DCM error (module doc)."""

    def __init__(self, cfg: StepperConfig) -> None:
        self.cfg = cfg
        self.reset()

    def reset(self) -> None:
        self._previous: FloatArray | None = None
        self._stance = -1
        self._velocity = np.zeros(2)  # of the position error
        self.shift = np.zeros(2)
        self.dcm_error = np.zeros(2)

    def update(
        self,
        *,
        stance: int,
        single_support: bool,
        com_from_stance: FloatArray,
        planned_com_from_stance: FloatArray,
        time_to_touchdown: float,
        omega: float,
        dt: float,
    ) -> FloatArray:
        """This tick's shift (2,), m, from the CoM (2,) relative to sole ``stance`` as
        estimated and the plan's (2,), ``time_to_touchdown`` s and the
        pendulum's ``omega`` 1/s; zero in double support (module docstring)."""
        position = np.asarray(com_from_stance, dtype=np.float64)[:2]
        planned = np.asarray(planned_com_from_stance, dtype=np.float64)[:2]
        deviation = position - planned
        if self._previous is not None and stance == self._stance:
            rate = (deviation - self._previous) / dt
            alpha = dt / (self.cfg.velocity_time_constant + dt)
            self._velocity = self._velocity + alpha * (rate - self._velocity)
        self._previous, self._stance = deviation, stance
        # the estimate is kept in double support too (an observation of it, envs/
        # observations.py's step_state); the law acts in single support only
        error = deviation + self._velocity / omega
        self.dcm_error = error
        if not single_support or not math.isfinite(time_to_touchdown):
            self.shift = np.zeros(2)
            return self.shift
        band = np.array([self.cfg.deadband_x, self.cfg.deadband_y])
        beyond = np.sign(error) * np.maximum(np.abs(error) - band, 0.0)
        shift = self.cfg.gain * beyond * math.exp(omega * max(time_to_touchdown, 0.0))
        if self.cfg.lateral_only:
            shift[0] = 0.0
        self.shift = shift
        return shift
