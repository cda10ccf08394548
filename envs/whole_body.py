"""The whole-body mapping of a control tick: feet and CoM targets -> torso pose -> leg joints.

Everything here runs on the controller's own, nominal model of the robot (``internal_model``),
never on the simulated (possibly disturbed) one: the controller does not know the
disturbance (README, "How it is built").

- :meth:`WholeBodyMapping.foot_targets`: the planned sole-centre poses plus ΔS (SPEC D9, S2).
- :meth:`WholeBodyMapping.torso_target`: the torso position whose whole-body CoM, with the
  legs at the IK solution, is the planned CoM (the legs are 40 % of the mass, so a fixed
  torso-CoM offset would be wrong whenever a leg swings); the orientation is the PLANNED one.
  Its last round's leg IK in the planned torso frame is the tick's joint targets
  (:meth:`WholeBodyMapping.ik`, :func:`envs.kinematics.leg_ik_clipped`: out-of-reach /
  out-of-limit targets are clipped and flagged, so a disturbed episode does not crash).
- :meth:`WholeBodyMapping.servo_feedforward`: the static deflection of the finite-stiffness
  servos under the planned loads.

The mapping is built once per plan and model (its CoM gain is a property of the plan's first
pose) and holds no episode state: the controller keeps the torso warm start, so one mapping
serves any number of controllers. (Its scratch ``MjData`` is fully rewritten by every use.)

The three per-tick methods run compiled kernels when ``envs.kernels`` is enabled
(:mod:`envs.kernels`: the same arithmetic, numpy's BLAS calls and MuJoCo's C functions, so
the same bits; ``tests/test_kernels.py`` binds them); the readable code below is what they
compute, and what runs without numba.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import kernels, robot
from envs.gait import PlanSample, WalkingPlan
from envs.kernels import whole_body as compiled
from envs.kernels.layouts import leg_constants
from envs.kinematics import LegGeometry, geometry_from_model, leg_ik_clipped
from estimation.rotations import exp_so3, rot_z

FloatArray = NDArray[np.float64]

# Quasi-Newton rounds of the CoM mapping from a cold start (the CoM itself, ~0.1 m from the
# torso origin) at reset: 2 mm after one round, 1 µm after two, 1e-13 m after three.
COLD_START_ROUNDS = 4
# Plain fixed-point rounds (G = I, error x0.2 a round) behind the CoM gain's linearisation point.
_GAIN_POINT_ROUNDS = 12
_GAIN_STEP_M = 1e-4  # central-difference step of the CoM Jacobian


def set_pose(
    data: mujoco.MjData,
    ids: robot.RobotIds,
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    q: FloatArray,
) -> None:
    """Write a torso pose (world) and the leg angles (2, 6) into ``data.qpos``."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(torso_rot).ravel())
    data.qpos[ids.root_qpos : ids.root_qpos + 3] = torso_pos
    data.qpos[ids.root_qpos + 3 : ids.root_qpos + 7] = quat
    data.qpos[ids.joint_qpos.ravel()] = q.ravel()


def foot_targets(
    sample: PlanSample, correction: FloatArray | None
) -> tuple[FloatArray, FloatArray]:
    """Planned sole-centre poses (world) [left, right], plus ΔS (2, 6) when given.

    ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ) per foot: a world-frame translation and a rotation vector
    about the sole centre, applied on the left of the planned orientation (SPEC D9, S2).
    """
    pos = np.array(sample.foot_pos, dtype=np.float64)
    rot = np.stack([rot_z(float(yaw)) for yaw in sample.foot_yaw])
    if correction is not None:
        pos = pos + correction[:, :3]
        rot = np.stack([exp_so3(correction[j, 3:]) @ rot[j] for j in range(2)])
    return pos, rot


class TorsoTarget(NamedTuple):
    """:meth:`WholeBodyMapping.torso_target`'s answer."""

    torso_pos: FloatArray  # (3,) world
    q: FloatArray  # (2, 6) leg joint targets, rad
    clipped: bool  # an IK target was out of reach or beyond a joint limit, and clipped


