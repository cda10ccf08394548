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

import copy
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from envs import robot
from envs.contact import copy_contact
from envs.controller import Controller
from envs.episode import RunConfig, build_controller
from envs.gait import GaitConfig
from envs.sensing import SensingConfig
from envs.truth import TruthRecord
from estimation.checks import finite_array
from estimation.config import Config
from estimation.fts import wrench_about_sole
from estimation.rotations import log_so3

FloatArray = NDArray[np.float64]

DOF_NAMES: tuple[str, ...] = ("x", "y", "z", "alpha", "beta", "gamma")
DOF_UNITS: tuple[str, ...] = ("N/m", "N/m", "N/m", "N·m/rad", "N·m/rad", "N·m/rad")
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


def off_diagonal_ratio(matrix: ArrayLike) -> float:
    """max_{i≠j} |M_ij| / sqrt(M_ii M_jj): 0 for a diagonal matrix (needs M_ii > 0)."""
    ratios = np.abs(scaled(matrix))
    np.fill_diagonal(ratios, 0.0)
    return float(ratios.max()) if ratios.shape[0] > 1 else 0.0


def _lstsq_map(loads: FloatArray, responses: FloatArray) -> FloatArray:
    """M with loads_k ≈ M responses_k (rows = trials), by least squares."""
    solution, *_ = np.linalg.lstsq(responses, loads, rcond=None)
    return np.asarray(solution.T, dtype=np.float64)


def _symmetric_fit(
    loads: FloatArray, responses: FloatArray
) -> tuple[FloatArray, FloatArray, float]:
    """The least-squares map, its symmetric part and that part's relative residual."""
    raw = _lstsq_map(loads, responses)
    block = 0.5 * (raw + raw.T)
    return raw, block, _relative_residual(block, loads, responses)


def _relative_residual(matrix: FloatArray, loads: FloatArray, responses: FloatArray) -> float:
    """max over trials of the energy-norm misfit sqrt(eᵀ M⁻¹ e / ΔFᵀ M⁻¹ ΔF), e = ΔF − M ΔS.

    The energy norm makes forces and moments comparable (a plain |e|/|ΔF| would add N to
    N·m); for a diagonal M it is the per-DOF relative error weighted by compliance.
    """
    inverse = np.linalg.inv(matrix)
    errors = loads - responses @ matrix.T
    misfit = np.einsum("ki,ij,kj->k", errors, inverse, errors)
    scale = np.einsum("ki,ij,kj->k", loads, inverse, loads)
    return float(np.sqrt(np.max(misfit / scale)))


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
    raw, block, fit_residual = _symmetric_fit(s_loads, s_resp)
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
        _, damping_block, damping_residual = _symmetric_fit(d_loads, d_rates)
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


# --------------------------------------------------------------------------------------
# Closed chain: the standing robot in double support
# --------------------------------------------------------------------------------------
#
# The rig above gives the contact-only C. The corrector, though, commands the *planned*
# sole pose: a commanded ΔS reaches the ground through the IK, the position servos
# (kp 2500-3000 N·m/rad, softer than the cubes in shear and rotation), the floating torso
# and the other foot's contact, all in series with the cubes, and the viscous friction
# creeps under the shear that builds. What D9 needs on this robot is therefore the map
# commanded ΔS -> ground-on-foot ΔF of the standing robot with both feet down.

#: mirror map of a 6-vector (sole frame) between the left and the right foot: y, α, γ flip
MIRROR = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


