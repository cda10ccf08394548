"""The CoM as the controller estimates it: from R_n and the leg kinematics, never truth.

The capture-point stepper (``correction/capture_point.py``) needs the CoM relative to the
stance sole. The controller knows the CoM in the torso frame at the pose it commands (the
whole-body mapping puts the model's CoM at the planned CoM: ``envs/whole_body.py``), and the
sensing stage gives each sole centre relative to the IMU in world axes (R_n times the leg
forward kinematics at the commanded joints, ``envs/sensing.py``). So

    r_j = R_n (c_torso − imu_torso) − s_j,

the vector from sole ``j`` to the CoM, world-aligned. A robot rolling over a sole edge
turns R_n, and with it r_j: a 5° roll of the 0.7 m pendulum moves the CoM 6 cm over the
foot, which is what the stepper has to see. What it cannot see is a sole that slides or
tilts on its ground without turning the torso (the feet are taken to be where the legs put
them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from envs.sensing import Estimates

FloatArray = NDArray[np.float64]


def com_in_torso(com: FloatArray, torso_pos: FloatArray, torso_rot: FloatArray) -> FloatArray:
    """The CoM (3,) in the torso frame, from the commanded CoM and torso pose (world)."""
    return np.asarray(torso_rot).T @ (np.asarray(com) - np.asarray(torso_pos))


def com_from_soles(
    estimates: Estimates, com_torso: FloatArray, imu_in_torso: FloatArray
) -> FloatArray:
    """(2, 3) the vectors from each sole centre [left, right] to the CoM, world-aligned
    (module docstring)."""
    rotation = estimates.attitude.rotation
    return (rotation @ (com_torso - imu_in_torso))[None, :] - estimates.sole_pos
