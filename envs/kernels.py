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
- numpy's reductions in numpy's order: ``x.sum(axis=1)`` of a C-contiguous ``x`` by numpy's
  pairwise summation (:func:`_pairwise_sum`), an ``einsum`` contraction as a sum from zero in
  index order (numpy's loop when ``optimize`` is off, its default);
- MuJoCo's functions (``mj_kinematics``, ``mj_rne``, ``mj_jacSite``, ...) by libmujoco's C
  entry points on the model's and data's own structures (the Python bindings call the same);
- the C library's ``sin``, ``cos``, ``atan2``, ``acos``, ``exp``, ``sqrt`` as Python's ``math``
  calls them; CPython's own ``math.hypot`` algorithm (:func:`py_hypot`), which is not C's
  ``hypot``; CPython's ``x ** 2`` of a float, which is C's ``pow`` and not ``x * x``
  (:func:`moment_norm`); CPython 3.11's ``sum`` of floats, a plain left-to-right sum from 0
  (3.12 compensates it, and changed ``hypot``: the kernels are off on 3.12+).

What the kernels cover (the readable forms stay where they are, and are what the tests hold
the kernels to):

- ``envs/sensors.py`` via ``Sensing.sample_codes``: the gyro, accelerometer and foot-sensor
  hardware models (:func:`sensor_codes`, the tick's normal draws taken in the models' order);
- ``Sensing.estimate`` (:func:`estimate_tick`): the attitude tick of
  ``estimation.attitude.AttitudeEstimator.update`` (:func:`attitude_step`, SPEC I1-I8 with the
  online bias; no I9 heading, which the loop never passes), both feet's
  ``estimation.fts.FootSensorProcessor.update_unchecked`` (:func:`fts_step`, F1-F3, F5 and the
  stuck detection) and the frame changes (:func:`frame_changes`: leg FK, R_n, F4 about each
  sole centre);
- ``CorrectionStage`` in paper and hybrid mode (:func:`paper_correction`): the lmn corrector
  D1-D9 with its time law (``correction/lmn.py``, ``correction/time_law.py``) and the attitude
  stabiliser S1-S2 (``correction/attitude.py``), their unvalidated float paths;
- ``envs/whole_body.py``: the foot targets with ΔS, the CoM fixed point with its leg IK
  (:func:`torso_target`; the IK is ``envs.kinematics._solve``) and the servo feed-forward
  (:func:`servo_feedforward`);
- ``envs/physics.py``: the servo targets (:func:`servo_targets`) and the truth record's copies
  (:func:`truth_gather`);
- ``envs/truth.py`` (``ContactWrenches``, by ``solve_contact_wrenches``): the truth record's
  contact wrenches, ``envs.robot.contact_wrenches`` with its defaults (about the sensor
  centres, in the sensor frames: :func:`contact_wrenches`; its other points and frames have
  the readable form only).

State: a kernel works on the estimators' and correctors' *public* tick states
(``AttitudeEstimator.state``, ``FootSensorProcessor.state``, ``LmnCorrector.state``,
``AttitudeStabiliser.state``: dataclasses of arrays, live and written in place by either
path), their settings packed from their public configurations; never on a private attribute.
A kernel that meets an input its readable form raises on changes nothing and says so, and the
caller runs the readable form, which raises its error.

``estimation/`` and ``correction/`` stay pure numpy: the SPEC formulas are implemented,
readably, there; a kernel here is their compiled copy, bound to them by the tests.

Optional by design: without numba (or with ``BIPED_KERNELS=0`` in the environment, or inside
:func:`disabled`) the loop runs the readable paths, which give the same bits; the kernels are
an accelerator, never the only implementation of a formula. Compiled code is cached on disk
(numba's ``cache=True``: ``__pycache__`` beside this file, or ``NUMBA_CACHE_DIR``); the first
process of a fresh checkout compiles every kernel it calls and writes the cache, later
processes load it (recompiling only when this file changes, or on another CPU).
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
    """The scalars of ``envs.kinematics.LegGeometry.constants`` as one float vector."""
    k = geometry.constants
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
# the F1 filter step (estimation.filters.LowPassBiquad._update)
# ---------------------------------------------------------------------------------------------


@_jit
def _biquad(sections: FloatArray, z1: FloatArray, z2: FloatArray, x: FloatArray) -> None:
    """One step of every channel of ``x`` in place; ``sections`` (n, 5) of (b0, b1, b2, a1,
    a2), delays ``z1``, ``z2`` (n, channels) advanced in place (direct form II transposed)."""
    for k in range(sections.shape[0]):
        b0, b1, b2 = sections[k, 0], sections[k, 1], sections[k, 2]
        a1, a2 = sections[k, 3], sections[k, 4]
        for i in range(x.size):
            value = x[i]
            y = b0 * value + z1[k, i]
            z1[k, i] = b1 * value - a1 * y + z2[k, i]
            z2[k, i] = b2 * value - a2 * y
            x[i] = y


# ---------------------------------------------------------------------------------------------
# the attitude tick (estimation.attitude.AttitudeEstimator.update, I1-I8 and the online bias,
# no I9 heading)
# ---------------------------------------------------------------------------------------------

# layout of the parameter vector (envs.sensing packs it from the estimator's public settings)
_A_ACCEL_ZERO, _A_ACCEL_GAIN, _A_GYRO_ZERO, _A_GAIN_POS, _A_GAIN_NEG = 0, 3, 6, 9, 12
_A_OMEGA_MAX, _A_K_ALPHA, _A_FULL_SCALE, _A_WINDOW, _A_GAIN = 15, 18, 21, 22, 23
_A_BIAS_GAIN, _A_BIAS_LIMIT = 24, 25  # the online bias: k_b (0: off, the paper's I8), clamp
_A_SWITCHES = 26  # bias compensation, cross-axis correction, vertical correction
ATTITUDE_PARAMETERS = 29


@_jit
def _attitude_valid(gyro_codes: FloatArray, accel_codes: FloatArray, p: FloatArray) -> bool:
    """Whether :func:`attitude_step` accepts the codes: all finite and I4 not singular (the
    readable estimator raises on exactly these)."""
    for i in range(3):
        if not (math.isfinite(gyro_codes[i]) and math.isfinite(accel_codes[i])):
            return False
    if p[_A_SWITCHES + 1] == 0.0:
        return True
    rate = np.empty(3)
    _gyro_rates_into(gyro_codes, p, rate)
    return abs(1.0 - (p[_A_K_ALPHA + 1] * rate[1]) * (p[_A_K_ALPHA + 2] * rate[2])) >= 1e-9


@_jit
def _gyro_rates_into(gyro_codes: FloatArray, p: FloatArray, rate: FloatArray) -> None:
    """I2 (``estimation.ins._gyro_rates``)."""
    for i in range(3):
        offset = gyro_codes[i] - p[_A_GYRO_ZERO + i]
        rate[i] = offset * (p[_A_GAIN_POS + i] if offset >= 0.0 else p[_A_GAIN_NEG + i])


@_jit
def attitude_step(
    gyro_codes: FloatArray,
    accel_codes: FloatArray,
    dt: float,
    p: FloatArray,
    sections: FloatArray,
    rotation: FloatArray,
    q_bar: FloatArray,
    online_bias: FloatArray,
    static_bias: FloatArray,
    z1: FloatArray,
    z2: FloatArray,
    out_rotation: FloatArray,
    omega: FloatArray,
    q: FloatArray,
    bias: FloatArray,
    saturated: NDArray[np.bool_],
) -> int:
    """One ``AttitudeEstimator.update`` without a heading, on the estimator's public state
    (``AttitudeEstimator.state``: R_n, q̄, b̂, the I3 bias and the I1 filter's delays ``z1``,
    ``z2``), advanced in place; writes the estimate (R_n again, ω, q, the total bias, the
    range flags) into ``out_rotation``, ``omega``, ``q``, ``bias``, ``saturated``.

    Returns 0, or 1 (nothing changed) when a code is not finite or I4 is singular (the
    caller runs the readable estimator, which raises).
    """
    if not _attitude_valid(gyro_codes, accel_codes, p):
        return 1
    rate = np.empty(3)
    _gyro_rates_into(gyro_codes, p, rate)  # I2
    for i in range(3):  # I3 and the range check
        if p[_A_SWITCHES] != 0.0:
            rate[i] = rate[i] - static_bias[i]
        c = gyro_codes[i]
        saturated[i] = c <= 0.0 or c >= p[_A_FULL_SCALE] or abs(rate[i]) > p[_A_OMEGA_MAX + i]
    if p[_A_SWITCHES + 1] != 0.0:  # I4 (estimation.ins._correct_cross_axis)
        m_x, m_y, m_z = rate[0], rate[1], rate[2]
        k_x, k_y, k_z = p[_A_K_ALPHA], p[_A_K_ALPHA + 1], p[_A_K_ALPHA + 2]
        alpha_x, alpha_y, alpha_z = k_x * m_x, k_y * m_y, k_z * m_z
        denominator = 1.0 - alpha_y * alpha_z
        omega_z = m_z * (1.0 + k_z * m_y) / denominator
        rate[0], rate[1], rate[2] = m_x + alpha_x * omega_z, m_y + alpha_y * omega_z, omega_z
    for i in range(3):  # I1 and its filter
        q[i] = (accel_codes[i] - p[_A_ACCEL_ZERO + i]) * p[_A_ACCEL_GAIN + i]
    _biquad(sections, z1, z2, q)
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
    if p[_A_SWITCHES + 2] != 0.0:  # I8 (_correct_vertical)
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
            if p[_A_BIAS_GAIN] > 0.0:  # b̂ <- clip(b̂ - k_b dt R_nᵀ e, ±limit)
                error_world = np.empty(3)
                error_world[0], error_world[1], error_world[2] = implied_y, -implied_x, 0.0
                error_body = np.empty(3)
                matvec_t(vertical, error_world, error_body)
                step = p[_A_BIAS_GAIN] * dt
                limit = p[_A_BIAS_LIMIT]
                for i in range(3):
                    online_bias[i] = min(max(online_bias[i] - step * error_body[i], -limit), limit)
    # _renormalise: 0.5 R (3 I - RᵀR)
    gram = np.empty((3, 3))
    gram33(turned, gram)
    half = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            half[i, j] = 0.5 * turned[i, j]
            gram[i, j] = (3.0 if i == j else 0.0) - gram[i, j]
    matmul33(half, gram, rotation)
    out_rotation[:, :] = rotation
    for i in range(3):
        bias[i] = static_bias[i] + online_bias[i]
    return 0


# ---------------------------------------------------------------------------------------------
# one foot sensor's processing (estimation.fts.FootSensorProcessor.update_unchecked, F1-F3, F5)
# ---------------------------------------------------------------------------------------------

# layout of a foot's parameter vector (envs.sensing packs it from the processor's calibration)
_F_ZERO, _F_GAIN, _F_MATRIX, _F_FULL_SCALE, _F_STUCK = 0, 8, 16, 64, 65
FTS_PARAMETERS = 66


@_jit
def fts_step(
    raw: FloatArray,
    p: FloatArray,
    sections: FloatArray,
    z1: FloatArray,
    z2: FloatArray,
    last_codes: FloatArray,
    unchanged: NDArray[np.int64],
    wrench: FloatArray,
    beam_forces: FloatArray,
    saturated: NDArray[np.bool_],
    stuck: NDArray[np.bool_],
) -> None:
    """One ``FootSensorProcessor.update_unchecked`` of 8 finite codes on the processor's
    public state (``FootSensorProcessor.state``: the F1 delays, the stuck detection's last
    codes and counts), advanced in place; writes the F3 wrench, the F2 beam forces and the
    F5 and stuck flags."""
    full_scale = p[_F_FULL_SCALE]
    offsets = np.empty(8)
    for i in range(8):
        c = raw[i]
        saturated[i] = c <= 0.0 or c >= full_scale
        offsets[i] = c - p[_F_ZERO + i]
    stuck_ticks = p[_F_STUCK]
    for i in range(8):
        if stuck_ticks == 0.0:
            stuck[i] = False
            continue
        # NaN (no last tick) never equals a code: the count restarts, as the readable one
        unchanged[i] = unchanged[i] + 1 if raw[i] == last_codes[i] else 0
        last_codes[i] = raw[i]
        stuck[i] = unchanged[i] >= stuck_ticks
    _biquad(sections, z1, z2, offsets)
    matvec(p[_F_MATRIX : _F_MATRIX + 48].reshape(6, 8), offsets, wrench)
    for i in range(8):
        beam_forces[i] = p[_F_GAIN + i] * offsets[i]


# ---------------------------------------------------------------------------------------------
# the whole estimation stage (envs.sensing.Sensing.estimate): attitude, both feet, frames
# ---------------------------------------------------------------------------------------------

# layout of the frame constants (envs.sensing packs them): the leg geometry, the IMU in the
# torso, each foot sensor's offset from its sole centre
_E_GEOMETRY, _E_IMU, _E_OFFSET = 0, GEOMETRY_SIZE, GEOMETRY_SIZE + 3
FRAME_PARAMETERS = GEOMETRY_SIZE + 9
# layout of the estimate buffer (floats): R_n, ω, q, bias; per foot wrench and beam forces;
# sole positions, rotations, wrenches in the world
E_ROTATION, E_OMEGA, E_Q, E_BIAS = 0, 9, 12, 15
E_WRENCH, E_BEAMS = 18, 24  # + 14 j
E_SOLE_POS, E_SOLE_ROT, E_WORLD = 46, 52, 70
ESTIMATE_SIZE = 82
# the flags buffer (bools): rate saturated; per foot saturated channels, then stuck ones
B_RATE, B_SATURATED, B_STUCK = 0, 3, 19  # saturated and stuck: + 8 j
FLAGS_SIZE = 35


@_jit
def estimate_tick(
    gyro_codes: FloatArray,
    accel_codes: FloatArray,
    fts_codes: FloatArray,
    joint_targets: FloatArray,
    dt: float,
    attitude_p: FloatArray,
    accel_sections: FloatArray,
    attitude_state: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray],
    fts_p: FloatArray,
    fts_sections: FloatArray,
    left_state: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64]],
    right_state: tuple[FloatArray, FloatArray, FloatArray, NDArray[np.int64]],
    frame_p: FloatArray,
    out: FloatArray,
    flags: NDArray[np.bool_],
) -> int:
    """``Sensing.estimate``: :func:`attitude_step`, :func:`fts_step` of each foot, then
    :func:`frame_changes`, on the estimators' public states (advanced in place), into the
    ``out`` (``ESTIMATE_SIZE``) and ``flags`` (``FLAGS_SIZE``) buffers.

    ``attitude_state`` is (R_n, q̄, b̂, I3 bias, z1, z2) and each foot's state (z1, z2, last
    codes, unchanged counts). Returns 0, or 1 (nothing changed) when an input is not finite
    or I4 is singular: the caller runs the readable stage, which raises its error.
    """
    if not (
        _attitude_valid(gyro_codes, accel_codes, attitude_p)
        and _finite(fts_codes)
        and _finite(joint_targets)
    ):
        return 1
    rotation, q_bar, online_bias, static_bias, z1, z2 = attitude_state
    attitude_step(
        gyro_codes, accel_codes, dt, attitude_p, accel_sections, rotation, q_bar, online_bias,
        static_bias, z1, z2, out[E_ROTATION : E_ROTATION + 9].reshape(3, 3),
        out[E_OMEGA : E_OMEGA + 3], out[E_Q : E_Q + 3], out[E_BIAS : E_BIAS + 3],
        flags[B_RATE : B_RATE + 3],
    )  # fmt: skip
    for j in range(2):
        state = left_state if j == 0 else right_state
        w, s, k = E_WRENCH + 14 * j, B_SATURATED + 8 * j, B_STUCK + 8 * j
        fts_step(
            fts_codes[j], fts_p[j], fts_sections, state[0], state[1], state[2], state[3],
            out[w : w + 6], out[w + 6 : w + 14], flags[s : s + 8], flags[k : k + 8],
        )  # fmt: skip
    frame_changes(
        out[E_ROTATION : E_ROTATION + 9].reshape(3, 3), frame_p[_E_IMU : _E_IMU + 3],
        joint_targets, frame_p[_E_GEOMETRY : _E_GEOMETRY + GEOMETRY_SIZE],
        frame_p[_E_OFFSET : _E_OFFSET + 6].reshape(2, 3), out[E_WRENCH : E_WRENCH + 6],
        out[E_WRENCH + 14 : E_WRENCH + 20], out[E_SOLE_POS : E_SOLE_POS + 6].reshape(2, 3),
        out[E_SOLE_ROT : E_SOLE_ROT + 18].reshape(2, 3, 3),
        out[E_WORLD : E_WORLD + 12].reshape(2, 6),
    )  # fmt: skip
    return 0