class ChainCalibrationConfig(Config):
    """Protocol of the closed-chain identification (project's choices).

    A standing robot (ideal sensors, open loop, a plan that stands) is settled; every trial
    starts from that same snapshot. The offset is eased in (raised cosine over ``ramp_s``:
    no impact), held, and the wrench change is taken against an unperturbed run from the
    same snapshot at the same ticks (exactly the same drift, so it cancels). The robot's
    rocking modes (≈2 Hz) ring after the ramp, so the default measurement is the *mean*
    over the hold (``average_s = hold_s``): what the corrector sees on average in a double
    support of length ``hold_s``; ``average_s`` = one tick gives the instantaneous value.
    """

    seed: int = Field(default=0, ge=0, description="build_controller seed (reset noise)")
    settle_s: float = Field(default=1.0, ge=0.0, description="standing after the reset, s")
    ramp_s: float = Field(default=0.05, gt=0.0, description="raised-cosine ease-in, s")
    hold_s: float = Field(default=0.15, gt=0.0, description="hold after the ramp, s (≈ a DS)")
    average_s: float = Field(
        default=0.15, gt=0.0, description="ΔF = mean over the last average_s of the hold, s"
    )
    report_holds_s: tuple[float, ...] = Field(
        default=(0.05, 0.15, 0.3), description="hold times at which the creep is reported, s"
    )
    position_step_m: float = Field(default=1e-3, gt=0.0, description="Δx, Δy, Δz offsets, m")
    rotation_step_rad: float = Field(default=0.01, gt=0.0, description="Δα, Δβ, Δγ, rad")
    coupling_floor: float = Field(
        default=0.05,
        ge=0.0,
        lt=1.0,
        description="off-diagonals below this x sqrt(K_ii K_jj) are zeroed (not significant)",
    )
    decouple_vertical: bool = Field(
        default=True,
        description="the corrector's matrix drops the z row/column couplings (ChainCalibration)",
    )
    diagonal: bool = Field(
        default=True,
        description="the corrector's matrix is K_eff's diagonal (SPEC D9: C diagonal in the "
        "sensor frame, as the paper assumes)",
    )


def standing_run(run: RunConfig | None = None) -> RunConfig:
    """``run`` (default: ``RunConfig.load()``) with ideal sensors and a plan that stands.

    ``settle_time`` 6 s with two steps: the CoM stays put for the first ~4 s.
    """
    base = run if run is not None else RunConfig.load()
    gait = base.gait.model_copy(update={"settle_time": 6.0, "n_steps": 2})
    gait = GaitConfig.from_mapping(gait.to_dict())  # re-validate the edited timing
    sensing = SensingConfig.from_mapping({**base.sensing.to_dict(), "ideal": True})
    return RunConfig(robot=base.robot, gait=gait, sensing=sensing, correction=base.correction)


