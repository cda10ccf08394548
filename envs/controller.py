"""The 100 Hz controller loop: sense, correct, and play the programmed walk.

One :class:`Controller` runs the loop of DESIGN "One control tick". The env, ``biped walk``
and ``biped evaluate`` all drive this one loop; the modes differ only in who fills the foot
correction. Each stage is a method:

1. :meth:`Controller.observe` - this tick's plan sample (``envs/gait.py``), the sensing
   stage (``envs/sensing.py``: the tick mean of the true signals -> raw codes -> the paper's
   estimates; never simulator truth) and the mode's analytic ΔS
   (``envs/correction_stage.py``). Computed once per tick; a policy reads it before acting.
2. :meth:`Controller.tick` merges the policy action (learned/hybrid), the disturbance's
   landing offset and any extra correction into ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ) per foot
   (world frame, SPEC D9 / S2), then :meth:`Controller.foot_targets` adds it to the planned
   sole-centre poses.
3. :meth:`Controller.torso_target` - the torso pose whose whole-body CoM, with the legs at
   the IK solution, is the planned CoM (on the controller's own, nominal model: the legs are
   40 % of the mass, so a fixed torso-CoM offset would be wrong whenever a leg swings);
   the orientation is the PLANNED one (``sample.torso_rot``), never the measured one.
4. :meth:`Controller.joint_targets` - leg IK in the planned torso frame
   (:func:`envs.kinematics.leg_ik_clipped`: out-of-reach / out-of-limit targets are clipped
   and flagged, so a disturbed episode does not crash), then
   :meth:`Controller.servo_feedforward` (static deflection of the finite-stiffness servos).
5. :meth:`Controller.actuate` and :meth:`Controller.step_physics` - position-servo targets,
   the disturbance's pushes, then ``control_substeps`` physics steps (keeping the tick mean
   of the sensor signals).
6. :meth:`Controller.truth` and :meth:`Controller.grade` - simulator truth for grading only
   (``envs/truth.py``), fall detection and the count of steps completed: a planned
   touchdown counts when, ``touchdown_check_s`` after it, the robot has not fallen, the
   landed foot carries ``touchdown_min_force`` and its position relative to the other foot
   (in that foot's yaw axes) is within ``touchdown_tolerance`` of the planned relative
   position. Relative, because open loop nothing holds the heading: a 1° heading error
   drifts the absolute footholds by 5 cm in 3 m while every step is still the planned step.

Truth is read after the last substep without an extra ``mj_forward``: every position-
dependent quantity (``xpos``, contacts) is then that of the last substep's forward pass,
i.e. consistent with itself and 1 ms old.

``envs.episode.run_episode`` runs and grades whole episodes of this loop (``biped walk``).
"""

from __future__ import annotations

import hashlib
import math
import weakref
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import robot
from envs.correction_stage import CorrectionConfig, CorrectionStage, Mode
from envs.disturbances import Disturbance
from envs.gait import GaitConfig, PlanSample, WalkingPlan, plan_walk, preview_gains, run_preview
from envs.kinematics import LegGeometry, geometry_from_model, leg_ik_clipped
from envs.sensing import Estimates, Sensing, SensingConfig
from envs.truth import ContactWrenches, TruthRecord
from estimation.checks import finite_array
from estimation.rotations import exp_so3, rot_z

FloatArray = NDArray[np.float64]


# Quasi-Newton rounds of the CoM mapping from a cold start (the CoM itself, ~0.1 m from the
# torso origin) at reset: 2 mm after one round, 1 µm after two, 1e-13 m after three.
_COLD_START_ROUNDS = 4

# Dynamics-filter results by digest of their inputs: an episode loop that builds a Controller
# per episode on the same plan and model pays the ~1-2 s precomputation once.
_FILTER_CACHE: dict[str, FloatArray] = {}
_FILTER_CACHE_SIZE = 8


