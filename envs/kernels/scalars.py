"""Scalar building blocks as CPython computes them: ``math.hypot``, ``x ** 2``, the SO(3) map.

The kernels compile the readable forms' Python float arithmetic; where CPython's own
algorithm is not the C library's, it is ported here: CPython 3.11's ``math.hypot``
(:func:`hypot_311`, not C's ``hypot``), ``x ** 2`` of a float (C's ``pow``, not ``x * x``:
:func:`moment_norm`). The C library's ``sin``, ``cos``, ``atan2``, ``acos``, ``exp`` and
``sqrt`` are the ones Python's ``math`` calls.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from envs.kernels.runtime import jit, numba

FloatArray = NDArray[np.float64]

_T27 = 134217729.0  # 2**27 + 1, Veltkamp's splitting constant


@jit
def hypot_311(x: float, y: float) -> float:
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
    return float(hypot_311(x, y)) if numba is not None else math.hypot(x, y)


@jit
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


@jit
def moment_norm(m: FloatArray, two: float) -> float:
    """``math.sqrt(m[0] ** 2 + m[1] ** 2 + m[2] ** 2)`` as CPython computes it, ``two`` = 2.0.

    ``x ** 2`` of a float is C's ``pow(|x|, 2.0)`` in CPython, which rounds unlike ``x * x``
    now and then (about once in a thousand); this is the same call, with its exponent passed
    in so that LLVM cannot turn it into ``x * x``.
    """
    return math.sqrt(math.pow(abs(m[0]), two) + math.pow(abs(m[1]), two) + math.pow(abs(m[2]), two))


@jit
def all_finite(values: FloatArray) -> bool:
    """Whether every value is finite (the readable forms' ``finite_array`` check)."""
    for v in values.ravel():
        if not math.isfinite(v):
            return False
    return True
