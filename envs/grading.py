"""Grading on simulator truth: falls, steps, and an episode's figures (never an observation).

Two graders, shared by ``run_episode`` (``biped walk``, ``biped evaluate``) and the
Gymnasium env, so a figure means the same wherever it is printed:

- :class:`WalkGrader`, every tick inside the controller loop: fall detection and the two
  step counts.

  * **steps taken**: planned touchdowns after which, ``touchdown_check_s`` later, the robot
    has not fallen and the landed foot carries at least ``touchdown_min_force``;
  * **steps on plan**: steps taken whose landed foot, seen from the other foot (in that
    foot's yaw axes), is within ``touchdown_tolerance`` of the planned relative position.
    Relative, because open loop nothing holds the heading: a 1° heading error drifts the
    absolute footholds by 5 cm in 3 m while every step is still the planned step.

- :class:`EpisodeGrader`, fed each tick's result: the walk figures (distance, speed, tilt),
  the estimators' errors against truth, and the paper's double-support quality figures
  (:class:`envs.metrics.QualityMeter`); :meth:`EpisodeGrader.report` makes the
  :class:`EpisodeReport`.

An episode whose simulation diverged (``envs.physics.PhysicsStage.diverged``) is graded on
the ticks before the divergence and says ``physics_diverged``: its own outcome, neither a
fall nor a standing walk. With no tick graded (it diverged in its first tick) its per-tick
figures are NaN, its distance and speed 0.

Both read a tick's contact wrenches within the tick (``envs/truth.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from envs.gait import PlanSample, WalkingPlan
from envs.metrics import DoubleSupportTick, QualityMeter, double_support_tick
from envs.robot import ControllerConfig
from envs.sensing import Estimates
from envs.truth import TruthRecord
from estimation.rotations import heading_of, tilts_between

FloatArray = NDArray[np.float64]
GroundNormal = Callable[[float, float], FloatArray]
_UP = np.eye(3)


def torso_tilt(rotation: FloatArray) -> float:
    """``tilt_between(rotation, I)`` in scalars: the angle of the body's world-up from its z."""
    up_x, up_y, up_z = rotation[2].tolist()
    return math.atan2(math.sqrt(up_x * up_x + up_y * up_y), up_z)


def relative_step(foot_pos: FloatArray, other_yaw: float, side: int) -> FloatArray:
    """Horizontal position of foot ``side`` seen from the other foot, in its yaw axes."""
    delta = foot_pos[side, :2] - foot_pos[1 - side, :2]
    c, s = np.cos(other_yaw), np.sin(other_yaw)
    return np.array([c * delta[0] + s * delta[1], -s * delta[0] + c * delta[1]])


def sole_wrenches_world(truth: TruthRecord, sensor_offset: FloatArray) -> FloatArray:
    """True ground-on-foot wrenches (2, 6), world axes, each about its own sole centre.

    F4 of each foot (``estimation.fts.wrench_about_sole``: ``F = R ᴰF``, ``M = R ᴰM +
    (R o) × F``) for both feet at once: the products ``R o``, ``R F``, ``R M`` by one stacked
    matmul (per vector the BLAS call ``R @ v`` makes), the lever moment by hand in np.cross's
    own operation order; float64 truth and a (2, 3) float64 ``sensor_offset``.
    ``tests/test_fast_paths.py`` holds it to ``wrench_about_sole`` bit for bit.
    """
    vectors = np.concatenate(  # (foot, [o, F, M], xyz)
        [sensor_offset[:, None, :], truth.contact_wrench.reshape(2, 2, 3)], axis=1
    )
    rotated = (truth.foot_rot[:, None] @ vectors[..., None])[..., 0].tolist()
    out = np.empty((2, 6))
    for j, ((lx, ly, lz), (fx, fy, fz), (mx, my, mz)) in enumerate(rotated):
        out[j] = (
            fx,
            fy,
            fz,
            mx + (ly * fz - lz * fy),
            my + (lz * fx - lx * fz),
            mz + (lx * fy - ly * fx),
        )
    return out


