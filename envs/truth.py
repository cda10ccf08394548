"""Simulator truth at the end of a control tick: what grades, never what observes.

:class:`TruthRecord` is built by ``envs.physics.PhysicsStage.truth`` every tick; its contact
wrenches are solved only when read (:class:`ContactWrenches`), since most ticks nobody reads
them. The rule that follows is explicit: read them in the tick that made the record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import kernels, robot
from envs.kernels import truth as compiled

FloatArray = NDArray[np.float64]


def compiled_contact_wrenches(
    model: mujoco.MjModel, data: mujoco.MjData, ids: robot.RobotIds
) -> FloatArray | None:
    """``robot.contact_wrenches(model, data, ids)`` by ``envs.kernels.truth.contact_wrenches``
    (the same bits; ``tests/test_kernels.py``), or ``None`` where the kernel declines the
    contacts."""
    contact = data.contact
    out = np.empty((2, 6))
    status = compiled.contact_wrenches(
        contact.geom, contact.efc_address, contact.dim, contact.frame, contact.pos,
        contact.friction, data.efc_force, int(model.opt.cone), ids.foot_of_geom,
        data.site_xpos, data.site_xmat, ids.fts_sites, out,
    )  # fmt: skip
    return out if status == 0 else None


def solve_contact_wrenches(
    model: mujoco.MjModel, data: mujoco.MjData, ids: robot.RobotIds
) -> FloatArray:
    """``robot.contact_wrenches(model, data, ids)``, compiled where the kernels are enabled."""
    if kernels.enabled():
        out = compiled_contact_wrenches(model, data, ids)
        if out is not None:
            return out
    return robot.contact_wrenches(model, data, ids)


class ContactWrenches:
    """The true contact wrenches of one instant, solved from the simulation when first read.

    ``robot.contact_wrenches`` costs about as much as the rest of the truth together (its
    compiled copy, :func:`solve_contact_wrenches`, a tenth of that), and most ticks nobody
    reads it (the bench; the grader between touchdown checks). It reads
    ``data`` as it is, so it can only be solved before the simulation moves on: a first read
    after ``data`` was stepped is refused with an error that says so (read it in the tick
    that made it, as the graders do). Copies and pickles carry the solved value, never
    ``data``.
    """

    __slots__ = ("_source", "_time", "_value")

    def __init__(
        self,
        source: tuple[mujoco.MjModel, mujoco.MjData, robot.RobotIds] | None,
        value: FloatArray | None = None,
    ) -> None:
        self._source = source
        self._time = float(source[1].time) if source is not None else math.nan
        self._value = value

    @property
    def solvable(self) -> bool:
        """Solved already, or the simulation is still at the record's instant."""
        source = self._source
        return self._value is not None or (
            source is not None and float(source[1].time) == self._time
        )

    def value(self) -> FloatArray:
        if self._value is None:
            if not self.solvable or self._source is None:
                raise RuntimeError(
                    f"TruthRecord.contact_wrench of t={self._time} s was not read before the "
                    "simulation moved on: read it in the tick that made the record"
                )
            model, data, ids = self._source
            self._value = solve_contact_wrenches(model, data, ids)
            self._source = None
        return self._value

    def __getstate__(self) -> tuple[None, dict[str, object]]:
        value = self.value() if self.solvable else None
        return None, {"_source": None, "_time": self._time, "_value": value}


@dataclass(frozen=True)
class TruthRecord:
    """Simulator truth at the end of a tick, for grading only (never an observation).

    torso_pos (3,), torso_rot (3, 3) world <- torso; com (3,) whole-robot CoM;
    foot_pos (2, 3), foot_rot (2, 3, 3) true sole-centre poses [left, right];
    contact_wrench (2, 6) ground on foot from the contact solver, sensor frame, about the
    sensor centre (solved when first read, within the tick: :class:`ContactWrenches`);
    fts_wrench (2, 6) what an ideal FTS reads (same frame and point), as the mean over the
    tick that the sensors' anti-aliasing front end delivers.
    """

    time: float
    torso_pos: FloatArray
    torso_rot: FloatArray
    torso_vel: FloatArray
    com: FloatArray
    foot_pos: FloatArray
    foot_rot: FloatArray
    fts_wrench: FloatArray
    _contact: ContactWrenches = field(repr=False, compare=False)

    @property
    def contact_wrench(self) -> FloatArray:
        """(2, 6) true ground-on-foot wrenches [left, right], sensor frame, about its centre."""
        return self._contact.value()
