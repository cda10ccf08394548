"""The I5 debugging stand in software: joint trajectories, true attitude, rates, specific force.

Everything is vectorised over time. The body rate is analytic, not differenced: with
``R_dat = Rz(q1) Ry(-q2) Rz(q3) Rx(-pi/2)`` (SPEC I5) the joint axes in the world are
``e_z``, ``Rz(q1)(-e_y)`` and ``Rz(q1) Ry(-q2) e_z``, so

    omega_world = q1' e_z - q2' Rz(q1) e_y + q3' Rz(q1) Ry(-q2) e_z,
    omega_body  = R_datᵀ omega_world            (= vee(R_datᵀ dR_dat/dt)).

The joint rates q' are analytic derivatives of the profile terms. The specific force in the
body frame is ``R_datᵀ (a_world - g_world)`` with ``g_world = (0, 0, -9.81)``: +9.81 m/s^2
along the world up axis at rest (SPEC I1, I8).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from estimation.ins import STANDARD_GRAVITY
from training.tools.ins_stand.config import JointMotion, ProfileConfig, SineTerm

FloatArray = NDArray[np.float64]
GRAVITY_WORLD = np.array([0.0, 0.0, -STANDARD_GRAVITY])


@dataclass(frozen=True)
class StandMotion:
    """Truth of one profile sampled at times ``t`` (n,)."""

    t: FloatArray  # (n,) s
    q: FloatArray  # (n, 3) joint angles, rad
    dq: FloatArray  # (n, 3) joint rates, rad/s
    rotation: FloatArray  # (n, 3, 3) R_dat, world <- platform
    omega_body: FloatArray  # (n, 3) true body rate, rad/s
    accel_world: FloatArray  # (n, 3) platform acceleration in the world, m/s^2
    specific_force: FloatArray  # (n, 3) true specific force, body frame, m/s^2


def envelope(tau: FloatArray, ramp_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Smooth start E(tau) (0 before the motion, raised cosine up to 1 over ``ramp_s``).

    Returns ``(E, dE/dtau, S)`` with ``S = integral of E`` from 0.
    """
    tau = np.asarray(tau, dtype=np.float64)
    moving = np.clip(tau, 0.0, None)
    if ramp_s <= 0.0:
        on = (tau >= 0.0).astype(np.float64)
        return on, np.zeros_like(tau), moving
    inside = moving < ramp_s
    phase = np.pi * np.minimum(moving, ramp_s) / ramp_s
    e = np.where(inside, 0.5 * (1.0 - np.cos(phase)), 1.0) * (tau >= 0.0)
    de = np.where(inside & (tau >= 0.0), 0.5 * np.pi / ramp_s * np.sin(phase), 0.0)
    s = np.where(
        inside,
        0.5 * (moving - ramp_s / np.pi * np.sin(phase)),
        0.5 * ramp_s + (moving - ramp_s),
    )
    return e, de, s


def _sines(terms: list[SineTerm], tau: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Sum of the sinusoids and its time derivative (units of ``amplitude``)."""
    value = np.zeros_like(tau)
    rate = np.zeros_like(tau)
    for term in terms:
        w = 2.0 * np.pi * term.frequency_hz
        arg = w * tau + np.radians(term.phase_deg)
        value += term.amplitude * np.sin(arg)
        rate += term.amplitude * w * np.cos(arg)
    return value, rate


def joint_trajectory(
    joint: JointMotion, tau: FloatArray, motion_s: float, ramp_s: float
) -> tuple[FloatArray, FloatArray]:
    """Angle (rad) and analytic rate (rad/s) of one stand joint at motion times ``tau``."""
    e, de, s = envelope(tau, ramp_s)
    sine, sine_rate = _sines(joint.sines, tau)
    angle = joint.offset_deg + joint.rate_deg_s * s + e * sine
    rate = joint.rate_deg_s * e + de * sine + e * sine_rate
    for bump in joint.bumps:
        start = bump.at_fraction * max(motion_s - bump.duration_s, 0.0)
        local = (tau - start) / bump.duration_s
        inside = (local >= 0.0) & (local <= 1.0)
        angle = angle + np.where(
            inside, 0.5 * bump.amplitude_deg * (1.0 - np.cos(2.0 * np.pi * local)), 0.0
        )
        rate = rate + np.where(
            inside,
            np.pi * bump.amplitude_deg / bump.duration_s * np.sin(2.0 * np.pi * local),
            0.0,
        )
    return np.radians(angle), np.radians(rate)


def stand_orientations(q: FloatArray) -> FloatArray:
    """SPEC (I5) R_dat for many joint vectors: ``q`` (n, 3) -> (n, 3, 3), the printed matrix."""
    c1, c2, c3 = np.cos(q).T
    s1, s2, s3 = np.sin(q).T
    rows = [
        [c1 * c2 * c3 - s1 * s3, c1 * s2, -c1 * c2 * s3 - s1 * c3],
        [s1 * c2 * c3 + c1 * s3, s1 * s2, -s1 * c2 * s3 + c1 * c3],
        [s2 * c3, -c2, -s2 * s3],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def stand_body_rates(q: FloatArray, dq: FloatArray, rotation: FloatArray) -> FloatArray:
    """Analytic body rate (n, 3) of the I5 gimbal (module docstring), rad/s."""
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    zeros = np.zeros_like(c1)
    axis1 = np.stack([zeros, zeros, np.ones_like(c1)], axis=-1)
    axis2 = -np.stack([-s1, c1, zeros], axis=-1)  # -Rz(q1) e_y
    # Rz(q1) Ry(-q2) e_z with Ry(-q2) e_z = (-sin q2, 0, cos q2)
    axis3 = np.stack([-c1 * s2, -s1 * s2, c2], axis=-1)
    omega_world = dq[:, :1] * axis1 + dq[:, 1:2] * axis2 + dq[:, 2:3] * axis3
    return np.einsum("nji,nj->ni", rotation, omega_world)


def stand_motion(
    profile: ProfileConfig, t: FloatArray, start_s: float, motion_s: float
) -> StandMotion:
    """Truth of ``profile`` at times ``t``; the motion starts at ``start_s`` (rest before)."""
    tau = np.asarray(t, dtype=np.float64) - start_s
    ramp = min(profile.ramp_s, motion_s / 4.0)
    joints = [
        joint_trajectory(j, tau, motion_s, ramp) for j in (profile.q1, profile.q2, profile.q3)
    ]
    q = np.stack([angle for angle, _ in joints], axis=-1)
    dq = np.stack([rate for _, rate in joints], axis=-1)
    rotation = stand_orientations(q)
    omega = stand_body_rates(q, dq, rotation)
    e, _, _ = envelope(tau, ramp)
    translation = profile.translation
    accel_world = np.stack(
        [e * _sines(terms, tau)[0] for terms in (translation.x, translation.y, translation.z)],
        axis=-1,
    )
    force = np.einsum("nji,nj->ni", rotation, accel_world - GRAVITY_WORLD)
    return StandMotion(
        t=np.asarray(t, dtype=np.float64),
        q=q,
        dq=dq,
        rotation=rotation,
        omega_body=omega,
        accel_world=accel_world,
        specific_force=force,
    )
