"""The programmed motion: footsteps, CoM by ZMP preview control, swing feet, planned forces F*.

Pure numpy/scipy (no MuJoCo); it lives in ``envs/`` because the design puts the gait there.
The whole plan is precomputed once by :func:`plan_walk` (it is a programmed motion) and then
read at the 100 Hz control tick with :meth:`WalkingPlan.sample`.

Method
------
Centre of mass: Kajita et al. 2003, "Biped walking pattern generation by using preview control
of zero-moment point" (ICRA), on the cart-table model, independently along x and y. State
``x = (c, ċ, c̈)``, jerk input ``u``::

    x_{k+1} = A x_k + B u_k,   p_k = C x_k,
    A = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]],  B = [dt³/6, dt²/2, dt],  C = [1, 0, −z_c/g].

The controller is the integral-action (servo) form of Katayama et al. 1985 used by Park & Youm
2007 and by Kajita's book: the augmented state ``X = (e, Δx)`` with ``e = p − p_ref``,
``X_{k+1} = Ã X_k + B̃ Δu_k − Ĩ Δp_ref_{k+1}``, ``Ã = [[1, CA], [0, A]]``, ``B̃ = [CB; B]``,
``Ĩ = [1; 0]``, cost ``Σ Q e² + R Δu²``. ``P`` solves the discrete algebraic Riccati equation
(``scipy.linalg.solve_discrete_are``); ``K = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ P Ã = [G_I, G_x]`` and the
preview gains ``f_l = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ (Ãcᵀ)^{l−1} P Ĩ`` (``Ãc = Ã − B̃K``) give::

    Δu_k = −G_I e_k − G_x Δx_k + Σ_{l=1..N} f_l Δp_ref_{k+l}.

(In Kajita's summed form, ``G_d(l) = −f_l``.) The preview horizon is ``preview_time``; the
reference is padded with its final value so the preview has data at the end.

Reference ZMP: at the support foot's sole centre in single support; in double support it moves
from the old support foot to the new one (``zmp_transition``: linear or smoothstep in time).
Standing (before the first and after the last step) it rests midway between the feet.

Footsteps (``step_length`` = L, the forward distance from one foothold to the next foothold of
the other foot): the first step lands L/2 ahead of the support foot, then L per step, the
second-to-last step advances L/2 and the last (closing) step puts the swing foot beside the
other. Each swing foot therefore travels L/2, 1.5L, 2L, …, 2L, 1.5L, L/2, and the walk advances
``(n_steps − 2)·L`` in total (``n_steps ≥ 2``; ``n_steps = 1`` steps in place).

Timing: step k occupies ``[t_k, t_k + T)``, ``t_k = settle_time + k·step_time``: first double
support (weight moves onto the support foot of step k), then single support (the other foot
swings and lands at ``t_{k+1}``). After the last landing a final double support moves the ZMP
to the middle and the robot stands until the end (``stop_time`` after the last landing).

Planned normal forces F* (SPEC D2 uses them for the loading coefficients ``k_o``, ``k_n``):
``W = m (g + z̈)``; all of it on the support foot in single support; in double support the
lever rule on the line between the sole centres, so that the total centre of pressure is the
reference ZMP: ``f_left = W · clip(((p − p_R)·d)/|d|², 0, 1)``, ``d = p_L − p_R``.

Old/new (SPEC D; CONTRIBUTING.md, Rules): in the double support of step k ≥ 1 the old foot is the
support foot of step k − 1's single support (which is also the foot about to lift in step k);
the new foot is the one that just landed. The final double support after the last landing has
an old foot too; the initial weight shift and the standing phases have none (``None``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pydantic import ConfigDict, Field, model_validator
from scipy.linalg import solve_discrete_are
from scipy.spatial import ConvexHull

from envs.sides import SIDES
from estimation.config import Config

FloatArray = NDArray[np.float64]

# SIDES (envs.sides): the foot order of every (2, ...) array of the plan, 0 = left, 1 = right
SUPPORT_CODES: tuple[str, str, str] = ("double", "left", "right")
"""``WalkingPlan.support`` holds indices into this tuple."""
NO_OLD_FOOT = -1
"""``WalkingPlan.old_foot`` code for "no old foot" (standing, initial weight shift)."""

_TIME_EPS = 1e-9  # s; phase boundaries that fall on a tick belong to the later phase


class GaitConfig(Config):
    """Parameters of the programmed walk (defaults: 40 kg, 1.2 m biped, hips 0.18 m apart)."""

    model_config = ConfigDict(**Config.model_config, allow_inf_nan=False)

    step_length: float = Field(
        default=0.15,
        ge=-0.5,
        le=0.5,
        description="m; forward distance from one foothold to the next foothold of the other "
        "foot (negative walks backwards); first and last strides are half-length",
    )
    step_width: float = Field(
        default=0.18, gt=0.0, le=0.6, description="m; lateral sole-centre distance"
    )
    step_time: float = Field(
        default=0.6, gt=0.0, description="s; one step = double + single support"
    )
    double_support_ratio: float = Field(
        default=0.25, gt=0.0, lt=1.0, description="DS share of a step"
    )
    n_steps: int = Field(
        default=24, ge=1, description="number of swing phases, closing step included"
    )
    com_height: float = Field(
        default=0.70, gt=0.0, description="m; CoM height above the ground (z_c)"
    )
    swing_height: float = Field(
        default=0.04, ge=0.0, description="m; swing-foot clearance at mid-swing"
    )
    settle_time: float = Field(default=1.0, ge=0.0, description="s; standing before the first step")
    stop_time: float = Field(default=1.5, ge=0.0, description="s; from the last landing to the end")
    preview_time: float = Field(default=1.6, gt=0.0, description="s; ZMP preview horizon")
    dt: float = Field(default=0.01, gt=0.0, le=0.1, description="s; plan tick (the control tick)")
    preview_weight_q: float = Field(default=1.0, gt=0.0, description="weight Q on the ZMP error")
    preview_weight_r: float = Field(
        default=1e-6, gt=0.0, description="weight R on the jerk increment"
    )
    zmp_transition: Literal["linear", "smooth"] = "smooth"
    first_swing: Literal["left", "right"] = "left"
    gravity: float = Field(default=9.81, gt=0.0, description="m/s²")
    touchdown_speed_zero: bool = True

    @model_validator(mode="after")
    def _check_timing(self) -> GaitConfig:
        double_support = self.step_time * self.double_support_ratio
        single_support = self.step_time - double_support
        if single_support < 2.0 * self.dt or double_support < self.dt:
            raise ValueError(
                "step_time and double_support_ratio give single support "
                f"{single_support:.4g} s and double support {double_support:.4g} s; "
                f"need at least 2 ticks and 1 tick of dt={self.dt}"
            )
        if self.stop_time < double_support:
            raise ValueError(
                f"stop_time={self.stop_time} must cover the final double support "
                f"({double_support:.4g} s)"
            )
        if self.preview_time < self.dt:
            raise ValueError(f"preview_time={self.preview_time} shorter than dt={self.dt}")
        return self

    @property
    def n_ticks(self) -> int:
        """Ticks of the plan: standing, ``n_steps`` steps, the stop; both ends included."""
        duration = self.settle_time + self.n_steps * self.step_time + self.stop_time
        return round(duration / self.dt) + 1

    @property
    def double_support_time(self) -> float:
        """Duration (s) of the double support in each step."""
        return self.step_time * self.double_support_ratio

    @property
    def single_support_time(self) -> float:
        """Duration (s) of the single support (swing) in each step."""
        return self.step_time - self.double_support_time


class Footstep(NamedTuple):
    """One landing: ``side`` of the swing foot, sole-centre ``position`` (3,), ``yaw``, time."""

    side: str
    position: FloatArray
    yaw: float
    t_land: float


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the integral-action ZMP preview controller (see the module docstring)."""

    integral: float  # G_I, on the summed ZMP error
    state: FloatArray  # G_x (3,), on the state increment
    preview: FloatArray  # f_l (N,), l = 1..N, on future reference increments
    closed_loop: FloatArray  # Ãc = Ã − B̃K (4, 4)
    riccati: FloatArray  # P (4, 4)
    a: FloatArray  # A (3, 3)
    b: FloatArray  # B (3,)
    c: FloatArray  # C (3,)


