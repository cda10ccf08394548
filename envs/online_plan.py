"""The online plan: the programmed walk rebuilt ahead when a touchdown or its timing changes.

The paper's controller walks a fixed plan (``envs/gait.py``'s :func:`plan_walk`). A step
(where and when the next foot lands) is the authority a biped has against a push or a bad
foothold (README, "The step channel"), so the plan ahead can be rebuilt from any tick: the
ticks already played stay as they were, and from tick ``start`` on every array of the plan
(footsteps, the reference ZMP, the preview CoM, the swing trajectories, the supports and old
feet of SPEC D, the planned normal forces F* and so the loading coefficients k) is computed
again from a :class:`StepSchedule`, with the method of ``envs/gait.py``:

- **phases** from the schedule's own times: step k occupies ``[t_start_k, t_land_k)``
  (``t_start_0`` the settle time, ``t_start_k = t_land_{k−1}``), double support until its
  lift-off ``t_lift_k``, then single support; a lengthened double support is a held one;
- **the swing in flight** at ``start`` (its lift-off already played) continues from the
  plan's own state at ``start − 1`` (position, and velocity and acceleration by backward
  differences of the planned positions) by a quintic to the new foothold, at rest there, in
  the remaining time; its height follows the plan's profile over the rest of its phase,
  re-timed; a swing not yet begun is the plan's minimum-jerk swing;
- **the CoM** continues the plan's own preview run (Kajita 2003, integral form): the state
  ``x``, its increment and the last jerk at ``start`` are the plan's, so the CoM, its
  velocity and acceleration are continuous, and a rebuild with an unchanged schedule gives
  the plan again (to rounding, ``tests/test_online_plan.py``);
- **F*** by the lever rule on the new reference ZMP and feet (module docstring of
  ``envs/gait.py``).

The controller's nominal model's dynamics filter (``envs/plan_refinement.py``) stays that
of the nominal plan: its offsets, a few millimetres of CoM against the legs' angular
momentum, are not recomputed on a rebuild (that would cost a multibody pass of the plan).

Pure numpy (no MuJoCo), beside the gait it extends.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import fftconvolve

from envs.gait import (
    _TIME_EPS,
    NO_OLD_FOOT,
    Footstep,
    PreviewGains,
    WalkingPlan,
    normal_force_split,
    swing_profile,
)
from envs.sides import SIDES

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StepSchedule:
    """Every step of a walk: which foot swings, where it lands, when it lifts and lands.

    ``swing_side`` (n,) indices into ``SIDES``; ``footholds`` (n, 3) sole centres;
    ``t_lift``, ``t_land`` (n,) s; ``start_feet`` (2, 3) the sole centres before the first
    step [left, right].
    """

    swing_side: NDArray[np.int64]
    footholds: FloatArray
    t_lift: FloatArray
    t_land: FloatArray
    start_feet: FloatArray

    def __len__(self) -> int:
        return int(self.swing_side.shape[0])

    @classmethod
    def of(cls, plan: WalkingPlan) -> StepSchedule:
        """The schedule a plan walks (its footsteps and lift-off times)."""
        return cls(
            swing_side=np.array([SIDES.index(s.side) for s in plan.footsteps], dtype=np.int64),
            footholds=np.array([s.position for s in plan.footsteps], dtype=np.float64),
            t_lift=np.asarray(plan.liftoff_times, dtype=np.float64).copy(),
            t_land=np.array([s.t_land for s in plan.footsteps], dtype=np.float64),
            start_feet=np.asarray(plan.foot_pos[0], dtype=np.float64).copy(),
        )

    def side_position_before(self, step: int, side: int) -> FloatArray:
        """Where foot ``side`` stands while step ``step`` begins (its last foothold before)."""
        return self.stances()[step, side]

    def stances(self) -> FloatArray:
        """(n + 1, 2, 3): where each foot [left, right] stands while step k begins (k = n:
        after the last landing)."""
        out = np.empty((len(self) + 1, 2, 3))
        feet = self.start_feet.copy()
        for k in range(len(self)):
            out[k] = feet
            feet[self.swing_side[k]] = self.footholds[k]
        out[len(self)] = feet
        return out


def rebuild(plan: WalkingPlan, start: int, schedule: StepSchedule) -> WalkingPlan:
    """``plan`` with its ticks from ``start`` on rebuilt for ``schedule`` (module docstring).

    Ticks ``0 .. start − 1`` are the plan's own; ``1 <= start < len(plan)``. The rebuilt
    plan ends ``stop_time`` after the schedule's last landing.
    """
    cfg, dt = plan.config, plan.dt
    n = len(schedule)
    if n != len(plan.footsteps):
        raise ValueError(f"schedule has {n} steps, the plan {len(plan.footsteps)}")
    if not 1 <= start < len(plan):
        raise ValueError(f"start={start} outside [1, {len(plan)})")
    t_lift, t_land = schedule.t_lift, schedule.t_land
    t_start = np.concatenate(([cfg.settle_time], t_land[:-1]))
    if np.any(t_lift < t_start - _TIME_EPS) or np.any(t_land <= t_lift + _TIME_EPS):
        raise ValueError("schedule: each step must lift off after it starts and land after")
    n_ticks = round((float(t_land[-1]) + cfg.stop_time) / dt) + 1
    if n_ticks <= start:
        raise ValueError(f"schedule ends before tick start={start}")
    t = np.arange(start, n_ticks, dtype=np.float64) * dt
    m = t.shape[0]

    # phases: -1 standing before the walk, k during step k, n after the last landing
    bounds = np.append(t_start, t_land[-1])
    step = np.searchsorted(bounds, t + _TIME_EPS, side="right") - 1
    in_steps = (step >= 0) & (step < n)
    k = np.clip(step, 0, n - 1)
    tau = np.where(step >= n, t - t_land[-1], t - t_start[k])
    t_ds = np.where(step >= n, cfg.double_support_time, t_lift[k] - t_start[k])
    single = in_steps & (t >= t_lift[k] - _TIME_EPS)
    swing_phase = np.full(m, np.nan)
    swing_phase[single] = (t[single] - t_lift[k[single]]) / (t_land[k[single]] - t_lift[k[single]])

    # feet: each side where it stands at the start of its step (after the last landing: its
    # last foothold), the swinging foot on its way
    stances = schedule.stances()
    landed = np.searchsorted(t_land, t + _TIME_EPS, side="right")  # landings so far
    foot_pos = stances[landed].copy()
    contact = np.ones((m, 2), dtype=bool)
    swing = np.flatnonzero(single)
    sides = schedule.swing_side[step[swing]]
    contact[swing, sides] = False
    progress, height = swing_profile(swing_phase[swing], cfg.touchdown_speed_zero)
    origin = stances[step[swing], sides]
    target = schedule.footholds[step[swing]]
    foot_pos[swing, sides, :2] = origin[:, :2] + progress[:, None] * (target - origin)[:, :2]
    foot_pos[swing, sides, 2] = cfg.swing_height * height
    in_flight = int(plan.step_index[start - 1]) if np.isfinite(plan.swing_phase[start - 1]) else -1
    if 0 <= in_flight < n and t_lift[in_flight] < t[0] - _TIME_EPS:
        flying = single & (step == in_flight)
        if flying.any():
            side = int(schedule.swing_side[in_flight])
            _continue_swing(plan, start, side, schedule.footholds[in_flight], t_land[in_flight],
                            t, flying, foot_pos, swing_phase)  # fmt: skip

    # reference ZMP: the centres of the successive support regions, blended over each DS
    centres = np.empty((n + 2, 2))
    centres[0] = schedule.start_feet[:, :2].mean(axis=0)
    centres[1 : n + 1] = stances[np.arange(n), 1 - schedule.swing_side, :2]
    centres[n + 1] = stances[n, :, :2].mean(axis=0)
    region = np.clip(step, -1, n) + 1
    blend_phase = np.where(step >= 0, tau / t_ds, 1.0)
    s = np.clip(blend_phase, 0.0, 1.0)
    weight_new = (s if cfg.zmp_transition == "linear" else s * s * (3.0 - 2.0 * s))[:, None]
    zmp = (1.0 - weight_new) * centres[np.maximum(region - 1, 0)] + weight_new * centres[region]

    support = np.zeros(m, dtype=np.int8)
    support_side = 1 - schedule.swing_side
    support[single] = 1 + support_side[step[single]]
    double_after_step = (step >= 1) & ~single & (tau < t_ds - _TIME_EPS)
    old_foot = np.full(m, NO_OLD_FOOT, dtype=np.int8)
    old_foot[double_after_step] = support_side[step[double_after_step] - 1]

    # the CoM: the plan's preview run, continued on the new reference
    states, jerk = continue_preview(plan, start, zmp)
    com = np.column_stack((states[:, 0], np.full(m, cfg.com_height)))
    com_vel = np.column_stack((states[:, 1], np.zeros(m)))
    com_acc = np.column_stack((states[:, 2], np.zeros(m)))
    zmp_cart = np.einsum("j,ijk->ik", plan.gains.c, states)

    weight = plan.mass * (cfg.gravity + com_acc[:, 2])
    forces = np.zeros((m, 2))
    both = ~single
    forces[both] = normal_force_split(
        zmp[both], foot_pos[both, 0, :2], foot_pos[both, 1, :2], weight[both]
    )
    for side in (0, 1):
        alone = single & (support == 1 + side)
        forces[alone, side] = weight[alone]

    def joined(old: NDArray[Any], new: NDArray[Any]) -> NDArray[Any]:
        return np.concatenate((old[:start], new.astype(old.dtype, copy=False)))

    footsteps = [
        Footstep(SIDES[int(schedule.swing_side[j])], schedule.footholds[j].copy(), 0.0,
                 float(t_land[j]))
        for j in range(n)
    ]  # fmt: skip
    return WalkingPlan(
        t=np.arange(n_ticks, dtype=np.float64) * dt,
        com=joined(plan.com, com),
        com_vel=joined(plan.com_vel, com_vel),
        com_acc=joined(plan.com_acc, com_acc),
        zmp=joined(plan.zmp, zmp),
        zmp_cart=joined(plan.zmp_cart, zmp_cart),
        foot_pos=joined(plan.foot_pos, foot_pos),
        foot_yaw=np.zeros((n_ticks, 2)),
        contact=joined(plan.contact, contact),
        support=joined(plan.support, support),
        old_foot=joined(plan.old_foot, old_foot),
        normal_force_pred=joined(plan.normal_force_pred, forces),
        step_index=joined(plan.step_index, step),
        swing_phase=joined(plan.swing_phase, swing_phase),
        com_jerk=joined(plan.com_jerk, jerk),
        footsteps=footsteps,
        liftoff_times=t_lift.copy(),
        dt=dt,
        mass=plan.mass,
        config=plan.config,
        gains=plan.gains,
    )


def _continue_swing(
    plan: WalkingPlan,
    start: int,
    side: int,
    foothold: FloatArray,
    t_land: float,
    t: FloatArray,
    swinging: NDArray[np.bool_],
    foot_pos: FloatArray,
    swing_phase: FloatArray,
) -> None:
    """The swing in flight at ``start``, to ``foothold`` at ``t_land`` (module docstring),
    written into ``foot_pos`` and ``swing_phase``.

    The plan's own path of this swing, read at the swing's phase (re-timed linearly over
    the remaining time when the landing moved), plus the change of its target blended in
    by the minimum-jerk progress from 0 now to 1 at touchdown: position, velocity and
    acceleration stay the plan's at ``start − 1``, and an unchanged target and time give
    the plan's path itself."""
    step = int(plan.step_index[start - 1])
    own = np.flatnonzero((plan.step_index == step) & np.isfinite(plan.swing_phase))
    phases = np.append(plan.swing_phase[own], 1.0)
    old_target = plan.footsteps[step].position
    path = np.vstack((plan.foot_pos[own, side], old_target))
    t_now = (start - 1) * plan.dt
    phase_now = float(plan.swing_phase[start - 1])
    fraction = (t[swinging] - t_now) / (t_land - t_now)
    phase = phase_now + (1.0 - phase_now) * fraction
    swing_phase[swinging] = phase
    blend = swing_profile(fraction, True)[0][:, None]
    for axis in range(3):
        foot_pos[swinging, side, axis] = np.interp(phase, phases, path[:, axis])
    foot_pos[swinging, side, :2] += blend * (np.asarray(foothold) - old_target)[:2]