class ChainRig:
    """The standing robot, settled once; trials replay from a deep copy of that snapshot.

    ``response(offset, side, ticks)`` applies a sole-frame offset ΔS to one foot's commanded
    pose through ``Controller.tick(foot_correction=...)`` and returns the change of both
    feet's true ground-on-foot wrench, tick by tick, against the unperturbed replay.

    Wrench frame: about each foot's *current* sole centre (the corrector's pole; from the
    solver's wrench about the sensor centre, ``M_sole = M_sensor + (p_sensor − p_sole) × F``),
    axes of that foot's sole frame *at the snapshot* (fixed in the world, as the corrector's
    lmn axes are: a 0.01 rad tilt of a 196 N foot would otherwise show 2 N of shear that
    the ground never applied). Offsets are in the snapshot sole frame too.
    """

    def __init__(
        self, run: RunConfig | None = None, config: ChainCalibrationConfig | None = None
    ) -> None:
        self.config = config or ChainCalibrationConfig()
        self.run = standing_run(run)
        controller, _, _ = build_controller(self.run, "open-loop", self.config.seed)
        plan = controller.plan
        self.dt = float(plan.dt)
        self.ramp_ticks = max(1, round(self.config.ramp_s / self.dt))
        longest = max((self.config.hold_s, *self.config.report_holds_s))
        self.max_ticks = self.ramp_ticks + max(1, round(longest / self.dt))
        settle_ticks = round(self.config.settle_s / self.dt)
        used = slice(0, settle_ticks + self.max_ticks + 1)
        drift = max(
            float(np.ptp(plan.com[used], axis=0).max()),
            float(np.ptp(plan.foot_pos[used], axis=0).max()),
        )
        if drift > 1e-6:
            raise ValueError(
                f"the plan moves by {drift:.2e} m within settle_s + ramp + hold: it must stand"
            )
        for _ in range(settle_ticks):
            controller.tick()
        self.snapshot: Controller = controller
        model, ids = controller.model, controller.ids
        self.sensor_offset = robot.sensor_offsets(model, ids)
        truth = controller.truth()
        self.base_rot = truth.foot_rot.copy()
        self.base_wrench = np.array([self._wrench(truth, j) for j in range(2)])
        self.robot_mass = float(controller.mass)
        self._reference = self._replay(np.zeros((2, 6)), self.max_ticks)

    def _wrench(self, truth: TruthRecord, j: int) -> FloatArray:
        world = wrench_about_sole(truth.foot_rot[j], truth.contact_wrench[j], self.sensor_offset[j])
        base = self.base_rot[j].T
        return np.concatenate([base @ world[:3], base @ world[3:]])

    def _replay(self, offsets: FloatArray, ticks: int) -> FloatArray:
        controller = copy.deepcopy(self.snapshot)
        world = np.zeros((2, 6))
        for j in range(2):
            world[j, :3] = self.base_rot[j] @ offsets[j, :3]
            world[j, 3:] = self.base_rot[j] @ offsets[j, 3:]
        out = np.empty((ticks, 2, 6))
        for k in range(ticks):
            u = min(1.0, (k + 1) / self.ramp_ticks)
            ease = 0.5 - 0.5 * np.cos(np.pi * u)
            result = controller.tick(foot_correction=ease * world)
            if result.fell:
                raise RuntimeError("the robot fell during a stiffness trial: offset too large")
            out[k] = [self._wrench(result.truth, j) for j in range(2)]
        return out

    def response(
        self, offset: ArrayLike, side: str = "left", ticks: int | None = None
    ) -> FloatArray:
        """(ticks, 2, 6) wrench change [left, right] for sole-frame ``offset`` on ``side``."""
        delta = finite_array(offset, "offset", (6,))
        n = self.max_ticks if ticks is None else int(ticks)
        if not 1 <= n <= self.max_ticks:
            raise ValueError(f"ticks must be in [1, {self.max_ticks}], got {ticks!r}")
        offsets = np.zeros((2, 6))
        if side not in robot.SIDES:
            raise ValueError(f"side must be one of {robot.SIDES}, got {side!r}")
        offsets[robot.SIDES.index(side)] = delta
        return self._replay(offsets, n) - self._reference[:n]

    def measure(
        self, series: FloatArray, hold_s: float | None = None, average_s: float | None = None
    ) -> FloatArray:
        """(2, 6) mean of ``series`` over the last ``average_s`` of a hold of ``hold_s``."""
        hold = self.config.hold_s if hold_s is None else hold_s
        average = self.config.average_s if average_s is None else average_s
        end = self.ramp_ticks + max(1, round(hold / self.dt))
        if end > series.shape[0]:
            raise ValueError(f"hold_s {hold} s is longer than the recorded trial")
        width = min(max(1, round(average / self.dt)), end - self.ramp_ticks)
        return np.asarray(series[end - width : end].mean(axis=0), dtype=np.float64)

    def steps(self) -> FloatArray:
        cfg = self.config
        return np.array([cfg.position_step_m] * 3 + [cfg.rotation_step_rad] * 3)


