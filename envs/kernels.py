"""Compiled kernels of the control tick (numba), each bound bit for bit to its readable form.

The tick's stages are a few hundred small numpy and Python-float operations; their interpreter
overhead, not their arithmetic, is most of the tick's own cost. The kernels here run the same
arithmetic compiled, and give the same bits as the readable forms they stand in for, so the
episode records do not change with them (``tests/test_kernels.py`` binds each kernel to its
readable form on random and on recorded inputs, and whole episodes tick for tick):

- the same IEEE operations in the same order as the readable Python: numba compiles without
  fast-math, so nothing is reassociated or contracted into fused multiply-adds;
- numpy's matrix products (``@`` of float64 arrays) by numpy's own OpenBLAS entry points,
  called with the arguments numpy's ``matmul`` passes for the same layouts (``gemm``, and
  ``gemv`` for a matrix-vector product): the BLAS kernels fuse multiply-adds in their own
  order, which scalar code cannot reproduce on every processor, but the same call can;
- MuJoCo's functions (``mj_kinematics``, ``mj_rne``, ``mj_jacSite``, ...) by libmujoco's C
  entry points on the model's and data's own structures (the Python bindings call the same);
- the C library's ``sin``, ``cos``, ``atan2``, ``acos``, ``sqrt`` as Python's ``math`` calls
  them, and CPython's own ``math.hypot`` algorithm (``py_hypot``), which is not C's ``hypot``.

What the kernels cover (the stages the readable modules still hold, and test against):

- ``envs/whole_body.py``: the foot targets with ΔS, the CoM fixed point with its leg IK
  (:func:`torso_target`; the IK is ``envs.kinematics._solve``) and the servo feed-forward
  (:func:`servo_feedforward`);
- ``envs/sensing.py``: the hardware models of ``envs/sensors.py`` (:func:`sensor_codes`, with
  the tick's normal draws taken in the models' order), the attitude tick of
  ``estimation.attitude.AttitudeEstimator.update`` (:func:`attitude_step`, SPEC I1-I8; the
  readable estimator keeps its state, which the kernel reads and writes back) and the
  frame changes of ``Sensing.estimate`` (:func:`frame_changes`: the leg FK, R_n, F4 about
  each sole centre).

``estimation/`` and ``correction/`` stay pure numpy: the SPEC formulas are implemented,
readably, there; a kernel here is their compiled copy, bound to them by the tests.

Optional by design: without numba (or with ``BIPED_KERNELS=0`` in the environment, or inside
:func:`disabled`) the loop runs the readable paths, which give the same bits; the kernels are
an accelerator, never the only implementation of a formula. Compiled code is cached on disk
(numba's ``cache=True``, beside this file); a first call in a fresh checkout compiles.
"""

from __future__ import annotations

import glob
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

numba: Any  # the module, or None where it is not installed
_llvm: Any
_t: Any
try:  # the accelerator is optional: the readable paths give the same bits
    import llvmlite.binding as _llvm_binding
    import numba as _numba
    from numba import types as _numba_types

    numba, _llvm, _t = _numba, _llvm_binding, _numba_types
except ImportError:  # pragma: no cover - exercised where numba is not installed
    numba = _llvm = _t = None
if sys.version_info >= (3, 12):  # pragma: no cover
    # CPython 3.12 changed math.hypot's algorithm (fma-based); only 3.11's is ported here
    numba = None

_ENABLED = numba is not None and os.environ.get("BIPED_KERNELS", "1") != "0"


def available() -> bool:
    """Whether the compiled kernels can run here (numba importable, libraries found)."""
    return numba is not None


def enabled() -> bool:
    """Whether the loop uses the compiled kernels now (see :func:`disabled`)."""
    return _ENABLED


@contextmanager
def disabled() -> Iterator[None]:
    """Run the readable paths inside this block (the bench's side-by-side, the tests)."""
    global _ENABLED
    saved = _ENABLED
    _ENABLED = False
    try:
        yield
    finally:
        _ENABLED = saved


def _jit(function: Callable[..., Any]) -> Any:
    """``numba.njit(cache=True)``: no fast-math, so no reassociation and no FMA contraction."""
    if numba is None:  # pragma: no cover
        return function
    return numba.njit(cache=True, nogil=False)(function)


# ---------------------------------------------------------------------------------------------
# external C functions: numpy's OpenBLAS and libmujoco, resolved by symbol name (cacheable)
# ---------------------------------------------------------------------------------------------

# CBLAS enums
_ROW_MAJOR, _COL_MAJOR, _NO_TRANS, _TRANS, _UPPER = 101, 102, 111, 112, 121


def _numpy_openblas() -> tuple[str, str]:
    """numpy's own OpenBLAS library and its symbol prefix/suffix convention."""
    libs = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    found = sorted(glob.glob(os.path.join(libs, "libscipy_openblas64_*.so")))
    if found:
        return found[0], "64"
    found = sorted(glob.glob(os.path.join(libs, "libscipy_openblas-*.so")))
    if found:
        return found[0], ""
    raise ImportError("numpy's bundled OpenBLAS was not found (numpy.libs)")