# ---------------------------------------------------------------------------------------------
# the paper's correction (envs.correction_stage.CorrectionStage._paper): the lmn corrector D1-D9
# with its time law (correction.lmn, correction.time_law) and the attitude stabiliser S1-S2
# (correction.attitude), their float paths compiled
# ---------------------------------------------------------------------------------------------

# layout of the parameter vector (envs.correction_stage packs it from the correctors' public
# settings): the lmn corrector, its time law and C⁻¹; the stabiliser and its C⁻¹
_C_K_MAX = 0  # k_o,max, k_n,max
_C_SWITCHES = 2  # D4, D6, D7, D8
_C_GAIN, _C_LEAK, _C_RELEASE, _C_RESET = 6, 7, 8, 9  # the time law; reset: 1 "reset", 0 "decay"
_C_LIMIT, _C_RATE = 10, 12  # (m, rad) and (m/s, rad/s)
_C_DIAGONAL, _C_COMPLIANCE = 14, 15  # 1 when C⁻¹ is diagonal; C⁻¹ row-major (36)
_C_S_ENABLED, _C_S_KP, _C_S_KD, _C_S_MAX_MOMENT, _C_S_MAX_ROTATION, _C_S_MAX_RATE = range(51, 57)
_C_S_DIAGONAL, _C_S_COMPLIANCE = 57, 58
_C_TWO = 94  # 2.0: the exponent of ``m ** 2``, read from memory (see _stabiliser)
CORRECTION_PARAMETERS = 95
_MIN_POLE_DISTANCE_M = 1e-6  # correction.lmn.MIN_POLE_DISTANCE_M
_MIN_HORIZONTAL_L = 1e-6  # correction.lmn.MIN_HORIZONTAL_L