@dataclass(frozen=True)
class ChainCalibration:
    """The closed-chain (effective) foot stiffness K_eff and how well it is identified.

    Sign convention (the corrector's, ``correction.lmn.foot_displacement``): the ground-on-
    foot wrench changes by ``ΔF = −K_eff ΔS`` when the commanded sole pose moves by ΔS, so
    K_eff is positive definite (commanding the foot down, Δz < 0, raises the normal force)
    and D9's ``ΔS = K_eff⁻¹ ΔF_excess`` yields along the excess.

    Attributes
    ----------
    side : the perturbed foot.
    hold_s, average_s : the protocol's hold and averaging window (ChainCalibrationConfig).
    stiffness : (6, 6) K_eff, sole frame, about the sole centre; symmetrised, couplings
        below ``coupling_floor`` zeroed; symmetric positive definite.
    raw : (6, 6) the least-squares map before symmetrising.
    cross : (6, 6) the other foot's response, ``ΔF_other = −cross ΔS`` (its own sole frame).
    asymmetry : ||raw − rawᵀ|| / ||raw|| after scaling by sqrt(K_ii K_jj).
    off_diagonal_ratio : max_{i≠j} |K_ij| / sqrt(K_ii K_jj) before zeroing.
    couplings : ((i, j, ratio), ...) the off-diagonals kept (i < j), ratio with its sign.
    fit_residual : max over the trials of the energy-norm misfit (as :func:`calibrate`).
    nonlinearity : max over DOFs of |ΔF(+δ) + ΔF(−δ)| / |ΔF(+δ) − ΔF(−δ)| on the DOF.
    condition_number : of ``stiffness`` (2-norm, SI units).
    creep : {hold_s: {"mean": (6, 6), "instant": (6, 6)}} the central-difference map at
        other hold times, averaged over the whole hold or over its last 0.03 s.
    for_corrector : (6, 6) the matrix D9 is given (SPD): the diagonal of ``stiffness`` when
        ``diagonal`` (the default, the paper's assumption), else ``stiffness`` with the
        couplings of z to the other DOFs zeroed when ``decouple_vertical``. Why the latter:
        the strongest coupling, z-α (≈ −0.96), is not the foot's: raising one foot by w·θ
        while rolling it by θ (w the step width) rolls the whole robot about the other
        foot, nearly free (gravity against the other foot's roll stiffness). With it, K⁻¹
        answers every moment-about-l request by a large roll-and-lift along that mode, to
        hold an F_z that D5 never asks to hold; measured, the corrector then rocks the robot
        (flat: 5 of 24 steps lost).
    offsets : (12, 6) the trials' ΔS; responses : (12, 2, 6) their ΔF [perturbed, other].
    """

    side: str
    hold_s: float
    average_s: float
    stiffness: FloatArray
    raw: FloatArray
    cross: FloatArray
    asymmetry: float
    off_diagonal_ratio: float
    couplings: tuple[tuple[int, int, float], ...]
    fit_residual: float
    nonlinearity: float
    condition_number: float
    creep: dict[float, dict[str, FloatArray]]
    for_corrector: FloatArray
    offsets: FloatArray = field(repr=False)
    responses: FloatArray = field(repr=False)

    def compliance(self) -> FloatArray:
        return np.asarray(np.linalg.inv(self.stiffness), dtype=np.float64)


def scaled(matrix: ArrayLike) -> FloatArray:
    """``M_ij / sqrt(M_ii M_jj)``: a unit-free view of a stiffness (needs M_ii > 0)."""
    m = np.asarray(matrix, dtype=np.float64)
    diag = np.diag(m)
    if np.any(diag <= 0.0):
        raise ValueError("matrix must have a positive diagonal")
    return np.asarray(m / np.sqrt(np.outer(diag, diag)), dtype=np.float64)


def _central(rig: ChainRig, plus: FloatArray, minus: FloatArray, hold: float, average: float):
    """(own, other) central-difference columns −(ΔF(+δ) − ΔF(−δ)) / 2δ for one DOF."""
    up, down = rig.measure(plus, hold, average), rig.measure(minus, hold, average)
    return -(up - down) / 2.0