@dataclass(frozen=True)
class TickResult:
    """One tick: what was planned, what was commanded, what happened."""

    index: int
    sample: PlanSample
    estimates: Estimates  # what the sensing stage knew at the start of the tick
    analytic_correction: FloatArray  # (2, 6) the mode's analytic ΔS (zeros open loop)
    applied_correction: FloatArray  # (2, 6) ΔS the IK got (analytic, action, disturbance)
    foot_target_pos: FloatArray  # (2, 3) world, correction included
    torso_target_pos: FloatArray  # (3,) world
    joint_targets: FloatArray  # (2, 6) rad
    ik_clipped: bool
    truth: TruthRecord
    fell: bool
    steps_completed: int
    done: bool  # the plan has been played to its end


@dataclass
class _PendingTouchdown:
    side: int
    check_tick: int
    planned_step: FloatArray  # landed foot relative to the other foot, other foot's yaw axes


@dataclass
class _LoopState:
    tick: int = 0
    torso_guess: FloatArray = field(default_factory=lambda: np.zeros(3))
    steps_completed: int = 0
    fell: bool = False
    pending: list[_PendingTouchdown] = field(default_factory=list)
    previous_contact: NDArray[np.bool_] = field(default_factory=lambda: np.ones(2, dtype=bool))


class Controller:
    """The programmed-walk control loop on one MuJoCo model (module docstring).

    Parameters
    ----------
    model : the compiled robot (``envs.robot.load_model`` or an edited spec).
    robot_cfg : its :class:`envs.robot.RobotConfig` (the ``controller`` section is used here).
    gait_cfg : the walk to play.
    plan : a precomputed plan (default: ``plan_walk(gait_cfg, total model mass)``). A plan
        built for another mass is how a "simplified planning model" disturbance is posed.
    internal_model : the controller's own model of the robot, used for the CoM mapping and
        the servo deflection feed-forward (default: ``model`` itself). Pass the nominal model
        when ``model`` carries mass/CoM disturbances the controller must not know about.
    sensing : the sensor hardware and estimators (default: realistic sensors).
    mode : who fills the foot correction (``envs.correction_stage``): ``open-loop``,
        ``paper``, ``kajita``, ``learned`` or ``hybrid``.
    correction : the correctors' settings (default: the embedded defaults).
    disturbance : what acts on the simulated robot and the controller does not know: pushes
        (before the substeps), landing errors (added to the commanded foot poses). Model-level
        disturbances (terrain, mass, drives) are already compiled into ``model``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_cfg: robot.RobotConfig,
        gait_cfg: GaitConfig,
        plan: WalkingPlan | None = None,
        internal_model: mujoco.MjModel | None = None,
        *,
        sensing: SensingConfig | None = None,
        mode: Mode = "open-loop",
        correction: CorrectionConfig | None = None,
        disturbance: Disturbance | None = None,
    ) -> None:
        self.model = model
        self.internal_model = internal_model if internal_model is not None else model
        self.robot_cfg = robot_cfg
        self.cfg = robot_cfg.controller
        self.gait_cfg = gait_cfg
        self.ids = robot.RobotIds.from_model(model)
        self._internal_ids = robot.RobotIds.from_model(self.internal_model)
        self.geometry: LegGeometry = geometry_from_model(self.internal_model)
        self.mass = float(mujoco.mj_getTotalmass(self.internal_model))
        self.plan = plan if plan is not None else plan_walk(gait_cfg, self.mass)
        if abs(self.plan.dt - model.opt.timestep * self.cfg.control_substeps) > 1e-9:
            raise ValueError(
                f"plan dt {self.plan.dt} s differs from control_substeps x timestep "
                f"= {self.cfg.control_substeps} x {model.opt.timestep} s"
            )
        self._scratch = mujoco.MjData(self.internal_model)
        self._body_mass = np.asarray(self.internal_model.body_mass)
        self._bias = np.zeros(self.internal_model.nv)
        self._jacp = np.zeros((3, self.internal_model.nv))
        servo = robot_cfg.servo  # nominal gains: the controller does not know the gain error
        self._kp_nominal = np.array(
            [[servo.kp.get(j) for j in robot.LEG_JOINTS] for _ in robot.SIDES]
        )
        self._kv_nominal = np.array(
            [[servo.kv.get(j) for j in robot.LEG_JOINTS] for _ in robot.SIDES]
        )
        self._state = _LoopState()
        self._data: mujoco.MjData | None = None
        self._previous_q: FloatArray | None = None
        self._lead = (self._kv_nominal / self._kp_nominal).ravel()  # kv / kp, s
        self._com_gain = self._com_gain_at_start()  # before the filter: it maps CoMs too
        self.com_offset = self._dynamics_filter()
        self.sensing = Sensing(model, self.ids, sensing or SensingConfig(), self.geometry)
        self.correction = CorrectionStage(mode, correction or CorrectionConfig())
        self.disturbance = disturbance if disturbance is not None else Disturbance()
        self._observed: tuple[int, Estimates, FloatArray] | None = None
        self._sensor_mean = np.zeros(model.nsensordata)
        # sensordata indices of each ideal FTS (force; torque), as robot.fts_true_wrench reads
        self._fts_index = np.array(
            [
                [*range(force, force + 3), *range(torque, torque + 3)]
                for force, torque in zip(
                    self.ids.fts_force_adr, self.ids.fts_torque_adr, strict=True
                )
            ]
        )
        self._joint_targets = np.zeros((2, 6))
        # the last torso_target's final IK: (its inputs, q, clipped), for joint_targets
        self._last_ik: tuple[tuple[FloatArray, ...], FloatArray, bool] | None = None
        # contact wrenches of the truth records handed out since the last step (weakly held)
        self._pending_truth: list[weakref.ref[ContactWrenches]] = []

    # ------------------------------------------------------------------ properties

    @property
    def data(self) -> mujoco.MjData:
        if self._data is None:
            raise RuntimeError("Controller.reset(data, rng) must be called before tick()")
        return self._data

    @property
    def tick_index(self) -> int:
        return self._state.tick

    @property
    def steps_completed(self) -> int:
        return self._state.steps_completed

    @property
    def fell(self) -> bool:
        return self._state.fell

    # ------------------------------------------------------------------ reset

    def reset(self, data: mujoco.MjData, rng: np.random.Generator) -> TruthRecord:
        """Stand the robot in the pose of ``plan.sample(0)``, settle it, add seeded noise.

        The joints and the torso are put at the IK solution for the planned CoM and feet
        (feet flat on z = 0), with uniform noise (± ``joint_noise_rad``) on every joint angle;
        the robot is lowered until its lowest cube touches the floor, the servos (targets:
        the noiseless pose) settle it for ``settle_s``, then uniform noise (±
        ``torso_vel_noise``) is added to the torso's linear velocity. (Joint noise put in
        after settling would shove the loaded feet across the floor in one millisecond.)
        """
        model, ids = self.model, self.ids
        self._settle_truth()
        mujoco.mj_resetData(model, data)
        self._data = data
        self._state = _LoopState()
        self._previous_q = None
        sample = self.plan.sample(0)
        foot_pos, foot_rot = self.foot_targets(sample, None)
        torso_rot = np.asarray(sample.torso_rot)
        # cold start from the CoM itself (~0.1 m off): converge before the per-tick rounds
        com = self._planned_com(sample)
        self._state.torso_guess = self._com_fixed_point(
            com, com, torso_rot, foot_pos, foot_rot, _COLD_START_ROUNDS, self._com_gain
        )[0]
        torso_pos, q = self.torso_target(sample, torso_rot, foot_pos, foot_rot)
        noise = rng.uniform(-self.cfg.joint_noise_rad, self.cfg.joint_noise_rad, q.shape)
        self._set_pose(data, torso_pos, torso_rot, q + noise)
        mujoco.mj_kinematics(model, data)
        cubes = ids.cube_geoms.ravel()
        lowest = float(np.min(data.geom_xpos[cubes, 2] - model.geom_size[cubes, 2]))
        data.qpos[ids.root_qpos + 2] -= lowest - 1e-4  # lowest cube just above the floor
        self.actuate(q, self.servo_feedforward(sample, torso_pos, torso_rot, q))
        for actuator in range(model.nu):  # drives with lag start at rest on their targets
            adr = int(model.actuator_actadr[actuator])
            if adr >= 0:
                data.act[adr] = data.ctrl[actuator]
        mujoco.mj_forward(model, data)
        for _ in range(round(self.cfg.settle_s / model.opt.timestep)):
            mujoco.mj_step(model, data)
        rest = np.empty((self.cfg.calibration_ticks, model.nsensordata))
        for k in range(self.cfg.calibration_ticks):  # standing still: I3 bias, I6 vertical
            self.step_physics()
            rest[k] = self._sensor_mean
        self.sensing.reset(rng, self.plan.dt, rest)
        data.qvel[ids.root_qvel : ids.root_qvel + 3] += rng.uniform(
            -self.cfg.torso_vel_noise, self.cfg.torso_vel_noise, 3
        )
        mujoco.mj_forward(model, data)
        self._sensor_mean[:] = data.sensordata
        self._joint_targets = q.copy()
        self._observed = None
        self.correction.reset()
        self.disturbance.reset(model, data, rng)
        return self.truth()

    def _set_pose(
        self, data: mujoco.MjData, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray
    ) -> None:
        # the simulated model's ids for its data, the internal model's for the scratch data
        ids = self._internal_ids if data is self._scratch else self.ids
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(torso_rot).ravel())
        data.qpos[ids.root_qpos : ids.root_qpos + 3] = torso_pos
        data.qpos[ids.root_qpos + 3 : ids.root_qpos + 7] = quat
        data.qpos[ids.joint_qpos.ravel()] = q.ravel()

    # ------------------------------------------------------------------ the tick

    def observe(self) -> tuple[PlanSample, Estimates, FloatArray]:
        """The sensing and analytic-correction stages of this tick (computed once per tick).

        Returns the plan sample, the estimates (from the sensors' raw codes, never simulator
        truth) and the mode's analytic ΔS (2, 6). A policy reads these before it acts.
        """
        sample = self.plan_stage()
        if self._observed is None or self._observed[0] != self._state.tick:
            estimates = self.sensing.read(self._sensor_mean, self._joint_targets)
            analytic = self.correction.analytic(sample, estimates, self.plan.dt)
            self._observed = (self._state.tick, estimates, analytic)
        return sample, self._observed[1], self._observed[2]

    def tick(
        self, foot_correction: FloatArray | None = None, *, action: FloatArray | None = None
    ) -> TickResult:
        """One 100 Hz tick: sense -> correct -> foot and torso targets -> IK -> servos -> physics.

        Parameters
        ----------
        foot_correction : (2, 6) optional extra ΔS per foot [left, right] = (Δx, Δy, Δz, Δα,
            Δβ, Δγ), world frame (rotation vector about the sole centre), added to the
            planned pose on top of the mode's correction (tests, experiments).
        action : (2, 6) policy action in [-1, 1] (``learned``/``hybrid`` modes only).
        """
        extra = (
            None
            if foot_correction is None
            else finite_array(foot_correction, "foot_correction", (2, 6))
        )
        sample, estimates, analytic = self.observe()
        correction = self.correction.combine(analytic, action)
        correction = correction + self.disturbance.foot_offset(sample)
        if extra is not None:
            correction = correction + extra
        foot_pos, foot_rot = self.foot_targets(sample, correction)
        torso_rot = np.asarray(sample.torso_rot)
        torso_pos, q = self.torso_target(sample, torso_rot, foot_pos, foot_rot)
        q, clipped = self.joint_targets(torso_pos, torso_rot, foot_pos, foot_rot)
        torque = self.servo_feedforward(sample, torso_pos, torso_rot, q)
        self.actuate(q, torque)
        self._joint_targets = q
        self.disturbance.before_substeps(self.data, sample.t)
        self.step_physics()
        truth = self.truth()
        self.grade(sample, truth)
        self._state.tick += 1
        return TickResult(
            index=self._state.tick - 1,
            sample=sample,
            estimates=estimates,
            analytic_correction=analytic,
            applied_correction=correction,
            foot_target_pos=foot_pos,
            torso_target_pos=torso_pos,
            joint_targets=q,
            ik_clipped=clipped,
            truth=truth,
            fell=self._state.fell,
            steps_completed=self._state.steps_completed,
            done=self._state.tick >= len(self.plan),
        )

    # ------------------------------------------------------------------ stages

    def plan_stage(self) -> PlanSample:
        """The plan at this tick (after the plan's end: its final stance)."""
        return self.plan.sample(min(self._state.tick, len(self.plan) - 1))

    def foot_targets(
        self, sample: PlanSample, correction: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """Planned sole-centre poses (world) [left, right], plus ΔS when given."""
        pos = np.array(sample.foot_pos, dtype=np.float64)
        rot = np.stack([rot_z(float(yaw)) for yaw in sample.foot_yaw])
        if correction is not None:
            pos = pos + correction[:, :3]
            rot = np.stack([exp_so3(correction[j, 3:]) @ rot[j] for j in range(2)])
        return pos, rot

    def torso_target(
        self,
        sample: PlanSample,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """Torso position putting the whole-body CoM at the planned CoM, and the leg angles.

        Quasi-Newton iteration ``p ← p + G (c_planned − c_model(p))`` with the legs at the IK
        solution for each guess, started from the last tick's answer (``com_iterations``
        rounds). ``G`` is the inverse of ``∂c_model/∂p`` (legs re-solved, feet held) at the
        plan's first pose (:meth:`_com_gain_at_start`): the map is nearly linear (moving the
        torso moves 60 % of the mass rigidly and the legs partly), so one round lands within
        0.06 mm of the converged answer on the walk, where the plain fixed point ``G = I``
        (error ×0.2 per round) needed three rounds for 0.03 mm.
        """
        guess, q, clipped = self._com_fixed_point(
            self._planned_com(sample), self._state.torso_guess, torso_rot, foot_pos, foot_rot,
            self.cfg.com_iterations, self._com_gain,
        )  # fmt: skip
        self._state.torso_guess = guess
        # the tick's joint_targets call has exactly these inputs: keep the answer for it
        inputs = (guess, torso_rot, foot_pos, foot_rot)
        self._last_ik = (tuple(np.array(a, dtype=np.float64) for a in inputs), q.copy(), clipped)
        return guess, q

    # ------------------------------------------------------------------ dynamics filter

    def multibody_zmp(self, com_offset: FloatArray) -> FloatArray:
        """ZMP (N, 2) of the whole multibody motion the plan commands, on the internal model.

        Every tick's pose comes from the CoM mapping and IK of the plan (with ``com_offset``
        (N, 2) added to the planned CoM); velocities by central differences; then
        ``p = c − c_z c̈/(g + z̈) ∓ L̇/(m (g + z̈))`` with L the angular momentum about the CoM
        (``p_x`` takes −L̇_y, ``p_y`` takes +L̇_x). The cart-table plan omits L̇: the heavy legs
        swinging under a torso that moves the other way to hold the CoM.
        """
        model, data, ids = self.internal_model, self._scratch, self._internal_ids
        plan = self.plan
        n = len(plan)
        qpos = np.empty((n, model.nq))
        com = np.empty((n, 3))
        guess = np.asarray(plan.com[0], dtype=np.float64).copy()
        for i in range(n):
            sample = plan.sample(i)
            foot_pos, foot_rot = self.foot_targets(sample, None)
            torso_rot = np.asarray(sample.torso_rot)
            target = np.asarray(sample.com, dtype=np.float64).copy()
            target[:2] += com_offset[i]
            guess, q, _ = self._com_fixed_point(
                target, guess, torso_rot, foot_pos, foot_rot,
                max(self.cfg.com_iterations, 1), self._com_gain,
            )  # fmt: skip
            self._set_pose(data, guess, torso_rot, q)
            qpos[i] = data.qpos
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
        vertical = self.mass * (gravity + com_acc[:, 2])
        zmp = np.empty((n, 2))
        zmp[:, 0] = com[:, 0] - com[:, 2] * com_acc[:, 0] * self.mass / vertical
        zmp[:, 0] -= angmom_rate[:, 1] / vertical
        zmp[:, 1] = com[:, 1] - com[:, 2] * com_acc[:, 1] * self.mass / vertical
        zmp[:, 1] += angmom_rate[:, 0] / vertical
        return zmp

    def _dynamics_filter(self) -> FloatArray:
        """CoM offsets (N, 2) that bring the multibody ZMP onto the plan's (Kajita 2003).

        Each round runs the plan's own preview controller on the negated multibody ZMP error
        and adds the resulting CoM motion (``dynamics_filter_iterations`` rounds, 0 = off).
        """
        plan = self.plan
        offset = np.zeros((len(plan), 2))
        rounds = self.cfg.dynamics_filter_iterations
        if rounds == 0:
            return offset
        key = self._filter_key()
        if key in _FILTER_CACHE:
            return _FILTER_CACHE[key].copy()
        gait = plan.config
        gains = preview_gains(
            plan.dt,
            gait.com_height,
            gait.gravity,
            max(1, round(gait.preview_time / plan.dt)),
            gait.preview_weight_q,
            gait.preview_weight_r,
        )
        horizon = gains.preview.shape[0]
        for _ in range(rounds):
            error = self.multibody_zmp(offset) - np.asarray(plan.zmp_cart)
            reference = np.concatenate((-error, np.zeros((horizon, 2))))
            states = run_preview(gains, reference, len(plan), start=np.zeros(2))
            offset = offset + states[:, 0, :]
        if len(_FILTER_CACHE) >= _FILTER_CACHE_SIZE:
            _FILTER_CACHE.pop(next(iter(_FILTER_CACHE)))
        _FILTER_CACHE[key] = offset.copy()
        return offset

    def _filter_key(self) -> str:
        """Digest of everything the dynamics filter depends on (plan, internal model, cfg)."""
        model, plan = self.internal_model, self.plan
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
        digest.update(
            repr((plan.dt, self.cfg.com_iterations, self.cfg.dynamics_filter_iterations)).encode()
        )
        return digest.hexdigest()

    def _planned_com(self, sample: PlanSample) -> FloatArray:
        """The plan's CoM plus the dynamics filter's offset at this sample."""
        com = np.asarray(sample.com, dtype=np.float64).copy()
        com[:2] += self.com_offset[self.plan.index_at(sample.t)]
        return com

    def _com_fixed_point(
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
        q, clipped = self._ik(guess, torso_rot, foot_pos, foot_rot)
        for _ in range(rounds):
            guess = guess + gain @ (com_target - self._model_com(guess, torso_rot, q))
            q, clipped = self._ik(guess, torso_rot, foot_pos, foot_rot)
        return guess, q, clipped

    def _com_gain_at_start(self) -> FloatArray:
        """``G`` (3, 3): inverse of ``∂c_model/∂p_torso`` at the plan's first pose.

        Central differences (±0.1 mm) of the model CoM with the legs re-solved for the
        planned feet, at the converged torso position (plain fixed point from the planned
        CoM). The derivative barely changes along a walk (the legs' share of the CoM moves
        with their pose, by a few % of the 60 % torso share), so one matrix serves the episode.
        """
        sample = self.plan.sample(0)
        foot_pos, foot_rot = self.foot_targets(sample, None)
        torso_rot = np.asarray(sample.torso_rot)
        target = np.asarray(sample.com, dtype=np.float64)
        plain = np.eye(3)  # error x0.2 a round
        pos = self._com_fixed_point(target, target, torso_rot, foot_pos, foot_rot, 12, plain)[0]
        step = 1e-4
        jacobian = np.empty((3, 3))
        for axis in range(3):
            delta = np.zeros(3)
            delta[axis] = step
            com_plus, com_minus = (
                self._model_com(p, torso_rot, self._ik(p, torso_rot, foot_pos, foot_rot)[0])
                for p in (pos + delta, pos - delta)
            )
            jacobian[:, axis] = (com_plus - com_minus) / (2.0 * step)
        return np.asarray(np.linalg.inv(jacobian))

    def _model_com(self, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray) -> FloatArray:
        scratch = self._scratch
        self._set_pose(scratch, torso_pos, torso_rot, q)
        mujoco.mj_kinematics(self.internal_model, scratch)
        return self._body_mass @ scratch.xipos / self.mass

    def _ik(
        self,
        torso_pos: FloatArray,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
    ) -> tuple[FloatArray, bool]:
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

    def joint_targets(
        self,
        torso_pos: FloatArray,
        torso_rot: FloatArray,
        foot_pos: FloatArray,
        foot_rot: FloatArray,
    ) -> tuple[FloatArray, bool]:
        """Leg IK (2, 6) in the planned torso frame; flag if any target had to be clipped.

        The IK is a pure function of its inputs: when they equal those of the last round of
        :meth:`torso_target` (always, within a tick) its answer is returned, not recomputed.
        """
        last = self._last_ik
        if last is not None and all(
            _same(given, kept)
            for given, kept in zip((torso_pos, torso_rot, foot_pos, foot_rot), last[0], strict=True)
        ):
            return last[1].copy(), last[2]
        return self._ik(torso_pos, torso_rot, foot_pos, foot_rot)

    def servo_feedforward(
        self, sample: PlanSample, torso_pos: FloatArray, torso_rot: FloatArray, q: FloatArray
    ) -> FloatArray:
        """Joint torques (2, 6) the planned pose needs, quasi-statically, on the internal model.

        ``τ = g(q) − Σ_j J_jᵀ F*_j``: gravity on every link minus the planned ground forces,
        F*_j (the plan's normal forces, plus its horizontal share of ``m c̈`` planned) at each
        planned sole centre. :meth:`actuate` turns them into target offsets ``τ/kp`` so the
        finite-stiffness servos do not sag by a load-dependent angle: without it the stance
        hip roll drops ≈0.7° in a step at every lift-off and rocks the robot on its feet.
        Returns zeros when ``deflection_compensation`` is off.
        """
        if not self.cfg.deflection_compensation:
            return np.zeros((2, 6))
        model, data, ids = self.internal_model, self._scratch, self._internal_ids
        self._set_pose(data, torso_pos, torso_rot, q)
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

    def actuate(self, q: FloatArray, torque: FloatArray | None = None) -> None:
        """Position-servo targets (the drives' lag and gain error live in the actuators).

        With ``velocity_feedforward`` the target is led by ``(kv/kp) q̇*`` (q̇* the backward
        difference of the joint targets), so the servo force is ``kp (q* − q) + kv (q̇* − q̇)``:
        MuJoCo's position actuator damps the absolute joint velocity, which would otherwise
        make a well-damped servo lag a moving target by kv/kp seconds.
        """
        flat = q.ravel()
        offset = 0.0 if torque is None else torque.ravel() / self._kp_nominal.ravel()
        if self._previous_q is None:
            self._previous_q = flat.copy()
        target = flat
        if self.cfg.velocity_feedforward:
            target = flat + self._lead * (flat - self._previous_q) / self.plan.dt
        self._previous_q = flat.copy()
        self.data.ctrl[self.ids.actuator_ids.ravel()] = target + offset

    def step_physics(self) -> None:
        """``control_substeps`` physics steps; keeps the tick mean of the sensor signals.

        The hardware samples its sensors once per tick behind analog anti-aliasing filters;
        the tick mean stands for them (a single 1 kHz sample would alias the contact and
        servo vibration into the 100 Hz codes, and into R_n's integration).
        """
        model, data = self.model, self.data
        if self._pending_truth:
            self._settle_truth()
        total = self._sensor_mean
        total[:] = 0.0
        # one view of MjData's sensor buffer (mj_step writes into it in place; each
        # ``data.sensordata`` read builds a new view), and the accumulation in place
        sensordata = data.sensordata
        step, add = mujoco.mj_step, np.add
        for _ in range(self.cfg.control_substeps):
            step(model, data)
            add(total, sensordata, out=total)
        total /= self.cfg.control_substeps

    def truth(self) -> TruthRecord:
        """Simulator truth now; its contact wrenches are computed when first read."""
        model, data, ids = self.model, self.data, self.ids
        torso = ids.torso_body
        contact = ContactWrenches((model, data, ids))
        self._pending_truth.append(weakref.ref(contact))
        return TruthRecord(
            time=float(data.time),
            torso_pos=data.xpos[torso].copy(),
            torso_rot=data.xmat[torso].reshape(3, 3).copy(),
            torso_vel=data.qvel[ids.root_qvel : ids.root_qvel + 3].copy(),
            com=data.subtree_com[torso].copy(),
            foot_pos=data.site_xpos[ids.sole_centre_sites].copy(),
            foot_rot=data.site_xmat[ids.sole_centre_sites].reshape(2, 3, 3).copy(),
            fts_wrench=-self._sensor_mean[self._fts_index],  # = robot.fts_true_wrench per foot
            _contact=contact,
        )

    def _settle_truth(self) -> None:
        """Compute the contact wrenches of the truth records still held, before ``data`` moves.

        A record nobody holds any more (the bench, a loop that drops its tick results) is
        gone from the weak references and costs nothing.
        """
        data = self._data
        for ref in self._pending_truth:
            contact = ref()
            if (
                contact is not None
                and contact.pending
                and data is not None
                and contact.data_is(data)
            ):
                contact.value()
        self._pending_truth.clear()

    def grade(self, sample: PlanSample, truth: TruthRecord) -> None:
        """Fall detection and the count of completed steps (module docstring, stage 6)."""
        state, cfg = self._state, self.cfg
        tilt = _tilt(truth.torso_rot)
        if truth.torso_pos[2] < cfg.fall_height or tilt > cfg.fall_tilt:
            state.fell = True
        contact = np.asarray(sample.contact)
        check_delay = round(cfg.touchdown_check_s / self.plan.dt)
        for j in range(2):
            if contact[j] and not state.previous_contact[j]:
                planned = _relative_step(
                    np.asarray(sample.foot_pos), float(sample.foot_yaw[1 - j]), j
                )
                state.pending.append(_PendingTouchdown(j, state.tick + check_delay, planned))
        state.previous_contact = contact.copy()
        still_pending = []
        for touchdown in state.pending:
            if state.tick < touchdown.check_tick:
                still_pending.append(touchdown)
                continue
            j = touchdown.side
            other_yaw = float(np.arctan2(truth.foot_rot[1 - j, 1, 0], truth.foot_rot[1 - j, 0, 0]))
            step = _relative_step(truth.foot_pos, other_yaw, j)
            error = float(np.linalg.norm(step - touchdown.planned_step))
            load = float(truth.contact_wrench[touchdown.side, 2])
            if (
                not state.fell
                and error < cfg.touchdown_tolerance
                and load > cfg.touchdown_min_force
            ):
                state.steps_completed += 1
        state.pending = still_pending


def _tilt(rotation: FloatArray) -> float:
    """``tilt_between(rotation, I)`` in scalars: the angle of the body's world-up from its z."""
    up_x, up_y, up_z = rotation[2].tolist()
    return math.atan2(math.sqrt(up_x * up_x + up_y * up_y), up_z)


def _same(given: FloatArray, kept: FloatArray) -> bool:
    """``given`` has the shape and bit for bit the values of ``kept`` (float64)."""
    array = np.asarray(given, dtype=np.float64)
    return array.shape == kept.shape and array.tobytes() == kept.tobytes()


def _relative_step(foot_pos: FloatArray, other_yaw: float, side: int) -> FloatArray:
    """Horizontal position of foot ``side`` seen from the other foot, in its yaw axes."""
    delta = foot_pos[side, :2] - foot_pos[1 - side, :2]
    c, s = np.cos(other_yaw), np.sin(other_yaw)
    return np.array([c * delta[0] + s * delta[1], -s * delta[0] + c * delta[1]])
