"""Threshold crossings (both directions), outcomes and extremes on synthetic metric sequences."""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.kinematics.metrics import MetricColumns, stacked_metrics
from jacolab.run.events import crossing_ticks, find_events, kind_failures, summarize


def _metrics(sigma_mins: list[float]) -> MetricColumns:
    """Metrics of 2x2 diagonal Jacobians diag(1, s) for each s."""
    return stacked_metrics(np.stack([np.diag([1.0, s]) for s in sigma_mins]), task_speed=0.1,
                           velocity_limits_rad_s=np.array([3.0, 3.0]))


def test_crossings_are_found_downward_and_upward() -> None:
    s = np.array([0.3, 0.2, 0.05, 0.01, 0.04, 0.2])
    assert crossing_ticks(s, 0.1) == [(2, "down"), (5, "up")]
    assert crossing_ticks(s, 0.02) == [(3, "down"), (4, "up")]
    assert crossing_ticks(s, 0.001) == []


def test_equality_counts_as_not_below() -> None:
    assert crossing_ticks(np.array([0.2, 0.1, 0.05]), 0.1) == [(2, "down")]


def test_outcomes_are_explicit_for_every_threshold() -> None:
    sig = [0.3, 0.2, 0.05, 0.01, 0.04, 0.2]
    t = np.arange(6) * 0.1
    elbow = np.array([90.0, 70.0, 50.0, 30.0, 10.0, 0.0])
    events, outcomes = find_events("full", _metrics(sig), [0.5, 0.1, 0.02, 0.001], t, elbow)
    by = {o.threshold: o for o in outcomes}
    assert by[0.5].outcome == "below_from_start"
    assert by[0.1].outcome == "crossed" and by[0.1].first_down_elbow_deg == 50.0
    assert (by[0.1].downward, by[0.1].upward) == (1, 1)
    assert by[0.001].outcome == "never_crossed" and by[0.001].first_down_tick is None
    down = next(e for e in events if e.threshold == 0.02 and e.direction == "down")
    assert (down.tick, down.t_s, down.elbow_deg) == (3, pytest.approx(0.3), 30.0)
    assert down.sigma_min == pytest.approx(0.01)
    assert down.demand_rad_s == pytest.approx(10.0)
    assert down.saturated


def test_summary_and_failures_come_from_the_measurements() -> None:
    metrics = _metrics([0.3, 0.05, 0.02, 1e-13])
    summary = summarize("position", metrics)
    assert summary.min_rank == 1 and summary.min_rank_tick == 3
    assert summary.max_kappa is None and summary.max_demand_rad_s is None
    # 0.1 / 0.05 = 2 rad/s is inside the 3 rad/s limit; 0.1 / 0.02 = 5 rad/s is not.
    assert summary.first_saturated_tick == 2
    labels = kind_failures("position", metrics, ["a", "b"], np.array([3.0, 3.0]), 0.1,
                           np.array([90.0, 45.0, 20.0, 0.0]))
    codes = {f.code: f for f in labels}
    assert codes["rank_deficient"].tick == 3
    assert codes["joint_speed_over_limit"].tick == 2
    assert "5 rad/s at b" in codes["joint_speed_over_limit"].message
    assert codes["joint_speed_over_limit"].category == "control"


def test_a_clean_sequence_raises_no_label() -> None:
    metrics = _metrics([0.5, 0.4, 0.3])
    assert kind_failures("full", metrics, ["a", "b"], np.array([3.0, 3.0]), 0.1,
                         np.array([3.0, 2.0, 1.0])) == []
