"""Unmodelled forces (SPEC intro): pushes on the torso, the ``push`` family."""

from __future__ import annotations

import math
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field, model_validator

from envs.disturbances.base import (
    TIME_EPS_S,
    Disturbance,
    FloatArray,
    PushEvent,
    body_id,
    unit_azimuth,
)
from envs.disturbances.family import Family, FamilyConfig
from envs.robot import TORSO_BODY

PUSH_HORIZON_S = 600.0  # pushes are scheduled up to this time (longer than any episode)


class PushConfig(FamilyConfig):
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
        self._body_id = body_id(model, cfg.body, "push.body")
        first = cfg.start_s if cfg.start_s is not None else float(rng.uniform(*cfg.start_window_s))
        count = 1
        if cfg.repeat_period_s is not None:
            count = max(1, math.ceil((PUSH_HORIZON_S - first) / cfg.repeat_period_s))
        self.starts = first + np.arange(count, dtype=np.float64) * (cfg.repeat_period_s or 0.0)
        if cfg.azimuth_deg is None:
            azimuths = rng.uniform(0.0, 2.0 * math.pi, size=count)
        else:
            azimuths = np.full(count, math.radians(cfg.azimuth_deg))
        self.directions = np.stack([unit_azimuth(a) for a in azimuths])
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


FAMILY = Family(
    name="push",
    config=PushConfig,
    build=lambda config, rng: Pushes(config),
    magnitudes=("force_n",),
    kind="repeatable",  # two pushes: two schedules
)
