"""What every disturbance family builds on: the hooks an episode calls, their composition.

:class:`Disturbance` is the base of a family's episode object (each hook a no-op), and
:class:`CompositeDisturbance` the several families of one scenario acting together (the
life cycle is in the package's docstring, ``envs/disturbances/__init__.py``). The helpers
below are shared by more than one family.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from estimation.config import Config

if TYPE_CHECKING:  # the hooks' argument types only: no sensing or plan import at run time
    from envs.gait import PlanSample
    from envs.sensing import CodeScales, RawCodes

FloatArray = NDArray[np.float64]

SERVO_LAG_FIELD = "servo.lag_s"
"""RobotConfig field (dotted path): first-order servo lag time constant (s)."""
KP_SCALE_FIELD = "servo.kp_scale"
"""RobotConfig field (dotted path): multiplier on every position actuator's kp (gain error)."""

TIME_EPS_S = 1e-6  # tick times are sums of floats; a boundary on a tick belongs to the later one
_UP = np.array([0.0, 0.0, 1.0])
_UP.setflags(write=False)

ConfigT = TypeVar("ConfigT", bound=Config)


@dataclass(frozen=True)
class PushEvent:
    """One push of an episode's schedule (read-only, for reports): when, how hard, which way.

    The push acts on the control ticks whose plan time lies in
    ``[start_s, start_s + duration_s)`` (:class:`envs.disturbances.push.Pushes`).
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

    def foot_offset(self, sample: PlanSample) -> FloatArray:
        """(2, 6) world-frame offset (Δx, Δy, Δz, Δα, Δβ, Δγ) of the [left, right] feet.

        Added to the commanded sole poses of the plan sample ``sample``; positions in m,
        small rotations (rad) about world x, y, z applied as
        ``R_cmd = exp_so3((Δα, Δβ, Δγ)) @ R_plan``.
        """
        return np.zeros((2, 6))

    def ground_height(self, x: float, y: float) -> float:
        """True height (m) of the walking surface under (x, y); flat floor z = 0 by default."""
        return 0.0

    def ground_normal(self, x: float, y: float) -> FloatArray:
        """True unit normal (3,) of the walking surface under (x, y); +z by default."""
        return _UP

    def corrupt_codes(self, codes: RawCodes, t: float, scales: CodeScales) -> RawCodes:
        """The raw codes the estimators get at plan time ``t``: a sensor fault
        (``envs/disturbances/sensor_fault.py``) changes them, others hand them on. ``scales``
        is the hardware's (each ADC's top code, zero codes and gains)."""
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

    def foot_offset(self, sample: PlanSample) -> FloatArray:
        total = np.zeros((2, 6))
        for part in self.parts:
            total += part.foot_offset(sample)
        return total

    def corrupt_codes(self, codes: RawCodes, t: float, scales: CodeScales) -> RawCodes:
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


def body_id(model: mujoco.MjModel, name: str, field: str) -> int:
    """The id of body ``name``; a ``ValueError`` naming the config ``field`` if absent."""
    found = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if found < 0:
        raise ValueError(f"{field}: the model has no body named {name!r}")
    return int(found)


def unit_azimuth(azimuth_rad: float) -> FloatArray:
    """The horizontal unit vector (3,) at ``azimuth_rad`` from +x toward +y."""
    return np.array([math.cos(azimuth_rad), math.sin(azimuth_rad), 0.0])


def smoothstep(x: float) -> float:
    """3x² − 2x³ on [0, 1], clamped: zero slope at both ends (no jump in foot velocity)."""
    u = min(1.0, max(0.0, x))
    return u * u * (3.0 - 2.0 * u)
