"""Disturbances of the walk, the paper's list (SPEC intro), as small composable objects.

The paper names four reasons a programmed walk goes wrong: the trajectory planner uses a
simplified dynamics model, unmodelled external forces act, the support surface is shaped
unlike the model, and the drives have limited dynamic accuracy; its double-support corrector
exists because a landing is never exact (SPEC D). Each becomes one family here (the support
surface lives in :mod:`envs.terrain`):

==================  ==========================  ============================================
family              class                       how it acts
==================  ==========================  ============================================
``mass_errors``     :class:`MassErrors`         torso mass / CoM / inertia edited in the
                                                ``MjSpec`` before compile (plan, IK nominal)
``push``            :class:`Pushes`             force on the torso CoM through
                                                ``data.xfrc_applied`` during given ticks
``drive_errors``    :class:`DriveErrors`        ``RobotConfig`` overrides (servo lag, kp)
``landing_errors``  :class:`LandingErrors`      6-D offset added to a swing foot's commanded
                                                pose, unknown to the plan and the corrector
``tiles``,          :mod:`envs.terrain`         geoms / hfield added to the world body
``heightfield``
``sensor_fault``    :mod:`envs.sensor_faults`   raw codes changed before the estimators
                                                (a stuck, saturated or drifting channel)
==================  ==========================  ============================================

Life cycle of one episode (the controller loop drives it; every hook is a no-op where the
family has nothing to do)::

    rng = np.random.default_rng(seed)
    disturbance = build_disturbance(scenario, rng)          # envs.scenarios
    real_cfg = apply_robot_overrides(robot_cfg, disturbance.robot_overrides())
    spec = build_spec(real_cfg)                             # envs.robot
    disturbance.apply_to_spec(spec, rng)                    # terrain, mass errors
    model = spec.compile(); data = mujoco.MjData(model)
    controller: nominal robot_cfg and nominal model (plan, IK, CoM mapping, feed-forward)
    controller.reset(data, rng)                             # mj_resetData: before the next
    disturbance.reset(model, data, rng)                     # ids by name; pushes, landings
    each control tick at plan time t, with the plan sample s:
        disturbance.before_substeps(data, t)                # pushes set/clear xfrc_applied
        commanded foot poses += disturbance.foot_offset(s)  # (2, 6), world frame
        ... physics substeps ...

(:func:`envs.scenarios.run_open_loop_episode` is this sequence with the open-loop
``envs.controller.Controller``.)

Randomness comes only from the generator handed down: the same seed gives the same terrain,
pushes, landing errors and drive values, bit for bit. :class:`CompositeDisturbance` gives each
part its own child stream (``Generator.spawn``), so one family's draws do not shift another's.
Truth for grading (never for the controller): :meth:`Disturbance.ground_height` and
:meth:`Disturbance.ground_normal` (flat floor at z = 0 unless a terrain family is present).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray
from pydantic import Field, model_validator

from estimation.config import Config

FloatArray = NDArray[np.float64]

SIDES: tuple[str, str] = ("left", "right")
"""Foot order of every (2, ...) array, as in the plan (envs.gait)."""
TORSO_BODY = "torso"
"""Default body for pushes and model errors (envs.robot's torso name)."""
SERVO_LAG_FIELD = "servo.lag_s"
"""RobotConfig field (dotted path): first-order servo lag time constant (s)."""
KP_SCALE_FIELD = "servo.kp_scale"
"""RobotConfig field (dotted path): multiplier on every position actuator's kp (gain error)."""

PUSH_HORIZON_S = 600.0  # pushes are scheduled up to this time (longer than any episode)
MAX_FOOTSTEPS = 4096  # landing errors are drawn for this many footsteps
TIME_EPS_S = 1e-6  # tick times are sums of floats; a boundary on a tick belongs to the later one
_ZERO_OFFSET = np.zeros((2, 6))
_ZERO_OFFSET.setflags(write=False)
_UP = np.array([0.0, 0.0, 1.0])
_UP.setflags(write=False)

ConfigT = TypeVar("ConfigT", bound=Config)


@dataclass(frozen=True)
class PushEvent:
    """One push of an episode's schedule (read-only, for reports): when, how hard, which way.

    The push acts on the control ticks whose plan time lies in
    ``[start_s, start_s + duration_s)`` (:class:`Pushes`).
    """

    start_s: float  # s, plan time
    duration_s: float  # s
    force_n: float  # N
    azimuth_deg: float  # world xy direction of the force in [0, 360): 0 = +x (walking), 90 = +y
    body: str

    @property
    def end_s(self) -> float:
        """s, plan time the push stops acting."""
        return self.start_s + self.duration_s


class Disturbance:
    """Base of every disturbance: each hook does nothing; a family overrides what it needs.

    Hooks, in the order an episode calls them (module docstring): :meth:`robot_overrides`,
    :meth:`apply_to_spec`, :meth:`reset`, then per tick :meth:`before_substeps` and
    :meth:`foot_offset`. :meth:`describe` is one line for reports (it includes the values
    drawn once the episode's hooks have run).
    """

    family: str = "none"
    shapes_ground: bool = False
    """True for terrain families; at most one per composite (it owns ground truth)."""

    def robot_overrides(self) -> dict[str, float]:
        """``RobotConfig`` field overrides (drive errors); empty for other families."""
        return {}

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        """Edit the model before compile (terrain, mass errors), drawing from ``rng``."""

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Start an episode on the compiled model: resolve ids by name, draw schedules."""

    def before_substeps(self, data: mujoco.MjData, t: float) -> None:
        """Called once per control tick at time ``t`` (s) before the physics substeps."""

    def foot_offset(self, sample: Any) -> FloatArray:
        """(2, 6) world-frame offset (Δx, Δy, Δz, Δα, Δβ, Δγ) of the [left, right] feet.

        Added to the commanded sole poses of the plan sample ``sample`` (an
        ``envs.gait.PlanSample``); positions in m, small rotations (rad) about world x, y, z
        applied as ``R_cmd = exp_so3((Δα, Δβ, Δγ)) @ R_plan``.
        """
        return np.zeros((2, 6))

    def ground_height(self, x: float, y: float) -> float:
        """True height (m) of the walking surface under (x, y); flat floor z = 0 by default."""
        return 0.0

    def ground_normal(self, x: float, y: float) -> FloatArray:
        """True unit normal (3,) of the walking surface under (x, y); +z by default."""
        return _UP

    def corrupt_codes(self, codes: Any, t: float, scales: Any) -> Any:
        """The raw codes (an ``envs.sensing.RawCodes``) the estimators get at plan time
        ``t``: a sensor fault (``envs/sensor_faults.py``) changes them, others hand them on.
        ``scales`` is the hardware's ``envs.sensor_faults.CodeScales``."""
        return codes

    @property
    def corrupts_codes(self) -> bool:
        """Whether :meth:`corrupt_codes` can change a code (the loop skips it otherwise)."""
        return type(self).corrupt_codes is not Disturbance.corrupt_codes

    def describe(self) -> str:
        """One line for reports."""
        return "nominal (no disturbance)"

    def push_events(self, until_s: float | None = None) -> list[PushEvent]:
        """The pushes drawn for this episode starting before ``until_s`` (all: None).

        Empty for families that do not push, and before :meth:`reset` has drawn them.
        """
        return []


class CompositeDisturbance(Disturbance):
    """Several disturbances acting together; hooks forward to each part in order.

    Each part gets its own child generator (``rng.spawn``) in :meth:`apply_to_spec` and
    :meth:`reset`. Overrides of the same ``RobotConfig`` field by two parts, or two terrain
    families, are errors.
    """

    family = "composite"

    def __init__(self, parts: Sequence[Disturbance]) -> None:
        self.parts: tuple[Disturbance, ...] = tuple(parts)
        terrains = [p for p in self.parts if p.shapes_ground]
        if len(terrains) > 1:
            names = ", ".join(p.family for p in terrains)
            raise ValueError(f"parts: at most one terrain family per scenario, got {names}")
        self._terrain: Disturbance | None = terrains[0] if terrains else None
        self.shapes_ground = self._terrain is not None

    def robot_overrides(self) -> dict[str, float]:
        merged: dict[str, float] = {}
        for part in self.parts:
            for name, value in part.robot_overrides().items():
                if name in merged:
                    raise ValueError(f"parts: RobotConfig field {name!r} overridden twice")
                merged[name] = value
        return merged

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        for part, child in zip(self.parts, rng.spawn(len(self.parts)), strict=True):
            part.apply_to_spec(spec, child)

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        for part, child in zip(self.parts, rng.spawn(len(self.parts)), strict=True):
            part.reset(model, data, child)

    def before_substeps(self, data: mujoco.MjData, t: float) -> None:
        for part in self.parts:
            part.before_substeps(data, t)

    def foot_offset(self, sample: Any) -> FloatArray:
        total = np.zeros((2, 6))
        for part in self.parts:
            total += part.foot_offset(sample)
        return total

    def corrupt_codes(self, codes: Any, t: float, scales: Any) -> Any:
        for part in self.parts:
            codes = part.corrupt_codes(codes, t, scales)
        return codes

    @property
    def corrupts_codes(self) -> bool:
        return any(part.corrupts_codes for part in self.parts)

    def ground_height(self, x: float, y: float) -> float:
        return 0.0 if self._terrain is None else self._terrain.ground_height(x, y)

    def ground_normal(self, x: float, y: float) -> FloatArray:
        return _UP if self._terrain is None else self._terrain.ground_normal(x, y)

    def describe(self) -> str:
        if not self.parts:
            return super().describe()
        return "; ".join(part.describe() for part in self.parts)

    def push_events(self, until_s: float | None = None) -> list[PushEvent]:
        events = [e for part in self.parts for e in part.push_events(until_s)]
        return sorted(events, key=lambda e: e.start_s)


def apply_robot_overrides(robot_cfg: ConfigT, overrides: Mapping[str, float]) -> ConfigT:
    """A validated copy of ``robot_cfg`` with ``overrides`` applied (drive errors).

    Keys are field paths, dotted into nested configs (``"servo.lag_s"``). Raises
    ``ValueError`` naming a path the robot config does not have, and the config's own
    ``ConfigError`` (naming the field) for a value it rejects.
    """
    values = robot_cfg.to_dict()
    for path, value in overrides.items():
        node: Any = robot_cfg
        target = values
        parts = path.split(".")
        for depth, part in enumerate(parts):
            if not isinstance(node, Config) or part not in type(node).model_fields:
                where = ".".join(parts[: depth + 1])
                raise ValueError(
                    f"overrides: {type(robot_cfg).__name__} has no field {where!r} "
                    f"(drive errors set {SERVO_LAG_FIELD!r} and {KP_SCALE_FIELD!r})"
                )
            node = getattr(node, part)
            if depth < len(parts) - 1:
                target = target[part]
        target[parts[-1]] = value
    return type(robot_cfg).from_mapping(values, source="disturbance overrides")


def _body_id(model: mujoco.MjModel, name: str, field: str) -> int:
    body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body_id < 0:
        raise ValueError(f"{field}: the model has no body named {name!r}")
    return int(body_id)


def _unit_azimuth(azimuth_rad: float) -> FloatArray:
    return np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])


