"""The plan's refinement on the multibody model: Kajita's (2003) dynamics filter.

The cart-table plan (``envs/gait.py``) treats the robot as one point mass; the real body's
legs swing under a torso that moves the other way to hold the CoM, and their angular
momentum moves the ZMP off the plan's. :func:`dynamics_filter` runs the plan's own preview
controller on the negated multibody ZMP error (:func:`multibody_zmp`) and adds the resulting
CoM motion to the plan, ``rounds`` times. It is an offline computation on the controller's
internal model, done once per plan and model (and cached by a digest of its inputs, since
``biped evaluate`` builds a controller per episode on the same plan).
"""

from __future__ import annotations

import hashlib

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.gait import run_preview
from envs.whole_body import WholeBodyMapping, foot_targets

FloatArray = NDArray[np.float64]

_CACHE: dict[str, FloatArray] = {}
_CACHE_SIZE = 8


def multibody_zmp(mapping: WholeBodyMapping, com_offset: FloatArray) -> FloatArray:
    """ZMP (N, 2) of the whole multibody motion the plan commands, on the internal model.

    Every tick's pose comes from the CoM mapping and IK of the plan (with ``com_offset``
    (N, 2) added to the planned CoM); velocities by central differences; then
    ``p = c − c_z c̈/(g + z̈) ∓ L̇/(m (g + z̈))`` with L the angular momentum about the CoM
    (``p_x`` takes −L̇_y, ``p_y`` takes +L̇_x). The cart-table plan omits L̇.
    """
    model, ids, plan = mapping.model, mapping.ids, mapping.plan
    data = mujoco.MjData(model)
    n = len(plan)
    qpos = np.empty((n, model.nq))
    com = np.empty((n, 3))
    guess = np.asarray(plan.com[0], dtype=np.float64).copy()
    rounds = max(mapping.com_iterations, 1)
    for i in range(n):
        sample = plan.sample(i)
        foot_pos, foot_rot = foot_targets(sample, None)
        torso_rot = np.asarray(sample.torso_rot)
        target = np.asarray(sample.com, dtype=np.float64).copy()
        target[:2] += com_offset[i]
        guess, q, _ = mapping.com_fixed_point(
            target, guess, torso_rot, foot_pos, foot_rot, rounds, mapping.com_gain
        )
        qpos[i] = mapping.pose_qpos(guess, torso_rot, q)
        com[i] = target
    dt = plan.dt
    angmom = np.empty((n, 3))
    qvel = np.zeros(model.nv)
    for i in range(n):
        before, after = qpos[max(i - 1, 0)], qpos[min(i + 1, n - 1)]
        span = (min(i + 1, n - 1) - max(i - 1, 0)) * dt
        mujoco.mj_differentiatePos(model, qvel, span, before, after)
        data.qpos[:] = qpos[i]
        data.qvel[:] = qvel
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_subtreeVel(model, data)
        angmom[i] = data.subtree_angmom[ids.torso_body]
    com_acc = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    angmom_rate: FloatArray = np.asarray(np.gradient(angmom, dt, axis=0))
    gravity = -float(model.opt.gravity[2])
    vertical = mapping.mass * (gravity + com_acc[:, 2])
    zmp = np.empty((n, 2))
    zmp[:, 0] = com[:, 0] - com[:, 2] * com_acc[:, 0] * mapping.mass / vertical
    zmp[:, 0] -= angmom_rate[:, 1] / vertical
    zmp[:, 1] = com[:, 1] - com[:, 2] * com_acc[:, 1] * mapping.mass / vertical
    zmp[:, 1] += angmom_rate[:, 0] / vertical
    return zmp


def dynamics_filter(mapping: WholeBodyMapping, rounds: int) -> FloatArray:
    """CoM offsets (N, 2) that bring the multibody ZMP onto the plan's (module docstring).

    Each round runs the plan's preview controller (its own gains, ``plan.gains``) on the
    negated multibody ZMP error and adds the resulting CoM motion; ``rounds`` = 0 is off.
    """
    plan = mapping.plan
    offset = np.zeros((len(plan), 2))
    if rounds == 0:
        return offset
    key = _digest(mapping, rounds)
    if key in _CACHE:
        return _CACHE[key].copy()
    horizon = plan.gains.preview.shape[0]
    for _ in range(rounds):
        error = multibody_zmp(mapping, offset) - np.asarray(plan.zmp_cart)
        reference = np.concatenate((-error, np.zeros((horizon, 2))))
        states = run_preview(plan.gains, reference, len(plan), start=np.zeros(2))
        offset = offset + states[:, 0, :]
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = offset.copy()
    return offset


def refine(mapping: WholeBodyMapping, rounds: int) -> None:
    """Run :func:`dynamics_filter` and give ``mapping`` its CoM offsets."""
    mapping.com_offset = dynamics_filter(mapping, rounds)


def _digest(mapping: WholeBodyMapping, rounds: int) -> str:
    """Digest of everything the dynamics filter depends on (plan, internal model, settings)."""
    model, plan = mapping.model, mapping.plan
    digest = hashlib.sha256()
    for array in (
        plan.com,
        plan.foot_pos,
        plan.foot_yaw,
        plan.zmp_cart,
        model.body_mass,
        model.body_inertia,
        model.body_ipos,
        model.body_iquat,
        model.body_pos,
        model.body_quat,
        model.jnt_range,
    ):
        digest.update(np.ascontiguousarray(array).tobytes())
    digest.update(repr((plan.dt, mapping.com_iterations, rounds)).encode())
    return digest.hexdigest()
