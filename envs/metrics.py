"""The paper's quality figures of double support, graded on simulator truth.

The paper names what goes wrong when the closed chain of two feet on the ground is loaded
against itself (SPEC D, intro): mutual loading of the drives along l, twisting about l,
rocking of the feet, slipping. :class:`QualityMeter` measures exactly those per
double-support phase, from the *true* ground-on-foot wrenches and sole poses. It grades; it
never feeds the controller or a policy (CONTRIBUTING.md, Rules).

Figures of one double-support phase (foot o = old, n = new, lmn frame of SPEC D1 built on
the true sole centres):

- ``mutual_force_l``: ``|F_ln − F_lo|`` (N), the difference D4 cancels; RMS and peak.
- ``twist_l``: the internal moment about l, ``ΔM_l = (M_lo + M_ln) k_o − M_lo`` of D6 with
  the planned loading coefficients (N·m); RMS.
- ``moment_n``: ``sqrt(M_no² + M_nn²)``, the moments about the vertical that D8 relieves
  (N·m); RMS.
- ``rocking``: angle between a loaded sole's normal and the ground normal under it (deg);
  RMS over loaded ticks of both feet.
- ``slip``: horizontal path length of the loaded soles' centres during the phase (m).

Every reported figure, these and the others, is defined in ``docs/FIGURES.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from correction.lmn import lmn_frame, loading_coefficients
from envs.sides import side_index

FloatArray = NDArray[np.float64]
LOADED_FORCE_N = 20.0  # a sole carrying less than this normal force is not "loaded"
_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class DoubleSupportTick:
    """The quality figures of one double-support tick (module docstring for the units)."""

    mutual_force_l: float  # N
    twist_l: float  # N·m, signed
    moment_n: float  # N·m
    rocking: tuple[float, ...]  # rad, one per loaded sole
    slip: tuple[float, ...]  # m, this tick's horizontal path of each loaded sole's centre


def double_support_tick(
    old_foot: str,
    planned_normal_forces: FloatArray,
    wrenches: FloatArray,
    sole_positions: FloatArray,
    sole_rotations: FloatArray,
    ground_normals: FloatArray,
    previous_sole_positions: FloatArray | None,
    loaded_force: float = LOADED_FORCE_N,
    *,
    checked: bool = True,
) -> DoubleSupportTick:
    """The paper's double-support figures of one tick (the quality meter and the reward).

    Arguments as :meth:`QualityMeter.update`, float64 arrays; ``previous_sole_positions``
    (2, 3) are the sole centres one tick earlier (``None``: no slip counted this tick). The
    lmn frame is D1's, built on the true sole centres; D6's coefficients are D2's of the
    planned forces. A sole is loaded when its world F_z exceeds ``loaded_force``.

    D3's ``R_lmnᵀ v`` of the four 3-vectors (F and M of each foot) by one stacked matmul,
    which makes per vector the BLAS call ``R_lmn.T @ v`` makes, and the clip and the slip's
    norm in floats: the same bits as the per-vector numpy form (``tests/test_fast_paths.py``
    holds it to that form), at a fraction of its overhead on a tick the grader runs.
    ``checked=False`` skips D1's and D2's input checks (the graders' own truth and plan, on
    every double-support tick: a quarter of this function's time); their errors otherwise
    apply.
    """
    o = side_index(old_foot)
    n = 1 - o
    r_t = lmn_frame(sole_positions[o], sole_positions[n], checked=checked).T
    lmn = (r_t @ wrenches.reshape(4, 3, 1))[..., 0].tolist()
    force_o, moment_o, force_n, moment_n = lmn[2 * o], lmn[2 * o + 1], lmn[2 * n], lmn[2 * n + 1]
    k_old, _ = loading_coefficients(
        planned_normal_forces[o], planned_normal_forces[n], checked=checked
    )
    rocking = []
    slip = []
    for j in (0, 1):
        if not wrenches[j, 2] > loaded_force:
            continue
        cos_tilt = min(max(sole_rotations[j][:, 2] @ ground_normals[j], -1.0), 1.0)
        rocking.append(float(np.arccos(cos_tilt)))
        if previous_sole_positions is not None:
            step = sole_positions[j, :2] - previous_sole_positions[j, :2]
            slip.append(math.sqrt(step.dot(step)))
    return DoubleSupportTick(
        mutual_force_l=abs(force_n[0] - force_o[0]),
        twist_l=(moment_o[0] + moment_n[0]) * k_old - moment_o[0],
        moment_n=float(np.hypot(moment_o[2], moment_n[2])),
        rocking=tuple(rocking),
        slip=tuple(slip),
    )


@dataclass(frozen=True)
class PhaseFigures:
    """Quality figures of one double-support phase (see module docstring for units)."""

    step_index: int
    ticks: int
    mutual_force_l_rms: float
    mutual_force_l_peak: float
    twist_l_rms: float
    moment_n_rms: float
    rocking_rms_deg: float
    slip_m: float


@dataclass
class _PhaseAccumulator:
    step_index: int
    mutual: list[float] = field(default_factory=list)
    twist: list[float] = field(default_factory=list)
    moment_n: list[float] = field(default_factory=list)
    rocking: list[float] = field(default_factory=list)
    slip: float = 0.0

    def close(self) -> PhaseFigures:
        def rms(values: list[float]) -> float:
            return float(np.sqrt(np.mean(np.square(values)))) if values else 0.0

        return PhaseFigures(
            step_index=self.step_index,
            ticks=len(self.mutual),
            mutual_force_l_rms=rms(self.mutual),
            mutual_force_l_peak=float(np.max(self.mutual)) if self.mutual else 0.0,
            twist_l_rms=rms(self.twist),
            moment_n_rms=rms(self.moment_n),
            rocking_rms_deg=float(np.degrees(rms(self.rocking))),
            slip_m=self.slip,
        )


class QualityMeter:
    """Accumulates the double-support quality figures over an episode, one tick at a time."""

    def __init__(self, loaded_force: float = LOADED_FORCE_N) -> None:
        self._loaded_force = loaded_force
        self.reset()

    def reset(self) -> None:
        self._phases: list[PhaseFigures] = []
        self._open: _PhaseAccumulator | None = None
        self._previous_sole_pos: NDArray[np.float64] | None = None

    def update(
        self,
        old_foot: str | None,
        step_index: int,
        planned_normal_forces: NDArray[np.float64],
        wrenches: NDArray[np.float64],
        sole_positions: NDArray[np.float64],
        sole_rotations: NDArray[np.float64],
        ground_normals: NDArray[np.float64],
    ) -> DoubleSupportTick | None:
        """Add one tick; returns its figures (``None`` outside double support).

        Parameters
        ----------
        old_foot:
            The plan's old foot in double support ("left"/"right"), ``None`` outside it.
        step_index, planned_normal_forces:
            The plan's step counter and F* [left, right] (N), for D6's coefficients (D2).
        wrenches:
            (2, 6) true ground-on-foot wrenches [left, right], world frame, each about its
            own sole centre.
        sole_positions, sole_rotations, ground_normals:
            (2, 3), (2, 3, 3), (2, 3): true sole centres, sole orientations (world <- sole)
            and the ground's unit normal under each sole.
        """
        previous = self._previous_sole_pos
        self._previous_sole_pos = sole_positions.copy()
        figures = (
            None
            if old_foot is None
            else double_support_tick(
                old_foot,
                planned_normal_forces,
                wrenches,
                sole_positions,
                sole_rotations,
                ground_normals,
                previous,
                self._loaded_force,
            )
        )
        self.record(step_index=step_index, figures=figures)
        return figures

    def record(self, *, step_index: int, figures: DoubleSupportTick | None) -> None:
        """Add one tick whose figures the caller computed (``None``: not double support).

        For a caller that computes :func:`double_support_tick` itself and shares it (the
        episode grader with the env's reward); such a caller keeps the previous sole
        positions for the slip, and feeds this meter through ``record`` only.
        """
        if figures is None:
            if self._open is not None:
                self._close_phase()
            return
        if self._open is None or self._open.step_index != step_index:
            self._close_phase()
            self._open = _PhaseAccumulator(step_index)
        phase = self._open
        phase.mutual.append(figures.mutual_force_l)
        phase.twist.append(figures.twist_l)
        phase.moment_n.append(figures.moment_n)
        phase.rocking.extend(figures.rocking)
        for path in figures.slip:
            phase.slip += path

    def _close_phase(self) -> None:
        if self._open is not None and self._open.mutual:
            self._phases.append(self._open.close())
        self._open = None

    @property
    def phases(self) -> list[PhaseFigures]:
        """Figures of every finished double-support phase (the open one is closed first)."""
        self._close_phase()
        return list(self._phases)

    def summary(self) -> dict[str, float]:
        """Episode figures: tick-weighted RMS over all phases, peaks, total slip."""
        phases = self.phases
        if not phases:
            return {
                "double_support_phases": 0,
                "mutual_force_l_rms": 0.0,
                "mutual_force_l_peak": 0.0,
                "twist_l_rms": 0.0,
                "moment_n_rms": 0.0,
                "rocking_rms_deg": 0.0,
                "slip_m": 0.0,
            }
        ticks = np.array([p.ticks for p in phases], dtype=float)

        def pooled(name: str) -> float:
            values = np.array([getattr(p, name) for p in phases])
            return float(np.sqrt(np.sum(ticks * values**2) / np.sum(ticks)))

        return {
            "double_support_phases": len(phases),
            "mutual_force_l_rms": pooled("mutual_force_l_rms"),
            "mutual_force_l_peak": max(p.mutual_force_l_peak for p in phases),
            "twist_l_rms": pooled("twist_l_rms"),
            "moment_n_rms": pooled("moment_n_rms"),
            "rocking_rms_deg": pooled("rocking_rms_deg"),
            "slip_m": float(sum(p.slip_m for p in phases)),
        }
