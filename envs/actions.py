"""The environment's action: named groups, as the observation has groups.

=======  ====  ===========================================================================
group    size  meaning of one unit (values outside [-1, 1] are clipped)
=======  ====  ===========================================================================
foot     12    ΔS of the left then the right foot (Δx, Δy, Δz, Δα, Δβ, Δγ), world frame:
               ``residual.max_translation`` m and ``residual.max_rotation`` rad (SPEC D9, S2)
step     3     the next touchdown (Δx, Δy) in the plan frame, ``step.max_shift_x``/``_y`` m,
               and its time Δt, ``step.max_timing`` s (``envs/stepping.py``)
com      2     an offset (Δx, Δy) of this tick's CoM reference, ``step.max_com_shift`` m
=======  ====  ===========================================================================

The groups are concatenated in the order the config names them (``action.groups``); the
default is ``foot`` alone, the 12 values every earlier result was trained with.
``BipedWalkEnv.action_structure`` maps each group to its slice, ``action_units`` to its
units. A hybrid adds each group to its base (``hybrid_base``): the foot group to the
paper's ΔS, the step group to the analytic stepper's shift (``paper-step``) or to none
(``paper``), the CoM group to the plan's CoM; learned-only has no analytic part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from pydantic import field_validator

from estimation.config import Config

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ActionGroup:
    size: int
    units: str


ACTION_GROUPS: dict[str, ActionGroup] = {
    "foot": ActionGroup(12, "ΔS [left, right] (x, y, z m; α, β, γ rad) / residual scale"),
    "step": ActionGroup(3, "next touchdown Δx, Δy / step.max_shift, Δt / step.max_timing"),
    "com": ActionGroup(2, "CoM reference Δx, Δy / step.max_com_shift"),
}
DEFAULT_ACTION_GROUPS: tuple[str, ...] = ("foot",)


class ActionConfig(Config):
    """Which action groups, in order (module docstring)."""

    groups: tuple[str, ...] = DEFAULT_ACTION_GROUPS

    @field_validator("groups")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        unknown = [g for g in value if g not in ACTION_GROUPS]
        if unknown:
            raise ValueError(f"unknown action group(s) {unknown}; known: {list(ACTION_GROUPS)}")
        if not value or len(set(value)) != len(value):
            raise ValueError(f"action groups must be non-empty and distinct, got {value}")
        return value


@dataclass(frozen=True)
class PolicyAction:
    """One action split into its groups (``None``: the group is not in the action)."""

    foot: FloatArray | None  # (2, 6)
    step: FloatArray | None  # (3,)
    com: FloatArray | None  # (2,)


class ActionLayout:
    """The slices of the chosen groups in the action vector."""

    def __init__(self, groups: tuple[str, ...]) -> None:
        ActionConfig(groups=groups)  # the same checks, the same messages
        self.groups = tuple(groups)
        self.structure: dict[str, slice] = {}
        start = 0
        for name in self.groups:
            self.structure[name] = slice(start, start + ACTION_GROUPS[name].size)
            start += ACTION_GROUPS[name].size
        self.size = start

    @property
    def units(self) -> dict[str, str]:
        return {name: ACTION_GROUPS[name].units for name in self.groups}

    def split(self, action: FloatArray) -> PolicyAction:
        """The groups of ``action`` (size,), views into it."""
        where = self.structure
        foot = action[where["foot"]].reshape(2, 6) if "foot" in where else None
        step = action[where["step"]] if "step" in where else None
        com = action[where["com"]] if "com" in where else None
        return PolicyAction(foot, step, com)
