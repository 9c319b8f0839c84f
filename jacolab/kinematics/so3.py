"""SO(3) helpers: the log map of a rotation matrix (axis * angle)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def so3_log(rot: FloatArray) -> FloatArray:
    """Axis * angle (rad) of a rotation matrix with angle < pi.

    ``vee = (R - R^T)^vee / 2 = sin(angle) * axis`` and ``angle = atan2(|vee|, (tr R - 1) / 2)``,
    which stays accurate at small angles, where ``acos`` of a cosine near 1 would not.
    """
    vee = 0.5 * np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    s = float(np.linalg.norm(vee))
    angle = math.atan2(s, (float(np.trace(rot)) - 1.0) / 2.0)
    return vee if s < 1e-12 else vee * (angle / s)
