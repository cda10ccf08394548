"""The 100 Hz controller loop: an orchestrator of named stages (README, "How it is built").

One :class:`Controller` runs the loop; the env, ``biped walk`` and ``biped evaluate`` all
drive it, and the modes differ only in who fills the foot correction. The stages, each in
its own module:

1. plan - this tick's sample of the programmed walk (``envs/gait.py``), refined once per plan
   by the dynamics filter (``envs/plan_refinement.py``); the walk ahead is rebuilt when a step
   command moves the next touchdown (the step channel, ``envs/stepping.py``,
   ``envs/online_plan.py``);
2. :meth:`Controller.observe` - the sensing stage (``envs/sensing.py``: the tick mean of the
   true signals -> raw codes -> the paper's estimates; never simulator truth) and the mode's
   analytic ΔS (``envs/correction_stage.py``). Computed once per tick; a policy reads it
   before acting;
3. :meth:`Controller.tick` merges the policy action (learned/hybrid), the disturbance's
   landing offset and any extra correction into ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ) per foot
   (world frame, SPEC D9 / S2); a CoM action offsets the CoM reference of the tick;
4. whole-body mapping (``envs/whole_body.py``, on the controller's nominal model): foot
   targets, the torso pose whose whole-body CoM is the planned CoM, leg IK, the servo
   deflection feed-forward;
5. physics (``envs/physics.py``): servo targets, the disturbance's pushes, the substeps and
   the tick mean of the sensor signals;
6. grading (``envs/grading.py``): simulator truth (``envs/truth.py``), falls and the step
   counts, for grading only;
7. the step channel: the analytic stepper's shift (``paper-step``, or a hybrid on that
   base: ``correction/capture_point.py`` on ``envs/com_state.py``'s estimate) plus a
   policy's step action move the next touchdown; the plan is rebuilt from the next tick.

A tick in which MuJoCo found the simulation diverged (``PhysicsStage.diverged``: a bad
``qpos``, ``qvel`` or ``qacc``, after which MuJoCo resets the state) is not graded: its truth is
not the robot's (the auto-reset pose, or NaN), so the walk grader does not see it (no fall, no
step); its :class:`TickResult` says ``physics_diverged``, and so does every later tick of the
episode. Whoever drives the loop ends the episode there (``envs.episode.run_episode``, the env).

Truth is read after the last substep without an extra ``mj_forward``: every position-
dependent quantity (``xpos``, contacts) is then that of the last substep's forward pass,
i.e. consistent with itself and 1 ms old.

What is built once per walk and nominal robot (the plan, its refinement, the whole-body
mapping's CoM gain) is a :class:`WalkProgram`; an episode's controller is built on one
cheaply. ``envs.episode.run_episode`` runs and grades whole episodes of this loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import robot
from envs.com_state import com_from_soles, com_in_torso
from envs.correction_stage import CorrectionConfig, CorrectionStage, Mode
from envs.disturbances import Disturbance
from envs.gait import GaitConfig, PlanSample, WalkingPlan, plan_walk
from envs.grading import WalkGrader
from envs.physics import PhysicsStage
from envs.plan_refinement import refine
from envs.sensing import Estimates, RawCodes, Sensing, SensingConfig
from envs.stepping import OnlinePlan, StepState
from envs.truth import TruthRecord
from envs.whole_body import WholeBodyMapping, set_pose
from estimation.checks import finite_array

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TickResult:
    """One tick: what was planned, what was commanded, what happened.

    ``truth``'s contact wrenches can be read only within the tick (``envs/truth.py``).
    """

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
    steps_taken: int
    steps_on_plan: int
    done: bool  # the plan has been played to its end
    # MuJoCo flagged the state diverged in this tick or before (module docstring): the truth
    # is not the robot's and the walk grader has not seen it
    physics_diverged: bool
    step_command: FloatArray  # (3,) the next touchdown's shift asked for: Δx m, Δy m, Δt s
    replanned: bool  # the plan ahead was rebuilt after this tick
    steps_adjusted: int  # steps whose touchdown or timing a command changed so far


@dataclass(frozen=True)
class WalkProgram:
    """What the controller knows before any episode, built once per walk and nominal robot.

    ``internal_model`` is the controller's own model of the robot (the nominal one: the
    controller does not know a disturbance), ``plan`` the walk, ``mapping`` the whole-body
    mapping on that model with the dynamics filter's CoM offsets. It holds no episode
    state: any number of controllers may share one.
    """

    robot_cfg: robot.RobotConfig
    gait_cfg: GaitConfig
    internal_model: mujoco.MjModel
    plan: WalkingPlan
    mapping: WholeBodyMapping

    @classmethod
    def build(
        cls,
        robot_cfg: robot.RobotConfig,
        gait_cfg: GaitConfig,
        *,
        internal_model: mujoco.MjModel | None = None,
        plan: WalkingPlan | None = None,
    ) -> WalkProgram:
        """Load the nominal model (default), plan the walk for its mass (default), refine.

        A plan built for another mass is how a "simplified planning model" disturbance is
        posed.
        """
        model = internal_model if internal_model is not None else robot.load_model(robot_cfg)
        cfg = robot_cfg.controller
        if plan is None:
            plan = plan_walk(gait_cfg, float(mujoco.mj_getTotalmass(model)))
        if abs(plan.dt - model.opt.timestep * cfg.control_substeps) > 1e-9:
            raise ValueError(
                f"plan dt {plan.dt} s differs from control_substeps x timestep "
                f"= {cfg.control_substeps} x {model.opt.timestep} s"
            )
        mapping = WholeBodyMapping(
            model,
            plan,
            com_iterations=cfg.com_iterations,
            deflection_compensation=cfg.deflection_compensation,
        )
        refine(mapping, cfg.dynamics_filter_iterations)
        return cls(robot_cfg, gait_cfg, model, plan, mapping)

    def __deepcopy__(self, memo: dict[int, object]) -> WalkProgram:
        return self  # no episode state: a copied controller (foot calibration) shares it


class Controller:
    """The programmed-walk control loop on one simulated robot (module docstring).

    Parameters
    ----------
    model : the simulated robot (``envs.robot.load_model`` or an edited spec; disturbances
        compiled in).
    program : the walk and the controller's nominal model (:meth:`WalkProgram.build`).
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
        program: WalkProgram,
        *,
        sensing: SensingConfig | None = None,
        mode: Mode = "open-loop",
        correction: CorrectionConfig | None = None,
        disturbance: Disturbance | None = None,
    ) -> None:
        self.model = model
        self.program = program
        self.robot_cfg = program.robot_cfg
        self.cfg = program.robot_cfg.controller
        self.gait_cfg = program.gait_cfg
        self.internal_model = program.internal_model
        self.mapping = program.mapping
        dt = program.plan.dt
        if abs(dt - model.opt.timestep * self.cfg.control_substeps) > 1e-9:
            raise ValueError(
                f"plan dt {dt} s differs from control_substeps x timestep "
                f"= {self.cfg.control_substeps} x {model.opt.timestep} s"
            )
        self.physics = PhysicsStage(model, program.robot_cfg, dt)
        self.ids = self.physics.ids
        self.sensing = Sensing(model, self.ids, sensing or SensingConfig(), self.mapping.geometry)
        self.correction = CorrectionStage(mode, correction or CorrectionConfig())
        self.online = OnlinePlan(program.plan, self.correction.cfg.step)
        self.disturbance = disturbance if disturbance is not None else Disturbance()
        self.walk_grader = WalkGrader(self.cfg, dt)
        # a sensor fault (envs/disturbances/sensor_fault.py) changes the raw codes before the
        # estimators
        self._faulty = self.disturbance.corrupts_codes
        self._code_scales = self.sensing.code_scales
        self._tick = 0
        self._observed: tuple[int, Estimates, FloatArray] | None = None
        self._joint_targets = np.zeros((2, 6))
        self._torso_guess = np.zeros(3)  # the CoM mapping's warm start: last tick's torso
        # the CoM in the torso frame at the commanded pose (the stepper's CoM estimate)
        self._com_in_torso = np.zeros(3)
        self._analytic_step = np.zeros(3)
        self._dcm_tick = -1  # the tick of the stepper's last DCM estimate
        self._imu_in_torso = np.asarray(model.site_pos[self.ids.imu_site], dtype=np.float64)
        self._omega = float(np.sqrt(self.gait_cfg.gravity / self.gait_cfg.com_height))

    # ------------------------------------------------------------------ properties

    @property
    def plan(self) -> WalkingPlan:
        """The walk being played: the program's plan, rebuilt ahead by the step channel."""
        return self.online.plan

    @property
    def analytic_step(self) -> FloatArray:
        """(3,) this tick's analytic step shift (Δx m, Δy m, Δt s; zeros without a stepper)."""
        self.observe()
        return self._analytic_step

    @property
    def data(self) -> mujoco.MjData:
        return self.physics.data

    @property
    def mass(self) -> float:
        """Total mass (kg) of the controller's own (nominal) model."""
        return self.mapping.mass

    @property
    def tick_index(self) -> int:
        return self._tick

    @property
    def steps_taken(self) -> int:
        return self.walk_grader.steps_taken

    @property
    def steps_on_plan(self) -> int:
        return self.walk_grader.steps_on_plan

    @property
    def fell(self) -> bool:
        return self.walk_grader.fell

    @property
    def physics_diverged(self) -> bool:
        """Whether MuJoCo has flagged the simulation diverged since the reset
        (``PhysicsStage.diverged``)."""
        return self.physics.diverged

    # ------------------------------------------------------------------ reset

    def reset(self, data: mujoco.MjData, rng: np.random.Generator) -> TruthRecord:
        """Stand the robot in the pose of ``plan.sample(0)``, settle it, add seeded noise.

        The joints and the torso are put at the IK solution for the planned CoM and feet
        (feet flat on z = 0), with uniform noise (± ``joint_noise_rad``) on every joint angle;
        the robot is lowered until its lowest cube touches the floor, the servos (targets:
        the noiseless pose) settle it for ``settle_s``, the sensors are calibrated over
        ``calibration_ticks`` of standing still, then uniform noise (± ``torso_vel_noise``)
        is added to the torso's linear velocity. (Joint noise put in after settling would
        shove the loaded feet across the floor in one millisecond.)
        """
        model, ids, physics, cfg = self.model, self.ids, self.physics, self.cfg
        physics.reset(data)
        self._tick = 0
        self.online.reset()
        self.walk_grader.reset()
        sample = self.plan.sample(0)
        torso_rot = np.asarray(sample.torso_rot)
        torso_pos, q = self.mapping.initial_pose(sample)
        self._torso_guess = torso_pos
        self._com_in_torso = com_in_torso(self.mapping.planned_com(sample), torso_pos, torso_rot)
        noise = rng.uniform(-cfg.joint_noise_rad, cfg.joint_noise_rad, q.shape)
        set_pose(data, ids, torso_pos, torso_rot, q + noise)
        mujoco.mj_kinematics(model, data)
        cubes = ids.cube_geoms.ravel()
        lowest = float(np.min(data.geom_xpos[cubes, 2] - model.geom_size[cubes, 2]))
        data.qpos[ids.root_qpos + 2] -= lowest - 1e-4  # lowest cube just above the floor
        physics.actuate(q, self.mapping.servo_feedforward(sample, torso_pos, torso_rot, q))
        physics.start_drives_on_targets()
        mujoco.mj_forward(model, data)
        settle_steps = round(cfg.settle_s / model.opt.timestep)
        if settle_steps > 0:  # one call: MuJoCo loops the steps in C
            mujoco.mj_step(model, data, nstep=settle_steps)
        rest = np.empty((cfg.calibration_ticks, model.nsensordata))
        for k in range(cfg.calibration_ticks):  # standing still: I3 bias, I6 vertical
            physics.step()
            rest[k] = physics.sensor_mean
        self.sensing.reset(rng, self.plan.dt, rest)
        data.qvel[ids.root_qvel : ids.root_qvel + 3] += rng.uniform(
            -cfg.torso_vel_noise, cfg.torso_vel_noise, 3
        )
        physics.sample_sensors_now()
        self._joint_targets = q.copy()
        self._observed = None
        self._dcm_tick = -1
        self.correction.reset()
        self.disturbance.reset(model, data, rng)
        return physics.truth()

    # ------------------------------------------------------------------ the tick

    def plan_stage(self) -> PlanSample:
        """The plan at this tick (after the plan's end: its final stance)."""
        return self.plan.sample(min(self._tick, len(self.plan) - 1))

    def observe(self) -> tuple[PlanSample, Estimates, FloatArray]:
        """The sensing and analytic-correction stages of this tick (computed once per tick).

        Returns the plan sample, the estimates (from the sensors' raw codes, never simulator
        truth) and the mode's analytic ΔS (2, 6). A policy reads these before it acts.
        """
        sample = self.plan_stage()
        if self._observed is None or self._observed[0] != self._tick:
            corrupt = self._sensor_fault(sample.t) if self._faulty else None
            estimates = self.sensing.read(self.physics.sensor_mean, self._joint_targets, corrupt)
            analytic = self.correction.analytic(sample, estimates, self.plan.dt)
            self._observed = (self._tick, estimates, analytic)
            if self.correction.has_stepper:
                self._analytic_step = self._stepper_shift(sample, estimates)
                self._dcm_tick = self._tick
        return sample, self._observed[1], self._observed[2]

    def step_state(self) -> StepState:
        """This tick's :class:`envs.stepping.StepState`. Without a stepper the DCM estimate
        is made here, its shift unused: call it at every tick from the reset on (as the
        env's ``step_state`` observation does), since its velocity is a filtered difference
        of consecutive ticks."""
        sample, estimates, _ = self.observe()
        if self._dcm_tick != self._tick:
            self._stepper_shift(sample, estimates)
            self._dcm_tick = self._tick
        return StepState(
            dcm_error=self.correction.dcm_error,
            analytic_shift=self._analytic_step[:2].copy(),
            adjustment=self.online.adjustment(self._tick),
            time_to_touchdown=self.online.time_to_touchdown(self._tick),
        )

    def _sensor_fault(self, t: float) -> Callable[[RawCodes], RawCodes]:
        """The disturbance's sensor faults at plan time ``t``, as a change of the codes."""
        disturbance, scales = self.disturbance, self._code_scales

        def corrupt(codes: RawCodes) -> RawCodes:
            changed: RawCodes = disturbance.corrupt_codes(codes, t, scales)
            return changed

        return corrupt

    def _stepper_shift(self, sample: PlanSample, estimates: Estimates) -> FloatArray:
        """The analytic stepper's (Δx, Δy, 0) from this tick's estimates and the reference
        plan (``envs/stepping.py``): the CoM relative to the stance sole, the robot's (from
        R_n and the commanded legs) against the plan's."""
        tick = self._tick
        reference = self.online.reference_sample(tick)
        single = sample.support != "double"
        stance = (0 if sample.support == "left" else 1) if single else _coming_stance(sample)
        measured = com_from_soles(estimates, self._com_in_torso, self._imu_in_torso)[stance]
        planned_com = self.mapping.planned_com(reference)
        planned = planned_com - np.asarray(reference.foot_pos[stance])
        shift = self.correction.step_shift(
            stance=stance, single_support=single, com_from_stance=measured,
            planned_com_from_stance=planned,
            time_to_touchdown=self.online.time_to_touchdown(tick), omega=self._omega,
            dt=self.plan.dt,
        )  # fmt: skip
        return np.array([shift[0], shift[1], 0.0])

    def tick(
        self,
        foot_correction: FloatArray | None = None,
        *,
        action: FloatArray | None = None,
        step_action: FloatArray | None = None,
        com_action: FloatArray | None = None,
    ) -> TickResult:
        """One 100 Hz tick: sense -> correct -> foot and torso targets -> IK -> servos -> physics
        -> the step channel.

        Parameters
        ----------
        foot_correction : (2, 6) optional extra ΔS per foot [left, right] = (Δx, Δy, Δz, Δα,
            Δβ, Δγ), world frame (rotation vector about the sole centre), added to the
            planned pose on top of the mode's correction (tests, experiments).
        action : (2, 6) policy action in [-1, 1] (``learned``/``hybrid`` modes only).
        step_action : (3,) policy step action in [-1, 1] (Δx, Δy, Δt of the next touchdown
            in units of the step channel's bounds; ``learned``/``hybrid`` only): added to the
            analytic stepper's shift where the mode has one.
        com_action : (2,) policy CoM action in [-1, 1] (Δx, Δy of this tick's CoM reference
            in units of ``step.max_com_shift``; ``learned``/``hybrid`` only).
        """
        extra = (
            None
            if foot_correction is None
            else finite_array(foot_correction, "foot_correction", (2, 6))
        )
        mapping, physics = self.mapping, self.physics
        sample, estimates, analytic = self.observe()
        correction = self.correction.combine(analytic, action)
        # the step channel, where a stepper or a step action drives it (else no command)
        stepping = self.correction.has_stepper or step_action is not None
        step_command = (
            self._analytic_step + self.correction.step_residual(step_action)
            if stepping
            else _NO_STEP
        )
        com_shift = self.correction.com_residual(com_action)
        correction = correction + self.disturbance.foot_offset(sample)
        if extra is not None:
            correction = correction + extra
        foot_pos, foot_rot = mapping.foot_targets(sample, correction)
        torso_rot = np.asarray(sample.torso_rot)
        aimed = sample if com_shift is None else _with_com_shift(sample, com_shift)
        torso_pos, q, clipped = mapping.torso_target(
            aimed, torso_rot, foot_pos, foot_rot, self._torso_guess
        )
        self._torso_guess = torso_pos
        self._com_in_torso = com_in_torso(mapping.planned_com(aimed), torso_pos, torso_rot)
        physics.actuate(q, mapping.servo_feedforward(sample, torso_pos, torso_rot, q))
        self._joint_targets = q
        self.disturbance.before_substeps(physics.data, sample.t)
        physics.step()
        truth = physics.truth()
        diverged = physics.diverged
        if not diverged:  # a diverged state is not the robot's (module docstring)
            self.walk_grader.update(self._tick, sample, truth)
        replanned = stepping and self.online.command(self._tick, step_command)
        self._tick += 1
        return TickResult(
            index=self._tick - 1,
            sample=sample,
            estimates=estimates,
            analytic_correction=analytic,
            applied_correction=correction,
            foot_target_pos=foot_pos,
            torso_target_pos=torso_pos,
            joint_targets=q,
            ik_clipped=clipped,
            truth=truth,
            fell=self.walk_grader.fell,
            steps_taken=self.walk_grader.steps_taken,
            steps_on_plan=self.walk_grader.steps_on_plan,
            done=self._tick >= len(self.plan),
            physics_diverged=diverged,
            step_command=step_command,
            replanned=bool(replanned),
            steps_adjusted=self.online.steps_adjusted,
        )

    def truth(self) -> TruthRecord:
        """Simulator truth now (grading only; ``PhysicsStage.truth``)."""
        return self.physics.truth()


_NO_STEP = np.zeros(3)
_NO_STEP.setflags(write=False)


def _coming_stance(sample: PlanSample) -> int:
    """In double support, the foot the coming single support stands on: the new foot after
    a step (SPEC D "n"), else (the first weight shift, the final stance) the left."""
    new = sample.new_foot
    return 1 if new == "right" else 0


def _with_com_shift(sample: PlanSample, shift: FloatArray) -> PlanSample:
    """``sample`` with its CoM reference moved by ``shift`` (2,) m."""
    com = np.asarray(sample.com, dtype=np.float64).copy()
    com[:2] += shift
    return replace(sample, com=com)
