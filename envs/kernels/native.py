"""The C functions the kernels call, and numpy's matrix products as numpy calls them.

numpy's OpenBLAS (``cblas_dgemm``, ``dgemv``, ``dsyrk``, ``ddot``, with the arguments numpy's
``matmul`` passes for the same layouts: the BLAS kernels fuse multiply-adds in their own
order, which scalar code cannot reproduce on every processor, but the same call can) and
libmujoco's entry points (``mj_kinematics``, ``mj_rne``, ...: the Python bindings call the
same), both loaded by :mod:`envs.kernels.runtime` and resolved by symbol name (so the
compiled code can be cached).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.kernels.runtime import BLAS_WIDTH, jit, numba, types

FloatArray = NDArray[np.float64]

# CBLAS enums
ROW_MAJOR, COL_MAJOR, NO_TRANS, TRANS, UPPER = 101, 102, 111, 112, 121

dgemm: Any
dgemv: Any
dsyrk: Any
ddot: Any
mj_kinematics: Any
mj_com_pos: Any
mj_com_vel: Any
mj_rne: Any
mj_jac_site: Any
mju_mat2quat: Any
if numba is not None:
    _u, _i32, _f64, _void = types.uintp, types.int32, types.float64, types.void
    # blasint: 64-bit for numpy's ILP64 OpenBLAS
    _bi = types.int64 if BLAS_WIDTH == "64" else types.int32
    _suffix = "64_" if BLAS_WIDTH == "64" else ""
    dgemm = types.ExternalFunction(
        f"scipy_cblas_dgemm{_suffix}",
        _void(_i32, _i32, _i32, _bi, _bi, _bi, _f64, _u, _bi, _u, _bi, _f64, _u, _bi),
    )
    dgemv = types.ExternalFunction(
        f"scipy_cblas_dgemv{_suffix}",
        _void(_i32, _i32, _bi, _bi, _f64, _u, _bi, _u, _bi, _f64, _u, _bi),
    )
    dsyrk = types.ExternalFunction(
        f"scipy_cblas_dsyrk{_suffix}",
        _void(_i32, _i32, _i32, _bi, _bi, _f64, _u, _bi, _f64, _u, _bi),
    )
    ddot = types.ExternalFunction(f"scipy_cblas_ddot{_suffix}", _f64(_bi, _u, _bi, _u, _bi))
    mj_kinematics = types.ExternalFunction("mj_kinematics", _void(_u, _u))
    mj_com_pos = types.ExternalFunction("mj_comPos", _void(_u, _u))
    mj_com_vel = types.ExternalFunction("mj_comVel", _void(_u, _u))
    mj_rne = types.ExternalFunction("mj_rne", _void(_u, _u, _i32, _u))
    mj_jac_site = types.ExternalFunction("mj_jacSite", _void(_u, _u, _u, _u, _i32))
    mju_mat2quat = types.ExternalFunction("mju_mat2Quat", _void(_u, _u))
else:  # pragma: no cover
    dgemm = dgemv = dsyrk = ddot = mj_kinematics = mj_com_pos = mj_com_vel = None
    mj_rne = mj_jac_site = mju_mat2quat = None


# ---------------------------------------------------------------------------------------------
# numpy's products, as numpy's matmul calls BLAS for these layouts
# ---------------------------------------------------------------------------------------------


@jit
def matmul33(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """``out = a @ b`` for C-contiguous (3, 3) arrays (numpy: ``gemm``, no transposes)."""
    dgemm(
        ROW_MAJOR, NO_TRANS, NO_TRANS, 3, 3, 3, 1.0, a.ctypes.data, 3, b.ctypes.data, 3,
        0.0, out.ctypes.data, 3,
    )  # fmt: skip


@jit
def matmul33_at(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ b`` for C-contiguous (3, 3) ``a``, ``b`` (numpy: ``gemm``, a transposed)."""
    dgemm(
        ROW_MAJOR, TRANS, NO_TRANS, 3, 3, 3, 1.0, a.ctypes.data, 3, b.ctypes.data, 3,
        0.0, out.ctypes.data, 3,
    )  # fmt: skip


@jit
def matvec(a: FloatArray, v: FloatArray, out: FloatArray) -> None:
    """``out = a @ v`` for a C-contiguous (m, n) ``a`` and contiguous ``v`` (numpy: ``gemv``)."""
    m, n = a.shape
    dgemv(COL_MAJOR, TRANS, n, m, 1.0, a.ctypes.data, n, v.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)  # fmt: skip


@jit
def matvec_t(a: FloatArray, v: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ v`` (= ``v @ a``) for a C-contiguous (n, m) ``a`` (numpy: ``gemv``)."""
    n, m = a.shape
    dgemv(ROW_MAJOR, TRANS, n, m, 1.0, a.ctypes.data, m, v.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)  # fmt: skip


@jit
def gram33(a: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ a`` for a C-contiguous (3, 3) ``a`` (numpy: ``syrk``, then the triangle)."""
    dsyrk(ROW_MAJOR, UPPER, TRANS, 3, 3, 1.0, a.ctypes.data, 3, 0.0, out.ctypes.data, 3)
    for i in range(3):
        for j in range(i + 1, 3):
            out[j, i] = out[i, j]


@jit
def dot(a: FloatArray, b: FloatArray) -> float:
    """``a.dot(b)`` of contiguous 1-D arrays (numpy: ``ddot``)."""
    return ddot(a.size, a.ctypes.data, 1, b.ctypes.data, 1)