@_jit
def _yield_into(dw: FloatArray, r: FloatArray, p: FloatArray, base: int, out: FloatArray) -> None:
    """``correction.lmn._yield``: ``blockdiag(R) C⁻¹ blockdiag(Rᵀ) ΔF`` (R flat, row-major),
    C⁻¹ at ``p[base + 1:]`` (diagonal flag at ``p[base]``) as ``_Compliance.times``."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        r[7],
        r[8],
    )
    fx, fy, fz, mx, my, mz = dw[0], dw[1], dw[2], dw[3], dw[4], dw[5]
    u = np.empty(6)
    u[0] = r00 * fx + r10 * fy + r20 * fz
    u[1] = r01 * fx + r11 * fy + r21 * fz
    u[2] = r02 * fx + r12 * fy + r22 * fz
    u[3] = r00 * mx + r10 * my + r20 * mz
    u[4] = r01 * mx + r11 * my + r21 * mz
    u[5] = r02 * mx + r12 * my + r22 * mz
    s = np.empty(6)
    for i in range(6):
        if p[base] != 0.0:
            s[i] = p[base + 1 + 7 * i] * u[i]
        else:  # sum(c * x for ...): 0 + the terms in order (CPython 3.11's float sum)
            total = 0.0
            for k in range(6):
                total += p[base + 1 + 6 * i + k] * u[k]
            s[i] = total
    a, b, c, d, e, f = s[0], s[1], s[2], s[3], s[4], s[5]
    out[0] = r00 * a + r01 * b + r02 * c
    out[1] = r10 * a + r11 * b + r12 * c
    out[2] = r20 * a + r21 * b + r22 * c
    out[3] = r00 * d + r01 * e + r02 * f
    out[4] = r10 * d + r11 * e + r12 * f
    out[5] = r20 * d + r21 * e + r22 * f


@_jit
def _advance(state: FloatArray, goal: FloatArray, active: bool, dt: float, p: FloatArray) -> None:
    """``correction.time_law.CorrectionIntegrator._advance``: S (6,) advanced in place."""
    if not active and p[_C_RESET] != 0.0:
        state[:] = 0.0
        return
    decay = math.exp(-dt / p[_C_LEAK])
    drive = p[_C_GAIN] * p[_C_LEAK] * (1.0 - decay)
    release = math.exp(-dt / p[_C_RELEASE])
    for i in range(6):
        x = state[i]
        u = decay * x + drive * goal[i] if active else release * x
        max_step = p[_C_RATE + i // 3] * dt
        limit = p[_C_LIMIT + i // 3]
        step = min(max(u - x, -max_step), max_step)
        state[i] = min(max(x + step, -limit), limit)


@_jit
def _lmn_targets(
    o: int,
    sole_pos: FloatArray,
    wrench_world: FloatArray,
    sole_rot: FloatArray,
    forces: FloatArray,
    p: FloatArray,
    targets: FloatArray,
) -> bool:
    """D1-D9 of ``LmnCorrector.update_unchecked`` for old foot ``o`` into ``targets`` (2, 6)
    [left, right]; False (nothing written) where D1 or D2 raise in the readable form."""
    n = 1 - o
    dx = sole_pos[n, 0] - sole_pos[o, 0]
    dy = sole_pos[n, 1] - sole_pos[o, 1]
    dz = sole_pos[n, 2] - sole_pos[o, 2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not distance >= _MIN_POLE_DISTANCE_M:
        return False
    lx, ly, lz = dx / distance, dy / distance, dz / distance
    horizontal = _hypot_311(lx, ly)
    if not horizontal >= _MIN_HORIZONTAL_L:
        return False
    mx, my, mz = -ly / horizontal + 0.0, lx / horizontal + 0.0, 0.0
    nx, ny, nz = ly * 0.0 - lz * my, lz * mx - lx * 0.0, lx * my - ly * mx
    fo, fn = forces[o], forces[n]  # D2 (loading_coefficients)
    if not (math.isfinite(fo) and fo >= 0.0 and math.isfinite(fn) and fn >= 0.0):
        return False
    total = fo + fn
    if total <= 0.0:
        return False
    k = np.empty(2)
    k[0], k[1] = fo / total, fn / total  # k_o, k_n
    lmn = np.empty((2, 6))
    for j in range(2):  # D3: the old foot's, then the new foot's wrench in lmn
        w = wrench_world[o if j == 0 else n]
        fx, fy, fz, tx, ty, tz = w[0], w[1], w[2], w[3], w[4], w[5]
        lmn[j, 0] = lx * fx + ly * fy + lz * fz
        lmn[j, 1] = mx * fx + my * fy + mz * fz
        lmn[j, 2] = nx * fx + ny * fy + nz * fz
        lmn[j, 3] = lx * tx + ly * ty + lz * tz
        lmn[j, 4] = mx * tx + my * ty + mz * tz
        lmn[j, 5] = nx * tx + ny * ty + nz * tz
    ko, kn = k[0], k[1]
    ko_max, kn_max = p[_C_K_MAX], p[_C_K_MAX + 1]
    wo, wn = lmn[0], lmn[1]
    dw = np.zeros((2, 6))  # _compensate: D4-D8
    if p[_C_SWITCHES] != 0.0:
        delta_f_l = wn[0] - wo[0]
        dw[0, 0] = -kn * delta_f_l
        dw[1, 0] = ko * delta_f_l
    if p[_C_SWITCHES + 1] != 0.0:
        delta_m_l = (wo[3] + wn[3]) * ko - wo[3]
        dw[0, 3] = -kn * delta_m_l
        dw[1, 3] = ko * delta_m_l
    if p[_C_SWITCHES + 2] != 0.0:
        keep_old = wo[4] > 0.0 and ko > ko_max
        keep_new = wn[4] < 0.0 and kn > kn_max
        dw[0, 4] = 0.0 if keep_old else wo[4]
        dw[1, 4] = 0.0 if keep_new else wn[4]
    if p[_C_SWITCHES + 3] != 0.0:
        dw[0, 5] = 0.0 if ko > ko_max else wo[5]
        dw[1, 5] = 0.0 if kn > kn_max else wn[5]
    world = np.empty(6)
    for j in range(2):  # _from_lmn, then D9's _yield with that foot's rotation
        a, b, c, d, e, f = dw[j, 0], dw[j, 1], dw[j, 2], dw[j, 3], dw[j, 4], dw[j, 5]
        world[0] = lx * a + mx * b + nx * c
        world[1] = ly * a + my * b + ny * c
        world[2] = lz * a + mz * b + nz * c
        world[3] = lx * d + mx * e + nx * f
        world[4] = ly * d + my * e + ny * f
        world[5] = lz * d + mz * e + nz * f
        side = o if j == 0 else n
        _yield_into(world, sole_rot[side].ravel(), p, _C_DIAGONAL, targets[side])
    return True


@_jit
def moment_norm(m: FloatArray, two: float) -> float:
    """``math.sqrt(m[0] ** 2 + m[1] ** 2 + m[2] ** 2)`` as CPython computes it, ``two`` = 2.0.

    ``x ** 2`` of a float is C's ``pow(|x|, 2.0)`` in CPython, which rounds unlike ``x * x``
    now and then (about once in a thousand); this is the same call, with its exponent passed
    in so that LLVM cannot turn it into ``x * x``.
    """
    return math.sqrt(math.pow(abs(m[0]), two) + math.pow(abs(m[1]), two) + math.pow(abs(m[2]), two))


@_jit
def _stabiliser(
    r_n: FloatArray,
    r_p: FloatArray,
    omega: FloatArray,
    has_omega: bool,
    k_left: float,
    k_right: float,
    dt: float,
    sole_rot: FloatArray,
    p: FloatArray,
    previous_error: FloatArray,
    previous: FloatArray,
    last_moment: FloatArray,
    out: FloatArray,
) -> None:
    """``AttitudeStabiliser.update_unchecked`` on its public state (advanced in place) into
    ``out`` (2, 6) [left, right]."""
    n, q = r_n.ravel(), r_p.ravel()
    ex, ey, ez = n[2], n[5], n[8]  # _tilt: planned up x estimated up
    px, py, pz = q[2], q[5], q[8]
    ax, ay, az = py * ez - pz * ey, pz * ex - px * ez, px * ey - py * ex
    sine = math.sqrt(ax * ax + ay * ay + az * az)
    error = np.zeros(3)
    if sine > 1e-12:
        scale = math.atan2(sine, px * ex + py * ey + pz * ez) / sine
        error[0], error[1] = ax * scale, ay * scale
    rate = np.zeros(3)
    if has_omega:
        wx, wy, wz = omega[0], omega[1], omega[2]
        rate[0] = n[0] * wx + n[1] * wy + n[2] * wz
        rate[1] = n[3] * wx + n[4] * wy + n[5] * wz
    elif not math.isnan(previous_error[0]):
        for i in range(3):
            rate[i] = (error[i] - previous_error[i]) / dt
    previous_error[:] = error
    kp, kd = p[_C_S_KP], p[_C_S_KD]
    moment = np.empty(3)
    for i in range(3):
        moment[i] = -(kp * error[i] + kd * rate[i])
    norm = moment_norm(moment, p[_C_TWO])
    if norm > p[_C_S_MAX_MOMENT]:
        scale = p[_C_S_MAX_MOMENT] / norm
        for i in range(3):
            moment[i] = moment[i] * scale
    last_moment[:] = moment
    max_step, max_rotation = p[_C_S_MAX_RATE] * dt, p[_C_S_MAX_ROTATION]
    excess = np.zeros(6)
    target = np.empty(6)
    for j in range(2):
        share = k_left if j == 0 else k_right
        for i in range(3):
            excess[3 + i] = -share * moment[i]
        _yield_into(excess, sole_rot[j].ravel(), p, _C_S_DIAGONAL, target)
        for i in range(6):
            out[j, i] = 0.0
        for i in range(3, 5):
            goal = min(max(target[i], -max_rotation), max_rotation)
            out[j, i] = previous[j, i] + min(max(goal - previous[j, i], -max_step), max_step)
        previous[j, :] = out[j]


@_jit
def paper_correction(
    old: int,
    sole_pos: FloatArray,
    wrench_world: FloatArray,
    sole_rot: FloatArray,
    r_n: FloatArray,
    r_p: FloatArray,
    omega: FloatArray,
    has_omega: bool,
    forces: FloatArray,
    flags: tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]],
    dt: float,
    p: FloatArray,
    left: FloatArray,
    right: FloatArray,
    previous_error: FloatArray,
    previous: FloatArray,
    last_moment: FloatArray,
    out: FloatArray,
) -> int:
    """``CorrectionStage._paper``: the lmn corrector (old foot ``old``, -1 outside double
    support; ``flags``: each foot's saturated and stuck channels, left then right: a flagged
    channel suspends D1-D9, F5) and, when enabled, the attitude
    stabiliser, on the correctors' public states (``LmnCorrector.state``'s ``left`` and
    ``right``, the ``StabiliserState`` arrays), advanced in place; ΔS (2, 6) into ``out``.

    Returns 0, or 1 (nothing changed) where D1 or D2 raise in the readable form (the caller
    runs it).
    """
    targets = np.zeros((2, 6))
    healthy = True
    for channels in flags:
        for flagged in channels:
            if flagged:
                healthy = False
    active = old >= 0 and healthy
    if active and not _lmn_targets(old, sole_pos, wrench_world, sole_rot, forces, p, targets):
        return 1
    _advance(left, targets[0], active, dt, p)
    _advance(right, targets[1], active, dt, p)
    if p[_C_S_ENABLED] == 0.0:
        out[0, :] = left
        out[1, :] = right
        return 0
    f_left, f_right = forces[0], forces[1]  # planned_loading
    total = f_left + f_right
    k_left, k_right = (0.0, 0.0) if total <= 0.0 else (f_left / total, f_right / total)
    _stabiliser(
        r_n, r_p, omega, has_omega, k_left, k_right, dt, sole_rot, p, previous_error, previous,
        last_moment, out,
    )  # fmt: skip
    for i in range(6):
        out[0, i] = left[i] + out[0, i]
        out[1, i] = right[i] + out[1, i]
    return 0


# ---------------------------------------------------------------------------------------------
# the physics stage's servo targets and truth record (envs.physics.PhysicsStage)
# ---------------------------------------------------------------------------------------------


@_jit
def servo_targets(
    q: FloatArray,
    torque: FloatArray,
    kp: FloatArray,
    lead: FloatArray,
    previous: FloatArray,
    feedforward: bool,
    dt: float,
    ctrl: FloatArray,
    actuators: NDArray[np.int64],
) -> None:
    """``PhysicsStage.actuate(q, torque)`` after its first call: ``ctrl[actuators] = q + (kv/kp)
    (q - q_previous) / dt + torque / kp`` (the lead only with ``feedforward``), ``previous``
    (the last targets, flat) set to ``q``; numpy's elementwise order."""
    flat, force = q.ravel(), torque.ravel()
    for i in range(flat.size):
        x = flat[i]
        target = x + lead[i] * (x - previous[i]) / dt if feedforward else x
        ctrl[actuators[i]] = target + force[i] / kp[i]
        previous[i] = x