if numba is not None:
    try:
        _blas_path, _blas_width = _numpy_openblas()
        _llvm.load_library_permanently(_blas_path)
        _mujoco_libs = sorted(
            glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*"))
        )
        if not _mujoco_libs:
            raise ImportError("libmujoco not found beside the mujoco package")
        _llvm.load_library_permanently(_mujoco_libs[0])
    except (ImportError, RuntimeError, OSError):  # pragma: no cover
        numba = None
        _ENABLED = False

_dgemm: Any
_dgemv: Any
_dsyrk: Any
_ddot: Any
_mj_kinematics: Any
_mj_com_pos: Any
_mj_com_vel: Any
_mj_rne: Any
_mj_jac_site: Any
_mju_mat2quat: Any
if numba is not None:
    _u, _i32, _f64, _void = _t.uintp, _t.int32, _t.float64, _t.void
    # blasint: 64-bit for numpy's ILP64 OpenBLAS
    _bi = _t.int64 if _blas_width == "64" else _t.int32
    _suffix = "64_" if _blas_width == "64" else ""
    _dgemm = _t.ExternalFunction(
        f"scipy_cblas_dgemm{_suffix}",
        _void(_i32, _i32, _i32, _bi, _bi, _bi, _f64, _u, _bi, _u, _bi, _f64, _u, _bi),
    )
    _dgemv = _t.ExternalFunction(
        f"scipy_cblas_dgemv{_suffix}",
        _void(_i32, _i32, _bi, _bi, _f64, _u, _bi, _u, _bi, _f64, _u, _bi),
    )
    _dsyrk = _t.ExternalFunction(
        f"scipy_cblas_dsyrk{_suffix}",
        _void(_i32, _i32, _i32, _bi, _bi, _f64, _u, _bi, _f64, _u, _bi),
    )
    _ddot = _t.ExternalFunction(f"scipy_cblas_ddot{_suffix}", _f64(_bi, _u, _bi, _u, _bi))
    _mj_kinematics = _t.ExternalFunction("mj_kinematics", _void(_u, _u))
    _mj_com_pos = _t.ExternalFunction("mj_comPos", _void(_u, _u))
    _mj_com_vel = _t.ExternalFunction("mj_comVel", _void(_u, _u))
    _mj_rne = _t.ExternalFunction("mj_rne", _void(_u, _u, _i32, _u))
    _mj_jac_site = _t.ExternalFunction("mj_jacSite", _void(_u, _u, _u, _u, _i32))
    _mju_mat2quat = _t.ExternalFunction("mju_mat2Quat", _void(_u, _u))
else:  # pragma: no cover
    _dgemm = _dgemv = _dsyrk = _ddot = _mj_kinematics = _mj_com_pos = _mj_com_vel = None
    _mj_rne = _mj_jac_site = _mju_mat2quat = None


# ---------------------------------------------------------------------------------------------
# numpy's products, as numpy's matmul calls BLAS for these layouts
# ---------------------------------------------------------------------------------------------


