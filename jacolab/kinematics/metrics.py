"""Singular-value diagnostics of one Jacobian: pure numpy, no simulator.

For a task Jacobian ``J`` (m x n, rows in task units, columns in rad/s of the arm joints) with the
thin SVD ``J = U diag(sigma) V^T`` and ``sigma_1 >= ... >= sigma_k`` (``k = min(m, n)``):

* ``sigma_min = sigma_k``, ``sigma_max = sigma_1`` (task units per rad/s);
* manipulability ``w = sqrt(det(J J^T)) = prod(sigma_i)`` (computed as the product of the singular
  values, which is exact for ``m <= n`` and never takes the square root of a rounded negative);
* condition number ``kappa = sigma_max / sigma_min``; ``None`` when ``sigma_min`` is zero to working
  precision, i.e. when the numerical rank is below ``k``;
* numerical rank: the number of ``sigma_i > rank_rtol * sigma_max``;
* ``u_min = U[:, k-1]``, the least-responsive task direction, and ``v_min = V[:, k-1]``, the joint
  direction that produces it (``J v_min = sigma_min u_min``); their common sign is fixed so that the
  largest-magnitude entry of ``u_min`` is positive, which makes traces reproducible;
* joint-speed demand for a task command of magnitude ``task_speed`` along ``u_min``: the
  minimum-norm solution ``q_dot = J^+ (task_speed u_min) = (task_speed / sigma_min) v_min``,
  whose norm is ``demand = task_speed / sigma_min`` (rad/s); ``None`` (unbounded) at a rank loss;
* ``saturated``: some ``|q_dot_i|`` exceeds that joint's velocity limit (always true when the
  demand is unbounded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

DEFAULT_RANK_RTOL = 1e-10
"""Relative rank tolerance: ``sigma_i`` counts toward the rank when ``> 1e-10 * sigma_max``.

PyBullet's and Pinocchio's Jacobians agree to ~1e-16 and a singular posture leaves ``sigma_min``
at 1e-17 to 1e-14 (measured on UR5 and iiwa), while the last tick before an exact singularity of a
1 kHz sweep is still above 1e-8; 1e-10 separates the two by four orders of magnitude either way.
"""


@dataclass(frozen=True)
class JacobianMetrics:
    """SVD diagnostics of one Jacobian; see the module docstring for every formula."""

    sigma: FloatArray
    sigma_min: float
    sigma_max: float
    w: float
    kappa: float | None
    rank: int
    u_min: FloatArray
    v_min: FloatArray
    demand_rad_s: float | None
    joint_speed_rad_s: FloatArray | None
    saturated: bool

    @property
    def full_rank(self) -> bool:
        """True when the numerical rank equals ``min(m, n)``."""
        return self.rank == self.sigma.shape[0]


def _fix_sign(u: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Flip ``u`` and ``v`` together so that the largest-magnitude entry of ``u`` is positive."""
    if u[np.argmax(np.abs(u))] < 0.0:
        return -u, -v
    return u, v


def jacobian_metrics(
    jacobian: FloatArray,
    *,
    task_speed: float,
    velocity_limits_rad_s: FloatArray,
    rank_rtol: float = DEFAULT_RANK_RTOL,
) -> JacobianMetrics:
    """Return the SVD diagnostics of ``jacobian`` (m x n) for a command of ``task_speed``.

    ``task_speed`` is in the units of the task rows (m/s for linear rows; for a 6 x n Jacobian the
    unit command along ``u_min`` mixes m/s and rad/s). ``velocity_limits_rad_s`` has one entry per
    column.
    """
    jac = np.asarray(jacobian, dtype=np.float64)
    if jac.ndim != 2:
        raise ValueError(f"expected a 2-D Jacobian, got shape {jac.shape}")
    u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
    k = sigma.shape[0]
    sigma_max = float(sigma[0])
    sigma_min = float(sigma[-1])
    tol = rank_rtol * sigma_max
    rank = k if sigma_min > tol else int(np.count_nonzero(sigma > tol))  # sigma is descending
    u_min, v_min = _fix_sign(u[:, k - 1].copy(), vt[k - 1, :].copy())
    if rank < k or sigma_min <= 0.0:
        kappa = None
        demand = None
        joint_speed = None
        saturated = True
    else:
        kappa = sigma_max / sigma_min
        demand = task_speed / sigma_min
        joint_speed = demand * v_min
        saturated = bool((np.abs(joint_speed) > velocity_limits_rad_s).any())
    return JacobianMetrics(
        sigma=sigma,
        sigma_min=sigma_min,
        sigma_max=sigma_max,
        w=math.prod(sigma.tolist()),
        kappa=kappa,
        rank=rank,
        u_min=u_min,
        v_min=v_min,
        demand_rad_s=demand,
        joint_speed_rad_s=joint_speed,
        saturated=saturated,
    )


def velocity_ellipse_axes(linear_jacobian: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return ``(semi_axes, directions)`` of the velocity ellipsoid ``{J q_dot : |q_dot| <= 1}``.

    ``semi_axes`` are the singular values of the 3 x n linear block (m/s per rad/s), descending;
    ``directions`` are the matching left singular vectors as columns (world axes).
    """
    u, sigma, _ = np.linalg.svd(np.asarray(linear_jacobian, dtype=np.float64), full_matrices=False)
    return sigma, u
