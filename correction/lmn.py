"""The paper's double-support foot corrector, SPEC D1–D9 (the "lmn corrector").

In double support the two feet and the ground close a kinematic chain; a landing that is
never exact loads the drives against each other. The corrector takes the measured foot
wrenches, keeps the part the planned motion needs and turns the rest (the *compensated*
wrench ΔF of D4–D8) into foot displacements through the known foot compliance (D9).

Sign convention (used by every module in ``correction/``)
--------------------------------------------------------
* A wrench is the ground's wrench **on** the foot, (force; moment), SI units.
* The compensated wrench ΔF is the **excess** to remove: the wrench the foot should stop
  receiving. The corrector wants the measured wrench to change by ``−ΔF``.
* A foot displacement ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ) is world-frame (metres; a rotation
  vector in radians, small-angle components about world x, y, z) and is **added** to the
  planned foot pose (position, and orientation as ``exp(Δθ) R_planned``).
* A compliant foot pushed by ΔS into the ground receives ``−C ΔS`` more wrench (push a
  sole down by Δz < 0 and the ground pushes back harder, +F_z). Hence, to remove ΔF the
  foot must yield **along** it: ``ΔS = C⁻¹ ΔF`` (D9 with a plus sign). Example: an excess
  +F_z of 400 N on a 4e5 N/m sole gives Δz = +1 mm, i.e. lift that foot 1 mm; an excess
  moment +M_x (the +y edge pressed harder) gives Δα > 0, which lifts the +y edge.
* The pole of each foot's wrench is its sole centre, the point about which the foot
  stiffness C is expressed; the lmn frame is built on those poles. A wrench about another
  point must first be moved there (``estimation.fts.shift_wrench``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, model_validator

from correction.time_law import CorrectionIntegrator, TimeLawConfig
from estimation.checks import finite_array, positive
from estimation.config import Config

Vector6 = NDArray[np.float64]
Vec3 = tuple[float, float, float]
Side = Literal["left", "right"]

# Below this the two poles are "coincident" (m) or l is "vertical" (norm of its horizontal
# part): both make the lmn frame undefined (SPEC erratum D1).
MIN_POLE_DISTANCE_M = 1e-6
MIN_HORIZONTAL_L = 1e-6
# k_o + k_n = 1 by D2; a larger mismatch is a wiring bug, not rounding.
COEFFICIENT_SUM_TOLERANCE = 1e-6
_EYE3 = np.eye(3)


# --------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------


class FootStiffnessConfig(Config):
    """6x6 foot stiffness ᶦC_i in the foot (sole) frame about the sole centre (SPEC D9).

    Placeholder until the calibration command identifies it: four rubber cubes under the
    sole corners, 0.2 m apart along x and 0.1 m along y, each k_z = 1e5 N/m and a shear
    stiffness k_z/3 (an incompressible rubber block: G = E/3). Summing the four springs:
    C_x = C_y = 4 k_z/3 ≈ 1.33e5 N/m, C_z = 4 k_z = 4e5 N/m, C_α = k_z Σ y² = 1e3 N·m/rad,
    C_β = k_z Σ x² = 4e3 N·m/rad, C_γ = (k_z/3) Σ (x² + y²) ≈ 1.67e3 N·m/rad.
    """

    diagonal: tuple[float, float, float, float, float, float] = Field(
        default=(1.33e5, 1.33e5, 4.0e5, 1.0e3, 4.0e3, 1.67e3),
        description="(N/m ×3, N·m/rad ×3), used when `matrix` is not given",
    )
    matrix: tuple[tuple[float, ...], ...] | None = Field(
        default=None, description="full identified 6x6 stiffness; overrides `diagonal`"
    )

    @model_validator(mode="after")
    def _positive_definite(self) -> FootStiffnessConfig:
        check_stiffness(self.stiffness(), "foot_stiffness")
        return self

    def stiffness(self) -> NDArray[np.float64]:
        """The 6x6 stiffness matrix (foot frame, about the sole centre)."""
        if self.matrix is not None:
            return np.array(self.matrix, dtype=np.float64)
        return np.diag(np.array(self.diagonal, dtype=np.float64))


class CorrectorConfig(Config):
    """The lmn corrector (SPEC D): safety margins, which components act, the time law."""

    k_old_max: float = Field(
        default=0.8, gt=0.0, le=1.0, description="D7/D8 margin k_o,max (project's choice)"
    )
    k_new_max: float = Field(
        default=0.8, gt=0.0, le=1.0, description="D7/D8 margin k_n,max (project's choice)"
    )
    force_l: bool = Field(default=True, description="D4: compensate the force along l")
    moment_l: bool = Field(default=True, description="D6: compensate the twist about l")
    moment_m: bool = Field(default=True, description="D7: conditional moment about m")
    moment_n: bool = Field(default=True, description="D8: conditional moment about n")
    time_law: TimeLawConfig = Field(default_factory=TimeLawConfig)


# --------------------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------------------


def check_stiffness(stiffness: ArrayLike, name: str = "stiffness") -> NDArray[np.float64]:
    """Return ``stiffness`` as a 6x6 array; ``ValueError`` unless symmetric positive definite."""
    c = finite_array(stiffness, name, (6, 6))
    scale = float(np.max(np.abs(c)))
    if not np.allclose(c, c.T, rtol=0.0, atol=1e-9 * max(scale, 1.0)):
        raise ValueError(f"{name} must be symmetric")
    try:
        np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        raise ValueError(f"{name} must be positive definite") from None
    return c


def compliance_of(stiffness: ArrayLike, name: str = "stiffness") -> NDArray[np.float64]:
    """C⁻¹ of a validated stiffness (see :func:`check_stiffness`), computed once per setup."""
    return np.asarray(np.linalg.inv(check_stiffness(stiffness, name)), dtype=np.float64)


def _cross3(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """a × b for 3-vectors (np.cross costs ~10x more on the 100 Hz path)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _rotation(value: ArrayLike, name: str) -> NDArray[np.float64]:
    r = finite_array(value, name, (3, 3))
    # cheap on the hot path: orthonormal columns and det > 0 (third column = first × second)
    if (
        float(np.abs(r.T @ r - _EYE3).max()) > 1e-6
        or float(_cross3(r[:, 0], r[:, 1]) @ r[:, 2]) < 0
    ):
        raise ValueError(f"{name} must be a proper rotation matrix")
    return r