# --------------------------------------------------------------------------------------------
# Unmodelled forces: pushes on the torso.


class PushConfig(Config):
    """Horizontal pushes on a body's centre of mass (no moment about it).

    A push of ``force_n`` lasts ``duration_s`` from its start; the first starts at ``start_s``
    or, when that is omitted, at a time drawn uniformly in ``start_window_s``. With
    ``repeat_period_s`` the push repeats that often until the episode ends. The direction is
    ``azimuth_deg`` in the world xy plane (0 = +x, the walking direction; 90 = +y, left) or,
    when omitted, drawn uniformly for each push.
    """

    family: Literal["push"] = "push"
    force_n: float = Field(ge=0.0, description="N; force magnitude")
    duration_s: float = Field(gt=0.0, description="s; length of each push")
    azimuth_deg: float | None = Field(
        default=None, description="deg; world direction, None = random"
    )
    start_s: float | None = Field(
        default=None, ge=0.0, description="s; first push start, None = random"
    )
    start_window_s: tuple[float, float] = Field(
        default=(2.0, 8.0), description="s; (earliest, latest) start when start_s is None"
    )
    repeat_period_s: float | None = Field(default=None, gt=0.0, description="s; None = one push")
    body: str = Field(default=TORSO_BODY, min_length=1, description="body pushed")

    @model_validator(mode="after")
    def _check(self) -> PushConfig:
        low, high = self.start_window_s
        if not 0.0 <= low <= high:
            raise ValueError(
                f"start_window_s must satisfy 0 <= earliest <= latest, got {low, high}"
            )
        if self.repeat_period_s is not None and self.repeat_period_s <= self.duration_s:
            raise ValueError(
                f"repeat_period_s={self.repeat_period_s} must exceed duration_s={self.duration_s}"
            )
        return self