def calibrate_chain(rig: ChainRig, side: str = "left") -> ChainCalibration:
    """Identify K_eff of ``side`` on the standing robot (ChainRig, ChainCalibrationConfig).

    Twelve trials (each DOF, ± its step) on one foot; ``ΔF = −K ΔS`` by least squares over
    them (with ± steps along the axes, the central differences), symmetrised.
    """
    cfg = rig.config
    steps = rig.steps()
    offsets, series = [], []
    for dof in range(6):
        for sign in (1.0, -1.0):
            offset = np.zeros(6)
            offset[dof] = sign * steps[dof]
            offsets.append(offset)
            series.append(rig.response(offset, side))
    own, other = robot.SIDES.index(side), 1 - robot.SIDES.index(side)
    offsets_arr = np.array(offsets)
    responses = np.array([rig.measure(s) for s in series])[:, [own, other]]

    raw = _lstsq_map(-responses[:, 0], offsets_arr)
    cross = _lstsq_map(-responses[:, 1], offsets_arr)
    if np.any(np.diag(raw) <= 0.0):
        raise RuntimeError(f"a commanded offset does not meet a restoring wrench:\n{raw}")
    symmetric = 0.5 * (raw + raw.T)
    ratios = scaled(symmetric)
    keep = np.abs(ratios) >= cfg.coupling_floor
    np.fill_diagonal(keep, True)
    stiffness = np.where(keep, symmetric, 0.0)
    try:
        np.linalg.cholesky(stiffness)
    except np.linalg.LinAlgError:
        raise RuntimeError(f"K_eff is not positive definite:\n{stiffness}") from None
    couplings = tuple(
        (i, j, float(ratios[i, j])) for i in range(6) for j in range(i + 1, 6) if keep[i, j]
    )
    for_corrector = stiffness.copy()
    if cfg.diagonal:
        # measured: the leg's x-β, y-α, x-γ couplings make the corrector answer a moment
        # request with sole shifts that raise the yaw moment and the slip; the diagonal
        # cuts F_l as much and twist and M_n more (see the README's corrector section)
        for_corrector = np.diag(np.diag(stiffness))
    elif cfg.decouple_vertical:
        vertical = DOF_NAMES.index("z")
        others = [d for d in range(6) if d != vertical]
        for_corrector[vertical, others] = 0.0
        for_corrector[others, vertical] = 0.0
    np.linalg.cholesky(for_corrector)  # blockdiag(K_zz, a principal block of SPD K): SPD
    scaled_raw = raw / np.sqrt(np.outer(np.diag(raw), np.diag(raw)))
    nonlinearity = 0.0
    for dof in range(6):
        plus, minus = responses[2 * dof, 0, dof], responses[2 * dof + 1, 0, dof]
        nonlinearity = max(nonlinearity, abs(plus + minus) / abs(plus - minus))

    creep: dict[float, dict[str, FloatArray]] = {}
    for hold in cfg.report_holds_s:
        maps = {"mean": np.zeros((6, 6)), "instant": np.zeros((6, 6))}
        for dof in range(6):
            for name, average in (("mean", hold), ("instant", 0.03)):
                column = _central(rig, series[2 * dof], series[2 * dof + 1], hold, average)
                maps[name][:, dof] = column[own] / steps[dof]
        creep[float(hold)] = maps

    return ChainCalibration(
        side=side,
        hold_s=cfg.hold_s,
        average_s=cfg.average_s,
        stiffness=stiffness,
        raw=raw,
        cross=cross,
        asymmetry=float(np.linalg.norm(scaled_raw - scaled_raw.T) / np.linalg.norm(scaled_raw)),
        off_diagonal_ratio=off_diagonal_ratio(symmetric),
        couplings=couplings,
        fit_residual=_relative_residual(stiffness, -responses[:, 0], offsets_arr),
        nonlinearity=nonlinearity,
        condition_number=float(np.linalg.cond(stiffness)),
        creep=creep,
        for_corrector=for_corrector,
        offsets=offsets_arr,
        responses=responses,
    )


def predict_and_measure_chain(
    rig: ChainRig, calibration: ChainCalibration, offset: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(predicted ``−K_eff ΔS``, measured ΔF) of the perturbed foot for a fresh ``offset``."""
    delta = finite_array(offset, "offset", (6,))
    measured = rig.measure(rig.response(delta, calibration.side))
    own = robot.SIDES.index(calibration.side)
    return -calibration.stiffness @ delta, measured[own]


def energy_error(stiffness: ArrayLike, predicted: ArrayLike, measured: ArrayLike) -> float:
    """sqrt(eᵀ K⁻¹ e / ΔFᵀ K⁻¹ ΔF), e = measured − predicted: forces and moments comparable."""
    k = np.asarray(stiffness, dtype=np.float64)
    p, m = np.asarray(predicted, dtype=np.float64), np.asarray(measured, dtype=np.float64)
    error = m - p
    return float(np.sqrt(error @ np.linalg.solve(k, error) / (p @ np.linalg.solve(k, p))))


def mirror_deviation(left: ArrayLike, right: ArrayLike) -> float:
    """max |scaled(K_right) − scaled(M K_left M)|: 0 when the right foot mirrors the left."""
    mirrored = MIRROR @ np.asarray(left, dtype=np.float64) @ MIRROR
    diag_error = np.max(np.abs(np.diag(np.asarray(right)) / np.diag(mirrored) - 1.0))
    return float(max(np.max(np.abs(scaled(right) - scaled(mirrored))), diag_error))