def double_support_figures(
    sample: PlanSample,
    truth: TruthRecord,
    *,
    sensor_offset: FloatArray,
    ground_normal: GroundNormal,
    previous_sole_positions: FloatArray | None,
) -> DoubleSupportTick | None:
    """The paper's double-support figures of one tick on truth (``None`` outside it).

    :func:`envs.metrics.double_support_tick` of the true sole wrenches
    (:func:`sole_wrenches_world`), sole poses and ground normals, with the plan's old foot
    and F*. Computed once per tick and shared by
    the quality meter (:meth:`EpisodeGrader.add`) and the env's reward.

    ``previous_sole_positions``: the true sole centres (2, 3) one tick earlier, ``None`` on
    the episode's first tick (no slip counted).
    """
    if sample.old_foot is None:
        return None
    foot_pos = truth.foot_pos
    (x_left, y_left), (x_right, y_right) = foot_pos[:, :2].tolist()
    normals = np.array([ground_normal(x_left, y_left), ground_normal(x_right, y_right)], float)
    return double_support_tick(
        sample.old_foot,
        np.asarray(sample.normal_force_pred),
        sole_wrenches_world(truth, sensor_offset),
        foot_pos,
        truth.foot_rot,
        normals,
        previous_sole_positions,
        checked=False,
    )


_NO_TICK = np.full(1, math.nan)  # the per-tick series of an episode with no graded tick


def _stack(arrays: list[Any], shape: tuple[int, ...]) -> FloatArray:
    """The per-tick arrays as one (ticks, *shape) float64 array (empty: zero ticks)."""
    return np.array(arrays, dtype=np.float64).reshape(-1, *shape)


def planned_touchdowns(contact: ArrayLike, ticks: int, check_ticks: int) -> int:
    """The planned steps a walk of the plan's first ``ticks`` ticks can grade.

    A planned touchdown is a tick at which a foot's planned contact begins (both feet are
    in contact before the plan's first tick); :class:`WalkGrader` grades it ``check_ticks``
    later (``round(touchdown_check_s / tick_dt)``), so it is planned within the walk when
    that check tick is one of the ``ticks`` walked. The whole plan's count is the gait's
    ``n_steps``; a walk shortened by ``--seconds`` plans fewer (the episode record's
    ``steps_planned``). ``contact``: (plan ticks, 2) booleans [left, right].
    """
    planned = np.asarray(contact, dtype=bool)
    if planned.ndim != 2 or planned.shape[1] != 2:
        raise ValueError(f"contact must be (ticks, 2), got shape {planned.shape}")
    if ticks < 0 or check_ticks < 0:
        raise ValueError(f"ticks and check_ticks must be >= 0, got {ticks}, {check_ticks}")
    before = np.vstack([np.ones((1, 2), dtype=bool), planned[:-1]])
    touchdowns = planned & ~before
    return int(np.sum(touchdowns[: max(0, ticks - check_ticks)]))


@dataclass
class _PendingTouchdown:
    side: int
    check_tick: int
    planned_step: FloatArray  # landed foot relative to the other foot, other foot's yaw axes


@dataclass
class WalkGrader:
    """Fall detection and the step counts, tick by tick (module docstring)."""

    cfg: ControllerConfig
    tick_dt: float
    fell: bool = False
    steps_taken: int = 0
    steps_on_plan: int = 0
    _pending: list[_PendingTouchdown] = field(default_factory=list)
    _previous_contact: list[bool] = field(default_factory=lambda: [True, True])

    @property
    def check_ticks(self) -> int:
        """Ticks from a planned touchdown to its grading (``touchdown_check_s``)."""
        return round(self.cfg.touchdown_check_s / self.tick_dt)

    def reset(self) -> None:
        self.fell = False
        self.steps_taken = self.steps_on_plan = 0
        self._pending = []
        self._previous_contact = [True, True]

    def update(self, tick: int, sample: PlanSample, truth: TruthRecord) -> None:
        """Grade tick ``tick`` (its plan sample and the truth at its end)."""
        cfg = self.cfg
        if truth.torso_pos[2] < cfg.fall_height or torso_tilt(truth.torso_rot) > cfg.fall_tilt:
            self.fell = True
        contact = np.asarray(sample.contact, dtype=bool).tolist()
        previous, self._previous_contact = self._previous_contact, contact
        for j in range(2):
            if contact[j] and not previous[j]:
                planned = relative_step(
                    np.asarray(sample.foot_pos), float(sample.foot_yaw[1 - j]), j
                )
                self._pending.append(_PendingTouchdown(j, tick + self.check_ticks, planned))
        if not self._pending:
            return
        still_pending = []
        for touchdown in self._pending:
            if tick < touchdown.check_tick:
                still_pending.append(touchdown)
                continue
            j = touchdown.side
            load = float(truth.contact_wrench[j, 2])
            if self.fell or load <= cfg.touchdown_min_force:
                continue
            self.steps_taken += 1
            rot = truth.foot_rot[1 - j]
            other_yaw = float(np.arctan2(rot[1, 0], rot[0, 0]))
            step = relative_step(truth.foot_pos, other_yaw, j)
            if float(np.linalg.norm(step - touchdown.planned_step)) < cfg.touchdown_tolerance:
                self.steps_on_plan += 1
        self._pending = still_pending