class Pushes(Disturbance):
    """Unmodelled forces (SPEC intro): pushes through ``data.xfrc_applied`` on one body.

    The force is set at each control tick whose time lies in ``[start, start + duration)``
    and held over that tick's substeps, so a push whose duration is a whole number n of
    ticks acts on exactly n ticks and gives the impulse ``force_n · duration_s``. The part
    adds and removes only its own contribution to ``xfrc_applied`` (composes with others).
    """

    family = "push"

    def __init__(self, config: PushConfig) -> None:
        self.config = config
        self.starts: FloatArray = np.zeros(0)
        self.directions: FloatArray = np.zeros((0, 3))
        self._body_id = -1
        self._applied = np.zeros(3)

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        cfg = self.config
        self._body_id = _body_id(model, cfg.body, "push.body")
        first = cfg.start_s if cfg.start_s is not None else float(rng.uniform(*cfg.start_window_s))
        count = 1
        if cfg.repeat_period_s is not None:
            count = max(1, math.ceil((PUSH_HORIZON_S - first) / cfg.repeat_period_s))
        self.starts = first + np.arange(count, dtype=np.float64) * (cfg.repeat_period_s or 0.0)
        if cfg.azimuth_deg is None:
            azimuths = rng.uniform(0.0, 2.0 * math.pi, size=count)
        else:
            azimuths = np.full(count, math.radians(cfg.azimuth_deg))
        self.directions = np.stack([_unit_azimuth(a) for a in azimuths])
        self._applied = np.zeros(3)

    def force_at(self, t: float) -> FloatArray:
        """Force (3,) N in the world frame the schedule asks for at time ``t``."""
        index = int(np.searchsorted(self.starts, t + TIME_EPS_S, side="right")) - 1
        if index < 0 or t + TIME_EPS_S >= self.starts[index] + self.config.duration_s:
            return np.zeros(3)
        return self.config.force_n * self.directions[index]

    def before_substeps(self, data: mujoco.MjData, t: float) -> None:
        if self._body_id < 0:
            raise RuntimeError("Pushes.before_substeps called before reset")
        wanted = self.force_at(t)
        data.xfrc_applied[self._body_id, :3] += wanted - self._applied
        self._applied = wanted

    def describe(self) -> str:
        cfg = self.config
        where = f"az {cfg.azimuth_deg:g}°" if cfg.azimuth_deg is not None else "random azimuth"
        when = f"t={self.starts[0]:.2f} s" if self.starts.size else "start not drawn yet"
        every = f", every {cfg.repeat_period_s:g} s" if cfg.repeat_period_s else ""
        return (
            f"push {cfg.force_n:g} N × {cfg.duration_s:g} s on {cfg.body}, {where}, {when}{every}"
        )

    def push_events(self, until_s: float | None = None) -> list[PushEvent]:
        cfg = self.config
        return [
            PushEvent(
                start_s=float(start),
                duration_s=cfg.duration_s,
                force_n=cfg.force_n,
                azimuth_deg=math.degrees(math.atan2(direction[1], direction[0])) % 360.0,
                body=cfg.body,
            )
            for start, direction in zip(self.starts, self.directions, strict=True)
            if until_s is None or start < until_s
        ]