def _floats(value: ArrayLike) -> list[float]:
    """A finite array or sequence of floats as a flat list of Python floats (no validation)."""
    return np.asarray(value, dtype=np.float64).ravel().tolist()


def _coefficient(value: float, name: str) -> float:
    number = float(value)
    if not np.isfinite(number) or not 0.0 <= number <= 1.0:
        raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
    return number


# --------------------------------------------------------------------------------------
# D1–D3
# --------------------------------------------------------------------------------------


def lmn_frame(p_old: ArrayLike, p_new: ArrayLike, *, checked: bool = True) -> NDArray[np.float64]:
    """SPEC (D1), robust form of erratum D1: ``R_lmn = [l | m | n]`` (world <- lmn).

    ``l = (p_n − p_o)/|p_n − p_o|``, ``m = (−l2, l1, 0)/sqrt(l1² + l2²)`` (horizontal,
    ⟂ l, a quarter turn anticlockwise from l seen from above), ``n = l × m`` with
    ``n_z = sqrt(l1² + l2²) ≥ 0``. Equals the printed form up to sign (the printed one
    for l2 < 0).

    ``checked=False`` skips the shape and finiteness checks of the poles (the graders' own
    finite arrays, on every double-support tick); D1's errors still apply.

    Raises
    ------
    ValueError
        Naming ``p_old``/``p_new`` when the poles coincide or l is (near) vertical.
    """
    if checked:
        po, pn = finite_array(p_old, "p_old", (3,)), finite_array(p_new, "p_new", (3,))
    else:
        po, pn = np.asarray(p_old, dtype=np.float64), np.asarray(p_new, dtype=np.float64)
    (lx, ly, lz), (mx, my, mz), (nx, ny, nz) = _lmn_axes(po.tolist(), pn.tolist())
    # the columns l, m, n (np.column_stack's values and C layout, without its overhead)
    return np.array([[lx, mx, nx], [ly, my, ny], [lz, mz, nz]])


