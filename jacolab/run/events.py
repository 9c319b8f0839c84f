"""Threshold crossings of sigma_min, extremes per kind, and failure labels, from measured traces.

A downward crossing of threshold ``c`` is a tick ``k`` with ``sigma_min[k-1] >= c > sigma_min[k]``;
an upward crossing has ``sigma_min[k-1] < c <= sigma_min[k]``. Values reported are those at tick
``k``, the first tick on the new side, and beside them the sub-tick crossing: ``sigma_min`` taken
as linear between ticks ``k-1`` and ``k`` reaches ``c`` at the fraction
``f = (sigma_min[k-1] - c) / (sigma_min[k-1] - sigma_min[k])`` of the step, and the elbow angle
and time are interpolated with the same ``f``
(:func:`jacolab.kinematics.refine.crossing_fraction`). A sweep that starts below ``c`` reports
``below_from_start``; one that never goes below it reports ``never_crossed``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import MetricColumns
from jacolab.kinematics.refine import crossing_fraction
from jacolab.record.models import (
    CrossingEvent,
    FailureLabel,
    KindSummary,
    ThresholdOutcome,
    finite_or_none,
)

FloatArray = NDArray[np.float64]


def crossing_ticks(sigma_min: FloatArray, threshold: float) -> list[tuple[int, str]]:
    """Return ``[(tick, "down" | "up"), ...]`` in tick order for one threshold."""
    below = np.asarray(sigma_min) < threshold
    changes = np.flatnonzero(below[1:] != below[:-1]) + 1
    return [(int(k), "down" if below[k] else "up") for k in changes]


def find_events(
    kind: str,
    metrics: MetricColumns,
    thresholds: Sequence[float],
    t_s: FloatArray,
    elbow_deg: FloatArray,
) -> tuple[list[CrossingEvent], list[ThresholdOutcome]]:
    """Every crossing of every threshold by one kind's sigma_min, and the per-threshold outcome."""
    sigma_min = metrics.sigma_min
    events: list[CrossingEvent] = []
    outcomes: list[ThresholdOutcome] = []
    for c in thresholds:
        ticks = crossing_ticks(sigma_min, c)
        interpolated: dict[int, float] = {}
        for k, direction in ticks:
            m = metrics.at(k)
            f = crossing_fraction(float(sigma_min[k - 1]), float(sigma_min[k]), c)
            interpolated[k] = float(elbow_deg[k - 1] + f * (elbow_deg[k] - elbow_deg[k - 1]))
            events.append(
                CrossingEvent(
                    kind=kind, threshold=c, direction=direction, tick=k, t_s=float(t_s[k]),
                    elbow_deg=float(elbow_deg[k]),
                    t_s_interpolated=float(t_s[k - 1] + f * (t_s[k] - t_s[k - 1])),
                    elbow_deg_interpolated=interpolated[k],
                    sigma_min=m.sigma_min, w=m.w, kappa=m.kappa,
                    demand_rad_s=m.demand_rad_s, saturated=m.saturated,
                    joint_speed_rad_s=None if m.joint_speed_rad_s is None
                    else m.joint_speed_rad_s.tolist(),
                    u_min=m.u_min.tolist(), v_min=m.v_min.tolist(),
                )
            )
        downs = [k for k, d in ticks if d == "down"]
        starts_below = bool(sigma_min[0] < c)
        outcomes.append(
            ThresholdOutcome(
                kind=kind, threshold=c,
                outcome="below_from_start" if starts_below
                else ("crossed" if downs else "never_crossed"),
                downward=len(downs), upward=len(ticks) - len(downs),
                first_down_elbow_deg=float(elbow_deg[downs[0]]) if downs else None,
                first_down_tick=downs[0] if downs else None,
                first_down_elbow_deg_interpolated=interpolated[downs[0]] if downs else None,
            )
        )
    return events, outcomes


