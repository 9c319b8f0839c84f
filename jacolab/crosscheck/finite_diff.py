"""Central finite differences of PyBullet forward kinematics: the Jacobian no library computed.

Column ``i`` of the 6 x n Jacobian at the tool link frame origin, world-aligned axes::

    J_v[:, i] = (p(q + h e_i) - p(q - h e_i)) / 2h
    J_w[:, i] = log(R(q + h e_i) R(q - h e_i)^T) / 2h     (log: SO(3) -> axis * angle)

PyBullet returns poses in float32 (``EPS32 = 2^-23``), so the step is a trade between rounding
(``eps32 |p| / h``) and truncation (``r h^2 / 6``); :mod:`jacolab.crosscheck.cross_check` states the
resulting tolerances. ``FD_STEP_RAD = 1e-2`` balances them for metre-sized arms.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.so3 import so3_log
from jacolab.robot.kinematic import KinematicArm

FloatArray = NDArray[np.float64]

FD_STEP_RAD = 1e-2
EPS32 = 2.0**-23


def fd_jacobian(arm: KinematicArm, q_rad: FloatArray, h: float = FD_STEP_RAD) -> FloatArray:
    """Central finite differences of the tool pose (module docstring); leaves ``arm`` at ``q``."""
    q = np.asarray(q_rad, dtype=np.float64)
    jac = np.empty((6, q.shape[0]))
    for i in range(q.shape[0]):
        step = np.zeros_like(q)
        step[i] = h
        arm.set_q(q + step)
        p_plus, r_plus = arm.tool_pose()
        arm.set_q(q - step)
        p_minus, r_minus = arm.tool_pose()
        jac[:3, i] = (p_plus - p_minus) / (2.0 * h)
        jac[3:, i] = so3_log(r_plus @ r_minus.T) / (2.0 * h)
    arm.set_q(q)
    return jac
