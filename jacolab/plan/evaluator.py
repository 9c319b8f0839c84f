"""The one singularity evaluator of the planner's cost, the path profile and the Gym env.

:class:`SingularityEvaluator` wraps the Pinocchio model of the arm
(:func:`jacolab.robot.engines.open_model` ``("pinocchio", ...)``: the 6 x n Jacobian at the tool
link's URDF frame origin, world-aligned axes, rows ``[v; omega]``, as every engine gives it) and
computes, for a stack of postures at once (one Pinocchio Jacobian per posture, one stacked
``np.linalg.svd(..., compute_uv=False)`` per kind):

* ``sigma_min`` (smallest singular value), ``w = prod(sigma_i)`` (manipulability) and
  ``kappa = sigma_max / sigma_min`` (NaN at a rank loss) of the **full** 6 x n and the
  **position** 3 x n Jacobian (:mod:`jacolab.kinematics.metrics` defines them);
* the singularity **penalty** the manipulability objective integrates,
  ``p(q) = w_ref / max(w_full(q), 1e-9 w_ref)``, where ``w_ref`` is the median ``w_full`` over
  1024 postures drawn uniformly inside the joint limits (seeded): dimensionless, 1 at a typical
  posture, large near a singularity, so one ``weight`` means the same on every arm.

An **edge** ``a -> b`` is the straight joint-space segment, sampled every ``step_rad`` (at least
both ends): :func:`edge_points`. Its cost under the manipulability objective is
``integral_0^L (1 + weight * p(q(s))) ds`` by the trapezoid rule over those samples, so a
singular middle is seen even when both ends are healthy.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import DEFAULT_RANK_RTOL
from jacolab.robot.engines import open_model
from jacolab.robot.pinocchio_model import PinocchioArm

FloatArray = NDArray[np.float64]

COST_STEP_RAD = 0.05
"""Joint-space spacing (rad, Euclidean) of the samples along an edge in the planner's cost."""

PROFILE_STEP_RAD = 0.01
"""Spacing (rad) of the samples of a planned path's recorded singularity profile."""

REFERENCE_SAMPLES = 1024
"""Postures (uniform in the limits, seeded) whose median full w is ``w_ref``."""

CONTINUOUS_BOUND_RAD = math.pi
"""A joint without position limits (continuous) is planned within +-pi."""


def edge_points(a: FloatArray, b: FloatArray, step_rad: float) -> tuple[FloatArray, float]:
    """Samples ``(m + 1) x n`` of the segment ``a -> b`` at most ``step_rad`` apart (both ends
    included), and its length (rad, Euclidean)."""
    length = float(np.linalg.norm(b - a))
    m = max(1, math.ceil(length / step_rad))
    t = np.linspace(0.0, 1.0, m + 1)[:, None]
    return a + t * (b - a), length


def path_points(waypoints: FloatArray, step_rad: float) -> tuple[FloatArray, FloatArray,
                                                                   NDArray[np.int64]]:
    """Samples along a polyline of ``waypoints`` (k x n): the points (each edge's samples, a
    shared waypoint once), their arc length ``s`` (rad) from the start, and the edge index of each
    point (the waypoint that ends an edge belongs to that edge; the start to edge 0)."""
    points, arc, edges = [waypoints[:1]], [np.zeros(1)], [np.zeros(1, dtype=np.int64)]
    s0 = 0.0
    for i, (a, b) in enumerate(itertools.pairwise(waypoints)):
        q, length = edge_points(a, b, step_rad)
        points.append(q[1:])
        arc.append(s0 + length * np.linspace(0.0, 1.0, q.shape[0])[1:])
        edges.append(np.full(q.shape[0] - 1, i, dtype=np.int64))
        s0 += length
    return np.vstack(points), np.concatenate(arc), np.concatenate(edges)


@dataclass(frozen=True)
class PostureMetrics:
    """Per-posture metrics of a stack of N postures (arrays of length N; kappa NaN at a rank
    loss)."""

    sigma_min: dict[str, FloatArray]
    w: dict[str, FloatArray]
    kappa: dict[str, FloatArray]


class SingularityEvaluator:
    """The arm's Pinocchio model and the batched metrics and penalty of the module docstring."""

    def __init__(self, urdf_path: Path, tool_link: str, *, seed: int = 0,
                 rank_rtol: float = DEFAULT_RANK_RTOL) -> None:
        self.model: PinocchioArm = open_model("pinocchio", Path(urdf_path), tool_link)
        self.joint_names = list(self.model.joint_names)
        self.rank_rtol = rank_rtol
        lower, upper = self.model.limits.lower_rad, self.model.limits.upper_rad
        limited = lower < upper
        self.lower_rad = np.where(limited, lower, -CONTINUOUS_BOUND_RAD)
        self.upper_rad = np.where(limited, upper, CONTINUOUS_BOUND_RAD)
        """The planning bounds (rad): the URDF limits, +-pi for a continuous joint."""
        rng = np.random.default_rng(seed)
        sample = rng.uniform(self.lower_rad, self.upper_rad,
                             size=(REFERENCE_SAMPLES, self.dof))
        self.w_ref = float(np.median(self.w(sample)))
        """Median full-Jacobian w over :data:`REFERENCE_SAMPLES` postures in the bounds."""

    @property
    def dof(self) -> int:
        """Number of arm joints."""
        return self.model.dof

    def jacobians(self, q_rad: FloatArray) -> FloatArray:
        """N x 6 x n Jacobians at the postures ``q_rad`` (N x n, rad)."""
        return self.model.jacobians(np.atleast_2d(np.asarray(q_rad, dtype=np.float64)))

    def w(self, q_rad: FloatArray) -> FloatArray:
        """Full-Jacobian manipulability ``w`` at each posture (length N)."""
        sigma = np.linalg.svd(self.jacobians(q_rad), compute_uv=False)
        return np.asarray(np.prod(sigma, axis=1))

    def metrics(self, q_rad: FloatArray) -> PostureMetrics:
        """sigma_min, w and kappa of the full and position Jacobians at each posture."""
        jac = self.jacobians(q_rad)
        out: dict[str, dict[str, FloatArray]] = {"sigma_min": {}, "w": {}, "kappa": {}}
        for kind, rows in (("full", slice(0, 6)), ("position", slice(0, 3))):
            sigma = np.linalg.svd(jac[:, rows], compute_uv=False) + 0.0
            smax, smin = sigma[:, 0], sigma[:, -1]
            with np.errstate(divide="ignore", invalid="ignore"):
                kappa = np.where(smin > self.rank_rtol * smax, smax / smin, np.nan)
            out["sigma_min"][kind] = smin
            out["w"][kind] = np.prod(sigma, axis=1)
            out["kappa"][kind] = kappa
        return PostureMetrics(**out)

    def penalty(self, q_rad: FloatArray) -> FloatArray:
        """``w_ref / max(w_full, 1e-9 w_ref)`` at each posture (module docstring)."""
        return self.w_ref / np.maximum(self.w(q_rad), 1e-9 * self.w_ref)

    def edge_cost(self, a: FloatArray, b: FloatArray, weight: float,
                  step_rad: float = COST_STEP_RAD) -> float:
        """``integral (1 + weight p) ds`` along the segment ``a -> b`` (trapezoid rule over samples
        ``step_rad`` apart)."""
        q, length = edge_points(a, b, step_rad)
        f = 1.0 + weight * self.penalty(q)
        return length * float(np.mean(0.5 * (f[1:] + f[:-1])))

    def close(self) -> None:
        """Release the model."""
        self.model.close()