def summarize(kind: str, metrics: MetricColumns) -> KindSummary:
    """Extremes of one kind's metrics over the sweep."""
    sigma_min, w, rank = metrics.sigma_min, metrics.w, metrics.rank
    kappa_or_inf = np.where(np.isnan(metrics.kappa), np.inf, metrics.kappa)
    demand_or_inf = np.where(np.isnan(metrics.demand_rad_s), np.inf, metrics.demand_rad_s)
    saturated = np.flatnonzero(metrics.saturated)
    k_kappa = int(np.argmax(kappa_or_inf))
    max_demand = float(np.max(demand_or_inf))
    return KindSummary(
        kind=kind,
        min_sigma_min=float(sigma_min.min()), min_sigma_min_tick=int(sigma_min.argmin()),
        min_w=float(w.min()), min_w_tick=int(w.argmin()),
        max_kappa=metrics.at(k_kappa).kappa, max_kappa_tick=k_kappa,
        min_rank=int(rank.min()), min_rank_tick=int(rank.argmin()),
        max_demand_rad_s=max_demand if np.isfinite(max_demand) else None,
        first_saturated_tick=int(saturated[0]) if saturated.size else None,
    )


def _first(flags: NDArray[np.bool_]) -> int | None:
    """The first tick where ``flags`` is true, or None."""
    hits = np.flatnonzero(flags)
    return int(hits[0]) if hits.size else None


def kind_phrase(kind: str, rows: Sequence[str] | None = None) -> str:
    """How a message names a kind's Jacobian: ``full 6xN``, ``position-only 3xN``, or the
    rows monitored with ``--rows`` (``rows vx,vy,vz (3xN of the full)``)."""
    if kind == "full" and rows is not None and list(rows) != list(ALL_ROWS):
        return f"rows {','.join(rows)} ({len(rows)}xN of the full)"
    return "full 6xN" if kind == "full" else "position-only 3xN"


ALL_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def kind_failures(
    kind: str,
    metrics: MetricColumns,
    joint_names: Sequence[str],
    velocity_limits: FloatArray,
    task_speed: float,
    elbow_deg: FloatArray,
    rows: Sequence[str] | None = None,
) -> list[FailureLabel]:
    """Control failures measured on one kind: a rank loss, and a demand above a joint limit.
    ``rows``: the full kind's rows monitored with ``--rows`` (named in the messages)."""
    labels: list[FailureLabel] = []
    label = kind_phrase(kind, rows)
    k_rank = _first(~metrics.full_rank)
    if k_rank is not None:
        m = metrics.at(k_rank)
        labels.append(FailureLabel(
            category="control", code="rank_deficient", tick=k_rank, kind=kind,
            message=f"The {label} Jacobian drops to rank {m.rank} of {m.sigma.shape[0]} at tick "
            f"{k_rank} (elbow {elbow_deg[k_rank]:.4g} deg, sigma_min {m.sigma_min:.3g}): one task "
            "direction cannot be commanded at any joint speed.",
            value=finite_or_none(m.sigma_min), quantity="sigma_min",
        ))
    k_sat = _first(metrics.saturated)
    if k_sat is not None:
        m = metrics.at(k_sat)
        speed: float | None = None
        if m.joint_speed_rad_s is None:
            detail = "an unbounded joint speed (rank loss)"
        else:
            ratio = np.abs(m.joint_speed_rad_s) / velocity_limits
            j = int(np.argmax(ratio))
            speed = abs(float(m.joint_speed_rad_s[j]))
            detail = (f"{speed:.4g} rad/s at {joint_names[j]} "
                      f"(limit {velocity_limits[j]:.4g} rad/s)")
        labels.append(FailureLabel(
            category="control", code="joint_speed_over_limit", tick=k_sat, kind=kind,
            message=f"From tick {k_sat} (elbow {elbow_deg[k_sat]:.4g} deg) an undamped J^+ "
            f"command of {task_speed:g} task-unit/s along the {label} u_min needs {detail} (the "
            "Jacobian's demand, not a command any controller sent).",
            value=finite_or_none(speed), quantity="joint_speed_rad_s",
        ))
    return labels


def failures_note(failures: Sequence[FailureLabel]) -> str:
    """The sentence that says how many labels there are, or that the run is clean."""
    if failures:
        return f"{len(failures)} failure label(s), each raised by a measurement."
    return "Clean run: no failure label was raised."
