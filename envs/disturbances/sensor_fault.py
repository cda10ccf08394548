"""Sensor faults: the hardware failing under the paper's processing (issue 24).

A family of the scenario schema (``family: sensor_fault``) acting on the **raw codes**,
between the hardware's forward models (``envs/sensors.py``) and the paper's processing
(``estimation/``): what a broken strain gauge, an overranged gyro or a shifted accelerometer
hands the estimators on the real robot. One fault per entry (a scenario may list several):

==========  ==============  =================================================================
sensor      kind            the codes during the fault
==========  ==============  =================================================================
``fts``     ``stuck``       one channel held at its code at the onset
``fts``     ``saturated``   one channel at the ADC rail (``2**bits − 1``)
``fts``     ``zero_drift``  one channel's code drifting by ``magnitude`` codes per second
``gyro``    ``saturated``   one axis at the ADC rail (a rate beyond the gyro's range)
``gyro``    ``dead``        one axis at its zero code (no rate sensed)
``accel``   ``bias_step``   one axis shifted by ``magnitude`` m/s² (in codes by its gain)
==========  ==============  =================================================================

Each fault starts at ``onset_s`` or at a time drawn uniformly in ``onset_window_s`` and
lasts ``duration_s``; the foot (``fts``) and the channel or axis are given or drawn. The
paper's processing has answers to some of them: F5 flags a saturated channel and the
estimator detects a stuck one (``estimation/fts.py``), and the paper's mode then suspends
D1-D9 (``envs/correction_stage.py``). The fault's truth (what, where, when) is in the
episode's description and record, never in the actor's observation.

A distribution's magnitude factor (``envs/distribution.py``) scales a fault's
``duration_s`` and ``magnitude`` (a drifting zero's rate too, so its total drift grows with
the square of the factor); at a factor of 0 it is no fault, and the drawn scenario leaves
it out.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import mujoco
import numpy as np
from pydantic import Field, model_validator

from envs.disturbances.base import TIME_EPS_S, Disturbance
from envs.disturbances.family import Family, FamilyConfig
from envs.sensing import CodeScales, RawCodes

Sensor = Literal["fts", "gyro", "accel"]
Kind = Literal["stuck", "saturated", "zero_drift", "dead", "bias_step"]
KINDS: dict[str, tuple[str, ...]] = {
    "fts": ("stuck", "saturated", "zero_drift"),
    "gyro": ("saturated", "dead"),
    "accel": ("bias_step",),
}
CHANNELS = {"fts": 8, "gyro": 3, "accel": 3}


class SensorFaultConfig(FamilyConfig):
    """One sensor fault of a scenario (module docstring)."""

    family: Literal["sensor_fault"] = "sensor_fault"
    sensor: Sensor
    kind: Kind
    foot: Literal["left", "right"] | None = Field(
        default=None, description="fts: the foot, None = drawn"
    )
    channel: int | None = Field(
        default=None, ge=0, description="fts channel 0-7 or IMU axis 0-2, None = drawn"
    )
    onset_s: float | None = Field(default=None, ge=0.0, description="s; None = drawn")
    onset_window_s: tuple[float, float] = Field(
        default=(3.0, 12.0), description="s; (earliest, latest) onset when onset_s is None"
    )
    duration_s: float = Field(gt=0.0, description="s; how long the fault lasts")
    magnitude: float = Field(
        default=0.0, description="zero_drift: codes/s; bias_step: m/s²; unused otherwise"
    )

    @model_validator(mode="after")
    def _check(self) -> SensorFaultConfig:
        if self.kind not in KINDS[self.sensor]:
            raise ValueError(
                f"kind {self.kind!r} is not a fault of sensor {self.sensor!r}; "
                f"its kinds: {list(KINDS[self.sensor])}"
            )
        if self.channel is not None and self.channel >= CHANNELS[self.sensor]:
            raise ValueError(
                f"channel {self.channel} outside sensor {self.sensor!r}'s "
                f"0-{CHANNELS[self.sensor] - 1}"
            )
        if self.foot is not None and self.sensor != "fts":
            raise ValueError(f"foot is for fts faults, not {self.sensor!r}")
        low, high = self.onset_window_s
        if not 0.0 <= low <= high:
            raise ValueError(
                f"onset_window_s must satisfy 0 <= earliest <= latest, got {low, high}"
            )
        if self.kind in ("zero_drift", "bias_step") and self.magnitude == 0.0:
            raise ValueError(f"magnitude: a {self.kind} fault needs a non-zero magnitude")
        return self


class SensorFault(Disturbance):
    """A :class:`SensorFaultConfig` drawn for one episode, acting on the codes."""

    family = "sensor_fault"

    def __init__(self, config: SensorFaultConfig) -> None:
        self.config = config
        self.onset = float("nan")
        self.foot = 0
        self.channel = 0
        self._held: float | None = None

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        cfg = self.config
        onset = cfg.onset_s if cfg.onset_s is not None else float(rng.uniform(*cfg.onset_window_s))
        foot = (0 if cfg.foot == "left" else 1) if cfg.foot else int(rng.integers(2))
        channel = (
            cfg.channel if cfg.channel is not None else int(rng.integers(CHANNELS[cfg.sensor]))
        )
        self.onset, self.foot, self.channel = onset, foot, channel
        self._held = None

    def active(self, t: float) -> bool:
        """Whether the fault acts at plan time ``t``."""
        return self.onset - TIME_EPS_S <= t < self.onset + self.config.duration_s - TIME_EPS_S

    def corrupt_codes(self, codes: RawCodes, t: float, scales: CodeScales) -> RawCodes:
        if not self.active(t):
            return codes
        cfg = self.config
        if cfg.sensor == "fts":
            fts = codes.fts.copy()
            value = float(fts[self.foot, self.channel])
            if cfg.kind == "stuck":
                if self._held is None:
                    self._held = value
                value = self._held
            elif cfg.kind == "saturated":
                value = scales.fts_top
            else:  # zero_drift
                value = value + cfg.magnitude * (t - self.onset)
            fts[self.foot, self.channel] = min(max(round(value), 0.0), scales.fts_top)
            return replace(codes, fts=fts)
        if cfg.sensor == "gyro":
            gyro = codes.gyro.copy()
            top = scales.imu_top
            gyro[self.channel] = top if cfg.kind == "saturated" else scales.gyro_zero[self.channel]
            return replace(codes, gyro=gyro)
        accel = codes.accel.copy()
        shifted = accel[self.channel] + cfg.magnitude / scales.accel_gain[self.channel]
        accel[self.channel] = min(max(round(shifted), 0.0), scales.imu_top)
        return replace(codes, accel=accel)

    def describe(self) -> str:
        cfg = self.config
        where = (
            f"{('left', 'right')[self.foot]} foot channel {self.channel}"
            if cfg.sensor == "fts"
            else f"axis {self.channel}"
        )
        size = f" {cfg.magnitude:g}" if cfg.kind in ("zero_drift", "bias_step") else ""
        return (
            f"{cfg.sensor} {cfg.kind}{size} on {where}, "
            f"t={self.onset:.2f} s for {cfg.duration_s:g} s"
        )


FAMILY = Family(
    name="sensor_fault",
    config=SensorFaultConfig,
    build=lambda config, rng: SensorFault(config),
    magnitudes=("duration_s", "magnitude"),
    vanishing=True,  # a fault lasting no time is no fault
    kind="repeatable",  # one fault per entry; a scenario may list several
)