def continue_preview(
    plan: WalkingPlan, start: int, zmp_ref: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The plan's preview run continued from tick ``start`` on the reference ``zmp_ref``
    (m, 2) for ticks ``start ..``: states (m, 3, 2) and jerks (m, 2).

    By superposition: the law and the model of ``envs.gait.run_preview`` are linear and
    time-invariant, and the continuation starts from the plan's own state at ``start`` (its
    ``x``, increment and last jerk), so it is the plan's own run from there plus the run,
    from rest at ``start``, of the change of reference ``δ`` (``zmp_ref`` minus the plan's,
    each padded with its last value). That change enters the law as an added jerk increment
    ``v_k = G_I δ_k + Σ_l f_l (δ_{k+l} − δ_{k+l−1})``, so its run is the causal convolution
    (by FFT) of ``v`` with the servo's response to a unit jerk increment
    (:func:`preview_response`). ``tests/test_online_plan.py`` holds it to the recursion
    itself (:func:`preview_run`). Past the plan's end its run is taken as at rest on its
    last state (the plan ends standing, ``stop_time`` after its last landing).
    """
    gains = plan.gains
    horizon = gains.preview.shape[0]
    m = zmp_ref.shape[0]
    old_m = len(plan) - start
    span = max(m, old_m) + horizon

    def padded(values: FloatArray) -> FloatArray:
        return np.concatenate((values, np.repeat(values[-1:], span - len(values), axis=0)))

    delta = padded(np.asarray(zmp_ref, dtype=np.float64)) - padded(np.asarray(plan.zmp[start:]))
    windows = np.lib.stride_tricks.sliding_window_view(np.diff(delta, axis=0), horizon, axis=0)
    pushed = gains.integral * delta[:m] + windows[:m] @ gains.preview  # (m, 2): v_k
    response = preview_response(gains)  # (L, 4): x, v, a, u
    states = np.empty((m, 3, 2))
    jerks = np.empty((m, 2))
    held = min(m, old_m)
    for axis in (0, 1):
        own = np.empty((m, 4))
        own[:held] = np.column_stack(
            (plan.com[start:start + held, axis], plan.com_vel[start:start + held, axis],
             plan.com_acc[start:start + held, axis], plan.com_jerk[start:start + held, axis])
        )  # fmt: skip
        own[held:] = (float(plan.com[-1, axis]), 0.0, 0.0, 0.0)
        moved = np.flatnonzero(pushed[:, axis])
        if moved.size:
            first = int(moved[0])
            own[first:] += fftconvolve(pushed[first:, axis, None], response, axes=0)[: m - first]
        states[:, :, axis] = own[:, :3]
        jerks[:, axis] = own[:, 3]
    return states, jerks


_RESPONSE_TICKS = 1200  # the closed loop's slowest pole, |0.963| per tick: 1e-19 after these
_RESPONSES: dict[bytes, FloatArray] = {}


def preview_response(gains: PreviewGains) -> FloatArray:
    """(L, 4): the servo's state ``(x, ẋ, ẍ)`` and jerk ``u`` at tick ``k`` of a run from
    rest on a zero reference, after a unit jerk increment at tick 0 (L
    ``_RESPONSE_TICKS``). Cached per gains."""
    key = np.concatenate((gains.preview, gains.state, gains.a.ravel(), [gains.integral])).tobytes()
    cached = _RESPONSES.get(key)
    if cached is not None:
        return cached
    states, jerks = preview_run(
        gains, np.zeros((_RESPONSE_TICKS, 1)), np.zeros(3), np.zeros(3), 1.0
    )
    response = np.column_stack((states[:, :, 0], jerks[:, 0]))
    response.setflags(write=False)
    _RESPONSES[key] = response
    return response


def preview_run(
    gains: PreviewGains, zmp_ref: FloatArray, state: FloatArray, increment: FloatArray,
    jerk: float,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """The preview law of ``envs.gait.run_preview`` from a given state ``x`` (3,), its
    increment (3,) and last jerk, on ``zmp_ref`` (m, axes) padded with its last value for the
    horizon: states (m, 3, axes) and jerks (m, axes). The recursion on floats per axis, the
    preview sums taken at once (a sliding window)."""
    horizon = gains.preview.shape[0]
    m, axes = zmp_ref.shape
    ref = np.concatenate((zmp_ref, np.repeat(zmp_ref[-1:], horizon, axis=0)))
    dref = np.diff(ref, axis=0)  # dref[k] = ref[k + 1] - ref[k]
    windows = np.lib.stride_tricks.sliding_window_view(dref[: m + horizon - 1], horizon, axis=0)
    feedforward = windows[:m] @ gains.preview  # (m, axes)
    (a00, a01, a02), (_, _, a12), _ = gains.a.tolist()
    b0, b1, b2 = gains.b.tolist()
    c0, c1, c2 = gains.c.tolist()
    g0, g1, g2 = gains.state.tolist()
    integral = gains.integral
    states = np.empty((m, 3, axes))
    jerks = np.empty((m, axes))
    for axis in range(axes):
        x, v, acc = (float(value) for value in state)
        dx, dv, da = (float(value) for value in increment)
        u = float(jerk)
        out: list[tuple[float, float, float]] = []
        jerk_out: list[float] = []
        for reference, forward in zip(
            ref[:m, axis].tolist(), feedforward[:, axis].tolist(), strict=True
        ):
            out.append((x, v, acc))
            error = c0 * x + c1 * v + c2 * acc - reference
            u += -integral * error - (g0 * dx + g1 * dv + g2 * da) + forward
            jerk_out.append(u)
            nx = a00 * x + a01 * v + a02 * acc + b0 * u
            nv = v + a12 * acc + b1 * u
            na = acc + b2 * u
            dx, dv, da = nx - x, nv - v, na - acc
            x, v, acc = nx, nv, na
        states[:, :, axis] = out
        jerks[:, axis] = jerk_out
    return states, jerks


def with_touchdown(
    schedule: StepSchedule,
    step: int,
    foothold: FloatArray,
    t_lift: float,
    t_land: float,
) -> StepSchedule:
    """``schedule`` with step ``step`` landing at ``foothold`` (3,) at ``t_land`` after a
    lift-off at ``t_lift``; every later step moves with it (by the foothold's shift and the
    landing's delay), so the walk ahead keeps its own geometry and rhythm."""
    shift = np.asarray(foothold, dtype=np.float64) - schedule.footholds[step]
    delay = float(t_land) - float(schedule.t_land[step])
    footholds = schedule.footholds.copy()
    footholds[step:] += shift
    lifts, lands = schedule.t_lift.copy(), schedule.t_land.copy()
    lifts[step + 1 :] += delay
    lands[step + 1 :] += delay
    lifts[step], lands[step] = t_lift, t_land
    return replace(schedule, footholds=footholds, t_lift=lifts, t_land=lands)
