"""The true contact wrenches (``envs.robot.contact_wrenches`` about the sensor centres, in the
sensor frames: what ``envs.truth.ContactWrenches`` solves), compiled; its other points and
frames have the readable form only.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.kernels.native import NO_TRANS, ROW_MAJOR, dgemm, matvec_t
from envs.kernels.runtime import jit

FloatArray = NDArray[np.float64]

_CONE_PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)


@jit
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


@jit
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
            dgemm(
                ROW_MAJOR, NO_TRANS, NO_TRANS, 2, 3, n, 1.0, sign.ctypes.data, n,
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
