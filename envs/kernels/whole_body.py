"""The whole-body mapping (``envs/whole_body.py``), compiled: foot targets with ΔS, the CoM
fixed point with its leg IK, the servo feed-forward (libmujoco's functions on the internal
model's scratch data, as the readable code calls them through the bindings).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.kernels.kinematics import both_legs_ik
from envs.kernels.native import (
    matmul33,
    matvec,
    matvec_t,
    mj_com_pos,
    mj_com_vel,
    mj_jac_site,
    mj_kinematics,
    mj_rne,
    mju_mat2quat,
)
from envs.kernels.runtime import jit
from envs.kernels.scalars import exp_so3_into

FloatArray = NDArray[np.float64]


@jit
def foot_targets(
    planned_pos: FloatArray,
    planned_rot: FloatArray,
    correction: FloatArray,
    pos: FloatArray,
    rot: FloatArray,
    work: FloatArray,
) -> None:
    """``envs.whole_body.foot_targets(sample, correction)`` into ``pos`` (2, 3), ``rot`` (2, 3, 3).

    ``planned_rot`` (2, 3, 3) is the plan's ``rot_z`` of each foot yaw (cached per tick by the
    mapping); ``work`` is scratch (≥ 9 floats).
    """
    turn = work[0:9].reshape(3, 3)
    for j in range(2):
        for i in range(3):
            pos[j, i] = planned_pos[j, i] + correction[j, i]
        exp_so3_into(correction[j, 3], correction[j, 4], correction[j, 5], turn)
        matmul33(turn, planned_rot[j], rot[j])


@jit
def _set_pose(
    qpos: FloatArray,
    root: int,
    joint_qpos: NDArray[np.int64],
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    q: FloatArray,
    quat: FloatArray,
) -> None:
    """``envs.whole_body.set_pose`` on the scratch data's ``qpos``."""
    quat[:] = 0.0
    mju_mat2quat(quat.ctypes.data, torso_rot.ctypes.data)
    for i in range(3):
        qpos[root + i] = torso_pos[i]
    for i in range(4):
        qpos[root + 3 + i] = quat[i]
    flat = q.ravel()
    for i in range(joint_qpos.size):
        qpos[joint_qpos[i]] = flat[i]


@jit
def torso_target(
    model: int,
    data: int,
    qpos: FloatArray,
    xipos: FloatArray,
    body_mass: FloatArray,
    mass: float,
    root: int,
    joint_qpos: NDArray[np.int64],
    com_target: FloatArray,
    guess: FloatArray,
    torso_rot: FloatArray,
    foot_pos: FloatArray,
    foot_rot: FloatArray,
    rounds: int,
    gain: FloatArray,
    g: FloatArray,
    pos: FloatArray,
    q: FloatArray,
) -> int:
    """``WholeBodyMapping.com_fixed_point`` into ``pos`` (3,) and ``q`` (2, 6).

    Returns 1 if the last IK was clipped, 0 if not, 4 if an IK target was not finite (the
    caller then runs the readable path, which raises its error).
    """
    work = np.empty(32)
    com = np.empty(3)
    error = np.empty(3)
    step = np.empty(3)
    quat = np.empty(4)
    for i in range(3):
        pos[i] = guess[i]
    status = both_legs_ik(pos, torso_rot, foot_pos, foot_rot, g, q, work)
    if status == 4:
        return status
    for _ in range(rounds):
        _set_pose(qpos, root, joint_qpos, pos, torso_rot, q, quat)
        mj_kinematics(model, data)
        matvec_t(xipos, body_mass, com)  # body_mass @ xipos
        for i in range(3):
            error[i] = com_target[i] - com[i] / mass
        matvec(gain, error, step)
        for i in range(3):
            pos[i] = pos[i] + step[i]
        status = both_legs_ik(pos, torso_rot, foot_pos, foot_rot, g, q, work)
        if status == 4:
            return status
    return status


@jit
def servo_feedforward(
    model: int,
    data: int,
    qpos: FloatArray,
    qvel: FloatArray,
    root: int,
    joint_qpos: NDArray[np.int64],
    joint_qvel: NDArray[np.int64],
    sites: NDArray[np.int64],
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    q: FloatArray,
    normal: FloatArray,
    com_acc: FloatArray,
    mass: float,
    bias: FloatArray,
    jacp: FloatArray,
    out: FloatArray,
) -> None:
    """``WholeBodyMapping.servo_feedforward`` (deflection compensation on) into ``out`` (2, 6)."""
    quat = np.empty(4)
    force = np.empty(3)
    pulled = np.empty(bias.size)
    _set_pose(qpos, root, joint_qpos, torso_pos, torso_rot, q, quat)
    qvel[:] = 0.0
    mj_kinematics(model, data)
    mj_com_pos(model, data)
    mj_com_vel(model, data)
    mj_rne(model, data, 0, bias.ctypes.data)
    generalized = bias.copy()
    total = normal[0] + normal[1]
    h0, h1 = mass * com_acc[0], mass * com_acc[1]
    for j in range(2):
        if normal[j] <= 0.0:
            continue
        force[0] = h0 * normal[j] / total
        force[1] = h1 * normal[j] / total
        force[2] = normal[j]
        mj_jac_site(model, data, jacp.ctypes.data, 0, sites[j])
        matvec_t(jacp, force, pulled)
        for i in range(generalized.size):
            generalized[i] = generalized[i] - pulled[i]
    flat = out.ravel()
    for i in range(joint_qvel.size):
        flat[i] = generalized[joint_qvel[i]]