@dataclass(frozen=True)
class PlanSample:
    """The plan at one tick. Arrays are read-only views into the plan."""

    t: float
    com: FloatArray  # (3,) m, world
    com_vel: FloatArray  # (3,) m/s
    zmp: FloatArray  # (2,) reference ZMP (x, y), m
    foot_pos: FloatArray  # (2, 3) sole centres [left, right], z = 0 in contact on flat ground
    foot_yaw: FloatArray  # (2,) rad
    contact: NDArray[np.bool_]  # (2,) planned contact [left, right]
    support: str  # "double" | "left" | "right"
    old_foot: str | None  # SPEC D "o" in double support after a step, else None
    normal_force_pred: FloatArray  # (2,) F* [left, right], N
    step_index: int  # -1 before the first step, k during step k, n_steps after the last
    swing_phase: float  # [0, 1] in single support, nan otherwise
    com_acc: FloatArray = field(default_factory=lambda: np.zeros(3))  # (3,) m/s²
    zmp_cart: FloatArray = field(default_factory=lambda: np.zeros(2))  # (2,) C x of the plan
    torso_rot: FloatArray = field(default_factory=lambda: np.eye(3))  # (3, 3) world <- torso

    @property
    def new_foot(self) -> str | None:
        """SPEC D "n": the other foot when there is an old foot, else None."""
        if self.old_foot is None:
            return None
        return SIDES[1 - SIDES.index(self.old_foot)]


