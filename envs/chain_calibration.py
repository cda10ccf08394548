"""The foot stiffness of SPEC D9 as the corrector meets it: the standing robot's closed chain.

The contact rig (``envs/foot_calibration.py``) gives the contact-only C. The corrector,
though, commands the *planned* sole pose: a commanded ΔS reaches the ground through the
IK, the position servos (kp 2500-3000 N·m/rad, softer than the cubes in shear and
rotation), the floating torso and the other foot's contact, all in series with the cubes,
and the viscous friction creeps under the shear that builds. What D9 needs on this robot
is therefore the map commanded ΔS -> ground-on-foot ΔF of the standing robot with both
feet down: :class:`ChainRig` measures it, :func:`calibrate_chain` fits K_eff
(:class:`ChainCalibration`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from envs import robot
from envs.controller import Controller
from envs.episode import RunConfig, build_controller
from envs.gait import GaitConfig
from envs.sensing import SensingConfig
from envs.stiffness_fit import DOF_NAMES, lstsq_map, off_diagonal_ratio, relative_residual, scaled
from envs.truth import TruthRecord
from estimation.checks import finite_array
from estimation.config import Config
from estimation.fts import wrench_about_sole

FloatArray = NDArray[np.float64]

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

    raw = lstsq_map(-responses[:, 0], offsets_arr)
    cross = lstsq_map(-responses[:, 1], offsets_arr)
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
        fit_residual=relative_residual(stiffness, -responses[:, 0], offsets_arr),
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
