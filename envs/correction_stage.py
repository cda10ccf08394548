"""The correction stage of a control tick: who fills the foot correction ΔS.

Every mode produces the same thing, a (2, 6) world-frame foot correction
(Δx, Δy, Δz, Δα, Δβ, Δγ) [left, right] that the controller adds to the planned sole poses
before the IK (SPEC D9, S2), and every mode reads the same inputs: this tick's estimates
(``envs/sensing.py``) and the plan's own state. So paper-only, Kajita, learned-only and
hybrid differ only in who fills the correction (README, "How it is built"):

- ``open-loop``: no correction, the programmed motion alone;
- ``paper``: the lmn corrector D1-D9 with its time law, plus the attitude stabiliser S1-S2
  (a foot sensor with a saturated or stuck channel, F5, suspends D1-D9: its correction
  decays instead of following a wrong wrench);
- ``kajita``: foot damping + foot force difference control (Kajita et al. 2010, hrpsys);
- ``learned``: the policy's correction alone, ``scale × action``;
- ``hybrid``: ``paper`` + ``scale × action`` (a residual on top of the analytic ΔS);
- ``paper-step``: ``paper``'s ΔS, and the capture-point stepper
  (``correction/capture_point.py``) moving the next touchdown (``envs/stepping.py``).

A hybrid's base is ``hybrid_base``: ``paper`` (no analytic step: the policy's step action
alone moves a touchdown) or ``paper-step`` (the policy's step action refines the stepper's).
With a zero action a hybrid is its base, bit for bit, whatever action groups it has.
The step and CoM actions (``step_residual``, ``com_residual``) are scaled by the step
channel's bounds (``StepConfig``); the analytic stepper's shift by ``step_shift``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from correction.attitude import AttitudeStabiliser, AttitudeStabiliserConfig
from correction.capture_point import CapturePointStepper, StepperConfig
from correction.kajita import KajitaConfig, KajitaStabiliser, wanted_moment_from_cop
from correction.lmn import CorrectorConfig, FootStiffnessConfig, LmnCorrector, Side
from envs import kernels
from envs.gait import PlanSample
from envs.kernels.correction import paper_correction
from envs.kernels.layouts import CORRECTION
from envs.sensing import Estimates
from envs.sides import SIDES
from envs.stepping import StepConfig
from estimation.checks import finite_array
from estimation.config import Config

FloatArray = NDArray[np.float64]
Mode = Literal["open-loop", "paper", "paper-step", "kajita", "learned", "hybrid"]
MODES: tuple[Mode, ...] = ("open-loop", "paper", "paper-step", "kajita", "learned", "hybrid")
POLICY_MODES: tuple[Mode, ...] = ("learned", "hybrid")


class ResidualConfig(Config):
    """How a policy's action in [-1, 1]^12 becomes a foot correction (learned, hybrid).

    3 mm and 0.015 rad per unit: of the order of the paper's own corrections on the severe
    levels (a few mm, below a degree); a first trial at 1 cm / 0.05 rad per unit put the
    feet off their planned steps and fell more often than paper alone.
    """

    max_translation: float = Field(default=0.003, gt=0.0, description="m per unit action")
    max_rotation: float = Field(default=0.015, gt=0.0, description="rad per unit action")

    @property
    def scale(self) -> FloatArray:
        """(6,) per-component scale: three translations, then three rotations."""
        return np.array([self.max_translation] * 3 + [self.max_rotation] * 3)


class CorrectionConfig(Config):
    """All analytic correctors' settings (configs/corrector.yaml) and the policy residual."""

    foot_stiffness: FootStiffnessConfig = Field(default_factory=FootStiffnessConfig)
    lmn: CorrectorConfig = Field(default_factory=CorrectorConfig)
    attitude: AttitudeStabiliserConfig = Field(default_factory=AttitudeStabiliserConfig)
    kajita: KajitaConfig = Field(default_factory=KajitaConfig)
    residual: ResidualConfig = Field(default_factory=ResidualConfig)
    stepper: StepperConfig = Field(default_factory=StepperConfig)
    step: StepConfig = Field(default_factory=StepConfig)
    hybrid_base: Literal["paper", "paper-step"] = Field(
        default="paper", description="what a hybrid's residual is added to"
    )


def planned_loading(sample: PlanSample) -> tuple[float, float]:
    """(k_left, k_right): each foot's planned share of the normal load, D2's k_o/k_n mapped
    to the sides in double support, (1, 0) or (0, 1) in single support, (0, 0) in flight."""
    # on floats: the sum of two forces and the quotients are the ones numpy takes
    f_left, f_right = np.asarray(sample.normal_force_pred, dtype=np.float64).tolist()
    total = f_left + f_right
    if total <= 0.0:
        return 0.0, 0.0
    return f_left / total, f_right / total