@dataclass(frozen=True)
class EpisodeReport:
    """Truth-graded figures of one episode (module docstring; units in the field comments)."""

    mode: str
    scenario: str
    seed: int
    steps_taken: int  # touchdowns that carried load, robot standing (module docstring)
    steps_on_plan: int  # steps taken that landed within touchdown_tolerance of the plan
    steps_planned: int
    fell: bool
    fall_time: float  # s of plan time, nan if it did not fall
    # MuJoCo flagged the simulation diverged: the walk ended there (neither fell nor stood)
    physics_diverged: bool
    distance: float  # m, CoM forward displacement from the start to the end
    mean_speed: float  # m/s, CoM forward displacement over the stepping phase / its duration
    tilt_rms_deg: float
    tilt_max_deg: float
    heading_deg: float
    attitude_error_rms_deg: float  # R_n tilt error
    attitude_error_max_deg: float
    foot_force_error_rms_pct: float  # |F_est - F_true| RMS, % of body weight
    foot_moment_error_rms: float  # |M_est - M_true| RMS about the sensor centre, N·m
    quality: dict[str, float]
    phases: list[dict[str, float]]  # the quality figures of each double-support phase
    ticks: int
    ticks_planned: int  # the plan's length: ticks < ticks_planned is a shortened or fallen walk
    wall_time: float
    description: str
    # steps whose touchdown or timing the step channel moved (envs/stepping.py); 0 on a
    # fixed plan, and in records written before the channel existed
    steps_adjusted: int = 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class EpisodeGrader:
    """Accumulates an episode's truth-graded figures tick by tick (module docstring).

    Parameters (keywords)
    ---------------------
    plan : the walk being played.
    body_weight : N, the force the foot force errors are expressed in % of.
    sensor_offset : (2, 3) each FTS centre relative to its sole centre, sole frame
        (``envs.robot.sensor_offsets``).
    ground_normal : ``(x, y) -> (3,)`` unit normal of the true ground (the disturbance's).
    start : the truth record at the start of the walk.
    """

    def __init__(
        self,
        *,
        plan: WalkingPlan,
        body_weight: float,
        sensor_offset: FloatArray,
        ground_normal: GroundNormal,
        start: TruthRecord,
    ) -> None:
        self.plan = plan
        self.weight = body_weight
        self._sensor_offset = sensor_offset
        self._ground_normal = ground_normal
        self.quality = QualityMeter()
        self._previous_sole_pos: FloatArray | None = None
        # what later ticks need of the truth, not the records
        self.previous_torso_rot = start.torso_rot
        self.previous_fts_wrench = start.fts_wrench
        self.start_com_x = float(start.com[0])
        self._com: list[FloatArray] = []
        # per tick, the arrays the error and tilt series are made of (all fresh per tick;
        # the series are computed at once when read: same operations per tick, same bits)
        self._truth_rot = [start.torso_rot]  # the truth at the start and at each tick's end
        self._truth_fts = [start.fts_wrench]
        self._estimated_rot: list[FloatArray] = []
        self._estimated_fts: list[tuple[FloatArray, FloatArray]] = []

    def add(
        self, sample: PlanSample, estimates: Estimates, truth: TruthRecord
    ) -> DoubleSupportTick | None:
        """One tick: its plan sample, what the sensing stage knew, the truth at its end.

        Returns the tick's double-support figures (:func:`double_support_figures`, ``None``
        outside double support), the ones the quality meter recorded, for the env's reward.
        """
        est = estimates
        self._estimated_rot.append(est.attitude.rotation)
        self._estimated_fts.append((est.feet[0].wrench, est.feet[1].wrench))
        self._truth_rot.append(truth.torso_rot)
        self._truth_fts.append(truth.fts_wrench)
        self.previous_torso_rot, self.previous_fts_wrench = truth.torso_rot, truth.fts_wrench
        self._com.append(truth.com)
        figures = double_support_figures(
            sample,
            truth,
            sensor_offset=self._sensor_offset,
            ground_normal=self._ground_normal,
            previous_sole_positions=self._previous_sole_pos,
        )
        self._previous_sole_pos = truth.foot_pos
        self.quality.record(step_index=sample.step_index, figures=figures)
        return figures

    @property
    def com_x(self) -> list[float]:
        """Per tick, the whole robot's CoM x (m) at its end."""
        return _stack(self._com, (3,))[:, 0].tolist()

    @property
    def tilts(self) -> FloatArray:
        """Per tick, the true torso tilt at its end, rad (``tilt_between(R, I)``)."""
        return tilts_between(_stack(self._truth_rot[1:], (3, 3)), _UP)

    @property
    def attitude_errors(self) -> FloatArray:
        """Per tick, the tilt error of R_n (rad) against the truth it was estimated from.

        The estimates of a tick were made from the sensors sampled at the end of the
        previous tick: ``tilt_between(R_n of tick k, true R at the end of tick k - 1)``.
        """
        estimated = _stack(self._estimated_rot, (3, 3))
        return tilts_between(estimated, _stack(self._truth_rot[: len(estimated)], (3, 3)))

    @property
    def force_errors(self) -> FloatArray:
        """Per tick, the mean over the feet of |F_est − F_true|² (N²), truth as above."""
        return self._wrench_errors(slice(0, 3))

    @property
    def moment_errors(self) -> FloatArray:
        """Per tick, the mean over the feet of |M_est − M_true|² (N²·m²), truth as above."""
        return self._wrench_errors(slice(3, 6))

    def _wrench_errors(self, part: slice) -> FloatArray:
        estimated = _stack(self._estimated_fts, (2, 6))
        errors = (estimated - _stack(self._truth_fts[: len(estimated)], (2, 6)))[..., part]
        # |e|² per foot by the BLAS dot ``e @ e`` takes; the pair's mean as np.mean sums two
        squared = np.vecdot(errors, errors)
        return (squared[:, 0] + squared[:, 1]) / 2

    def report(
        self,
        *,
        mode: str,
        scenario: str,
        seed: int,
        walk: WalkGrader,
        steps_planned: int,
        fall_time: float,
        wall_time: float,
        description: str,
        physics_diverged: bool,
        plan: WalkingPlan | None = None,
        steps_adjusted: int = 0,
    ) -> EpisodeReport:
        """The episode's report; ``plan`` the walk as it was played to the end (rebuilt by
        the step channel: ``Controller.plan``; default the plan at the start)."""
        plan = self.plan if plan is None else plan
        graded_com_x = self.com_x
        ticks = len(graded_com_x)
        # nothing graded (it diverged in its first tick): it stands where it started
        com_x = graded_com_x or [self.start_com_x]
        swinging = np.asarray(~np.all(plan.contact, axis=1), dtype=bool)
        first_swing = int(np.argmax(swinging))
        last_swing = len(plan) - 1 - int(np.argmax(swinging[::-1]))
        end = len(com_x) - 1
        stepping_end = min(last_swing, end)
        duration = (stepping_end - first_swing) * plan.dt
        speed = (
            (com_x[stepping_end] - com_x[first_swing]) / duration
            if duration > 0 and end >= first_swing
            else 0.0
        )
        tilt = np.degrees(self.tilts) if ticks else _NO_TICK
        attitude = np.degrees(self.attitude_errors) if ticks else _NO_TICK
        force_errors = self.force_errors if ticks else _NO_TICK
        moment_errors = self.moment_errors if ticks else _NO_TICK
        return EpisodeReport(
            mode=mode,
            scenario=scenario,
            seed=seed,
            steps_taken=walk.steps_taken,
            steps_on_plan=walk.steps_on_plan,
            steps_planned=steps_planned,
            fell=walk.fell,
            fall_time=fall_time,
            physics_diverged=physics_diverged,
            distance=float(com_x[end] - self.start_com_x),
            mean_speed=float(speed),
            tilt_rms_deg=float(np.sqrt(np.mean(tilt**2))),
            tilt_max_deg=float(tilt.max()),
            heading_deg=float(np.degrees(heading_of(self.previous_torso_rot))),
            attitude_error_rms_deg=float(np.sqrt(np.mean(attitude**2))),
            attitude_error_max_deg=float(attitude.max()),
            foot_force_error_rms_pct=float(100.0 * np.sqrt(np.mean(force_errors)) / self.weight),
            foot_moment_error_rms=float(np.sqrt(np.mean(moment_errors))),
            quality=self.quality.summary(),
            phases=[asdict(phase) for phase in self.quality.phases],
            ticks=ticks,
            ticks_planned=len(plan),
            wall_time=wall_time,
            description=description,
            steps_adjusted=steps_adjusted,
        )
