"""A planned path's dense singularity profile, and the path as a timed motion.

:func:`path_profile` samples the waypoint polyline every
:data:`~jacolab.plan.evaluator.PROFILE_STEP_RAD` along **every edge** (waypoints included) and
evaluates sigma_min, w and kappa of the full and position Jacobians there with the planner's own
evaluator; the means are length-weighted, ``integral f ds / L`` (trapezoid rule, ``s`` the
joint-space arc length), so a long healthy edge counts more than a short one.

:func:`timed_path` turns the polyline into ``(t_s, q_rad)`` for the monitor loop: each edge takes
``max_j |dq_j| / (speed_fraction * v_j)`` seconds (``v_j`` the URDF velocity limit; joints without
one do not limit), the samples are ``rate_hz`` apart and the last one is the goal.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import PlanError
from jacolab.plan.evaluator import PROFILE_STEP_RAD, SingularityEvaluator, path_points
from jacolab.record.models import finite_or_none
from jacolab.record.plan import KindProfile, PathProfile
from jacolab.spec.choices import DEFAULT_MAX_TICKS

FloatArray = NDArray[np.float64]

DEFAULT_SPEED_FRACTION = 0.25
"""A planned path is run with each edge's fastest joint at this fraction of its velocity limit."""

DEFAULT_RATE_HZ = 100.0
"""Tick rate (Hz) of a planned path run as a timed motion."""


def weighted_mean(values: FloatArray, s: FloatArray) -> float:
    """``integral values ds / (s[-1] - s[0])`` (trapezoid); the plain mean for a zero length."""
    length = float(s[-1] - s[0])
    if length <= 0.0:
        return float(np.mean(values))
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(s)) / length)


def path_profile(evaluator: SingularityEvaluator, waypoints: FloatArray,
                 step_rad: float = PROFILE_STEP_RAD) -> PathProfile:
    """The module docstring's profile of the polyline ``waypoints`` (k x n, rad)."""
    q, s, edge = path_points(np.asarray(waypoints, dtype=np.float64), step_rad)
    m = evaluator.metrics(q)
    kinds = []
    for kind in ("full", "position"):
        smin, w, kappa = m.sigma_min[kind], m.w[kind], m.kappa[kind]
        kinds.append(KindProfile(
            kind=kind, sigma_min=smin.tolist(), w=w.tolist(),
            kappa=[finite_or_none(x) for x in kappa.tolist()],
            min_sigma_min=float(smin.min()), min_w=float(w.min()),
            mean_sigma_min=weighted_mean(smin, s), mean_w=weighted_mean(w, s)))
    return PathProfile(step_rad=step_rad, s_rad=s.tolist(), edge=edge.tolist(),
                       q_rad=q.tolist(), kinds=kinds)


def timed_path(waypoints: FloatArray, velocity_rad_s: FloatArray, *,
               speed_fraction: float = DEFAULT_SPEED_FRACTION, rate_hz: float = DEFAULT_RATE_HZ,
               max_ticks: int = DEFAULT_MAX_TICKS) -> tuple[FloatArray, FloatArray]:
    """``(t_s, q_rad)`` of the polyline as a timed motion (module docstring)."""
    wp = np.asarray(waypoints, dtype=np.float64)
    speed = np.where(np.isfinite(velocity_rad_s), speed_fraction * velocity_rad_s, np.inf)
    steps = np.abs(np.diff(wp, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        per_joint = np.where(steps > 0.0, steps / speed, 0.0)
    durations = per_joint.max(axis=1) if len(per_joint) else np.zeros(0)
    if len(durations) and not np.isfinite(speed).any():  # no limits at all: 1 rad/s
        durations = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    knots = np.concatenate([[0.0], np.cumsum(durations)])
    total = float(knots[-1])
    n = max(2, math.ceil(total * rate_hz) + 1)
    if n > max_ticks:
        raise PlanError(f"The planned path would take {total:.6g} s, {n:,} ticks at "
                        f"{rate_hz:g} Hz, above the cap of {max_ticks:,} ticks.")
    t = np.linspace(0.0, total, n) if total > 0.0 else np.linspace(0.0, 1.0 / rate_hz, n)
    if total <= 0.0:
        return t, np.tile(wp[-1], (n, 1))
    q = np.column_stack([np.interp(t, knots, wp[:, j]) for j in range(wp.shape[1])])
    q[-1] = wp[-1]
    return t, q