# layout of the truth buffer (TruthRecord's arrays)
T_TORSO_POS, T_TORSO_ROT, T_TORSO_VEL, T_COM, T_FOOT_POS, T_FOOT_ROT, T_FTS = (
    0,
    3,
    12,
    15,
    18,
    24,
    42,
)
TRUTH_SIZE = 54


@_jit
def truth_gather(
    xpos: FloatArray,
    xmat: FloatArray,
    qvel: FloatArray,
    subtree_com: FloatArray,
    site_xpos: FloatArray,
    site_xmat: FloatArray,
    sensor_mean: FloatArray,
    torso: int,
    root_qvel: int,
    sites: NDArray[np.int64],
    fts_index: NDArray[np.int64],
    out: FloatArray,
) -> None:
    """The arrays of ``PhysicsStage.truth``'s record, copied from MjData into ``out``
    (``TRUTH_SIZE``): torso pose and velocity, CoM, sole poses, the ideal FTS wrenches
    (``-sensor_mean[fts_index]``)."""
    for i in range(3):
        out[T_TORSO_POS + i] = xpos[torso, i]
        out[T_TORSO_VEL + i] = qvel[root_qvel + i]
        out[T_COM + i] = subtree_com[torso, i]
    for i in range(9):
        out[T_TORSO_ROT + i] = xmat[torso, i]
    for j in range(2):
        for i in range(3):
            out[T_FOOT_POS + 3 * j + i] = site_xpos[sites[j], i]
        for i in range(9):
            out[T_FOOT_ROT + 9 * j + i] = site_xmat[sites[j], i]
        for i in range(6):
            out[T_FTS + 6 * j + i] = -sensor_mean[fts_index[j, i]]


