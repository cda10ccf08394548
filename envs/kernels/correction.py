"""The paper's correction (``envs.correction_stage.CorrectionStage._paper``), compiled: the
lmn corrector D1-D9 with its time law (``correction/lmn.py``, ``correction/time_law.py``) and
the attitude stabiliser S1-S2 (``correction/attitude.py``), on the correctors' public states;
settings in a :data:`envs.kernels.layouts.CORRECTION` vector.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from correction.lmn import MIN_HORIZONTAL_L, MIN_POLE_DISTANCE_M
from envs.kernels.layouts import (
    C_COMPLIANCE,
    C_DIAGONAL,
    C_FORCE_L,
    C_GAIN,
    C_K_MAX,
    C_LEAK,
    C_LIMIT,
    C_MOMENT_L,
    C_MOMENT_M,
    C_MOMENT_N,
    C_RATE,
    C_RELEASE,
    C_RESET,
    C_S_COMPLIANCE,
    C_S_DIAGONAL,
    C_S_ENABLED,
    C_S_KD,
    C_S_KP,
    C_S_MAX_MOMENT,
    C_S_MAX_RATE,
    C_S_MAX_ROTATION,
    C_SQUARE_EXPONENT,
)
from envs.kernels.runtime import jit
from envs.kernels.scalars import hypot_311, moment_norm

FloatArray = NDArray[np.float64]


@jit
def _yield_into(
    dw: FloatArray, r: FloatArray, p: FloatArray, diagonal: int, compliance: int, out: FloatArray
) -> None:
    """``correction.lmn._yield``: ``blockdiag(R) C⁻¹ blockdiag(Rᵀ) ΔF`` (R flat, row-major),
    C⁻¹ row-major at ``p[compliance:]`` (its diagonal flag at ``p[diagonal]``) as
    ``_Compliance.times``."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        r[7],
        r[8],
    )
    fx, fy, fz, mx, my, mz = dw[0], dw[1], dw[2], dw[3], dw[4], dw[5]
    u = np.empty(6)
    u[0] = r00 * fx + r10 * fy + r20 * fz
    u[1] = r01 * fx + r11 * fy + r21 * fz
    u[2] = r02 * fx + r12 * fy + r22 * fz
    u[3] = r00 * mx + r10 * my + r20 * mz
    u[4] = r01 * mx + r11 * my + r21 * mz
    u[5] = r02 * mx + r12 * my + r22 * mz
    s = np.empty(6)
    for i in range(6):
        if p[diagonal] != 0.0:
            s[i] = p[compliance + 7 * i] * u[i]
        else:  # sum(c * x for ...): 0 + the terms in order (CPython 3.11's float sum)
            total = 0.0
            for k in range(6):
                total += p[compliance + 6 * i + k] * u[k]
            s[i] = total
    a, b, c, d, e, f = s[0], s[1], s[2], s[3], s[4], s[5]
    out[0] = r00 * a + r01 * b + r02 * c
    out[1] = r10 * a + r11 * b + r12 * c
    out[2] = r20 * a + r21 * b + r22 * c
    out[3] = r00 * d + r01 * e + r02 * f
    out[4] = r10 * d + r11 * e + r12 * f
    out[5] = r20 * d + r21 * e + r22 * f