# --------------------------------------------------------------------------------------------
# Simplified planning model: torso mass, CoM and inertia errors.


class MassErrorsConfig(Config):
    """The real torso differs from the model the plan and the IK were made for.

    ``added_mass_kg`` is added to (sign ``+``) or removed from (``-``) the torso mass;
    ``com_offset_m`` shifts its centre of mass horizontally in the torso frame, toward
    ``com_azimuth_deg`` (0 = torso +x, forward) or a random direction; ``inertia_fraction``
    scales its principal moments by ``1 ± inertia_fraction``. ``sign`` = ``random`` draws the
    signs of the mass and inertia errors independently per episode.
    """

    family: Literal["mass_errors"] = "mass_errors"
    added_mass_kg: float = Field(default=0.0, ge=0.0, description="kg; magnitude of the mass error")
    com_offset_m: float = Field(default=0.0, ge=0.0, le=0.2, description="m; horizontal CoM shift")
    com_azimuth_deg: float | None = Field(
        default=None, description="deg in the torso frame; None=random"
    )
    inertia_fraction: float = Field(
        default=0.0, ge=0.0, lt=1.0, description="relative inertia error"
    )
    sign: Literal["random", "plus", "minus"] = "random"
    body: str = Field(default=TORSO_BODY, min_length=1, description="body edited")