def _lmn_axes(po: Sequence[float], pn: Sequence[float]) -> tuple[Vec3, Vec3, Vec3]:
    """The axes l, m, n of :func:`lmn_frame` on Python floats (its errors, no validation)."""
    dx, dy, dz = pn[0] - po[0], pn[1] - po[1], pn[2] - po[2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    if distance < MIN_POLE_DISTANCE_M:
        raise ValueError(f"p_old and p_new coincide (distance {distance:.3g} m): no l axis")
    lx, ly, lz = dx / distance, dy / distance, dz / distance
    horizontal = math.hypot(lx, ly)
    if horizontal < MIN_HORIZONTAL_L:
        raise ValueError("p_new - p_old is vertical: the m axis of D1 is undefined")
    mx, my = -ly / horizontal + 0.0, lx / horizontal + 0.0  # + 0.0: no -0.0
    # n = l x m with m_z = 0
    return (lx, ly, lz), (mx, my, 0.0), (ly * 0.0 - lz * my, lz * mx - lx * 0.0, lx * my - ly * mx)


def loading_coefficients(
    f_old_pred: float, f_new_pred: float, *, checked: bool = True
) -> tuple[float, float]:
    """SPEC (D2): ``k_o = F*_no/(F*_no + F*_nn)``, ``k_n = F*_nn/(F*_no + F*_nn)``.

    The F* are the *planned* normal forces (N) on the old and new feet; ``checked=False``
    skips the check of each (the plan's own forces, on every double-support tick).

    Raises
    ------
    ValueError
        Naming the argument when it is negative or not finite, or when the sum is not
        positive (no planned support).
    """
    fo = float(f_old_pred)
    fn = float(f_new_pred)
    for value, name in ((fo, "f_old_pred"), (fn, "f_new_pred")) if checked else ():
        if not np.isfinite(value) or value < 0.0:
            raise ValueError(f"{name} must be a finite non-negative force, got {value!r}")
    total = fo + fn
    if total <= 0.0:
        raise ValueError("f_old_pred + f_new_pred must be positive (no planned support)")
    return fo / total, fn / total


def to_lmn(wrench_world: ArrayLike, R_lmn: ArrayLike) -> Vector6:
    """SPEC (D3): a world-frame wrench rotated into lmn, ``(F_l, F_m, F_n, M_l, M_m, M_n)``.

    Pure rotation: the moment stays about the same pole (the foot's own).
    """
    w = finite_array(wrench_world, "wrench_world", (6,))
    r = finite_array(R_lmn, "R_lmn", (3, 3))
    return np.concatenate([r.T @ w[:3], r.T @ w[3:]])


def from_lmn(wrench_lmn: ArrayLike, R_lmn: ArrayLike) -> Vector6:
    """Inverse of :func:`to_lmn`: an lmn-frame 6-vector back into the world frame."""
    w = finite_array(wrench_lmn, "wrench_lmn", (6,))
    r = finite_array(R_lmn, "R_lmn", (3, 3))
    return np.concatenate([r @ w[:3], r @ w[3:]])


# --------------------------------------------------------------------------------------
# D4–D8
# --------------------------------------------------------------------------------------


def compensated_wrenches(
    w_old: ArrayLike,
    w_new: ArrayLike,
    k_old: float,
    k_new: float,
    k_old_max: float,
    k_new_max: float,
    *,
    force_l: bool = True,
    moment_l: bool = True,
    moment_m: bool = True,
    moment_n: bool = True,
) -> tuple[Vector6, Vector6]:
    """SPEC (D4–D8): the harmful part ΔF of each foot's wrench, in lmn.

    Parameters
    ----------
    w_old, w_new
        (6,) measured ground-on-foot wrenches ``(F_l, F_m, F_n, M_l, M_m, M_n)`` in the lmn
        frame, each about its own foot's pole (D3).
    k_old, k_new
        Loading coefficients of D2 (``k_old + k_new = 1``).
    k_old_max, k_new_max
        Safety margins of D7/D8 in (0, 1].
    force_l, moment_l, moment_m, moment_n
        Switch D4, D6, D7, D8 off individually (off = that component's ΔF is zero).

    Returns
    -------
    (dw_old, dw_new)
        The excess wrenches to remove, lmn frame (see module docstring for the sign):

        * D4 ``ΔF_l = F_ln − F_lo``; ``ΔF_lo = −k_n ΔF_l``, ``ΔF_ln = +k_o ΔF_l``.
        * D5 forces along m and n: 0.
        * D6 ``ΔM_l = (M_lo + M_ln) k_o − M_lo``; ``ΔM_lo = −k_n ΔM_l``, ``ΔM_ln = k_o ΔM_l``.
        * D7 ``ΔM_mo = 0`` if ``M_mo > 0 and k_o > k_o,max`` else ``M_mo``;
          ``ΔM_mn = 0`` if ``M_mn < 0 and k_n > k_n,max`` else ``M_mn`` (equality
          compensates).
        * D8 ``ΔM_no = 0`` if ``k_o > k_o,max`` else ``M_no``; likewise for n.
    """
    wo = finite_array(w_old, "w_old", (6,))
    wn = finite_array(w_new, "w_new", (6,))
    ko = _coefficient(k_old, "k_old")
    kn = _coefficient(k_new, "k_new")
    if abs(ko + kn - 1.0) > COEFFICIENT_SUM_TOLERANCE:
        raise ValueError(f"k_old + k_new must equal 1 (D2), got {ko + kn!r}")
    ko_max = _coefficient(k_old_max, "k_old_max")
    kn_max = _coefficient(k_new_max, "k_new_max")
    dw_old, dw_new = _compensate(
        wo.tolist(), wn.tolist(), ko, kn, ko_max, kn_max, (force_l, moment_l, moment_m, moment_n)
    )
    return np.array(dw_old), np.array(dw_new)


def _compensate(
    wo: Sequence[float],
    wn: Sequence[float],
    ko: float,
    kn: float,
    ko_max: float,
    kn_max: float,
    switches: tuple[bool, bool, bool, bool],
) -> tuple[list[float], list[float]]:
    """D4-D8 of :func:`compensated_wrenches` on Python floats (no validation)."""
    force_l, moment_l, moment_m, moment_n = switches
    dw_old = [0.0] * 6
    dw_new = [0.0] * 6
    if force_l:  # D4: each foot takes the other foot's share, the loaded foot moves less
        delta_f_l = wn[0] - wo[0]
        dw_old[0] = -kn * delta_f_l
        dw_new[0] = ko * delta_f_l
    if moment_l:  # D6: the twist about l is shared as k_o : k_n of the total
        delta_m_l = (wo[3] + wn[3]) * ko - wo[3]
        dw_old[3] = -kn * delta_m_l
        dw_new[3] = ko * delta_m_l
    if moment_m:  # D7: keep the balancing moment when the CoP sits at a loaded outer edge
        keep_old = wo[4] > 0.0 and ko > ko_max
        keep_new = wn[4] < 0.0 and kn > kn_max
        dw_old[4] = 0.0 if keep_old else wo[4]
        dw_new[4] = 0.0 if keep_new else wn[4]
    if moment_n:  # D8: keep the yaw moment only on the foot that carries the robot
        dw_old[5] = 0.0 if ko > ko_max else wo[5]
        dw_new[5] = 0.0 if kn > kn_max else wn[5]
    return dw_old, dw_new


# --------------------------------------------------------------------------------------
# D9
# --------------------------------------------------------------------------------------


class _Compliance:
    """C⁻¹ (6, 6) as Python floats for the per-tick D9 (diagonal ones take a shortcut)."""

    __slots__ = ("diagonal", "rows")

    def __init__(self, compliance: NDArray[np.float64]) -> None:
        self.rows: tuple[tuple[float, ...], ...] = tuple(tuple(row) for row in compliance.tolist())
        off = compliance - np.diag(np.diag(compliance))
        self.diagonal: tuple[float, ...] | None = (
            tuple(np.diag(compliance).tolist()) if not off.any() else None
        )

    def times(self, u: Sequence[float]) -> list[float]:
        """C⁻¹ u."""
        if self.diagonal is not None:
            return [c * x for c, x in zip(self.diagonal, u, strict=True)]
        return [sum(c * x for c, x in zip(row, u, strict=True)) for row in self.rows]


def _yield(dw_world: Sequence[float], r: Sequence[float], compliance: _Compliance) -> list[float]:
    """D9 from a world-frame excess: ``blockdiag(R) C⁻¹ blockdiag(Rᵀ) ΔF`` (R flat, row-major)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    fx, fy, fz, mx, my, mz = dw_world
    s = compliance.times(
        (
            r00 * fx + r10 * fy + r20 * fz,
            r01 * fx + r11 * fy + r21 * fz,
            r02 * fx + r12 * fy + r22 * fz,
            r00 * mx + r10 * my + r20 * mz,
            r01 * mx + r11 * my + r21 * mz,
            r02 * mx + r12 * my + r22 * mz,
        )
    )
    a, b, c, d, e, f = s
    return [
        r00 * a + r01 * b + r02 * c,
        r10 * a + r11 * b + r12 * c,
        r20 * a + r21 * b + r22 * c,
        r00 * d + r01 * e + r02 * f,
        r10 * d + r11 * e + r12 * f,
        r20 * d + r21 * e + r22 * f,
    ]


def _from_lmn(dw: Sequence[float], axes: tuple[Vec3, Vec3, Vec3]) -> list[float]:
    """``blockdiag(R_lmn) ΔF`` with R_lmn = [l | m | n] given by its columns."""
    (lx, ly, lz), (mx, my, mz), (nx, ny, nz) = axes
    a, b, c, d, e, f = dw
    return [
        lx * a + mx * b + nx * c,
        ly * a + my * b + ny * c,
        lz * a + mz * b + nz * c,
        lx * d + mx * e + nx * f,
        ly * d + my * e + ny * f,
        lz * d + mz * e + nz * f,
    ]


def _displacement(
    dw_lmn: Vector6,
    R_lmn: NDArray[np.float64],
    R_foot: NDArray[np.float64],
    compliance: NDArray[np.float64],
) -> Vector6:
    """D9 without validation (compliance = C⁻¹ precomputed)."""
    r = R_lmn.T.tolist()
    axes = ((r[0][0], r[0][1], r[0][2]), (r[1][0], r[1][1], r[1][2]), (r[2][0], r[2][1], r[2][2]))
    world = _from_lmn(dw_lmn.tolist(), axes)
    return np.array(_yield(world, R_foot.ravel().tolist(), _Compliance(compliance)))


def foot_displacement(
    dw_lmn: ArrayLike, R_lmn: ArrayLike, R_foot: ArrayLike, stiffness: ArrayLike
) -> Vector6:
    """SPEC (D9): ``ΔS = R_foot (C)⁻¹ R_footᵀ R_lmn ΔF`` (rotations block-diagonal on 6-vectors).

    Parameters
    ----------
    dw_lmn
        (6,) compensated wrench ΔF of one foot in lmn (from :func:`compensated_wrenches`).
    R_lmn
        (3, 3) lmn frame (world <- lmn).
    R_foot
        (3, 3) that foot's orientation (world <- foot).
    stiffness
        (6, 6) foot stiffness in the foot frame about the sole centre (N/m, N·m/rad);
        symmetric positive definite.

    Returns
    -------
    ΔS
        (6,) world-frame (Δx, Δy, Δz, Δα, Δβ, Δγ) to **add** to the planned foot pose. The
        foot yields along ΔF: applying ΔS changes the ground wrench by ``−ΔF`` (to first
        order, ``blockdiag(R_foot) C blockdiag(R_footᵀ) ΔS = blockdiag(R_lmn) ΔF``).
    """
    dw = finite_array(dw_lmn, "dw_lmn", (6,))
    r_lmn = _rotation(R_lmn, "R_lmn")
    r_foot = _rotation(R_foot, "R_foot")
    return _displacement(dw, r_lmn, r_foot, compliance_of(stiffness, "stiffness"))


# --------------------------------------------------------------------------------------
# One tick of the whole corrector
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LmnCorrection:
    """Output of one :meth:`LmnCorrector.update` tick.

    ``dS_left``/``dS_right``: the time-law outputs (world-frame ΔS to add to each planned
    foot pose). ``target_left``/``target_right``: this tick's static D9 displacement
    (zero outside double support). ``k_old``/``k_new``: D2 (NaN outside double support).
    """

    dS_left: Vector6
    dS_right: Vector6
    target_left: Vector6
    target_right: Vector6
    k_old: float
    k_new: float


@dataclass(eq=False)
class LmnState:
    """Everything :meth:`LmnCorrector.update` changes: the time law's S of each foot (world
    frame, the ΔS it returns), ``left`` and ``right``, (6,) each.

    A corrector's :attr:`LmnCorrector.state` is its live state, not a copy: the same
    C-contiguous float64 arrays for the corrector's lifetime (its integrators' own), written
    in place by every tick (and by a compiled copy of the tick, ``envs/kernels/``, which may
    advance them instead). :meth:`copy` is a snapshot, and :meth:`LmnCorrector.restore` puts
    one back.
    """

    left: NDArray[np.float64]
    right: NDArray[np.float64]

    def copy(self) -> LmnState:
        """A snapshot (new arrays)."""
        return LmnState(self.left.copy(), self.right.copy())


class LmnCorrector:
    """D1–D9 plus the time law, per side, at the controller rate.

    The integrator state follows the physical foot (left/right), not the role: the old foot
    of one double support is the new foot of the next, and its leftover correction must
    stay with it while it decays. The tick state is :attr:`state` (:class:`LmnState`); the
    inverse stiffness D9 uses is :attr:`compliance`.
    """

    def __init__(self, cfg: CorrectorConfig, stiffness: ArrayLike) -> None:
        self.cfg = cfg
        self._compliance = compliance_of(stiffness, "stiffness")
        self._c = _Compliance(self._compliance)
        self._switches = (cfg.force_l, cfg.moment_l, cfg.moment_m, cfg.moment_n)
        self._state = LmnState(np.zeros(6), np.zeros(6))
        self._integrators = {
            "left": CorrectionIntegrator(cfg.time_law, out=self._state.left),
            "right": CorrectionIntegrator(cfg.time_law, out=self._state.right),
        }

    @property
    def state(self) -> LmnState:
        """The live tick state (:class:`LmnState`: written in place by every tick)."""
        return self._state

    @property
    def compliance(self) -> NDArray[np.float64]:
        """C⁻¹ (6, 6) of the foot stiffness, foot frame (a copy)."""
        return self._compliance.copy()

    def restore(self, state: LmnState) -> None:
        """Set the tick state to a snapshot (``state.copy()``).

        Raises
        ------
        ValueError
            If ``left`` or ``right`` is not a finite (6,) array.
        """
        self._state.left[...] = finite_array(state.left, "left", (6,))
        self._state.right[...] = finite_array(state.right, "right", (6,))

    def reset(self) -> None:
        """Zero both feet's corrections."""
        for integrator in self._integrators.values():
            integrator.reset()

    def update(
        self,
        old_side: Side | None,
        p_old: ArrayLike,
        p_new: ArrayLike,
        w_old_world: ArrayLike,
        w_new_world: ArrayLike,
        R_old: ArrayLike,
        R_new: ArrayLike,
        f_old_pred: float,
        f_new_pred: float,
        dt: float,
        *,
        checked: bool = True,
    ) -> LmnCorrection:
        """One tick: D1-D9 on D1's frame, :func:`compensated_wrenches` and
        :func:`foot_displacement` on Python floats (``tests/test_fast_paths.py`` binds them),
        then the time law.

        Parameters
        ----------
        old_side
            ``"left"``/``"right"``: double support with that foot old; ``None``: not in
            double support (both corrections decay; the other arguments are ignored and
            may be anything, e.g. the last values).
        p_old, p_new
            (3,) world positions of the old and new sole centres (the poles).
        w_old_world, w_new_world
            (6,) estimated ground-on-foot wrenches, world frame, about p_old / p_new.
        R_old, R_new
            (3, 3) foot orientations (world <- foot), the frames the stiffness is in.
        f_old_pred, f_new_pred
            Planned normal forces (N) for D2.
        dt
            Tick length (s).
        checked
            ``False`` skips the validation of the arguments (shapes, finite values, proper
            rotations, a positive ``dt``; D1's and D2's errors still apply): for the control
            loop's own arrays (``envs/correction_stage.py``), the estimators' finite arrays
            and proper rotations, where the checks cost a tenth of the readable tick.
        """
        if checked:
            dt = positive(dt, "dt")
        if old_side is None:
            left = self._integrators["left"]._advance(None, dt)
            right = self._integrators["right"]._advance(None, dt)
            return LmnCorrection(
                np.array(left), np.array(right), np.zeros(6), np.zeros(6), math.nan, math.nan
            )
        if checked:
            if old_side not in ("left", "right"):
                raise ValueError(f"old_side must be 'left', 'right' or None, got {old_side!r}")
            lmn_frame(p_old, p_new)  # its errors, named after the arguments
            loading_coefficients(f_old_pred, f_new_pred)
            po = finite_array(p_old, "p_old", (3,)).tolist()
            pn = finite_array(p_new, "p_new", (3,)).tolist()
            w_old = finite_array(w_old_world, "wrench_world", (6,)).tolist()
            w_new = finite_array(w_new_world, "wrench_world", (6,)).tolist()
            r_old = _rotation(R_old, "R_old").ravel().tolist()
            r_new = _rotation(R_new, "R_new").ravel().tolist()
        else:
            po, pn = _floats(p_old), _floats(p_new)
            w_old, w_new = _floats(w_old_world), _floats(w_new_world)
            r_old, r_new = _floats(R_old), _floats(R_new)
        axes = _lmn_axes(po, pn)
        k_old, k_new = loading_coefficients(f_old_pred, f_new_pred)
        (lx, ly, lz), (mx, my, mz), (nx, ny, nz) = axes
        lmn = []
        for w in (w_old, w_new):  # D3: R_lmnᵀ on both halves
            fx, fy, fz, tx, ty, tz = w
            lmn.append(
                (
                    lx * fx + ly * fy + lz * fz,
                    mx * fx + my * fy + mz * fz,
                    nx * fx + ny * fy + nz * fz,
                    lx * tx + ly * ty + lz * tz,
                    mx * tx + my * ty + mz * tz,
                    nx * tx + ny * ty + nz * tz,
                )
            )
        cfg = self.cfg
        dw_old, dw_new = _compensate(
            lmn[0], lmn[1], k_old, k_new, cfg.k_old_max, cfg.k_new_max, self._switches
        )
        target_old = _yield(_from_lmn(dw_old, axes), r_old, self._c)
        target_new = _yield(_from_lmn(dw_new, axes), r_new, self._c)
        if old_side == "left":
            target_left, target_right = target_old, target_new
        else:
            target_left, target_right = target_new, target_old
        left = self._integrators["left"]._advance(target_left, dt)
        right = self._integrators["right"]._advance(target_right, dt)
        return LmnCorrection(
            np.array(left),
            np.array(right),
            np.array(target_left),
            np.array(target_right),
            k_old,
            k_new,
        )