# ---------------------------------------------------------------------------------------------
# the true contact wrenches (envs.robot.contact_wrenches, about the sensor centres, in the
# sensor frames: what envs.truth.ContactWrenches solves)
# ---------------------------------------------------------------------------------------------

_CONE_PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)


@_jit
def _pairwise_sum(values: FloatArray, start: int, count: int) -> float:
    """numpy's ``pairwise_sum`` of ``values[start:start + count]``, ``count`` ≤ 128 (longer
    sums recurse in numpy; a contact has at most 10 edges).

    ``x.sum(axis=1)`` of a C-contiguous ``x`` adds each row with it, onto the result's zero:
    below 8 terms a plain loop from 0, else eight running sums added pairwise, then the rest.
    """
    if count < 8:
        total = 0.0
        for i in range(count):
            total += values[start + i]
        return total
    r = np.empty(8)
    for k in range(8):
        r[k] = values[start + k]
    i = 8
    while i < count - count % 8:
        for k in range(8):
            r[k] += values[start + i + k]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < count:
        total += values[start + i]
        i += 1
    return total


@_jit
def contact_wrenches(
    geom: NDArray[np.int32],
    efc_address: NDArray[np.int32],
    dim: NDArray[np.int32],
    frame: FloatArray,
    pos: FloatArray,
    friction: FloatArray,
    efc_force: FloatArray,
    cone: int,
    foot_of_geom: NDArray[np.int64],
    site_xpos: FloatArray,
    site_xmat: FloatArray,
    sites: NDArray[np.int64],
    out: FloatArray,
) -> int:
    """``envs.robot.contact_wrenches(model, data, ids)`` (about the sensor centres ``sites``, in
    the sensor frames) into ``out`` (2, 6), from ``data.contact``'s arrays (``geom``, ...,
    ``friction``), ``data.efc_force`` and ``model.opt.cone``.

    The readable form's steps on the same layouts: its ``einsum`` sums from 0 in index order,
    ``sign @ forces`` and ``sign @ torsions`` are numpy's ``gemm`` on the (contacts, 2, 3)
    world array (``ldb`` 6), or its plain loop from 0 for one contact; ``Rᵀ @ v`` is
    ``gemv``. Returns 0, or 1 (nothing written) where the readable form raises: a foot
    contact's rows past ``efc_force``, or a ``dim`` outside 1-6.
    """
    out[:, :] = 0.0
    rows = np.empty(geom.shape[0], dtype=np.int64)
    n = 0
    for c in range(geom.shape[0]):
        if max(foot_of_geom[geom[c, 0]], foot_of_geom[geom[c, 1]]) >= 0:
            rows[n] = c
            n += 1
    if n == 0:
        return 0
    pyramidal = cone == _CONE_PYRAMIDAL
    for k in range(n):  # the readable form raises on rows past the solver's: no reads there
        c = rows[k]
        address, d = efc_address[c], dim[c]
        width = 2 * (d - 1) if pyramidal and d > 1 else d
        if address >= 0 and (d < 1 or d > 6 or address + width > efc_force.size):
            return 1
    sign = np.empty((2, n))
    local = np.zeros((n, 6))
    for k in range(n):
        c = rows[k]
        first, second = foot_of_geom[geom[c, 0]], foot_of_geom[geom[c, 1]]
        for j in range(2):  # where the foot is geom1, geom1's force on geom2 is flipped
            sign[j, k] = -1.0 if first == j else (1.0 if second == j else 0.0)
        address, d = efc_address[c], dim[c]
        if address < 0:  # excluded: no force
            continue
        if not pyramidal:
            for i in range(d):
                local[k, i] = efc_force[address + i]
        elif d == 1:
            local[k, 0] = efc_force[address]
        else:
            local[k, 0] = 0.0 + _pairwise_sum(efc_force, address, 2 * (d - 1))
            for i in range(d - 1):
                edges = efc_force[address + 2 * i] - efc_force[address + 2 * i + 1]
                local[k, 1 + i] = edges * friction[c, i]
    world = np.empty((n, 2, 3))  # the readable form's einsum output, C order
    for k in range(n):
        c = rows[k]
        for part in range(2):
            for j in range(3):
                total = 0.0
                for i in range(3):
                    total += local[k, 3 * part + i] * frame[c, 3 * i + j]
                world[k, part, j] = total
        px, py, pz = pos[c, 0], pos[c, 1], pos[c, 2]
        fx, fy, fz = world[k, 0, 0], world[k, 0, 1], world[k, 0, 2]
        world[k, 1, 0] = world[k, 1, 0] + (py * fz - pz * fy)
        world[k, 1, 1] = world[k, 1, 1] + (pz * fx - px * fz)
        world[k, 1, 2] = world[k, 1, 2] + (px * fy - py * fx)
    sums = np.empty((2, 2, 3))  # [force, moment] of [left, right]
    for part in range(2):
        if n == 1:  # numpy's matmul loop: a contraction over one contact is no BLAS call
            for j in range(2):
                for i in range(3):
                    sums[part, j, i] = 0.0 + sign[j, 0] * world[0, part, i]
        else:
            _dgemm(
                _ROW_MAJOR, _NO_TRANS, _NO_TRANS, 2, 3, n, 1.0, sign.ctypes.data, n,
                world[0, part].ctypes.data, 6, 0.0, sums[part].ctypes.data, 3,
            )  # fmt: skip
    vector = np.empty(3)
    for j in range(2):
        s = sites[j]
        cx, cy, cz = site_xpos[s, 0], site_xpos[s, 1], site_xpos[s, 2]
        sx, sy, sz = sums[0, j, 0], sums[0, j, 1], sums[0, j, 2]
        rot = site_xmat[s].reshape(3, 3)
        matvec_t(rot, sums[0, j], out[j, 0:3])
        vector[0] = sums[1, j, 0] - (cy * sz - cz * sy)
        vector[1] = sums[1, j, 1] - (cz * sx - cx * sz)
        vector[2] = sums[1, j, 2] - (cx * sy - cy * sx)
        matvec_t(rot, vector, out[j, 3:6])
    return 0