@jit
def _advance(state: FloatArray, goal: FloatArray, active: bool, dt: float, p: FloatArray) -> None:
    """``correction.time_law.CorrectionIntegrator._advance``: S (6,) advanced in place."""
    if not active and p[C_RESET] != 0.0:
        state[:] = 0.0
        return
    decay = math.exp(-dt / p[C_LEAK])
    drive = p[C_GAIN] * p[C_LEAK] * (1.0 - decay)
    release = math.exp(-dt / p[C_RELEASE])
    for i in range(6):
        x = state[i]
        u = decay * x + drive * goal[i] if active else release * x
        max_step = p[C_RATE + i // 3] * dt
        limit = p[C_LIMIT + i // 3]
        step = min(max(u - x, -max_step), max_step)
        state[i] = min(max(x + step, -limit), limit)


@jit
def _lmn_targets(
    o: int,
    sole_pos: FloatArray,
    wrench_world: FloatArray,
    sole_rot: FloatArray,
    forces: FloatArray,
    p: FloatArray,
    targets: FloatArray,
) -> bool:
    """D1-D9 of ``LmnCorrector.update`` for old foot ``o`` into ``targets`` (2, 6)
    [left, right]; False (nothing written) where D1 or D2 raise in the readable form."""
    n = 1 - o
    dx = sole_pos[n, 0] - sole_pos[o, 0]
    dy = sole_pos[n, 1] - sole_pos[o, 1]
    dz = sole_pos[n, 2] - sole_pos[o, 2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not distance >= MIN_POLE_DISTANCE_M:
        return False
    lx, ly, lz = dx / distance, dy / distance, dz / distance
    horizontal = hypot_311(lx, ly)
    if not horizontal >= MIN_HORIZONTAL_L:
        return False
    mx, my, mz = -ly / horizontal + 0.0, lx / horizontal + 0.0, 0.0
    nx, ny, nz = ly * 0.0 - lz * my, lz * mx - lx * 0.0, lx * my - ly * mx
    fo, fn = forces[o], forces[n]  # D2 (loading_coefficients)
    if not (math.isfinite(fo) and fo >= 0.0 and math.isfinite(fn) and fn >= 0.0):
        return False
    total = fo + fn
    if total <= 0.0:
        return False
    k = np.empty(2)
    k[0], k[1] = fo / total, fn / total  # k_o, k_n
    lmn = np.empty((2, 6))
    for j in range(2):  # D3: the old foot's, then the new foot's wrench in lmn
        w = wrench_world[o if j == 0 else n]
        fx, fy, fz, tx, ty, tz = w[0], w[1], w[2], w[3], w[4], w[5]
        lmn[j, 0] = lx * fx + ly * fy + lz * fz
        lmn[j, 1] = mx * fx + my * fy + mz * fz
        lmn[j, 2] = nx * fx + ny * fy + nz * fz
        lmn[j, 3] = lx * tx + ly * ty + lz * tz
        lmn[j, 4] = mx * tx + my * ty + mz * tz
        lmn[j, 5] = nx * tx + ny * ty + nz * tz
    ko, kn = k[0], k[1]
    ko_max, kn_max = p[C_K_MAX], p[C_K_MAX + 1]
    wo, wn = lmn[0], lmn[1]
    dw = np.zeros((2, 6))  # _compensate: D4-D8
    if p[C_FORCE_L] != 0.0:
        delta_f_l = wn[0] - wo[0]
        dw[0, 0] = -kn * delta_f_l
        dw[1, 0] = ko * delta_f_l
    if p[C_MOMENT_L] != 0.0:
        delta_m_l = (wo[3] + wn[3]) * ko - wo[3]
        dw[0, 3] = -kn * delta_m_l
        dw[1, 3] = ko * delta_m_l
    if p[C_MOMENT_M] != 0.0:
        keep_old = wo[4] > 0.0 and ko > ko_max
        keep_new = wn[4] < 0.0 and kn > kn_max
        dw[0, 4] = 0.0 if keep_old else wo[4]
        dw[1, 4] = 0.0 if keep_new else wn[4]
    if p[C_MOMENT_N] != 0.0:
        dw[0, 5] = 0.0 if ko > ko_max else wo[5]
        dw[1, 5] = 0.0 if kn > kn_max else wn[5]
    world = np.empty(6)
    for j in range(2):  # _from_lmn, then D9's _yield with that foot's rotation
        a, b, c, d, e, f = dw[j, 0], dw[j, 1], dw[j, 2], dw[j, 3], dw[j, 4], dw[j, 5]
        world[0] = lx * a + mx * b + nx * c
        world[1] = ly * a + my * b + ny * c
        world[2] = lz * a + mz * b + nz * c
        world[3] = lx * d + mx * e + nx * f
        world[4] = ly * d + my * e + ny * f
        world[5] = lz * d + mz * e + nz * f
        side = o if j == 0 else n
        _yield_into(world, sole_rot[side].ravel(), p, C_DIAGONAL, C_COMPLIANCE, targets[side])
    return True


@jit
def _stabiliser(
    r_n: FloatArray,
    r_p: FloatArray,
    omega: FloatArray,
    has_omega: bool,
    k_left: float,
    k_right: float,
    dt: float,
    sole_rot: FloatArray,
    p: FloatArray,
    previous_error: FloatArray,
    previous: FloatArray,
    last_moment: FloatArray,
    out: FloatArray,
) -> None:
    """``AttitudeStabiliser.update`` on its public state (advanced in place) into
    ``out`` (2, 6) [left, right]."""
    n, q = r_n.ravel(), r_p.ravel()
    ex, ey, ez = n[2], n[5], n[8]  # _tilt: planned up x estimated up
    px, py, pz = q[2], q[5], q[8]
    ax, ay, az = py * ez - pz * ey, pz * ex - px * ez, px * ey - py * ex
    sine = math.sqrt(ax * ax + ay * ay + az * az)
    error = np.zeros(3)
    if sine > 1e-12:
        scale = math.atan2(sine, px * ex + py * ey + pz * ez) / sine
        error[0], error[1] = ax * scale, ay * scale
    rate = np.zeros(3)
    if has_omega:
        wx, wy, wz = omega[0], omega[1], omega[2]
        rate[0] = n[0] * wx + n[1] * wy + n[2] * wz
        rate[1] = n[3] * wx + n[4] * wy + n[5] * wz
    elif not math.isnan(previous_error[0]):
        for i in range(3):
            rate[i] = (error[i] - previous_error[i]) / dt
    previous_error[:] = error
    kp, kd = p[C_S_KP], p[C_S_KD]
    moment = np.empty(3)
    for i in range(3):
        moment[i] = -(kp * error[i] + kd * rate[i])
    norm = moment_norm(moment, p[C_SQUARE_EXPONENT])
    if norm > p[C_S_MAX_MOMENT]:
        scale = p[C_S_MAX_MOMENT] / norm
        for i in range(3):
            moment[i] = moment[i] * scale
    last_moment[:] = moment
    max_step, max_rotation = p[C_S_MAX_RATE] * dt, p[C_S_MAX_ROTATION]
    excess = np.zeros(6)
    target = np.empty(6)
    for j in range(2):
        share = k_left if j == 0 else k_right
        for i in range(3):
            excess[3 + i] = -share * moment[i]
        _yield_into(excess, sole_rot[j].ravel(), p, C_S_DIAGONAL, C_S_COMPLIANCE, target)
        for i in range(6):
            out[j, i] = 0.0
        for i in range(3, 5):
            goal = min(max(target[i], -max_rotation), max_rotation)
            out[j, i] = previous[j, i] + min(max(goal - previous[j, i], -max_step), max_step)
        previous[j, :] = out[j]


@jit
def paper_correction(
    old: int,
    sole_pos: FloatArray,
    wrench_world: FloatArray,
    sole_rot: FloatArray,
    r_n: FloatArray,
    r_p: FloatArray,
    omega: FloatArray,
    has_omega: bool,
    forces: FloatArray,
    flags: tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]],
    dt: float,
    p: FloatArray,
    left: FloatArray,
    right: FloatArray,
    previous_error: FloatArray,
    previous: FloatArray,
    last_moment: FloatArray,
    out: FloatArray,
) -> int:
    """``CorrectionStage._paper``: the lmn corrector (old foot ``old``, -1 outside double
    support; ``flags``: each foot's saturated and stuck channels, left then right: a flagged
    channel suspends D1-D9, F5) and, when enabled, the attitude
    stabiliser, on the correctors' public states (``LmnCorrector.state``'s ``left`` and
    ``right``, the ``StabiliserState`` arrays), advanced in place; ΔS (2, 6) into ``out``.

    Returns 0, or 1 (nothing changed) where D1 or D2 raise in the readable form (the caller
    runs it).
    """
    targets = np.zeros((2, 6))
    healthy = True
    for channels in flags:
        for flagged in channels:
            if flagged:
                healthy = False
    active = old >= 0 and healthy
    if active and not _lmn_targets(old, sole_pos, wrench_world, sole_rot, forces, p, targets):
        return 1
    _advance(left, targets[0], active, dt, p)
    _advance(right, targets[1], active, dt, p)
    if p[C_S_ENABLED] == 0.0:
        out[0, :] = left
        out[1, :] = right
        return 0
    f_left, f_right = forces[0], forces[1]  # planned_loading
    total = f_left + f_right
    k_left, k_right = (0.0, 0.0) if total <= 0.0 else (f_left / total, f_right / total)
    _stabiliser(
        r_n, r_p, omega, has_omega, k_left, k_right, dt, sole_rot, p, previous_error, previous,
        last_moment, out,
    )  # fmt: skip
    for i in range(6):
        out[0, i] = left[i] + out[0, i]
        out[1, i] = right[i] + out[1, i]
    return 0