class CorrectionStage:
    """Computes the analytic foot correction of a mode and merges a policy's action into it."""

    def __init__(self, mode: Mode, cfg: CorrectionConfig) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.mode = mode
        self.cfg = cfg
        stiffness = cfg.foot_stiffness.stiffness()
        self._lmn = LmnCorrector(cfg.lmn, stiffness)
        self._attitude = AttitudeStabiliser(cfg.attitude, stiffness)
        self._kajita = KajitaStabiliser(cfg.kajita)
        self._stepper = CapturePointStepper(cfg.stepper)
        self._scale = cfg.residual.scale
        self._step_scale = cfg.step.step_scale
        self.last_analytic = np.zeros((2, 6))
        self._kernel_parameters = self._pack_kernel_parameters()
        self._no_omega = np.zeros(3)

    @property
    def needs_action(self) -> bool:
        return self.mode in POLICY_MODES

    @property
    def uses_paper(self) -> bool:
        return self.mode in ("paper", "paper-step", "hybrid")

    @property
    def has_stepper(self) -> bool:
        """Whether the capture-point stepper moves touchdowns (``paper-step``, or a hybrid
        on that base)."""
        return self.mode == "paper-step" or (
            self.mode == "hybrid" and self.cfg.hybrid_base == "paper-step"
        )

    @property
    def dcm_error(self) -> FloatArray:
        """(2,) m, the capture-point stepper's last estimate of the DCM error (robot minus
        plan, about the stance sole; ``correction.capture_point``), from the estimators."""
        return self._stepper.dcm_error.copy()

    def reset(self) -> None:
        self._stepper.reset()
        self._lmn.reset()
        self._attitude.reset()
        self._kajita.reset()
        self.last_analytic = np.zeros((2, 6))

    def analytic(self, sample: PlanSample, est: Estimates, dt: float) -> FloatArray:
        """This mode's analytic ΔS (2, 6); zeros for open-loop and learned-only."""
        if self.uses_paper:
            out = self._paper(sample, est, dt)
        elif self.mode == "kajita":
            out = self._kajita_correction(sample, est, dt)
        else:
            out = np.zeros((2, 6))
        self.last_analytic = out
        return out

    def combine(self, analytic: FloatArray, action: FloatArray | None) -> FloatArray:
        """The correction to apply: analytic, plus (hybrid) or instead of (learned) the action."""
        if not self.needs_action:
            if action is not None:
                raise ValueError(f"mode {self.mode!r} takes no policy action")
            return analytic
        if action is None:
            raise ValueError(f"mode {self.mode!r} needs a policy action (2, 6) in [-1, 1]")
        residual = np.clip(finite_array(action, "action", (2, 6)), -1.0, 1.0) * self._scale
        return residual if self.mode == "learned" else analytic + residual

    def step_shift(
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
        """The capture-point stepper's (Δx, Δy) m of the next touchdown
        (``correction.capture_point.CapturePointStepper.update``), within the channel's
        bounds."""
        shift = self._stepper.update(
            stance=stance, single_support=single_support, com_from_stance=com_from_stance,
            planned_com_from_stance=planned_com_from_stance,
            time_to_touchdown=time_to_touchdown,
            omega=omega, dt=dt,
        )  # fmt: skip
        return np.clip(shift, -self._step_scale[:2], self._step_scale[:2])

    def step_residual(self, action: FloatArray | None) -> FloatArray:
        """A policy's step action (3,) in [-1, 1] as (Δx m, Δy m, Δt s); zeros for none."""
        if action is None:
            return np.zeros(3)
        if not self.needs_action:
            raise ValueError(f"mode {self.mode!r} takes no policy step action")
        return np.clip(finite_array(action, "step action", (3,)), -1.0, 1.0) * self._step_scale

    def com_residual(self, action: FloatArray | None) -> FloatArray | None:
        """A policy's CoM action (2,) in [-1, 1] as a CoM reference offset (Δx, Δy) m."""
        if action is None:
            return None
        if not self.needs_action:
            raise ValueError(f"mode {self.mode!r} takes no policy CoM action")
        clipped = np.clip(finite_array(action, "com action", (2,)), -1.0, 1.0)
        return clipped * self.cfg.step.max_com_shift

    def _pack_kernel_parameters(self) -> FloatArray:
        """The correctors' settings for ``envs.kernels.correction.paper_correction`` (a
        :data:`~envs.kernels.layouts.CORRECTION` vector, from their public configurations and
        compliances)."""
        lmn, law, att = self.cfg.lmn, self.cfg.lmn.time_law, self.cfg.attitude

        def diagonal(matrix: FloatArray) -> float:
            off = matrix - np.diag(np.diag(matrix))  # correction.lmn._Compliance's shortcut
            return 0.0 if off.any() else 1.0

        lmn_compliance, stabiliser_compliance = self._lmn.compliance, self._attitude.compliance
        return CORRECTION.pack(
            {
                "k_max": (lmn.k_old_max, lmn.k_new_max),
                "force_l": lmn.force_l,
                "moment_l": lmn.moment_l,
                "moment_m": lmn.moment_m,
                "moment_n": lmn.moment_n,
                "gain": law.gain,
                "leak_time": law.leak_time,
                "release_time": law.release_time,
                "reset": law.inactive == "reset",
                "limit": (law.max_displacement, law.max_rotation),
                "rate": (law.max_rate, law.max_angular_rate),
                "lmn_diagonal": diagonal(lmn_compliance),
                "lmn_compliance": lmn_compliance,
                "stabiliser_enabled": att.enabled,
                "kp": att.kp,
                "kd": att.kd,
                "max_moment": att.max_moment,
                "max_rotation": att.max_rotation,
                "max_rate": att.max_rate,
                "stabiliser_diagonal": diagonal(stabiliser_compliance),
                "stabiliser_compliance": stabiliser_compliance,
                "square_exponent": 2.0,
            }
        )

    def _paper(self, sample: PlanSample, est: Estimates, dt: float) -> FloatArray:
        """D1-D9 + time law, plus S1-S2, on the loop's own inputs (the correctors' ticks with
        ``checked=False``: the estimates are the estimators' finite arrays, their rotations
        proper).

        By ``envs.kernels.correction.paper_correction`` where enabled (the same bits; the
        correctors' public states advanced in place), else the correctors' readable ticks.
        """
        if kernels.enabled():
            compiled = self._paper_compiled(sample, est, dt)
            if compiled is not None:
                return compiled
        old = sample.old_foot
        forces = sample.normal_force_pred
        if old is not None and not (est.feet[0].healthy and est.feet[1].healthy):
            old = None  # F5: a saturated or stuck channel's wrench is not acted on
        if old is None:
            # outside double support (or on a flagged sensor) both corrections decay
            lmn = self._lmn.update(None, (), (), (), (), (), (), 0.0, 0.0, dt, checked=False)
        else:
            o = 0 if old == "left" else 1
            n = 1 - o
            side: Side = "left" if o == 0 else "right"
            lmn = self._lmn.update(
                side, est.sole_pos[o], est.sole_pos[n], est.wrench_world[o], est.wrench_world[n],
                est.sole_rot[o], est.sole_rot[n], float(forces[o]), float(forces[n]), dt,
                checked=False,
            )  # fmt: skip
        if not self.cfg.attitude.enabled:
            return np.array([lmn.dS_left, lmn.dS_right])
        k_left, k_right = planned_loading(sample)
        att_left, att_right = self._attitude.update(
            est.attitude.rotation, sample.torso_rot, est.attitude.omega, k_left, k_right, dt,
            R_left=est.sole_rot[0], R_right=est.sole_rot[1], checked=False,
        )  # fmt: skip
        return np.array([lmn.dS_left + att_left, lmn.dS_right + att_right])

    def _paper_compiled(self, sample: PlanSample, est: Estimates, dt: float) -> FloatArray | None:
        """:meth:`_paper` by ``envs.kernels.correction.paper_correction``; ``None`` (nothing
        changed) where the readable form raises (D1, D2), which then runs."""
        old = sample.old_foot
        omega = est.attitude.omega
        lmn, att = self._lmn.state, self._attitude.state
        left, right = est.feet
        out = np.empty((2, 6))
        status = paper_correction(
            -1 if old is None else (0 if old == "left" else 1), est.sole_pos, est.wrench_world,
            est.sole_rot, est.attitude.rotation, sample.torso_rot,
            self._no_omega if omega is None else omega, omega is not None,
            sample.normal_force_pred, (left.saturated, left.stuck, right.saturated, right.stuck),
            dt, self._kernel_parameters, lmn.left, lmn.right, att.previous_error, att.previous,
            att.last_moment, out,
        )  # fmt: skip
        return out if status == 0 else None

    def _kajita_correction(self, sample: PlanSample, est: Estimates, dt: float) -> FloatArray:
        in_foot = [
            np.concatenate(
                [
                    est.sole_rot[j].T @ est.wrench_world[j, :3],
                    est.sole_rot[j].T @ est.wrench_world[j, 3:],
                ]
            )
            for j in range(2)
        ]
        wanted: list[FloatArray | None] = [None, None]
        if sample.support in SIDES:
            # single support: the planned ZMP is the support foot's wanted centre of pressure
            j = 0 if sample.support == "left" else 1
            offset = np.append(np.asarray(sample.zmp) - sample.foot_pos[j][:2], 0.0)
            cop = (est.sole_rot[j].T @ offset)[:2]
            wanted[j] = wanted_moment_from_cop(cop, float(sample.normal_force_pred[j]))
        left, right = self._kajita.update(
            in_foot[0],
            in_foot[1],
            float(sample.normal_force_pred[0]),
            float(sample.normal_force_pred[1]),
            bool(sample.contact[0]),
            bool(sample.contact[1]),
            dt,
            R_left=est.sole_rot[0],
            R_right=est.sole_rot[1],
            tau_d_left=wanted[0],
            tau_d_right=wanted[1],
        )
        return np.stack([left, right])