class MassErrors(Disturbance):
    """Simplified planning model (SPEC intro): edit the torso's inertial in the spec.

    The nominal inertial is read from a compile of the unedited spec (it may come from the
    geoms); the body then gets an explicit inertial with the drawn errors. Everything that
    plans (gait, IK) must keep using the nominal robot.
    """

    family = "mass_errors"

    def __init__(self, config: MassErrorsConfig) -> None:
        self.config = config
        self.mass_delta_kg = 0.0
        self.com_delta_m = np.zeros(3)
        self.inertia_scale = 1.0
        self.nominal_mass_kg = math.nan

    def _sign(self, rng: np.random.Generator) -> float:
        if self.config.sign == "plus":
            return 1.0
        if self.config.sign == "minus":
            return -1.0
        return 1.0 if rng.random() < 0.5 else -1.0

    def apply_to_spec(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        cfg = self.config
        body = spec.body(cfg.body)
        if body is None:
            raise ValueError(f"mass_errors.body: the spec has no body named {cfg.body!r}")
        if spec.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
            raise ValueError("mass_errors: compiler inertiafromgeom='true' ignores body inertials")
        nominal = spec.compile()
        body_id = _body_id(nominal, cfg.body, "mass_errors.body")
        mass = float(nominal.body_mass[body_id])
        self.nominal_mass_kg = mass
        self.mass_delta_kg = self._sign(rng) * cfg.added_mass_kg
        if mass + self.mass_delta_kg <= 0.0:
            raise ValueError(
                f"mass_errors.added_mass_kg={cfg.added_mass_kg} would leave {cfg.body} with "
                f"mass {mass + self.mass_delta_kg:.3g} kg"
            )
        self.inertia_scale = 1.0 + self._sign(rng) * cfg.inertia_fraction
        azimuth = (
            math.radians(cfg.com_azimuth_deg)
            if cfg.com_azimuth_deg is not None
            else float(rng.uniform(0.0, 2.0 * math.pi))
        )
        self.com_delta_m = cfg.com_offset_m * _unit_azimuth(azimuth)
        body.explicitinertial = True
        body.mass = mass + self.mass_delta_kg
        body.ipos = nominal.body_ipos[body_id] + self.com_delta_m
        body.iquat = nominal.body_iquat[body_id].copy()
        body.fullinertia = [math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]
        body.inertia = nominal.body_inertia[body_id] * self.inertia_scale

    def describe(self) -> str:
        cfg = self.config
        return (
            f"mass errors on {cfg.body}: Δm {self.mass_delta_kg:+.2f} kg, "
            f"ΔCoM ({self.com_delta_m[0]:+.3f}, {self.com_delta_m[1]:+.3f}) m, "
            f"inertia ×{self.inertia_scale:.2f}"
        )


# --------------------------------------------------------------------------------------------
# Drives of limited accuracy: servo lag and gain error.


class DriveErrorsConfig(Config):
    """Drives of limited dynamic accuracy: first-order lag and a kp gain error.

    The episode's values are ``servo_lag_s · (1 + u₁)`` and ``kp_scale · (1 + u₂)`` with
    ``u₁, u₂`` uniform in ``±spread_fraction`` (0: exactly the configured values).
    """

    family: Literal["drive_errors"] = "drive_errors"
    servo_lag_s: float = Field(
        default=0.0, ge=0.0, le=0.5, description="s; servo lag time constant"
    )
    kp_scale: float = Field(default=1.0, gt=0.0, le=10.0, description="multiplier on actuator kp")
    spread_fraction: float = Field(default=0.0, ge=0.0, lt=1.0, description="per-episode spread")


class DriveErrors(Disturbance):
    """Drives of limited accuracy (SPEC intro), as ``RobotConfig`` overrides.

    The values are drawn when the object is built (they are needed before the spec is built,
    which is before any other hook).
    """

    family = "drive_errors"

    def __init__(self, config: DriveErrorsConfig, rng: np.random.Generator) -> None:
        self.config = config
        spread = config.spread_fraction
        lag_factor, kp_factor = 1.0 + rng.uniform(-spread, spread, size=2)
        self.servo_lag_s = config.servo_lag_s * float(lag_factor)
        self.kp_scale = config.kp_scale * float(kp_factor)

    def robot_overrides(self) -> dict[str, float]:
        return {SERVO_LAG_FIELD: self.servo_lag_s, KP_SCALE_FIELD: self.kp_scale}

    def describe(self) -> str:
        return f"drive errors: servo lag {self.servo_lag_s * 1e3:.1f} ms, kp ×{self.kp_scale:.3f}"


# --------------------------------------------------------------------------------------------
# Landing errors: the new foot does not land where the plan says.


class LandingErrorsConfig(Config):
    """Per-footstep pose errors of the landing foot, uniform in ± the given magnitudes.

    Δx, Δy in ``±position_m``, Δz in ``±height_m`` (negative: the foot is commanded into the
    ground), roll Δα and pitch Δβ in ``±tilt_deg``, yaw Δγ in ``±yaw_deg``. The offset ramps
    in (smoothstep) between swing phases ``ramp_start`` and ``ramp_end`` and stays until the
    foot next lifts off, where it ramps out the same way during the next swing.
    """

    family: Literal["landing_errors"] = "landing_errors"
    position_m: float = Field(default=0.0, ge=0.0, le=0.1, description="m; Δx, Δy magnitude")
    height_m: float = Field(default=0.0, ge=0.0, le=0.05, description="m; Δz magnitude")
    tilt_deg: float = Field(default=0.0, ge=0.0, le=15.0, description="deg; Δα, Δβ magnitude")
    yaw_deg: float = Field(default=0.0, ge=0.0, le=30.0, description="deg; Δγ magnitude")
    ramp_start: float = Field(
        default=0.5, ge=0.0, lt=1.0, description="swing phase where ramp begins"
    )
    ramp_end: float = Field(default=0.95, gt=0.0, le=1.0, description="swing phase where ramp ends")

    @model_validator(mode="after")
    def _check(self) -> LandingErrorsConfig:
        if self.ramp_end <= self.ramp_start:
            raise ValueError(f"ramp_end={self.ramp_end} must exceed ramp_start={self.ramp_start}")
        return self


def smoothstep(x: float) -> float:
    """3x² − 2x³ on [0, 1], clamped: zero slope at both ends (no jump in foot velocity)."""
    u = min(1.0, max(0.0, x))
    return u * u * (3.0 - 2.0 * u)


class LandingErrors(Disturbance):
    """Landing errors (SPEC D: "landing is never exact"), an offset the plan does not know.

    Footstep k (``plan.footsteps[k]``, the landing that ends step k) gets the offset
    ``offsets[k]`` (drawn at :meth:`reset`). The offset of a foot is a function of the plan
    sample alone: in contact, that of its last landing (zero before its first); in swing
    during step k, a smoothstep blend from its previous landing's offset to ``offsets[k]``.
    The gait alternates feet, so footstep k is the swing foot of step k and, in the double
    support of step k, the new foot landed footstep k − 1 and the old foot footstep k − 2.
    Which foot swings first is learned from the first swing or double-support sample seen.
    """

    family = "landing_errors"

    def __init__(self, config: LandingErrorsConfig) -> None:
        self.config = config
        self.offsets: FloatArray = np.zeros((MAX_FOOTSTEPS, 6))
        self._first_swing: int | None = None  # SIDES index of footstep 0's foot

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        cfg = self.config
        scale = np.array(
            [cfg.position_m, cfg.position_m, cfg.height_m]
            + [math.radians(cfg.tilt_deg)] * 2
            + [math.radians(cfg.yaw_deg)]
        )
        self.offsets = rng.uniform(-1.0, 1.0, size=(MAX_FOOTSTEPS, 6)) * scale
        self._first_swing = None

    def _learn_sides(self, sample: Any) -> None:
        k = int(sample.step_index)
        side: int | None = None
        if sample.support in SIDES:
            side = 1 - SIDES.index(sample.support)  # the swing foot of step k
        elif sample.old_foot is not None and k >= 1:
            side = SIDES.index(sample.old_foot)  # old foot = the foot that swings in step k
        if side is not None and k >= 0:
            self._first_swing = (side - k) % 2

    def _landing_offset(self, k: int) -> FloatArray:
        if k < 0:
            return _ZERO_OFFSET[0]
        if k >= MAX_FOOTSTEPS:
            raise ValueError(f"sample.step_index: more than {MAX_FOOTSTEPS} footsteps")
        return self.offsets[k]

    def foot_offset(self, sample: Any) -> FloatArray:
        k = int(sample.step_index)
        if k <= 0 and sample.support == "double":
            return np.zeros((2, 6))  # standing or first weight shift: nothing has landed yet
        if self._first_swing is None:
            self._learn_sides(sample)
        if self._first_swing is None:
            raise ValueError(
                "sample: cannot tell which foot landed last (no swing or double-support sample "
                "with an old foot seen yet)"
            )
        out = np.zeros((2, 6))
        swinging = sample.support in SIDES
        for side in range(2):
            # Latest footstep index ≤ k that belongs to this foot (footstep j is foot
            # (first + j) % 2). In step k's double support, footstep k has not landed yet.
            landed_by = k if swinging else k - 1
            last = landed_by if (self._first_swing + landed_by) % 2 == side else landed_by - 1
            if swinging and side != (self._first_swing + k) % 2:
                out[side] = self._landing_offset(last)
            elif swinging:
                cfg = self.config
                phase = float(sample.swing_phase)
                blend = smoothstep((phase - cfg.ramp_start) / (cfg.ramp_end - cfg.ramp_start))
                before = self._landing_offset(k - 2)
                out[side] = before + blend * (self._landing_offset(k) - before)
            else:
                out[side] = self._landing_offset(last)
        return out

    def describe(self) -> str:
        cfg = self.config
        return (
            f"landing errors: ±{cfg.position_m * 1e3:g} mm xy, ±{cfg.height_m * 1e3:g} mm z, "
            f"±{cfg.tilt_deg:g}° tilt, ±{cfg.yaw_deg:g}° yaw"
        )