@_jit
def matmul33(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """``out = a @ b`` for C-contiguous (3, 3) arrays (numpy: ``gemm``, no transposes)."""
    _dgemm(
        _ROW_MAJOR, _NO_TRANS, _NO_TRANS, 3, 3, 3, 1.0, a.ctypes.data, 3, b.ctypes.data, 3,
        0.0, out.ctypes.data, 3,
    )  # fmt: skip


@_jit
def matmul33_at(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ b`` for C-contiguous (3, 3) ``a``, ``b`` (numpy: ``gemm``, a transposed)."""
    _dgemm(
        _ROW_MAJOR, _TRANS, _NO_TRANS, 3, 3, 3, 1.0, a.ctypes.data, 3, b.ctypes.data, 3,
        0.0, out.ctypes.data, 3,
    )  # fmt: skip


@_jit
def matvec(a: FloatArray, v: FloatArray, out: FloatArray) -> None:
    """``out = a @ v`` for a C-contiguous (m, n) ``a`` and contiguous ``v`` (numpy: ``gemv``)."""
    m, n = a.shape
    _dgemv(_COL_MAJOR, _TRANS, n, m, 1.0, a.ctypes.data, n, v.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)  # fmt: skip


@_jit
def matvec_t(a: FloatArray, v: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ v`` (= ``v @ a``) for a C-contiguous (n, m) ``a`` (numpy: ``gemv``)."""
    n, m = a.shape
    _dgemv(_ROW_MAJOR, _TRANS, n, m, 1.0, a.ctypes.data, m, v.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)  # fmt: skip


@_jit
def gram33(a: FloatArray, out: FloatArray) -> None:
    """``out = a.T @ a`` for a C-contiguous (3, 3) ``a`` (numpy: ``syrk``, then the triangle)."""
    _dsyrk(_ROW_MAJOR, _UPPER, _TRANS, 3, 3, 1.0, a.ctypes.data, 3, 0.0, out.ctypes.data, 3)
    for i in range(3):
        for j in range(i + 1, 3):
            out[j, i] = out[i, j]


@_jit
def dot(a: FloatArray, b: FloatArray) -> float:
    """``a.dot(b)`` of contiguous 1-D arrays (numpy: ``ddot``)."""
    return _ddot(a.size, a.ctypes.data, 1, b.ctypes.data, 1)


# ---------------------------------------------------------------------------------------------
# scalar helpers: CPython's hypot, the exponential map
# ---------------------------------------------------------------------------------------------

_T27 = 134217729.0  # 2**27 + 1, Veltkamp's splitting constant


@_jit
def _hypot_311(x: float, y: float) -> float:
    """CPython 3.10/3.11 ``math.hypot(x, y)`` (``vector_norm``, Veltkamp splitting), finite."""
    a, b = abs(x), abs(y)
    top = a if a > b else b
    if top == 0.0:
        return top
    max_e = math.frexp(top)[1]
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    if max_e >= -1023:
        scale = math.ldexp(1.0, -max_e)
        for value in (a, b):
            v = value * scale
            t = v * _T27
            hi = t - (t - v)
            lo = v - hi
            v = hi * hi
            old = csum
            csum += v
            frac1 += (old - csum) + v
            v = 2.0 * hi * lo
            old = csum
            csum += v
            frac2 += (old - csum) + v
            frac3 += lo * lo
        h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
        v = h
        t = v * _T27
        hi = t - (t - v)
        lo = v - hi
        v = -hi * hi
        old = csum
        csum += v
        frac1 += (old - csum) + v
        v = -2.0 * hi * lo
        old = csum
        csum += v
        frac2 += (old - csum) + v
        v = -lo * lo
        old = csum
        csum += v
        frac3 += (old - csum) + v
        v = csum - 1.0 + (frac1 + frac2 + frac3)
        return (h + v / (2.0 * h)) / scale
    for value in (a, b):
        v = value / top
        v = v * v
        old = csum
        csum += v
        frac1 += (old - csum) + v
    return top * math.sqrt(csum - 1.0 + frac1)


def py_hypot(x: float, y: float) -> float:
    """``math.hypot`` as compiled code computes it (the test binds it to CPython's)."""
    return float(_hypot_311(x, y)) if numba is not None else math.hypot(x, y)


@_jit
def exp_so3_into(x: float, y: float, z: float, out: FloatArray) -> None:
    """``estimation.rotations.exp_so3((x, y, z))`` written into ``out`` (3, 3)."""
    angle_sq = x * x + y * y + z * z
    if angle_sq < 1e-16:
        out[0, 0] = 1.0 - 0.5 * (y * y + z * z)
        out[0, 1] = -z + 0.5 * x * y
        out[0, 2] = y + 0.5 * x * z
        out[1, 0] = z + 0.5 * x * y
        out[1, 1] = 1.0 - 0.5 * (x * x + z * z)
        out[1, 2] = -x + 0.5 * y * z
        out[2, 0] = -y + 0.5 * x * z
        out[2, 1] = x + 0.5 * y * z
        out[2, 2] = 1.0 - 0.5 * (x * x + y * y)
        return
    angle = math.sqrt(angle_sq)
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / angle_sq
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[0, 1] = -a * z + b * x * y
    out[0, 2] = a * y + b * x * z
    out[1, 0] = a * z + b * x * y
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[1, 2] = -a * x + b * y * z
    out[2, 0] = -a * y + b * x * z
    out[2, 1] = a * x + b * y * z
    out[2, 2] = 1.0 - b * (x * x + y * y)


# ---------------------------------------------------------------------------------------------
# leg IK (envs.kinematics._solve, clip=True)
# ---------------------------------------------------------------------------------------------

# layout of the geometry vector (:func:`leg_constants`)
_G_HIP = 0  # 6: left hip (x, y, z), right hip (x, y, z)
_G_THIGH, _G_SHANK, _G_HEIGHT, _G_MAX, _G_MIN = 6, 7, 8, 9, 10
_G_LOW, _G_HIGH = 11, 17  # 6 each
GEOMETRY_SIZE = 23


def leg_constants(geometry: Any) -> FloatArray:
    """The scalars of ``envs.kinematics.LegGeometry._constants`` as one float vector."""
    k = geometry._constants
    return np.array(
        [*k.hip["left"], *k.hip["right"], k.thigh, k.shank, k.ankle_height, k.max_reach,
         k.min_reach, *k.low, *k.high],
        dtype=np.float64,
    )  # fmt: skip


@_jit
def _solve_clipped(side: int, p: FloatArray, rot: FloatArray, g: FloatArray, q: FloatArray) -> int:
    """``envs.kinematics._solve(side, p, rot.ravel(), geometry, clip=True)`` into ``q`` (6,).

    Returns bit 0: reach clipped, bit 1: limits clipped.
    """
    thigh, shank, height = g[_G_THIGH], g[_G_SHANK], g[_G_HEIGHT]
    r00, r01, r02 = rot[0, 0], rot[0, 1], rot[0, 2]
    r10, r11, r12 = rot[1, 0], rot[1, 1], rot[1, 2]
    r20, r21, r22 = rot[2, 0], rot[2, 1], rot[2, 2]
    hx, hy, hz = g[_G_HIP + 3 * side], g[_G_HIP + 3 * side + 1], g[_G_HIP + 3 * side + 2]
    dx = hx - (p[0] + height * r02)
    dy = hy - (p[1] + height * r12)
    dz = hz - (p[2] + height * r22)
    rx = r00 * dx + r10 * dy + r20 * dz
    ry = r01 * dx + r11 * dy + r21 * dz
    rz = r02 * dx + r12 * dy + r22 * dz
    distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    flags = 0
    max_reach, min_reach = g[_G_MAX], g[_G_MIN]
    if distance > max_reach or distance < min_reach:
        flags = 1
        scale = min(max(distance, min_reach), max_reach) / max(distance, 1e-12)
        rx, ry, rz = rx * scale, ry * scale, rz * scale
        distance = math.sqrt(rx * rx + ry * ry + rz * rz)
    cos_knee = (distance * distance - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(max(cos_knee, -1.0), 1.0))
    flip = 1.0 if rz >= 0.0 else -1.0
    ankle_roll = math.atan2(flip * ry, flip * rz)
    u_z = flip * _hypot_311(ry, rz)
    ankle_pitch = math.atan2(-thigh * math.sin(knee), thigh * math.cos(knee) + shank) - math.atan2(
        rx, u_z
    )
    c, s = math.cos(ankle_roll), -math.sin(ankle_roll)
    m01, m11, m21 = c * r01 + s * r02, c * r11 + s * r12, c * r21 + s * r22
    m22 = c * r22 - s * r21
    bend = -(knee + ankle_pitch)
    c, s = math.cos(bend), math.sin(bend)
    h20 = c * r20 - s * m22
    h22 = s * r20 + c * m22
    q[0] = math.atan2(-m01, m11)
    q[1] = math.atan2(m21, _hypot_311(m01, m11))
    q[2] = math.atan2(-h20, h22)
    q[3] = knee
    q[4] = ankle_pitch
    q[5] = ankle_roll
    for i in range(6):
        low, high = g[_G_LOW + i], g[_G_HIGH + i]
        if q[i] < low or q[i] > high:
            flags |= 2
            q[i] = min(max(q[i], low), high)
    return flags


@_jit
def _finite(values: FloatArray) -> bool:
    for v in values.ravel():
        if not math.isfinite(v):
            return False
    return True


@_jit
def _ik(
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    foot_pos: FloatArray,
    foot_rot: FloatArray,
    g: FloatArray,
    q: FloatArray,
    work: FloatArray,
) -> int:
    """``WholeBodyMapping.ik``: both legs into ``q`` (2, 6); bit 0 clipped, bit 2 non-finite.

    ``torso_rot.T @ (foot_pos[j] - torso_pos)`` and ``torso_rot.T @ foot_rot[j]`` by numpy's
    BLAS calls; ``work`` is scratch (≥ 15 floats).
    """
    delta = work[0:3]
    local_p = work[3:6]
    local_r = work[6:15].reshape(3, 3)
    clipped = 0
    for j in range(2):
        for i in range(3):
            delta[i] = foot_pos[j, i] - torso_pos[i]
        matvec_t(torso_rot, delta, local_p)
        matmul33_at(torso_rot, foot_rot[j], local_r)
        if not (_finite(local_p) and _finite(local_r)):
            return 4
        if _solve_clipped(j, local_p, local_r, g, q[j]) != 0:
            clipped = 1
    return clipped


# ---------------------------------------------------------------------------------------------
# whole-body mapping (envs.whole_body)
# ---------------------------------------------------------------------------------------------


@_jit
def foot_targets(
    planned_pos: FloatArray,
    planned_rot: FloatArray,
    correction: FloatArray,
    pos: FloatArray,
    rot: FloatArray,
    work: FloatArray,
) -> None:
    """``envs.whole_body.foot_targets(sample, correction)`` into ``pos`` (2, 3), ``rot`` (2, 3, 3).

    ``planned_rot`` (2, 3, 3) is the plan's ``rot_z`` of each foot yaw (cached per tick by the
    mapping); ``work`` is scratch (≥ 9 floats).
    """
    turn = work[0:9].reshape(3, 3)
    for j in range(2):
        for i in range(3):
            pos[j, i] = planned_pos[j, i] + correction[j, i]
        exp_so3_into(correction[j, 3], correction[j, 4], correction[j, 5], turn)
        matmul33(turn, planned_rot[j], rot[j])


@_jit
def _set_pose(
    qpos: FloatArray,
    root: int,
    joint_qpos: NDArray[np.int64],
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    q: FloatArray,
    quat: FloatArray,
) -> None:
    """``envs.whole_body.set_pose`` on the scratch data's ``qpos``."""
    quat[:] = 0.0
    _mju_mat2quat(quat.ctypes.data, torso_rot.ctypes.data)
    for i in range(3):
        qpos[root + i] = torso_pos[i]
    for i in range(4):
        qpos[root + 3 + i] = quat[i]
    flat = q.ravel()
    for i in range(joint_qpos.size):
        qpos[joint_qpos[i]] = flat[i]


@_jit
def torso_target(
    model: int,
    data: int,
    qpos: FloatArray,
    xipos: FloatArray,
    body_mass: FloatArray,
    mass: float,
    root: int,
    joint_qpos: NDArray[np.int64],
    com_target: FloatArray,
    guess: FloatArray,
    torso_rot: FloatArray,
    foot_pos: FloatArray,
    foot_rot: FloatArray,
    rounds: int,
    gain: FloatArray,
    g: FloatArray,
    pos: FloatArray,
    q: FloatArray,
) -> int:
    """``WholeBodyMapping.com_fixed_point`` into ``pos`` (3,) and ``q`` (2, 6).

    Returns 1 if the last IK was clipped, 0 if not, 4 if an IK target was not finite (the
    caller then runs the readable path, which raises its error).
    """
    work = np.empty(32)
    com = np.empty(3)
    error = np.empty(3)
    step = np.empty(3)
    quat = np.empty(4)
    for i in range(3):
        pos[i] = guess[i]
    status = _ik(pos, torso_rot, foot_pos, foot_rot, g, q, work)
    if status == 4:
        return status
    for _ in range(rounds):
        _set_pose(qpos, root, joint_qpos, pos, torso_rot, q, quat)
        _mj_kinematics(model, data)
        matvec_t(xipos, body_mass, com)  # body_mass @ xipos
        for i in range(3):
            error[i] = com_target[i] - com[i] / mass
        matvec(gain, error, step)
        for i in range(3):
            pos[i] = pos[i] + step[i]
        status = _ik(pos, torso_rot, foot_pos, foot_rot, g, q, work)
        if status == 4:
            return status
    return status


@_jit
def servo_feedforward(
    model: int,
    data: int,
    qpos: FloatArray,
    qvel: FloatArray,
    root: int,
    joint_qpos: NDArray[np.int64],
    joint_qvel: NDArray[np.int64],
    sites: NDArray[np.int64],
    torso_pos: FloatArray,
    torso_rot: FloatArray,
    q: FloatArray,
    normal: FloatArray,
    com_acc: FloatArray,
    mass: float,
    bias: FloatArray,
    jacp: FloatArray,
    out: FloatArray,
) -> None:
    """``WholeBodyMapping.servo_feedforward`` (deflection compensation on) into ``out`` (2, 6)."""
    quat = np.empty(4)
    force = np.empty(3)
    pulled = np.empty(bias.size)
    _set_pose(qpos, root, joint_qpos, torso_pos, torso_rot, q, quat)
    qvel[:] = 0.0
    _mj_kinematics(model, data)
    _mj_com_pos(model, data)
    _mj_com_vel(model, data)
    _mj_rne(model, data, 0, bias.ctypes.data)
    generalized = bias.copy()
    total = normal[0] + normal[1]
    h0, h1 = mass * com_acc[0], mass * com_acc[1]
    for j in range(2):
        if normal[j] <= 0.0:
            continue
        force[0] = h0 * normal[j] / total
        force[1] = h1 * normal[j] / total
        force[2] = normal[j]
        _mj_jac_site(model, data, jacp.ctypes.data, 0, sites[j])
        matvec_t(jacp, force, pulled)
        for i in range(generalized.size):
            generalized[i] = generalized[i] - pulled[i]
    flat = out.ravel()
    for i in range(joint_qvel.size):
        flat[i] = generalized[joint_qvel[i]]


# ---------------------------------------------------------------------------------------------
# sensor hardware (envs.sensors via envs.sensing.Sensing.sample_codes)
# ---------------------------------------------------------------------------------------------

# layout of the parameter vector (envs.sensing.Sensing packs it at reset)
_S_K_ALPHA, _S_OMEGA_MAX, _S_BIAS, _S_GYRO_ZERO, _S_GAIN_POS, _S_GAIN_NEG = 0, 3, 6, 9, 12, 15
_S_SCALE, _S_OFFSET, _S_ACCEL_ZERO, _S_ACCEL_GAIN = 18, 21, 24, 27
_S_ACCEL_NOISE, _S_ACCEL_RANGE, _S_IMU_TOP = 30, 31, 32
_S_FTS_GAIN, _S_FTS_ZERO = 33, 49  # 2 x 8 each
_S_FTS_NOISE, _S_FTS_LIMIT, _S_FTS_TOP = 65, 66, 67
_S_DECAY, _S_STEP_STD, _S_GYRO_NOISE = 68, 69, 70
# switches (1.0 on): cross axis, gimbal stop, drift, gyro noise, accel noise, fts noise, stop
_S_SWITCHES = 71
SENSOR_PARAMETERS = 78


@_jit
def _quantise(code: float, top: float) -> float:
    """``envs.sensors._adc_quantise`` of one code."""
    return min(max(np.rint(code), 0.0), top)


@_jit
def sensor_codes(
    sensordata: FloatArray,
    fts_index: NDArray[np.int64],
    gyro_adr: int,
    accel_adr: int,
    p: FloatArray,
    split: FloatArray,
    normals: FloatArray,
    drift: FloatArray,
    gyro: FloatArray,
    accel: FloatArray,
    fts: FloatArray,
) -> int:
    """``Sensing.sample_codes``: the gyro, accelerometer and both foot sensors' codes.

    ``normals`` are this tick's standard normal draws in the models' order (gyro drift, gyro
    noise, accelerometer noise, left and right foot noise, each only when on); ``drift`` is
    the gyro drift, advanced in place. Returns 0, or 1 when an input is not finite or the I4
    forward model is singular (the caller runs the readable models, which raise).
    """
    k = 0
    w = np.empty(3)
    for i in range(3):
        w[i] = sensordata[gyro_adr + i]
        if not math.isfinite(w[i]) or not math.isfinite(sensordata[accel_adr + i]):
            return 1
    s = np.empty(3)
    if p[_S_SWITCHES] != 0.0:  # I4 forward model
        d0 = 1.0 + p[_S_K_ALPHA] * w[2]
        d1 = 1.0 + p[_S_K_ALPHA + 1] * w[2]
        d2 = 1.0 + p[_S_K_ALPHA + 2] * w[1]
        if min(abs(d0), abs(d1), abs(d2)) < 1e-9:
            return 1
        s[0], s[1], s[2] = w[0] / d0, w[1] / d1, w[2] / d2
    else:
        s[:] = w
    if p[_S_SWITCHES + 1] != 0.0:  # gimbal stop
        for i in range(3):
            limit = p[_S_OMEGA_MAX + i]
            s[i] = min(max(s[i], -limit), limit)
    if p[_S_SWITCHES + 2] != 0.0:  # drift
        for i in range(3):
            drift[i] = p[_S_DECAY] * drift[i] + p[_S_STEP_STD] * normals[k + i]
        k += 3
    for i in range(3):
        s[i] = s[i] + p[_S_BIAS + i] + drift[i]
    if p[_S_SWITCHES + 3] != 0.0:  # gyro white noise
        for i in range(3):
            s[i] = s[i] + p[_S_GYRO_NOISE] * normals[k + i]
        k += 3
    top = p[_S_IMU_TOP]
    for i in range(3):
        gain = p[_S_GAIN_POS + i] if s[i] >= 0.0 else p[_S_GAIN_NEG + i]
        gyro[i] = _quantise(p[_S_GYRO_ZERO + i] + s[i] / gain, top)
    for i in range(3):
        s[i] = sensordata[accel_adr + i] * p[_S_SCALE + i] + p[_S_OFFSET + i]
    if p[_S_SWITCHES + 4] != 0.0:
        for i in range(3):
            s[i] = s[i] + p[_S_ACCEL_NOISE] * normals[k + i]
        k += 3
    reach = p[_S_ACCEL_RANGE]
    for i in range(3):
        measured = min(max(s[i], -reach), reach)
        accel[i] = _quantise(p[_S_ACCEL_ZERO + i] + measured / p[_S_ACCEL_GAIN + i], top)
    wrench = np.empty(6)
    forces = np.empty(8)
    on_stop = np.zeros(8, dtype=np.bool_)
    fts_top, limit = p[_S_FTS_TOP], p[_S_FTS_LIMIT]
    for j in range(2):
        for i in range(6):
            wrench[i] = -sensordata[fts_index[j, i]]
            if not math.isfinite(wrench[i]):
                return 1
        matvec(split, wrench, forces)
        stopped = False
        if p[_S_SWITCHES + 6] != 0.0:  # F5 overload stop on the vertical beams 5-8
            if max(forces[4], forces[5], forces[6], forces[7]) > limit:
                stopped = True
                for i in range(4, 8):
                    on_stop[i] = forces[i] > limit
                    forces[i] = min(forces[i], limit)
        for i in range(8):
            raw = forces[i] / p[_S_FTS_GAIN + 8 * j + i] + p[_S_FTS_ZERO + 8 * j + i]
            if p[_S_SWITCHES + 5] != 0.0:
                raw = raw + p[_S_FTS_NOISE] * normals[k + i]
            fts[j, i] = _quantise(raw, fts_top)
        if p[_S_SWITCHES + 5] != 0.0:
            k += 8
        if stopped:
            for i in range(4, 8):
                if on_stop[i]:
                    fts[j, i] = fts_top if p[_S_FTS_GAIN + 8 * j + i] > 0.0 else 0.0
    return 0


# ---------------------------------------------------------------------------------------------
# the sensing stage's frame changes (envs.sensing.Sensing.estimate)
# ---------------------------------------------------------------------------------------------


@_jit
def _times_ry(m: FloatArray, c: float, s: float, out: FloatArray) -> None:
    """``envs.kinematics._times_ry`` on a flat (9,) matrix."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        m[0],
        m[1],
        m[2],
        m[3],
        m[4],
        m[5],
        m[6],
        m[7],
        m[8],
    )
    out[0], out[1], out[2] = c * m00 - s * m02, m01, s * m00 + c * m02
    out[3], out[4], out[5] = c * m10 - s * m12, m11, s * m10 + c * m12
    out[6], out[7], out[8] = c * m20 - s * m22, m21, s * m20 + c * m22


@_jit
def _times_rx(m: FloatArray, c: float, s: float, out: FloatArray) -> None:
    """``envs.kinematics._times_rx`` on a flat (9,) matrix."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (
        m[0],
        m[1],
        m[2],
        m[3],
        m[4],
        m[5],
        m[6],
        m[7],
        m[8],
    )
    out[0], out[1], out[2] = m00, c * m01 + s * m02, c * m02 - s * m01
    out[3], out[4], out[5] = m10, c * m11 + s * m12, c * m12 - s * m11
    out[6], out[7], out[8] = m20, c * m21 + s * m22, c * m22 - s * m21


@_jit
def leg_fk(side: int, q: FloatArray, g: FloatArray, pos: FloatArray, rot: FloatArray) -> None:
    """``envs.kinematics.leg_fk_unchecked`` into ``pos`` (3,) and ``rot`` (9,), row-major."""
    hx, hy, hz = g[_G_HIP + 3 * side], g[_G_HIP + 3 * side + 1], g[_G_HIP + 3 * side + 2]
    ca, sa, cb, sb = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    base = np.empty(9)
    base[0], base[1], base[2] = ca, -sa * cb, sa * sb
    base[3], base[4], base[5] = sa, ca * cb, -ca * sb
    base[6], base[7], base[8] = 0.0, sb, cb
    r_hip, r_shank, r_ankle = np.empty(9), np.empty(9), np.empty(9)
    _times_ry(base, math.cos(q[2]), math.sin(q[2]), r_hip)
    _times_ry(r_hip, math.cos(q[3]), math.sin(q[3]), r_shank)
    _times_ry(r_shank, math.cos(q[4]), math.sin(q[4]), r_ankle)
    _times_rx(r_ankle, math.cos(q[5]), math.sin(q[5]), rot)
    thigh, shank, height = g[_G_THIGH], g[_G_SHANK], g[_G_HEIGHT]
    pos[0] = hx - thigh * r_hip[2] - shank * r_shank[2] - height * rot[2]
    pos[1] = hy - thigh * r_hip[5] - shank * r_shank[5] - height * rot[5]
    pos[2] = hz - thigh * r_hip[8] - shank * r_shank[8] - height * rot[8]


@_jit
def frame_changes(
    rotation: FloatArray,
    imu: FloatArray,
    joint_targets: FloatArray,
    g: FloatArray,
    sensor_offset: FloatArray,
    wrench_left: FloatArray,
    wrench_right: FloatArray,
    sole_pos: FloatArray,
    sole_rot: FloatArray,
    wrench_world: FloatArray,
) -> int:
    """The frame changes of ``Sensing.estimate``: leg FK, R_n times it, each sensor wrench
    rotated into the world and carried to its sole centre. Returns 1 (nothing written) when
    a joint target is not finite (the readable path raises), else 0."""
    if not _finite(joint_targets):
        return 1
    n = rotation.ravel()
    n00, n01, n02, n10, n11, n12, n20, n21, n22 = (
        n[0],
        n[1],
        n[2],
        n[3],
        n[4],
        n[5],
        n[6],
        n[7],
        n[8],
    )
    p = np.empty(3)
    t = np.empty(9)
    for j in range(2):
        leg_fk(j, joint_targets[j], g, p, t)
        px, py, pz = p[0] - imu[0], p[1] - imu[1], p[2] - imu[2]
        sole_pos[j, 0] = n00 * px + n01 * py + n02 * pz
        sole_pos[j, 1] = n10 * px + n11 * py + n12 * pz
        sole_pos[j, 2] = n20 * px + n21 * py + n22 * pz
        r = sole_rot[j].ravel()
        r[0] = n00 * t[0] + n01 * t[3] + n02 * t[6]
        r[1] = n00 * t[1] + n01 * t[4] + n02 * t[7]
        r[2] = n00 * t[2] + n01 * t[5] + n02 * t[8]
        r[3] = n10 * t[0] + n11 * t[3] + n12 * t[6]
        r[4] = n10 * t[1] + n11 * t[4] + n12 * t[7]
        r[5] = n10 * t[2] + n11 * t[5] + n12 * t[8]
        r[6] = n20 * t[0] + n21 * t[3] + n22 * t[6]
        r[7] = n20 * t[1] + n21 * t[4] + n22 * t[7]
        r[8] = n20 * t[2] + n21 * t[5] + n22 * t[8]
        w = wrench_left if j == 0 else wrench_right
        fx, fy, fz, mx, my, mz = w[0], w[1], w[2], w[3], w[4], w[5]
        ox, oy, oz = sensor_offset[j, 0], sensor_offset[j, 1], sensor_offset[j, 2]
        wx = r[0] * fx + r[1] * fy + r[2] * fz
        wy = r[3] * fx + r[4] * fy + r[5] * fz
        wz = r[6] * fx + r[7] * fy + r[8] * fz
        lx = r[0] * ox + r[1] * oy + r[2] * oz
        ly = r[3] * ox + r[4] * oy + r[5] * oz
        lz = r[6] * ox + r[7] * oy + r[8] * oz
        wrench_world[j, 0] = wx
        wrench_world[j, 1] = wy
        wrench_world[j, 2] = wz
        wrench_world[j, 3] = (r[0] * mx + r[1] * my + r[2] * mz) + (ly * wz - lz * wy)
        wrench_world[j, 4] = (r[3] * mx + r[4] * my + r[5] * mz) + (lz * wx - lx * wz)
        wrench_world[j, 5] = (r[6] * mx + r[7] * my + r[8] * mz) + (lx * wy - ly * wx)
    return 0


# ---------------------------------------------------------------------------------------------
# the attitude tick (estimation.attitude.AttitudeEstimator.update, I1-I8, no I9 heading)
# ---------------------------------------------------------------------------------------------

# layout of the parameter vector (envs.sensing packs it)
_A_ACCEL_ZERO, _A_ACCEL_GAIN, _A_GYRO_ZERO, _A_GAIN_POS, _A_GAIN_NEG = 0, 3, 6, 9, 12
_A_OMEGA_MAX, _A_K_ALPHA, _A_FULL_SCALE, _A_WINDOW, _A_GAIN = 15, 18, 21, 22, 23
_A_SWITCHES = 24  # bias compensation, cross-axis correction, vertical correction
ATTITUDE_PARAMETERS = 27


@_jit
def attitude_step(
    gyro_codes: FloatArray,
    accel_codes: FloatArray,
    dt: float,
    p: FloatArray,
    sections: FloatArray,
    z1: FloatArray,
    z2: FloatArray,
    static_bias: FloatArray,
    online_bias: FloatArray,
    rotation: FloatArray,
    q_bar: FloatArray,
    omega: FloatArray,
    q: FloatArray,
    saturated: NDArray[np.bool_],
) -> int:
    """One ``AttitudeEstimator.update`` without a heading and without the online bias (its
    gain 0, the paper's I8): updates ``z1``, ``z2`` (the I1 filter's delays, (sections, 3)),
    ``rotation`` (R_n) and ``q_bar`` in place, writes ``omega``, ``q``, ``saturated``.

    Returns 0, or 1 (nothing changed) when a code is not finite or I4 is singular (the
    caller runs the readable estimator, which raises).
    """
    for i in range(3):
        if not (math.isfinite(gyro_codes[i]) and math.isfinite(accel_codes[i])):
            return 1
    rate = np.empty(3)
    for i in range(3):  # I2, I3 and the range check
        offset = gyro_codes[i] - p[_A_GYRO_ZERO + i]
        rate[i] = offset * (p[_A_GAIN_POS + i] if offset >= 0.0 else p[_A_GAIN_NEG + i])
        if p[_A_SWITCHES] != 0.0:
            rate[i] = rate[i] - static_bias[i]
        c = gyro_codes[i]
        saturated[i] = c <= 0.0 or c >= p[_A_FULL_SCALE] or abs(rate[i]) > p[_A_OMEGA_MAX + i]
    if p[_A_SWITCHES + 1] != 0.0:  # I4
        m_x, m_y, m_z = rate[0], rate[1], rate[2]
        k_x, k_y, k_z = p[_A_K_ALPHA], p[_A_K_ALPHA + 1], p[_A_K_ALPHA + 2]
        alpha_x, alpha_y, alpha_z = k_x * m_x, k_y * m_y, k_z * m_z
        denominator = 1.0 - alpha_y * alpha_z
        if abs(denominator) < 1e-9:
            return 1
        omega_z = m_z * (1.0 + k_z * m_y) / denominator
        rate[0], rate[1], rate[2] = m_x + alpha_x * omega_z, m_y + alpha_y * omega_z, omega_z
    # I1 and its filter (LowPassBiquad._update)
    for i in range(3):
        q[i] = (accel_codes[i] - p[_A_ACCEL_ZERO + i]) * p[_A_ACCEL_GAIN + i]
    for k in range(sections.shape[0]):
        b0, b1, b2, a1, a2 = (
            sections[k, 0],
            sections[k, 1],
            sections[k, 2],
            sections[k, 3],
            sections[k, 4],
        )
        for i in range(3):
            x = q[i]
            y = b0 * x + z1[k, i]
            z1[k, i] = b1 * x - a1 * y + z2[k, i]
            z2[k, i] = b2 * x - a2 * y
            q[i] = y
    # _step: I7 and the I8 average
    for i in range(3):
        omega[i] = rate[i] - online_bias[i]
    increment = np.empty((3, 3))
    exp_so3_into(omega[0] * dt, omega[1] * dt, omega[2] * dt, increment)
    turned = np.empty((3, 3))
    matmul33(rotation, increment, turned)
    carried = np.empty(3)
    matvec_t(increment, q_bar, carried)
    blend = 1.0 - math.exp(-dt / p[_A_WINDOW])
    for i in range(3):
        q_bar[i] = carried[i] + blend * (q[i] - carried[i])
    if p[_A_SWITCHES + 2] != 0.0:  # I8
        norm = math.sqrt(dot(q_bar, q_bar))
        if norm >= 1e-6:
            up = np.empty(3)
            matvec(turned, q_bar, up)
            implied_x, implied_y = up[0] / norm, up[1] / norm
            gain = min(p[_A_GAIN] * dt, 1.0)
            turn = np.empty((3, 3))
            exp_so3_into(gain * implied_y, gain * -implied_x, gain * 0.0, turn)
            vertical = np.empty((3, 3))
            matmul33(turn, turned, vertical)
            turned[:, :] = vertical
    # _renormalise: 0.5 R (3 I - RᵀR)
    gram = np.empty((3, 3))
    gram33(turned, gram)
    half = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            half[i, j] = 0.5 * turned[i, j]
            gram[i, j] = (3.0 if i == j else 0.0) - gram[i, j]
    matmul33(half, gram, rotation)
    return 0