class WholeBodyMapping:
    """Torso target, leg IK and servo feed-forward on the controller's internal model.

    Parameters
    ----------
    internal_model : the controller's own (nominal) model of the robot.
    plan : the walk; its first pose is where the CoM gain is linearised.
    com_iterations : quasi-Newton rounds of the CoM mapping per tick
        (``RobotConfig.controller.com_iterations``).
    deflection_compensation : whether :meth:`servo_feedforward` returns the planned static
        torques (else zeros).
    com_offset : (N, 2) offsets added to the plan's CoM (the dynamics filter,
        :mod:`envs.plan_refinement`); default none. Settable once known.
    """

    def __init__(
        self,
        internal_model: mujoco.MjModel,
        plan: WalkingPlan,
        *,
        com_iterations: int,
        deflection_compensation: bool,
        com_offset: FloatArray | None = None,
    ) -> None:
        self.model = internal_model
        self.ids = robot.RobotIds.from_model(internal_model)
        self.geometry: LegGeometry = geometry_from_model(internal_model)
        self.mass = float(mujoco.mj_getTotalmass(internal_model))
        self.plan = plan
        self.com_iterations = com_iterations
        self.deflection_compensation = deflection_compensation
        self._scratch = mujoco.MjData(internal_model)
        self._body_mass = np.asarray(internal_model.body_mass)
        self._bias = np.zeros(internal_model.nv)
        self._jacp = np.zeros((3, internal_model.nv))
        self.com_gain = self._com_gain_at_start()
        self.com_offset = np.zeros((len(plan), 2)) if com_offset is None else com_offset
        # the compiled kernels' constants and views (envs.kernels); the planned foot rotations
        # rot_z(yaw) by yaw pair, computed by the readable code once
        self._leg_constants = leg_constants(self.geometry)
        self._joint_qpos = np.ascontiguousarray(self.ids.joint_qpos.ravel(), dtype=np.int64)
        self._joint_qvel = np.ascontiguousarray(self.ids.joint_qvel.ravel(), dtype=np.int64)
        self._sole_sites = np.ascontiguousarray(self.ids.sole_centre_sites, dtype=np.int64)
        self._planned_rot: dict[tuple[float, float], FloatArray] = {}

    # ------------------------------------------------------------------ the tick's stages

    def initial_pose(self, sample: PlanSample) -> tuple[FloatArray, FloatArray]:
        """The torso position and leg angles (2, 6) of ``sample``'s planned pose (reset).

        Feet as planned, no correction; the CoM mapping converged from a cold start (the
        CoM itself), then one tick's :meth:`torso_target` from there.
        """
        foot_pos, foot_rot = foot_targets(sample, None)
        torso_rot = np.asarray(sample.torso_rot)
        com = self.planned_com(sample)
        guess = self.com_fixed_point(
            com, com, torso_rot, foot_pos, foot_rot, COLD_START_ROUNDS, self.com_gain
        )[0]
        target = self.torso_target(sample, torso_rot, foot_pos, foot_rot, guess)
        return target.torso_pos, target.q

    def foot_targets(
        self, sample: PlanSample, correction: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """:func:`foot_targets`: planned sole-centre poses, plus ΔS when given."""
        if correction is None or not kernels.enabled():
            return foot_targets(sample, correction)
        yaw = sample.foot_yaw
        key = (float(yaw[0]), float(yaw[1]))
        planned_rot = self._planned_rot.get(key)
        if planned_rot is None:
            planned_rot = self._planned_rot[key] = foot_targets(sample, None)[1]
        pos, rot = np.empty((2, 3)), np.empty((2, 3, 3))
        compiled.foot_targets(
            np.asarray(sample.foot_pos, dtype=np.float64), planned_rot,
            np.ascontiguousarray(correction, dtype=np.float64), pos, rot, np.empty(9),
        )  # fmt: skip
        return pos, rot

    def planned_com(self, sample: PlanSample) -> FloatArray:
        """The plan's CoM plus the dynamics filter's offset at this sample."""
        com = np.asarray(sample.com, dtype=np.float64).copy()
        com[:2] += self.com_offset[self.plan.index_at(sample.t)]
        return com

    def torso_target(
        self,
        sample: PlanSample,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
        guess: FloatArray,
    ) -> TorsoTarget:
        """Torso position putting the whole-body CoM at the planned CoM, and the leg IK.

        Quasi-Newton iteration ``p ← p + G (c_planned − c_model(p))`` with the legs at the IK
        solution for each guess, started from ``guess`` (the last tick's answer;
        ``com_iterations`` rounds). ``G`` is the inverse of ``∂c_model/∂p`` (legs re-solved,
        feet held) at the plan's first pose (:meth:`_com_gain_at_start`): the map is nearly
        linear (moving the torso moves 60 % of the mass rigidly and the legs partly), so one
        round lands within 0.06 mm of the converged answer on the walk, where the plain
        fixed point ``G = I`` (error ×0.2 per round) needed three rounds for 0.03 mm. The leg
        IK of the last round is the tick's joint targets.
        """
        if kernels.enabled():
            compiled = self._torso_target_compiled(sample, torso_rot, foot_pos, foot_rot, guess)
            if compiled is not None:
                return compiled
        pos, q, clipped = self.com_fixed_point(
            self.planned_com(sample), guess, torso_rot, foot_pos, foot_rot,
            self.com_iterations, self.com_gain,
        )  # fmt: skip
        return TorsoTarget(pos, q, clipped)

    def servo_feedforward(
        self, sample: PlanSample, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray
    ) -> FloatArray:
        """Joint torques (2, 6) the planned pose needs, quasi-statically, on the internal model.

        ``τ = g(q) − Σ_j J_jᵀ F*_j``: gravity on every link minus the planned ground forces,
        F*_j (the plan's normal forces, plus its horizontal share of ``m c̈`` planned) at each
        planned sole centre. The physics stage turns them into target offsets ``τ/kp`` so the
        finite-stiffness servos do not sag by a load-dependent angle: without it the stance
        hip roll drops ≈0.7° in a step at every lift-off and rocks the robot on its feet.
        Returns zeros when ``deflection_compensation`` is off.
        """
        if not self.deflection_compensation:
            return np.zeros((2, 6))
        if kernels.enabled():
            return self._servo_feedforward_compiled(sample, torso_pos, torso_rot, q)
        model, data, ids = self.model, self._scratch, self.ids
        set_pose(data, ids, torso_pos, torso_rot, q)
        data.qvel[:] = 0.0
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 0, self._bias)
        generalized = self._bias.copy()
        normal = np.asarray(sample.normal_force_pred, dtype=np.float64)
        total = float(normal.sum())
        horizontal = self.mass * np.asarray(sample.com_acc, dtype=np.float64)[:2]
        for j in range(2):
            if normal[j] <= 0.0:
                continue
            force = np.array([*(horizontal * normal[j] / total), normal[j]])
            mujoco.mj_jacSite(model, data, self._jacp, None, int(ids.sole_centre_sites[j]))
            generalized -= self._jacp.T @ force
        return generalized[ids.joint_qvel]

    # ------------------------------------------------------------------ compiled paths

    def _torso_target_compiled(
        self,
        sample: PlanSample,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
        guess: FloatArray,
    ) -> TorsoTarget | None:
        """:meth:`torso_target` by ``envs.kernels.whole_body.torso_target`` (same bits);
        ``None`` when an IK target is not finite (the readable path then raises its error)."""
        scratch = self._scratch
        pos, q = np.empty(3), np.empty((2, 6))
        status = compiled.torso_target(
            self.model._address, scratch._address, scratch.qpos, scratch.xipos,
            self._body_mass, self.mass, self.ids.root_qpos, self._joint_qpos,
            self.planned_com(sample), np.ascontiguousarray(guess, dtype=np.float64),
            np.ascontiguousarray(torso_rot, dtype=np.float64),
            np.ascontiguousarray(foot_pos, dtype=np.float64),
            np.ascontiguousarray(foot_rot, dtype=np.float64), self.com_iterations,
            self.com_gain, self._leg_constants, pos, q,
        )  # fmt: skip
        if status == 4:
            return None
        return TorsoTarget(pos, q, bool(status))

    def _servo_feedforward_compiled(
        self, sample: PlanSample, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray
    ) -> FloatArray:
        """:meth:`servo_feedforward` by ``envs.kernels.whole_body.servo_feedforward`` (same
        bits)."""
        scratch = self._scratch
        out = np.empty((2, 6))
        compiled.servo_feedforward(
            self.model._address, scratch._address, scratch.qpos, scratch.qvel,
            self.ids.root_qpos, self._joint_qpos, self._joint_qvel, self._sole_sites,
            np.ascontiguousarray(torso_pos, dtype=np.float64),
            np.ascontiguousarray(torso_rot, dtype=np.float64),
            np.ascontiguousarray(q, dtype=np.float64),
            np.asarray(sample.normal_force_pred, dtype=np.float64),
            np.asarray(sample.com_acc, dtype=np.float64), self.mass, self._bias, self._jacp, out,
        )  # fmt: skip
        return out

    # ------------------------------------------------------------------ building blocks

    def com_fixed_point(
        self,
        com_target: FloatArray,
        guess: FloatArray,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
        rounds: int,
        gain: FloatArray,
    ) -> tuple[FloatArray, FloatArray, bool]:
        """``rounds`` rounds ``p ← p + gain (c_target − c_model(p))`` from ``guess``.

        Returns the torso position, the leg IK (2, 6) at it and the IK's clipped flag.
        """
        q, clipped = self.ik(guess, torso_rot, foot_pos, foot_rot)
        for _ in range(rounds):
            guess = guess + gain @ (com_target - self.model_com(guess, torso_rot, q))
            q, clipped = self.ik(guess, torso_rot, foot_pos, foot_rot)
        return guess, q, clipped

    def model_com(self, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray) -> FloatArray:
        """Whole-body CoM (3,) of the internal model in this pose."""
        scratch = self._scratch
        set_pose(scratch, self.ids, torso_pos, torso_rot, q)
        mujoco.mj_kinematics(self.model, scratch)
        return self._body_mass @ scratch.xipos / self.mass

    def pose_qpos(self, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray) -> FloatArray:
        """The internal model's ``qpos`` (nq,) of this pose (a copy)."""
        set_pose(self._scratch, self.ids, torso_pos, torso_rot, q)
        return np.array(self._scratch.qpos)

    def ik(
        self,
        torso_pos: FloatArray,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
    ) -> tuple[FloatArray, bool]:
        """Both legs' IK (2, 6) for sole poses in the world and a torso pose; clipped flag."""
        q = np.empty((2, 6))
        clipped = False
        for j, side in enumerate(robot.SIDES):
            result = leg_ik_clipped(
                side,
                torso_rot.T @ (foot_pos[j] - torso_pos),
                torso_rot.T @ foot_rot[j],
                self.geometry,
            )
            q[j] = result.q
            clipped = clipped or result.reach_clipped or result.limits_clipped
        return q, clipped

    def _com_gain_at_start(self) -> FloatArray:
        """``G`` (3, 3): inverse of ``∂c_model/∂p_torso`` at the plan's first pose.

        Central differences (±0.1 mm) of the model CoM with the legs re-solved for the
        planned feet, at the converged torso position (plain fixed point from the planned
        CoM). The derivative barely changes along a walk (the legs' share of the CoM moves
        with their pose, by a few % of the 60 % torso share), so one matrix serves the episode.
        """
        sample = self.plan.sample(0)
        foot_pos, foot_rot = foot_targets(sample, None)
        torso_rot = np.asarray(sample.torso_rot)
        target = np.asarray(sample.com, dtype=np.float64)
        plain = np.eye(3)
        pos = self.com_fixed_point(
            target, target, torso_rot, foot_pos, foot_rot, _GAIN_POINT_ROUNDS, plain
        )[0]
        jacobian = np.empty((3, 3))
        for axis in range(3):
            delta = np.zeros(3)
            delta[axis] = _GAIN_STEP_M
            com_plus, com_minus = (
                self.model_com(p, torso_rot, self.ik(p, torso_rot, foot_pos, foot_rot)[0])
                for p in (pos + delta, pos - delta)
            )
            jacobian[:, axis] = (com_plus - com_minus) / (2.0 * _GAIN_STEP_M)
        return np.asarray(np.linalg.inv(jacobian))
