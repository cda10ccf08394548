"""Identify the 6x6 foot stiffness C of SPEC D9 from the simulated contact model.

The corrector (``correction/lmn.py``) turns a wrench excess into a foot displacement with
``ΔS = C⁻¹ ΔF`` (D9, S2). Rather than guess C, this module measures it on a *test rig*: the
robot's sole body (plate, four rubber cubes with the robot's friction/solref/solimp/condim,
the sensor site ``{side}_fts`` and the pole ``{side}_sole_centre``) copied from
:func:`envs.robot.build_spec` onto a free body above the robot's floor, with the robot's
physics options. Zero gravity: every load on the rig is applied, hence known exactly.

Why a rig reproduces the robot's contact
----------------------------------------
At a static equilibrium MuJoCo's soft-contact force is ``f = R⁻¹ a_ref`` with
``a_ref = −K·imp·r`` and ``R = (1 − imp)/imp · A_diag``, where ``A_diag`` is MuJoCo's
diagonal approximation built from ``body_invweight0`` (computed once at ``qpos0`` from the
whole tree). So the contact stiffness depends on the penetration ``r`` through ``solimp``
(nonlinear: it depends on the preload) *and on the sole's inverse weight in the robot*
(≈3.0 kg of effective mass, the whole robot hanging on its free joint, not the 0.5 kg
sole). The rig's sole gets mass ``1/invweight0[0]`` and isotropic inertia
``1/invweight0[1]`` of the robot's sole body, which gives the rig the same
``body_invweight0`` (checked on build). The rig's vertical secant stiffness then matches
the robot's standing one (≈5.6e5 N/m per foot, ``tests/test_model.py``).

Procedure (:func:`calibrate`)
-----------------------------
1. Preload: a world-vertical force ``−P`` (down on the foot) at the pole, default half the
   robot's weight (its standing load per foot, which the corrector linearises about).
   Settle until the pose rate vanishes (or fail).
2. For each of the six directions and both signs, add a small increment (force or moment,
   about the pole, in the preloaded sole frame, fixed in the world), settle again from the
   preloaded state, and measure the pole's pose change ``ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ)``
   in the preloaded sole frame (rotation vector via ``log_so3``). Central differences
   (± increments) give the *tangent* stiffness.
3. A direction *slides* when its own load gives no static equilibrium: the pose keeps
   moving at a constant rate. MuJoCo's friction is soft but *viscous*, not elastic: the
   pyramid-edge forces depend on the penetration and on the slip velocity, never on the
   tangential displacement, so x, y and yaw γ creep at ``v = D⁻¹ ΔF`` under any
   sub-friction load. Their static stiffness is zero; this module measures the creep
   damping D and regularises those entries as ``C = ω D``, the stiffness a damper shows at
   the corrector's bandwidth ω (the time law's gain, 1/s): a correction applied at rate
   ``ω ΔS`` meets the force ``D ω ΔS``.
4. Fit ``ΔF = C ΔS`` by least squares on the static block, symmetrise, assemble with the
   regularised block (cross terms zero, their measured size reported), and report the
   condition number, the off-diagonal ratio ``max |C_ij|/sqrt(C_ii C_jj)``, the fit
   residual and the asymmetry before symmetrising.

Frames: the sole frame and the sensor frame D_j have the same axes (``R_Dj = I``); the
stiffness is about the sole centre (the corrector's pole), so ``C`` here is the ᶦC_i of D9.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from envs import robot
from envs.contact import copy_contact
from envs.stiffness_fit import off_diagonal_ratio, symmetric_fit
from estimation.checks import finite_array
from estimation.config import Config
from estimation.rotations import log_so3

FloatArray = NDArray[np.float64]

RIG_BODY = "sole"
RIG_JOINT = "sole_free"
RIG_POLE_SITE = "sole_centre"
RIG_SENSOR_SITE = "fts"
# body_invweight0 of the rig must reproduce the robot's to this relative accuracy
_INVWEIGHT_RTOL = 1e-6


class CalibrationConfig(Config):
    """Loads and settling of the stiffness identification (project's choices).

    Increments are small against the preload (5 N on ≈196 N; 0.5 N·m moves the centre of
    pressure by 2.5 mm): the central difference then gives the tangent stiffness, the
    solimp curvature stays below the fit residual.
    """

    preload_n: float | None = Field(
        default=None, gt=0.0, description="vertical preload, N; None: half the robot's weight"
    )
    force_step_n: float = Field(default=5.0, gt=0.0, description="force increments, N")
    moment_step_nm: float = Field(default=0.5, gt=0.0, description="moment increments, N·m")
    settle_min_s: float = Field(default=0.3, gt=0.0, description="settle at least this long")
    settle_max_s: float = Field(default=2.0, gt=0.0, description="give up settling after this")
    window_s: float = Field(default=0.1, gt=0.0, description="pose-rate window, s")
    rate_tolerance: float = Field(
        default=1e-3,
        gt=0.0,
        description="converged when |rate| x 1 s < this x |displacement| on the loaded DOF",
    )
    noise_floor: float = Field(
        default=1e-9,
        ge=0.0,
        description="off-diagonal entries below this x sqrt(C_ii C_jj) are solver noise: 0",
    )
    bandwidth: float = Field(
        default=10.0,
        gt=0.0,
        description="ω (1/s) regularising a sliding DOF: C = ω D (the time law's gain)",
    )


# --------------------------------------------------------------------------------------
# Rigs
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rig:
    """A compiled model with one loaded body and the pole its loads and pose refer to.

    Attributes
    ----------
    model : the rig (zero gravity: every load is applied).
    body : id of the body the wrenches act on (through ``xfrc_applied``).
    pole_site : id of the site about which wrenches and displacements are expressed; its
        frame's axes are the stiffness axes.
    robot_mass : total mass of the robot the rig stands for, kg (sets the default preload).
    """

    model: mujoco.MjModel
    body: int
    pole_site: int
    robot_mass: float
    description: str = ""


def build_foot_rig(cfg: robot.RobotConfig | None = None, side: str = "left") -> Rig:
    """One foot of the robot, copied from :func:`envs.robot.build_spec`, on a free body.

    The sole's geoms (plate and cubes, with their contact parameters after ``cfg`` is
    applied) and sites are copied; the rig's sole has the robot's sole ``body_invweight0``
    (see the module docstring), the floor and physics options are the robot's, gravity is
    zero. The cube bottoms start on the floor (pole at z = 0), unloaded and at rest.
    """
    if side not in robot.SIDES:
        raise ValueError(f"side must be one of {robot.SIDES}, got {side!r}")
    cfg = cfg or robot.RobotConfig()
    robot_spec = robot.build_spec(cfg)
    robot_model = robot_spec.compile()
    sole_id = int(mujoco.mj_name2id(robot_model, mujoco.mjtObj.mjOBJ_BODY, robot.sole_body(side)))
    invweight = np.array(robot_model.body_invweight0[sole_id], dtype=np.float64)
    robot_mass = float(mujoco.mj_getTotalmass(robot_model))

    spec = mujoco.MjSpec()
    spec.modelname = f"foot_rig_{side}"
    for attr in ("timestep", "integrator", "cone", "impratio", "solver", "iterations"):
        setattr(spec.option, attr, getattr(robot_spec.option, attr))
    spec.option.tolerance = robot_spec.option.tolerance
    spec.option.gravity = [0.0, 0.0, 0.0]
    floor = robot_spec.geom(robot.FLOOR_GEOM)
    copy_contact(
        source=floor,
        target=spec.worldbody.add_geom(
            name=robot.FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05]
        ),
    )
    source = robot_spec.body(robot.sole_body(side))
    pole = np.array(robot_spec.site(robot.sole_centre_site(side)).pos, dtype=np.float64)
    body = spec.worldbody.add_body(name=RIG_BODY, pos=list(-pole))
    body.add_freejoint(name=RIG_JOINT)
    # the robot's inverse weight: same constraint impedance, hence same contact law
    body.mass = 1.0 / invweight[0]
    body.ipos = list(pole)
    body.inertia = [1.0 / invweight[1]] * 3
    for geom in source.geoms:
        copy_contact(
            source=geom,
            target=body.add_geom(
                name=geom.name, type=geom.type, size=geom.size, pos=geom.pos, quat=geom.quat
            ),
        )
    body.add_site(name=RIG_POLE_SITE, pos=list(pole))
    body.add_site(name=RIG_SENSOR_SITE, pos=list(robot_spec.site(robot.fts_site(side)).pos))
    model = spec.compile()
    rig_body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY))
    if not np.allclose(model.body_invweight0[rig_body], invweight, rtol=_INVWEIGHT_RTOL):
        raise RuntimeError(
            f"rig invweight0 {model.body_invweight0[rig_body]} differs from the robot's "
            f"sole {invweight}: the rig would not reproduce the robot's contact"
        )
    return Rig(
        model=model,
        body=rig_body,
        pole_site=int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, RIG_POLE_SITE)),
        robot_mass=robot_mass,
        description=f"{side} foot of the robot (4 cubes, robot contact), free body",
    )


# --------------------------------------------------------------------------------------
# Loading and measuring
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Pose:
    """Pole position (world) and frame orientation (world <- pole frame)."""

    position: FloatArray
    rotation: FloatArray

    def displacement_from(self, reference: Pose) -> FloatArray:
        """ΔS = (Δp; Δθ) of this pose from ``reference``, in the reference frame."""
        dp = reference.rotation.T @ (self.position - reference.position)
        dtheta = log_so3(reference.rotation.T @ self.rotation)
        return np.concatenate([dp, dtheta])


@dataclass(frozen=True)
class Settled:
    """Outcome of holding one load: final displacement, pose rate, convergence."""

    load: FloatArray
    displacement: FloatArray
    rate: FloatArray
    converged: bool
    seconds: float


class RigRunner:
    """Applies wrenches about the rig's pole and measures the pole's pose (MjData owner)."""

    def __init__(self, rig: Rig, config: CalibrationConfig) -> None:
        self.rig = rig
        self.config = config
        self.data = mujoco.MjData(rig.model)
        mujoco.mj_forward(rig.model, self.data)
        self._state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._saved: FloatArray | None = None
        self.reference = self.pose()

    def pose(self) -> Pose:
        site = self.rig.pole_site
        return Pose(
            position=np.array(self.data.site_xpos[site], dtype=np.float64),
            rotation=np.array(self.data.site_xmat[site], dtype=np.float64).reshape(3, 3),
        )

    def save(self) -> None:
        """Remember the current state (and pose) as the reference for later loads."""
        size = mujoco.mj_stateSize(self.rig.model, self._state_spec)
        state = np.empty(size)
        mujoco.mj_getState(self.rig.model, self.data, state, self._state_spec)
        self._saved = state
        self.reference = self.pose()

    def restore(self) -> None:
        if self._saved is None:
            raise RuntimeError("no saved state")
        mujoco.mj_setState(self.rig.model, self.data, self._saved, self._state_spec)
        mujoco.mj_forward(self.rig.model, self.data)

    def preload_in_frame(self, preload_n: float) -> FloatArray:
        """The world-vertical preload (down on the foot) in the reference frame."""
        down = self.reference.rotation.T @ np.array([0.0, 0.0, -preload_n])
        return np.concatenate([down, np.zeros(3)])

    def _apply(self, world_wrench: FloatArray) -> None:
        """Set ``xfrc_applied`` (at the body's CoM) equal to ``world_wrench`` about the pole."""
        lever = self.data.site_xpos[self.rig.pole_site] - self.data.xipos[self.rig.body]
        force = world_wrench[:3]
        self.data.xfrc_applied[self.rig.body, :3] = force
        self.data.xfrc_applied[self.rig.body, 3:] = world_wrench[3:] + np.cross(lever, force)

    def hold(self, wrench: ArrayLike, watch_dof: int | None = None) -> Settled:
        """Apply ``wrench`` (about the pole, in the reference frame) until the pose settles.

        Convergence: after ``settle_min_s``, the pose rate over the last window times 1 s is
        below ``rate_tolerance`` times the displacement on ``watch_dof`` (all DOFs, with
        their norm, if None). Stops at ``settle_max_s`` otherwise (``converged=False``).
        """
        load = finite_array(wrench, "wrench", (6,))
        rotation = self.reference.rotation
        world = np.concatenate([rotation @ load[:3], rotation @ load[3:]])
        cfg = self.config
        dt = float(self.rig.model.opt.timestep)
        window_steps = max(1, round(cfg.window_s / dt))
        max_windows = max(1, int(np.ceil(cfg.settle_max_s / (window_steps * dt))))
        min_windows = max(1, int(np.ceil(cfg.settle_min_s / (window_steps * dt))))
        previous = self.pose().displacement_from(self.reference)
        displacement, rate = previous, np.zeros(6)
        converged = False
        windows = 0
        for windows in range(1, max_windows + 1):
            for _ in range(window_steps):
                self._apply(world)
                mujoco.mj_step(self.rig.model, self.data)
            displacement = self.pose().displacement_from(self.reference)
            rate = (displacement - previous) / (window_steps * dt)
            previous = displacement
            if not np.all(np.isfinite(displacement)):
                raise RuntimeError("rig simulation diverged")
            if windows >= min_windows and _settled(displacement, rate, watch_dof, cfg):
                converged = True
                break
        return Settled(
            load=load,
            displacement=displacement,
            rate=rate,
            converged=converged,
            seconds=windows * window_steps * dt,
        )


def _settled(
    displacement: FloatArray, rate: FloatArray, dof: int | None, cfg: CalibrationConfig
) -> bool:
    if dof is None:
        size, speed = float(np.linalg.norm(displacement)), float(np.linalg.norm(rate))
    else:
        size, speed = abs(float(displacement[dof])), abs(float(rate[dof]))
    # 1e-12: a displacement that is numerically nothing is settled when its rate is too
    return speed * 1.0 <= cfg.rate_tolerance * size + 1e-12


# --------------------------------------------------------------------------------------
# Identification
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StiffnessCalibration:
    """The identified foot stiffness and how well it is identified.

    Attributes
    ----------
    preload_n : vertical preload the tangent stiffness is taken about, N.
    preload_sink_m : sink of the pole under the preload (from the unloaded touch), m.
    stiffness : (6, 6) C about the pole in the pole (sole = sensor) frame, symmetric
        positive definite: static block fitted, sliding block ``bandwidth × damping``.
    static_dofs, sliding_dofs : indices (``DOF_NAMES`` order).
    raw_static_block : the least-squares block before symmetrising.
    damping : (6, 6) creep damping on the sliding DOFs (N·s/m, N·m·s/rad), zero elsewhere.
    bandwidth : ω of the regularisation, 1/s.
    fit_residual : max over the static trials of the energy-norm misfit
        sqrt(eᵀ C⁻¹ e / ΔFᵀ C⁻¹ ΔF), e = ΔF − C ΔS, with the symmetrised static block.
    damping_residual : the same for the creep fit ``ΔF = D v`` on the sliding DOFs.
    asymmetry : ||B − Bᵀ|| / ||B|| of the raw static block B.
    condition_number : of ``stiffness`` (2-norm).
    off_diagonal_ratio : max_{i≠j} |C_ij| / sqrt(C_ii C_jj) of ``stiffness`` before the
        entries below ``noise_floor`` (solver round-off) were set to zero.
    static_off_diagonal_ratio : the same within the raw static block.
    cross_coupling : max over sliding-DOF loads of the induced static displacement of a
        static DOF i, as the fraction of load it is worth: |C_ii ΔS_i| / |ΔF_j| (units of
        the load's own DOF; 0 = no coupling).
    nonlinearity : max over DOFs of |ΔS(+δ) + ΔS(−δ)| / |ΔS(+δ) − ΔS(−δ)| on the loaded DOF.
    trials : every held load.
    """

    preload_n: float
    preload_sink_m: float
    stiffness: FloatArray
    static_dofs: tuple[int, ...]
    sliding_dofs: tuple[int, ...]
    raw_static_block: FloatArray
    damping: FloatArray
    bandwidth: float
    fit_residual: float
    damping_residual: float
    asymmetry: float
    condition_number: float
    off_diagonal_ratio: float
    static_off_diagonal_ratio: float
    cross_coupling: float
    nonlinearity: float
    trials: tuple[Settled, ...] = field(repr=False)

    def compliance(self) -> FloatArray:
        return np.asarray(np.linalg.inv(self.stiffness), dtype=np.float64)


def _increments(cfg: CalibrationConfig) -> FloatArray:
    steps = np.array([cfg.force_step_n] * 3 + [cfg.moment_step_nm] * 3)
    return np.diag(steps)


def default_preload(rig: Rig) -> float:
    """Half the robot's weight: the standing load of one foot, N."""
    gravity = 9.81 if rig.model.opt.gravity[2] == 0.0 else abs(float(rig.model.opt.gravity[2]))
    return 0.5 * rig.robot_mass * gravity


def preloaded_runner(rig: Rig, config: CalibrationConfig, preload_n: float) -> RigRunner:
    """A runner settled under the vertical preload, its state saved as the reference."""
    runner = RigRunner(rig, config)
    settled = runner.hold(np.array([0.0, 0.0, -preload_n, 0.0, 0.0, 0.0]), watch_dof=None)
    if not settled.converged:
        raise RuntimeError(f"the rig does not settle under the preload {preload_n:.1f} N")
    runner.save()
    return runner


def calibrate(
    rig: Rig,
    config: CalibrationConfig | None = None,
    preload_n: float | None = None,
) -> StiffnessCalibration:
    """Identify the tangent stiffness of ``rig`` about its preload (module docstring)."""
    cfg = config or CalibrationConfig()
    preload = preload_n if preload_n is not None else cfg.preload_n
    preload = float(preload) if preload is not None else default_preload(rig)
    if not np.isfinite(preload) or preload <= 0.0:
        raise ValueError(f"preload_n must be positive, got {preload!r}")
    touch = RigRunner(rig, cfg).pose()
    runner = preloaded_runner(rig, cfg, preload)
    sink = float(touch.position[2] - runner.reference.position[2])
    preload_in_frame = runner.preload_in_frame(preload)

    trials: list[Settled] = []
    pairs: list[tuple[Settled, Settled]] = []
    for dof, step in enumerate(_increments(cfg)):
        pair = []
        for sign in (1.0, -1.0):
            runner.restore()
            held = runner.hold(preload_in_frame + sign * step, watch_dof=dof)
            # store the increment, not the total load
            held = Settled(
                load=sign * step,
                displacement=held.displacement,
                rate=held.rate,
                converged=held.converged,
                seconds=held.seconds,
            )
            trials.append(held)
            pair.append(held)
        pairs.append((pair[0], pair[1]))

    sliding = tuple(
        d for d, (plus, minus) in enumerate(pairs) if not (plus.converged and minus.converged)
    )
    static = tuple(d for d in range(6) if d not in sliding)
    if not static:
        raise RuntimeError("no direction of the rig reaches a static equilibrium")
    stiffness = np.zeros((6, 6))

    s_idx = np.array(static)
    static_trials = [t for d in static for t in pairs[d]]
    s_loads = np.array([t.load[s_idx] for t in static_trials])
    s_resp = np.array([t.displacement[s_idx] for t in static_trials])
    raw, block, fit_residual = symmetric_fit(s_loads, s_resp)
    stiffness[np.ix_(s_idx, s_idx)] = block
    asymmetry = float(np.linalg.norm(raw - raw.T) / np.linalg.norm(raw))

    damping = np.zeros((6, 6))
    damping_residual = 0.0
    cross = 0.0
    if sliding:
        d_idx = np.array(sliding)
        d_trials = [t for d in sliding for t in pairs[d]]
        d_loads = np.array([t.load[d_idx] for t in d_trials])
        d_rates = np.array([t.rate[d_idx] for t in d_trials])
        _, damping_block, damping_residual = symmetric_fit(d_loads, d_rates)
        damping[np.ix_(d_idx, d_idx)] = damping_block
        stiffness[np.ix_(d_idx, d_idx)] = cfg.bandwidth * damping_block
        for t in d_trials:
            load = float(np.linalg.norm(t.load))
            induced = np.abs(np.diag(block) * t.displacement[s_idx])
            cross = max(cross, float(induced.max()) / load)

    nonlinearity = 0.0
    for dof, (plus, minus) in enumerate(pairs):
        if dof in static:
            span = abs(plus.displacement[dof] - minus.displacement[dof])
            nonlinearity = max(
                nonlinearity, abs(plus.displacement[dof] + minus.displacement[dof]) / span
            )

    # ratios of ~1e-13 are the solver's round-off (tolerance 1e-8), not a coupling
    ratio_before_cleaning = off_diagonal_ratio(stiffness)
    scale = np.sqrt(np.outer(np.diag(stiffness), np.diag(stiffness)))
    noise = np.abs(stiffness) < cfg.noise_floor * scale
    np.fill_diagonal(noise, False)
    stiffness[noise] = 0.0
    try:
        np.linalg.cholesky(stiffness)
    except np.linalg.LinAlgError:
        raise RuntimeError(f"identified stiffness is not positive definite:\n{stiffness}") from None
    return StiffnessCalibration(
        preload_n=preload,
        preload_sink_m=sink,
        stiffness=stiffness,
        static_dofs=static,
        sliding_dofs=sliding,
        raw_static_block=raw,
        damping=damping,
        bandwidth=cfg.bandwidth,
        fit_residual=fit_residual,
        damping_residual=damping_residual,
        asymmetry=asymmetry,
        condition_number=float(np.linalg.cond(stiffness)),
        off_diagonal_ratio=ratio_before_cleaning,
        static_off_diagonal_ratio=off_diagonal_ratio(raw),
        cross_coupling=cross,
        nonlinearity=nonlinearity,
        trials=tuple(trials),
    )


def predict_and_measure(
    rig: Rig,
    calibration: StiffnessCalibration,
    load: ArrayLike,
    config: CalibrationConfig | None = None,
) -> tuple[FloatArray, FloatArray]:
    """(predicted, measured) static displacement under a fresh increment ``load``.

    ``load`` must act on the static DOFs only (a sliding DOF has no static displacement).
    The prediction is ``C⁻¹ ΔF`` restricted to the static block.
    """
    increment = finite_array(load, "load", (6,))
    sliding = list(calibration.sliding_dofs)
    if np.any(increment[sliding] != 0.0):
        raise ValueError("load must not act on a sliding DOF")
    cfg = config or CalibrationConfig()
    runner = preloaded_runner(rig, cfg, calibration.preload_n)
    s_idx = np.array(calibration.static_dofs)
    block = calibration.stiffness[np.ix_(s_idx, s_idx)]
    predicted = np.zeros(6)
    predicted[s_idx] = np.linalg.solve(block, increment[s_idx])
    held = runner.hold(runner.preload_in_frame(calibration.preload_n) + increment)
    if not held.converged:
        raise RuntimeError("the fresh load did not settle")
    return predicted, held.displacement


def vertical_sink(rig: Rig, load_n: float, config: CalibrationConfig | None = None) -> float:
    """Direct measurement: sink of the pole (m) under a vertical load from the unloaded touch."""
    cfg = config or CalibrationConfig()
    runner = RigRunner(rig, cfg)
    touch = runner.pose()
    held = runner.hold(np.array([0.0, 0.0, -float(load_n), 0.0, 0.0, 0.0]), watch_dof=None)
    if not held.converged:
        raise RuntimeError(f"the rig does not settle under {load_n} N")
    return float(touch.position[2] - runner.pose().position[2])