@dataclass(frozen=True, eq=False)
class WalkingPlan:
    """The precomputed walk: arrays over N ticks ``t = i·dt``, i = 0..N−1.

    Codes: ``support`` indexes :data:`SUPPORT_CODES`; ``old_foot`` indexes :data:`SIDES` or is
    :data:`NO_OLD_FOOT`. Foot arrays are ordered [left, right].
    """

    t: FloatArray  # (N,)
    com: FloatArray  # (N, 3)
    com_vel: FloatArray  # (N, 3)
    com_acc: FloatArray  # (N, 3)
    zmp: FloatArray  # (N, 2) reference ZMP
    zmp_cart: FloatArray  # (N, 2) cart-table ZMP of the planned CoM, C x
    foot_pos: FloatArray  # (N, 2, 3)
    foot_yaw: FloatArray  # (N, 2)
    contact: NDArray[np.bool_]  # (N, 2)
    support: NDArray[np.int8]  # (N,)
    old_foot: NDArray[np.int8]  # (N,)
    normal_force_pred: FloatArray  # (N, 2)
    step_index: NDArray[np.int64]  # (N,)
    swing_phase: FloatArray  # (N,)
    com_jerk: FloatArray  # (N, 2) the preview's input u_k (x_{k+1} = A x_k + B u_k)
    footsteps: list[Footstep]
    liftoff_times: FloatArray  # (n_steps,) s, start of each single support
    dt: float
    mass: float
    config: GaitConfig
    gains: PreviewGains
    # samples handed out, by tick index: the plan is immutable (its arrays read-only), so a
    # tick's sample is built once (the 100 Hz loop asks for one every tick)
    _samples: dict[int, PlanSample] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        for value in self.__dict__.values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time (s) of the last tick."""
        return float(self.t[-1])

    def index_at(self, t: float) -> int:
        """Tick index nearest to time ``t``, clamped to the plan (holds the final stance)."""
        # min/max on the int, not np.clip (a scalar np.clip costs a few µs per tick)
        return min(max(round(float(t) / self.dt), 0), len(self) - 1)

    def sample_at(self, t: float) -> PlanSample:
        """:meth:`sample` at the tick nearest ``t`` (clamped: after the end, the final stance)."""
        return self.sample(self.index_at(t))

    def sample(self, i: int) -> PlanSample:
        """The plan at tick ``i`` (0 ≤ i < len(plan)); cheap enough for the 100 Hz loop.

        The sample of a tick is built once and then handed out again (it is frozen and its
        arrays are read-only views into the plan).
        """
        cached = self._samples.get(i)
        if cached is not None:
            return cached
        if not 0 <= i < len(self):
            raise IndexError(f"tick index i={i} outside the plan [0, {len(self)})")
        sample = self._samples[int(i)] = self._build_sample(int(i))
        return sample

    def _build_sample(self, i: int) -> PlanSample:
        old = int(self.old_foot[i])
        return PlanSample(
            t=float(self.t[i]),
            com=self.com[i],
            com_vel=self.com_vel[i],
            zmp=self.zmp[i],
            foot_pos=self.foot_pos[i],
            foot_yaw=self.foot_yaw[i],
            contact=self.contact[i],
            support=SUPPORT_CODES[int(self.support[i])],
            old_foot=None if old == NO_OLD_FOOT else SIDES[old],
            normal_force_pred=self.normal_force_pred[i],
            step_index=int(self.step_index[i]),
            swing_phase=float(self.swing_phase[i]),
            com_acc=self.com_acc[i],
            zmp_cart=self.zmp_cart[i],
            torso_rot=_IDENTITY,
        )


_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


# ---------------------------------------------------------------------------------------------
# ZMP preview control (Kajita 2003, integral form of Katayama 1985 / Park & Youm 2007)
# ---------------------------------------------------------------------------------------------


def preview_gains(
    dt: float,
    com_height: float,
    gravity: float,
    preview_steps: int,
    weight_q: float = 1.0,
    weight_r: float = 1e-6,
) -> PreviewGains:
    """Gains of the cart-table ZMP preview servo for one axis (module docstring).

    Raises ``ValueError`` for a non-positive ``dt``, height, gravity, weight or horizon.
    """
    for name, value in (
        ("dt", dt),
        ("com_height", com_height),
        ("gravity", gravity),
        ("weight_q", weight_q),
        ("weight_r", weight_r),
    ):
        if not np.isfinite(value) or value <= 0.0:
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    if preview_steps < 1:
        raise ValueError(f"preview_steps must be >= 1, got {preview_steps}")
    a = np.array([[1.0, dt, dt**2 / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6.0, dt**2 / 2.0, dt])
    c = np.array([1.0, 0.0, -com_height / gravity])
    a_aug = np.zeros((4, 4))
    a_aug[0, 0] = 1.0
    a_aug[0, 1:] = c @ a
    a_aug[1:, 1:] = a
    b_aug = np.concatenate(([c @ b], b)).reshape(4, 1)
    i_aug = np.array([1.0, 0.0, 0.0, 0.0]).reshape(4, 1)
    q_aug = np.diag([weight_q, 0.0, 0.0, 0.0])
    r_aug = np.array([[weight_r]])
    p = solve_discrete_are(a_aug, b_aug, q_aug, r_aug)
    scale = 1.0 / float(weight_r + (b_aug.T @ p @ b_aug)[0, 0])
    k = scale * (b_aug.T @ p @ a_aug)  # (1, 4) = [G_I, G_x]
    closed = a_aug - b_aug @ k
    preview = np.empty(preview_steps)
    carry = p @ i_aug  # (Ãcᵀ)^{l−1} P Ĩ
    for step in range(preview_steps):
        preview[step] = scale * float((b_aug.T @ carry)[0, 0])
        carry = closed.T @ carry
    return PreviewGains(
        integral=float(k[0, 0]),
        state=k[0, 1:].copy(),
        preview=preview,
        closed_loop=closed,
        riccati=p,
        a=a,
        b=b,
        c=c,
    )


def run_preview(
    gains: PreviewGains,
    zmp_ref: FloatArray,
    n_ticks: int,
    start: FloatArray | None = None,
    *,
    jerk_out: FloatArray | None = None,
) -> FloatArray:
    """Drive the cart-table model along ``zmp_ref``; return states (n_ticks, 3, axes).

    ``zmp_ref`` is (n_ticks + N, axes) (already padded for the preview horizon N). The model
    starts at rest at ``start`` (default: the first reference point), with the reference taken
    as constant before tick 0, and is advanced with the incremental law Δu (module docstring).
    ``jerk_out`` (n_ticks, axes), when given, receives each tick's input ``u_k`` (the jerk
    that takes ``x_k`` to ``x_{k+1}``: what a continuation of the run needs,
    ``envs.online_plan``).
    """
    n_preview = gains.preview.shape[0]
    ref = np.asarray(zmp_ref, dtype=np.float64)
    if ref.ndim != 2 or ref.shape[0] < n_ticks + n_preview:
        raise ValueError(
            f"zmp_ref must have shape (>= n_ticks + {n_preview}, axes), got {ref.shape}"
        )
    if not np.all(np.isfinite(ref)):
        raise ValueError("zmp_ref contains NaN or inf")
    axes = ref.shape[1]
    x = np.zeros((3, axes))
    x[0] = ref[0] if start is None else np.asarray(start, dtype=np.float64)
    dx = np.zeros((3, axes))
    u = np.zeros(axes)
    dref = np.diff(ref, axis=0, prepend=ref[:1])  # Δp_ref_j = p_ref_j − p_ref_{j−1}
    states = np.empty((n_ticks, 3, axes))
    for k in range(n_ticks):
        states[k] = x
        error = gains.c @ x - ref[k]
        du = (
            -gains.integral * error
            - gains.state @ dx
            + gains.preview @ dref[k + 1 : k + 1 + n_preview]
        )
        u = u + du
        if jerk_out is not None:
            jerk_out[k] = u
        x_next = gains.a @ x + np.outer(gains.b, u)
        dx = x_next - x
        x = x_next
    return states


# ---------------------------------------------------------------------------------------------
# Footsteps, swing profiles, force split
# ---------------------------------------------------------------------------------------------


def stride_advances(step_length: float, n_steps: int) -> FloatArray:
    """Forward advance of each foothold over the previous one of the other foot.

    ``[L/2, L, …, L, L/2, 0]``: half-length first and second-to-last steps, a closing step.
    """
    advance = np.full(n_steps, float(step_length))
    advance[0] = step_length / 2.0
    if n_steps >= 2:
        advance[n_steps - 2] = step_length / 2.0
    advance[n_steps - 1] = 0.0
    return advance


def swing_profile(phase: FloatArray, zero_speed: bool = True) -> tuple[FloatArray, FloatArray]:
    """Horizontal progress fraction and height fraction of the swing foot at ``phase`` ∈ [0, 1].

    ``zero_speed``: quintic minimum-jerk progress ``10s³ − 15s⁴ + 6s⁵`` and height
    ``64 s³(1 − s)³`` (peak 1 at s = ½): zero velocity and acceleration at lift-off and
    touchdown in every direction. Otherwise smoothstep progress and ``sin(πs)`` height (the
    foot leaves and meets the ground with vertical speed ``π·h/T_ss``).
    """
    s = np.clip(np.asarray(phase, dtype=np.float64), 0.0, 1.0)
    if zero_speed:
        progress = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        height = 64.0 * s**3 * (1.0 - s) ** 3
    else:
        progress = s**2 * (3.0 - 2.0 * s)
        height = np.sin(np.pi * s)
    return progress, height


def normal_force_split(
    zmp: FloatArray, left_xy: FloatArray, right_xy: FloatArray, weight: FloatArray
) -> FloatArray:
    """Lever rule: normal forces [left, right] whose centre of pressure is ``zmp`` (N, 2).

    ``f_left = W · clip(((p − p_R)·d)/|d|², 0, 1)`` with ``d = p_L − p_R``: the ZMP projected
    on the line between the sole centres. Inputs are (N, 2) arrays and ``weight`` (N,).
    """
    d = left_xy - right_xy
    length_sq = np.einsum("ij,ij->i", d, d)
    if np.any(length_sq <= 1e-12):
        raise ValueError("left_xy and right_xy coincide: the force split is undefined")
    share = np.clip(np.einsum("ij,ij->i", zmp - right_xy, d) / length_sq, 0.0, 1.0)
    return np.stack((weight * share, weight * (1.0 - share)), axis=1)


def _blend(phase: FloatArray, kind: str) -> FloatArray:
    s = np.clip(phase, 0.0, 1.0)
    return s if kind == "linear" else s * s * (3.0 - 2.0 * s)


# ---------------------------------------------------------------------------------------------
# The plan
# ---------------------------------------------------------------------------------------------


def plan_walk(cfg: GaitConfig, mass: float) -> WalkingPlan:
    """Precompute the programmed walk for a robot of ``mass`` kg (module docstring)."""
    if not np.isfinite(mass) or mass <= 0.0:
        raise ValueError(f"mass must be a positive finite number, got {mass!r}")
    n = cfg.n_steps
    t_ds, t_ss, period = cfg.double_support_time, cfg.single_support_time, cfg.step_time
    t_first = cfg.settle_time
    n_ticks = cfg.n_ticks
    t = np.arange(n_ticks, dtype=np.float64) * cfg.dt

    # Footholds. Side index 0 = left (+y), 1 = right (−y).
    swing_side = np.array(
        [(SIDES.index(cfg.first_swing) + k) % 2 for k in range(n)], dtype=np.int64
    )
    support_side = 1 - swing_side
    feet = np.array([[0.0, cfg.step_width / 2.0, 0.0], [0.0, -cfg.step_width / 2.0, 0.0]])
    advance = stride_advances(cfg.step_length, n)
    footholds = np.empty((n, 3))
    front_x = 0.0
    for k in range(n):
        front_x += advance[k]
        footholds[k] = (front_x, feet[swing_side[k], 1], 0.0)
    steps = np.arange(n, dtype=np.float64)
    t_land = t_first + (steps + 1.0) * period
    t_lift = t_first + steps * period + t_ds

    # Phase bookkeeping per tick.
    step_index = np.floor((t - t_first) / period + _TIME_EPS).astype(np.int64)
    step_index = np.clip(step_index, -1, n)
    in_steps = (step_index >= 0) & (step_index < n)
    tau = t - t_first - np.clip(step_index, 0, n) * period  # time into the current step
    single = in_steps & (tau >= t_ds - _TIME_EPS)
    swing_phase = np.full(n_ticks, np.nan)
    swing_phase[single] = (tau[single] - t_ds) / t_ss

    # Feet: each step moves its swing foot; later steps override earlier ones.
    foot_pos = np.repeat(feet[None], n_ticks, axis=0)
    contact = np.ones((n_ticks, 2), dtype=bool)
    progress, height = swing_profile(swing_phase, cfg.touchdown_speed_zero)
    current = feet.copy()
    for k in range(n):
        side = swing_side[k]
        start = current[side].copy()
        current[side] = footholds[k]
        swinging = single & (step_index == k)
        foot_pos[t >= t_land[k] - _TIME_EPS, side] = footholds[k]
        foot_pos[swinging, side, :2] = start[:2] + progress[swinging, None] * (
            footholds[k, :2] - start[:2]
        )
        foot_pos[swinging, side, 2] = cfg.swing_height * height[swinging]
        contact[swinging, side] = False

    # Reference ZMP: centres of the successive support regions.
    centres = np.empty((n + 2, 2))  # [initial middle, support of step 0..n−1, final middle]
    centres[0] = feet[:, :2].mean(axis=0)
    last = feet.copy()
    for k in range(n):
        centres[k + 1] = last[support_side[k], :2]
        last[swing_side[k]] = footholds[k]
    centres[n + 1] = last[:, :2].mean(axis=0)
    # Step k (and the final transfer, k = n) blends centres[k] -> centres[k + 1] over DS.
    region = np.clip(step_index, -1, n) + 1  # index into centres of the target region
    blend_phase = np.where(step_index >= 0, tau / t_ds, 1.0)
    weight_new = _blend(blend_phase, cfg.zmp_transition)[:, None]
    zmp = (1.0 - weight_new) * centres[np.maximum(region - 1, 0)] + weight_new * centres[region]

    # Support and old-foot codes.
    support = np.zeros(n_ticks, dtype=np.int8)
    support[single] = 1 + support_side[step_index[single]]
    double_after_step = (step_index >= 1) & ~single & (tau < t_ds - _TIME_EPS)
    old_foot = np.full(n_ticks, NO_OLD_FOOT, dtype=np.int8)
    old_foot[double_after_step] = support_side[step_index[double_after_step] - 1]

    # CoM by preview control, both axes at once; padded reference for the horizon.
    gains = preview_gains(
        cfg.dt,
        cfg.com_height,
        cfg.gravity,
        max(1, round(cfg.preview_time / cfg.dt)),
        cfg.preview_weight_q,
        cfg.preview_weight_r,
    )
    padded = np.concatenate((zmp, np.repeat(zmp[-1:], gains.preview.shape[0], axis=0)))
    jerk = np.empty((n_ticks, 2))
    states = run_preview(gains, padded, n_ticks, jerk_out=jerk)
    com = np.column_stack((states[:, 0], np.full(n_ticks, cfg.com_height)))
    com_vel = np.column_stack((states[:, 1], np.zeros(n_ticks)))
    com_acc = np.column_stack((states[:, 2], np.zeros(n_ticks)))
    zmp_cart = np.einsum("j,ijk->ik", gains.c, states)

    # Planned normal forces F*.
    weight = mass * (cfg.gravity + com_acc[:, 2])
    forces = np.zeros((n_ticks, 2))
    both = ~single
    forces[both] = normal_force_split(
        zmp[both], foot_pos[both, 0, :2], foot_pos[both, 1, :2], weight[both]
    )
    for side in (0, 1):
        alone = single & (support == 1 + side)
        forces[alone, side] = weight[alone]

    footsteps = [
        Footstep(SIDES[swing_side[k]], footholds[k].copy(), 0.0, float(t_land[k])) for k in range(n)
    ]
    return WalkingPlan(
        t=t,
        com=com,
        com_vel=com_vel,
        com_acc=com_acc,
        zmp=zmp,
        zmp_cart=zmp_cart,
        foot_pos=foot_pos,
        foot_yaw=np.zeros((n_ticks, 2)),
        contact=contact,
        support=support,
        old_foot=old_foot,
        normal_force_pred=forces,
        step_index=step_index,
        swing_phase=swing_phase,
        com_jerk=jerk,
        footsteps=footsteps,
        liftoff_times=t_lift,
        dt=cfg.dt,
        mass=float(mass),
        config=cfg,
        gains=gains,
    )


# ---------------------------------------------------------------------------------------------
# Summary figures
# ---------------------------------------------------------------------------------------------


def support_polygon(
    foot_pos: FloatArray,
    foot_yaw: FloatArray,
    contact: NDArray[np.bool_],
    foot_length: float,
    foot_width: float,
) -> FloatArray:
    """Corners (M, 2), counter-clockwise, of the hull of the soles in contact (rectangles)."""
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * (foot_length / 2.0, foot_width / 2.0)
    corners = []
    for side in (0, 1):
        if contact[side]:
            cos, sin = np.cos(foot_yaw[side]), np.sin(foot_yaw[side])
            rotation = np.array([[cos, -sin], [sin, cos]])
            corners.append(foot_pos[side, :2] + half @ rotation.T)
    if not corners:
        raise ValueError("contact has no foot on the ground: no support polygon")
    points = np.concatenate(corners)
    return points[ConvexHull(points).vertices]


def polygon_margin(point: FloatArray, polygon: FloatArray) -> float:
    """Signed distance (m) from ``point`` to the edge of a convex counter-clockwise polygon.

    Positive inside.
    """
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack((edges[:, 1], -edges[:, 0]))  # outward for counter-clockwise
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return float(-np.max(np.einsum("ij,ij->i", point - polygon, normals)))


def plan_report(
    plan: WalkingPlan, foot_length: float = 0.22, foot_width: float = 0.12
) -> dict[str, float]:
    """Figures of a plan: speed, ZMP tracking error and the least support-polygon margin.

    The margin is that of the cart-table ZMP of the planned CoM (``zmp_cart``).
    """
    cfg = plan.config
    margins = [
        polygon_margin(
            plan.zmp_cart[i],
            support_polygon(
                plan.foot_pos[i], plan.foot_yaw[i], plan.contact[i], foot_length, foot_width
            ),
        )
        for i in range(len(plan))
    ]
    walking = (plan.t >= cfg.settle_time) & (plan.t <= plan.footsteps[-1].t_land)
    distance = plan.footsteps[-1].position[0]
    return {
        "nominal_speed_m_s": cfg.step_length / cfg.step_time,
        "mean_speed_walking_m_s": float(distance / (plan.footsteps[-1].t_land - cfg.settle_time)),
        "max_zmp_tracking_error_m": float(np.max(np.linalg.norm(plan.zmp_cart - plan.zmp, axis=1))),
        "min_support_margin_m": float(np.min(margins)),
        "max_com_speed_m_s": float(np.max(np.linalg.norm(plan.com_vel[walking], axis=1))),
        "final_com_speed_m_s": float(np.linalg.norm(plan.com_vel[-1])),
        "spectral_radius": float(np.max(np.abs(np.linalg.eigvals(plan.gains.closed_loop)))),
    }


if __name__ == "__main__":  # python -m envs.gait [configs/gait.yaml] [mass]
    import sys

    config = GaitConfig.from_yaml(sys.argv[1]) if len(sys.argv) > 1 else GaitConfig()
    robot_mass = float(sys.argv[2]) if len(sys.argv) > 2 else 40.0
    for name, value in plan_report(plan_walk(config, robot_mass)).items():
        print(f"{name:28s} {value:.6g}")
