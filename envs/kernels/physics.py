"""The physics stage's own work (``envs.physics.PhysicsStage``), compiled: the servo
targets and the truth record's copies out of MjData (into a
:data:`envs.kernels.layouts.TRUTH` buffer).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.kernels.layouts import (
    T_COM,
    T_FOOT_POS,
    T_FOOT_ROT,
    T_FTS,
    T_TORSO_POS,
    T_TORSO_ROT,
    T_TORSO_VEL,
)
from envs.kernels.runtime import jit

FloatArray = NDArray[np.float64]


@jit
def servo_targets(
    q: FloatArray,
    torque: FloatArray,
    kp: FloatArray,
    lead: FloatArray,
    previous: FloatArray,
    feedforward: bool,
    dt: float,
    ctrl: FloatArray,
    actuators: NDArray[np.int64],
) -> None:
    """``PhysicsStage.actuate(q, torque)`` after its first call: ``ctrl[actuators] = q + (kv/kp)
    (q - q_previous) / dt + torque / kp`` (the lead only with ``feedforward``), ``previous``
    (the last targets, flat) set to ``q``; numpy's elementwise order."""
    flat, force = q.ravel(), torque.ravel()
    for i in range(flat.size):
        x = flat[i]
        target = x + lead[i] * (x - previous[i]) / dt if feedforward else x
        ctrl[actuators[i]] = target + force[i] / kp[i]
        previous[i] = x


@jit
def truth_gather(
    xpos: FloatArray,
    xmat: FloatArray,
    qvel: FloatArray,
    subtree_com: FloatArray,
    site_xpos: FloatArray,
    site_xmat: FloatArray,
    sensor_mean: FloatArray,
    torso: int,
    root_qvel: int,
    sites: NDArray[np.int64],
    fts_index: NDArray[np.int64],
    out: FloatArray,
) -> None:
    """The arrays of ``PhysicsStage.truth``'s record, copied from MjData into ``out``
    (:data:`~envs.kernels.layouts.TRUTH`): torso pose and velocity, CoM, sole poses, the
    ideal FTS wrenches (``-sensor_mean[fts_index]``)."""
    for i in range(3):
        out[T_TORSO_POS + i] = xpos[torso, i]
        out[T_TORSO_VEL + i] = qvel[root_qvel + i]
        out[T_COM + i] = subtree_com[torso, i]
    for i in range(9):
        out[T_TORSO_ROT + i] = xmat[torso, i]
    for j in range(2):
        for i in range(3):
            out[T_FOOT_POS + 3 * j + i] = site_xpos[sites[j], i]
        for i in range(9):
            out[T_FOOT_ROT + 9 * j + i] = site_xmat[sites[j], i]
        for i in range(6):
            out[T_FTS + 6 * j + i] = -sensor_mean[fts_index[j, i]]
