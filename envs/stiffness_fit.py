"""A 6x6 foot stiffness (SPEC D9) fitted from load/response trials, and its unit-free views.

Shared by the two identifications: the contact rig (``envs/foot_calibration.py``) and the
standing robot's closed chain (``envs/chain_calibration.py``). Pure numpy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

DOF_NAMES: tuple[str, ...] = ("x", "y", "z", "alpha", "beta", "gamma")
DOF_UNITS: tuple[str, ...] = ("N/m", "N/m", "N/m", "N·m/rad", "N·m/rad", "N·m/rad")


def off_diagonal_ratio(matrix: ArrayLike) -> float:
    """max_{i≠j} |M_ij| / sqrt(M_ii M_jj): 0 for a diagonal matrix (needs M_ii > 0)."""
    ratios = np.abs(scaled(matrix))
    np.fill_diagonal(ratios, 0.0)
    return float(ratios.max()) if ratios.shape[0] > 1 else 0.0


def lstsq_map(loads: FloatArray, responses: FloatArray) -> FloatArray:
    """M with loads_k ≈ M responses_k (rows = trials), by least squares."""
    solution, *_ = np.linalg.lstsq(responses, loads, rcond=None)
    return np.asarray(solution.T, dtype=np.float64)


def symmetric_fit(loads: FloatArray, responses: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """The least-squares map, its symmetric part and that part's relative residual."""
    raw = lstsq_map(loads, responses)
    block = 0.5 * (raw + raw.T)
    return raw, block, relative_residual(block, loads, responses)


def relative_residual(matrix: FloatArray, loads: FloatArray, responses: FloatArray) -> float:
    """max over trials of the energy-norm misfit sqrt(eᵀ M⁻¹ e / ΔFᵀ M⁻¹ ΔF), e = ΔF − M ΔS.

    The energy norm makes forces and moments comparable (a plain |e|/|ΔF| would add N to
    N·m); for a diagonal M it is the per-DOF relative error weighted by compliance.
    """
    inverse = np.linalg.inv(matrix)
    errors = loads - responses @ matrix.T
    misfit = np.einsum("ki,ij,kj->k", errors, inverse, errors)
    scale = np.einsum("ki,ij,kj->k", loads, inverse, loads)
    return float(np.sqrt(np.max(misfit / scale)))


def scaled(matrix: ArrayLike) -> FloatArray:
    """``M_ij / sqrt(M_ii M_jj)``: a unit-free view of a stiffness (needs M_ii > 0)."""
    m = np.asarray(matrix, dtype=np.float64)
    diag = np.diag(m)
    if np.any(diag <= 0.0):
        raise ValueError("matrix must have a positive diagonal")
    return np.asarray(m / np.sqrt(np.outer(diag, diag)), dtype=np.float64)
